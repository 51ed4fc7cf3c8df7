//! What the endpoint holds unacknowledged per (peer, stream), and since when: the outbox
//! depth and the oldest unacknowledged age of the operator view.
//!
//! Times are this vehicle's monotonic clock; entries restored from the store count from
//! the moment they were restored (their age before the restart is not kept).

use std::collections::BTreeMap;

use glide_messages::VehicleId;

use crate::identity::EntryKey;
use crate::stream::Stream;

/// Unacknowledged entries by (peer, stream), each with the time it was queued.
#[derive(Debug, Default)]
pub(super) struct Backlog {
    queued: BTreeMap<(VehicleId, Stream), BTreeMap<(u32, u64), u64>>,
}

/// One (peer, stream)'s backlog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Depth {
    /// Entries unacknowledged.
    pub(super) entries: u64,
    /// When the oldest of them was queued.
    pub(super) oldest_us: u64,
}

impl Backlog {
    /// `key` was queued at `now_us`.
    pub(super) fn add(&mut self, key: EntryKey, now_us: u64) {
        self.queued.entry((key.dest, key.stream)).or_default().insert((key.epoch, key.seq), now_us);
    }

    /// `key` is gone (expired or evicted).
    pub(super) fn remove(&mut self, key: EntryKey) {
        if let Some(q) = self.queued.get_mut(&(key.dest, key.stream)) {
            q.remove(&(key.epoch, key.seq));
        }
    }

    /// `dest` acknowledged every entry of (`stream`, `epoch`) up to `cumulative`.
    pub(super) fn acknowledged(&mut self, dest: VehicleId, stream: Stream, epoch: u32, cumulative: u64) {
        if let Some(q) = self.queued.get_mut(&(dest, stream)) {
            let acked: Vec<(u32, u64)> = q.range((epoch, 0)..=(epoch, cumulative)).map(|(k, _)| *k).collect();
            for key in acked {
                q.remove(&key);
            }
        }
    }

    /// Every (peer, stream) with entries, with its depth.
    pub(super) fn depths(&self) -> Vec<((VehicleId, Stream), Depth)> {
        self.queued
            .iter()
            .filter(|(_, q)| !q.is_empty())
            .map(|(k, q)| {
                // Entries are queued in stream order, so the first is the oldest.
                let oldest_us = q.values().next().copied().unwrap_or(0);
                (*k, Depth { entries: q.len() as u64, oldest_us })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(seq: u64) -> EntryKey {
        EntryKey { dest: VehicleId(1), stream: Stream::Victims, epoch: 2, seq }
    }

    #[test]
    fn cumulative_acknowledgements_shrink_the_backlog_from_its_oldest() {
        let mut b = Backlog::default();
        for seq in 1..=5 {
            b.add(key(seq), seq * 10);
        }
        b.add(EntryKey { epoch: 3, ..key(1) }, 60);
        b.acknowledged(VehicleId(1), Stream::Victims, 2, 3);
        assert_eq!(b.depths(), vec![((VehicleId(1), Stream::Victims), Depth { entries: 3, oldest_us: 40 })]);
        b.remove(key(4));
        b.acknowledged(VehicleId(1), Stream::Victims, 2, 5);
        assert_eq!(b.depths()[0].1, Depth { entries: 1, oldest_us: 60 });
        b.acknowledged(VehicleId(1), Stream::Victims, 3, 1);
        assert!(b.depths().is_empty());
    }
}
