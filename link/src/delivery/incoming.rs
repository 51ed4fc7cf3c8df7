//! One stream of one peer's boot as this vehicle receives it: the high-water mark, what is
//! durable, and what waits for a gap to fill.

use std::collections::BTreeMap;

use glide_messages::WireMessage;

use crate::frame::Ack;
use crate::stream::Stream;

/// An arrived message waiting for its turn.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Slot {
    /// A message to deliver.
    Message(WireMessage),
    /// An authentic frame whose message did not decode: its turn passes without delivery.
    Rejected,
}

/// What became of an arrived sequence number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Admit {
    /// New, and now buffered (or ready to drain).
    Accepted,
    /// Seen before.
    Duplicate,
    /// Further ahead than the buffer reaches.
    Overrun,
}

/// Receiver state of one (source, epoch, stream).
///
/// `hwm` is the high-water mark: in a never-drop stream every sequence number up to it has
/// been delivered in order; in a latest-only or expiring stream it is the newest number
/// taken. `committed` is the part of it that is durable, and what acknowledgements say.
#[derive(Debug, Clone, Default)]
pub(super) struct InStream {
    pub(super) committed: u64,
    pub(super) hwm: u64,
    buffer: BTreeMap<u64, Slot>,
}

impl InStream {
    /// The state restored from a durable high-water mark.
    pub(super) fn restored(hwm: u64) -> Self {
        Self { committed: hwm, hwm, buffer: BTreeMap::new() }
    }

    /// Offer an arrived message of a never-drop stream; `limit` is how far past the
    /// high-water mark the buffer reaches.
    pub(super) fn admit(&mut self, seq: u64, slot: Slot, limit: u64) -> Admit {
        if seq <= self.hwm || self.buffer.contains_key(&seq) {
            return Admit::Duplicate;
        }
        if seq - self.hwm > limit {
            return Admit::Overrun;
        }
        self.buffer.insert(seq, slot);
        Admit::Accepted
    }

    /// Take every buffered slot that is next in order, advancing the high-water mark.
    pub(super) fn drain(&mut self) -> Vec<(u64, Slot)> {
        let mut out = Vec::new();
        while let Some(next) = self.hwm.checked_add(1) {
            let Some(slot) = self.buffer.remove(&next) else { break };
            self.hwm = next;
            out.push((next, slot));
        }
        out
    }

    /// Raise the durable mark (never lowers it).
    pub(super) fn commit(&mut self, hwm: u64) {
        self.committed = self.committed.max(hwm.min(self.hwm));
    }

    fn received(&self, seq: u64) -> bool {
        seq <= self.hwm || self.buffer.contains_key(&seq)
    }

    /// The acknowledgement of this state: cumulative up to what is durable, and the
    /// arrived numbers above it.
    pub(super) fn ack(&self, stream: Stream, epoch: u32) -> Ack {
        let mut selective = 0u64;
        for i in 0..64u64 {
            if self.received(self.committed.saturating_add(1 + i)) {
                selective |= 1 << i;
            }
        }
        Ack { stream, epoch, cumulative: self.committed, selective }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_order_arrivals_wait_for_the_gap_and_drain_in_order() {
        let mut s = InStream::default();
        assert_eq!(s.admit(2, Slot::Rejected, 10), Admit::Accepted);
        assert_eq!(s.admit(3, Slot::Rejected, 10), Admit::Accepted);
        assert!(s.drain().is_empty());
        assert_eq!(s.admit(3, Slot::Rejected, 10), Admit::Duplicate);
        assert_eq!(s.admit(12, Slot::Rejected, 10), Admit::Overrun);
        assert_eq!(s.admit(1, Slot::Rejected, 10), Admit::Accepted);
        assert_eq!(s.drain().iter().map(|(q, _)| *q).collect::<Vec<_>>(), vec![1, 2, 3]);
        assert_eq!(s.admit(2, Slot::Rejected, 10), Admit::Duplicate);
    }

    #[test]
    fn acks_say_what_is_durable_and_select_what_arrived_beyond() {
        let mut s = InStream::default();
        for seq in [1, 2, 4, 6] {
            s.admit(seq, Slot::Rejected, 100);
        }
        s.drain();
        s.commit(1);
        let ack = s.ack(Stream::Map, 3);
        assert_eq!((ack.cumulative, ack.epoch), (1, 3));
        // 2 arrived (delivered, not yet durable), 3 and 5 did not.
        assert_eq!(ack.selected().collect::<Vec<_>>(), vec![2, 4, 6]);
        s.commit(99);
        assert_eq!(s.committed, 2);
    }
}
