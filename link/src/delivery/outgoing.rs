//! One stream's queue towards one peer: what is waiting, what is in flight, when to resend.

use std::collections::BTreeMap;
use std::ops::Bound;
use std::sync::Arc;

use crate::frame::Ack;
use crate::identity::{Expiry, Outgoing};
use crate::stream::{Stream, StreamClass};

use super::backoff::RttEstimator;

/// An outbox entry as the protocol tracks it.
#[derive(Debug, Clone)]
pub(super) struct OutEntry {
    pub(super) frame: Arc<[u8]>,
    pub(super) expiry: Option<Expiry>,
    /// Transmissions so far.
    pub(super) sends: u32,
    /// Transmissions since the backoff was last reset.
    attempt: u32,
    last_sent_us: u64,
    due_us: u64,
}

/// What an acknowledgement did to the queue.
#[derive(Debug, Default)]
pub(super) struct AckOutcome {
    /// Entries the acknowledgement let go.
    pub(super) removed: usize,
    /// Round-trip samples from entries sent once.
    pub(super) rtt_samples: Vec<u64>,
}

/// The queue of one (peer, stream), ordered by (epoch, seq).
#[derive(Debug, Clone)]
pub(super) struct OutStream {
    stream: Stream,
    entries: BTreeMap<(u32, u64), OutEntry>,
    /// The last key sent for the first time: every key up to it is in flight.
    cursor: Option<(u32, u64)>,
}

impl OutStream {
    pub(super) fn new(stream: Stream) -> Self {
        Self { stream, entries: BTreeMap::new(), cursor: None }
    }

    /// Queued entries, in flight or not.
    pub(super) fn len(&self) -> usize {
        self.entries.len()
    }

    /// The oldest boot epoch with an entry queued.
    pub(super) fn oldest_epoch(&self) -> Option<u32> {
        self.entries.keys().next().map(|k| k.0)
    }

    /// Queue an entry. In a latest-only stream it replaces every older one.
    pub(super) fn insert(&mut self, out: Outgoing) {
        let key = (out.key.epoch, out.key.seq);
        if self.stream.class() == StreamClass::LatestOnly {
            self.entries.retain(|k, _| *k > key);
            if self.entries.keys().any(|k| *k > key) {
                return;
            }
        }
        let entry = OutEntry { frame: out.frame, expiry: out.expiry, sends: 0, attempt: 0, last_sent_us: 0, due_us: 0 };
        self.entries.insert(key, entry);
        if self.cursor.is_some_and(|c| key <= c) {
            // Only a restored or out-of-order insert lands behind the cursor: send it anew.
            self.cursor = self.entries.range(..key).next_back().map(|(k, _)| *k);
        }
    }

    /// Drop one entry (evicted by the outbox's quota).
    pub(super) fn remove(&mut self, epoch: u32, seq: u64) -> bool {
        self.entries.remove(&(epoch, seq)).is_some()
    }

    fn in_flight(&self) -> impl Iterator<Item = (&(u32, u64), &OutEntry)> {
        let upper = self.cursor.map_or(Bound::Excluded((0, 0)), Bound::Included);
        self.entries.range((Bound::Unbounded, upper))
    }

    fn in_flight_count(&self) -> usize {
        self.in_flight().count()
    }

    /// The next entry to send for the first time, if the window and the stream's order
    /// allow one: a never-drop stream sends a newer boot's entries only once the older
    /// boots' are all acknowledged, so the receiver's order holds across the sender's
    /// restarts.
    pub(super) fn next_new(&self, window: usize) -> Option<(u32, u64)> {
        if self.in_flight_count() >= window {
            return None;
        }
        let lower = self.cursor.map_or(Bound::Unbounded, Bound::Excluded);
        let (key, _) = self.entries.range((lower, Bound::Unbounded)).next()?;
        let oldest = self.oldest_epoch()?;
        if self.stream.class() == StreamClass::NeverDrop && key.0 != oldest {
            return None;
        }
        Some(*key)
    }

    /// In-flight entries whose resend is due.
    pub(super) fn due(&self, now_us: u64) -> Vec<(u32, u64)> {
        self.in_flight().filter(|(_, e)| e.due_us <= now_us).map(|(k, _)| *k).collect()
    }

    /// The frame of an entry.
    pub(super) fn frame(&self, key: (u32, u64)) -> Option<&Arc<[u8]>> {
        self.entries.get(&key).map(|e| &e.frame)
    }

    /// Record a transmission of `key` at `now_us`; returns true when it was a resend.
    pub(super) fn mark_sent(&mut self, key: (u32, u64), now_us: u64, rtt: &RttEstimator) -> bool {
        let Some(entry) = self.entries.get_mut(&key) else { return false };
        entry.sends += 1;
        entry.attempt += 1;
        entry.last_sent_us = now_us;
        entry.due_us = now_us.saturating_add(rtt.backoff_us(entry.attempt));
        if self.cursor.is_none_or(|c| key > c) {
            self.cursor = Some(key);
        }
        entry.sends > 1
    }

    /// Apply an acknowledgement from the peer.
    pub(super) fn ack(&mut self, ack: &Ack, now_us: u64, rtt: &RttEstimator) -> AckOutcome {
        let mut outcome = AckOutcome::default();
        let acked: Vec<(u32, u64)> =
            self.entries.range((ack.epoch, 0)..=(ack.epoch, ack.cumulative)).map(|(k, _)| *k).collect();
        for key in acked {
            if let Some(entry) = self.entries.remove(&key) {
                outcome.removed += 1;
                if entry.sends == 1 {
                    outcome.rtt_samples.push(now_us.saturating_sub(entry.last_sent_us));
                }
            }
        }
        // Selectively acknowledged entries have arrived: keep them (they are not durable
        // at the receiver yet) but hold their resend back to the cap. Unacknowledged
        // entries below the highest selected one were probably lost: resend them now,
        // unless sent within the last round trip.
        let mut highest = None;
        for seq in ack.selected() {
            if let Some(entry) = self.entries.get_mut(&(ack.epoch, seq)) {
                if entry.sends > 0 {
                    entry.due_us = entry.due_us.max(now_us.saturating_add(rtt.max_us()));
                    highest = Some(seq);
                }
            }
        }
        if let Some(highest) = highest {
            let sel = ack.selective;
            let srtt = rtt.srtt_us();
            let lower = (ack.epoch, ack.cumulative.saturating_add(1));
            let upper = self.cursor.unwrap_or((0, 0)).min((ack.epoch, highest));
            let holes = if lower <= upper { Some(self.entries.range_mut(lower..=upper)) } else { None };
            for (key, entry) in holes.into_iter().flatten() {
                let bit = key.1.checked_sub(ack.cumulative.saturating_add(1));
                let selected = bit.is_some_and(|b| b < 64 && sel & (1 << b) != 0);
                if !selected && entry.sends > 0 && now_us.saturating_sub(entry.last_sent_us) >= srtt {
                    entry.due_us = now_us;
                }
            }
        }
        outcome
    }

    /// The peer is back: reset every in-flight entry's backoff, and make those sent at
    /// least `min_age_us` ago (lost, most likely) due now; younger ones may still arrive.
    pub(super) fn reset_backoff(&mut self, now_us: u64, min_age_us: u64, rtt: &RttEstimator) {
        let upper = self.cursor.map_or(Bound::Excluded((0, 0)), Bound::Included);
        for (_, entry) in self.entries.range_mut((Bound::Unbounded, upper)) {
            entry.attempt = 0;
            if now_us.saturating_sub(entry.last_sent_us) >= min_age_us {
                entry.due_us = now_us;
            } else {
                entry.due_us = entry.due_us.min(entry.last_sent_us.saturating_add(rtt.backoff_us(1)));
            }
        }
    }

    /// Remove the entries expired at `now_us`; returns their keys.
    pub(super) fn expire(&mut self, now_us: u64) -> Vec<(u32, u64)> {
        let expired: Vec<(u32, u64)> = self
            .entries
            .iter()
            .filter(|(_, e)| e.expiry.is_some_and(|x| x.expired_at(now_us)))
            .map(|(k, _)| *k)
            .collect();
        for key in &expired {
            self.entries.remove(key);
        }
        expired
    }

    /// The earliest time something is to be done: a resend, a first send the window
    /// allows (`now_us`), or an expiry.
    pub(super) fn deadline(&self, now_us: u64, window: usize) -> Option<u64> {
        if self.entries.is_empty() {
            return None;
        }
        let resend = self.in_flight().map(|(_, e)| e.due_us).min();
        let send = self.next_new(window).map(|_| now_us);
        let expiry = match self.stream.class() {
            StreamClass::Expiring => self.entries.values().filter_map(|e| e.expiry.map(|x| x.deadline_us())).min(),
            StreamClass::NeverDrop | StreamClass::LatestOnly => None,
        };
        [resend, send, expiry].into_iter().flatten().min()
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::VehicleId;

    use super::*;
    use crate::identity::EntryKey;

    fn entry(stream: Stream, epoch: u32, seq: u64) -> Outgoing {
        Outgoing {
            key: EntryKey { dest: VehicleId(2), stream, epoch, seq },
            expiry: None,
            frame: Arc::from(vec![seq as u8; 10]),
        }
    }

    fn rtt() -> RttEstimator {
        RttEstimator::new(100, 10, 1_000)
    }

    #[test]
    fn the_window_bounds_frames_in_flight_and_acks_open_it() {
        let mut q = OutStream::new(Stream::Map);
        for seq in 1..=5 {
            q.insert(entry(Stream::Map, 1, seq));
        }
        let rtt = rtt();
        for expected in 1..=2 {
            let key = q.next_new(2).unwrap();
            assert_eq!(key, (1, expected));
            q.mark_sent(key, 0, &rtt);
        }
        assert_eq!(q.next_new(2), None);
        let ack = Ack { stream: Stream::Map, epoch: 1, cumulative: 1, selective: 0 };
        let outcome = q.ack(&ack, 30, &rtt);
        assert_eq!((outcome.removed, outcome.rtt_samples), (1, vec![30]));
        assert_eq!(q.next_new(2), Some((1, 3)));
    }

    #[test]
    fn a_newer_boot_waits_for_the_older_boot_to_be_acknowledged() {
        let mut q = OutStream::new(Stream::Victims);
        q.insert(entry(Stream::Victims, 1, 7));
        q.insert(entry(Stream::Victims, 2, 1));
        let rtt = rtt();
        q.mark_sent(q.next_new(8).unwrap(), 0, &rtt);
        assert_eq!(q.next_new(8), None);
        q.ack(&Ack { stream: Stream::Victims, epoch: 1, cumulative: 7, selective: 0 }, 5, &rtt);
        assert_eq!(q.next_new(8), Some((2, 1)));
    }

    #[test]
    fn latest_only_keeps_the_newest_alone() {
        let mut q = OutStream::new(Stream::VehicleState);
        q.insert(entry(Stream::VehicleState, 1, 1));
        q.insert(entry(Stream::VehicleState, 1, 3));
        q.insert(entry(Stream::VehicleState, 1, 2));
        assert_eq!(q.len(), 1);
        assert_eq!(q.next_new(8), Some((1, 3)));
    }

    #[test]
    fn resends_back_off_and_a_selective_ack_triggers_a_fast_resend_of_the_hole() {
        let mut q = OutStream::new(Stream::Map);
        let rtt = rtt();
        for seq in 1..=4 {
            q.insert(entry(Stream::Map, 1, seq));
            q.mark_sent((1, seq), 0, &rtt);
        }
        assert!(q.due(99).is_empty());
        assert_eq!(q.due(100).len(), 4);
        assert!(q.mark_sent((1, 1), 100, &rtt));
        assert_eq!(q.due(299), vec![(1, 2), (1, 3), (1, 4)]);
        // 2 and 4 arrived (bits 1 and 3 above cumulative 0 name seqs 2 and 4): 3 is a hole,
        // and so is 1, resent too recently to be due again.
        let ack = Ack { stream: Stream::Map, epoch: 1, cumulative: 0, selective: 0b1010 };
        q.ack(&ack, 150, &rtt);
        assert_eq!(q.due(150), vec![(1, 3)]);
    }
}
