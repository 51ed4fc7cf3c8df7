//! The outbox's disk quota: what it holds, and what goes when a new entry does not fit.
//!
//! The quota counts the sealed frames' bytes. When an entry does not fit, expired entries
//! go first (they would never be sent again), then latest-only entries, oldest first
//! (each is only the newest of its kind so far); if it still does not fit, the send is
//! refused, whatever its stream. A latest-only entry always replaces its predecessor of
//! the same (destination, stream).

use std::collections::{BTreeMap, BTreeSet};

use crate::identity::{EntryKey, Expiry};
use crate::stream::{Stream, StreamClass};
use glide_messages::VehicleId;

use super::error::SendError;

/// The bytes an outbox holds against its limit.
#[derive(Debug, Clone)]
pub(super) struct Quota {
    limit: u64,
    used: u64,
    entries: BTreeMap<EntryKey, u64>,
    latest: BTreeSet<EntryKey>,
    expiring: BTreeMap<EntryKey, Expiry>,
}

impl Quota {
    pub(super) fn new(limit: u64) -> Self {
        Self { limit, used: 0, entries: BTreeMap::new(), latest: BTreeSet::new(), expiring: BTreeMap::new() }
    }

    /// Bytes held.
    pub(super) fn used(&self) -> u64 {
        self.used
    }

    /// Entries held.
    pub(super) fn len(&self) -> usize {
        self.entries.len()
    }

    /// Entries held per (destination, stream).
    pub(super) fn depth(&self, dest: VehicleId, stream: Stream) -> usize {
        let lo = EntryKey { dest, stream, epoch: 0, seq: 0 };
        let hi = EntryKey { dest, stream, epoch: u32::MAX, seq: u64::MAX };
        self.entries.range(lo..=hi).count()
    }

    /// Which entries must go for a new entry of `len` bytes in (`dest`, `stream`) at the
    /// sender's time `now_us`, or why it cannot be queued. Changes nothing.
    pub(super) fn plan(
        &self,
        dest: VehicleId,
        stream: Stream,
        len: u64,
        now_us: u64,
    ) -> Result<Vec<EntryKey>, SendError> {
        let mut evict: BTreeSet<EntryKey> = BTreeSet::new();
        if stream.class() == StreamClass::LatestOnly {
            evict.extend(self.latest.iter().filter(|k| k.dest == dest && k.stream == stream));
        }
        evict.extend(self.expiring.iter().filter(|(_, x)| x.expired_at(now_us)).map(|(k, _)| *k));
        let freed =
            |evict: &BTreeSet<EntryKey>| evict.iter().map(|k| self.entries.get(k).copied().unwrap_or(0)).sum::<u64>();
        let fits = |evict: &BTreeSet<EntryKey>| self.used - freed(evict) + len <= self.limit;
        if !fits(&evict) {
            let mut latest: Vec<EntryKey> = self.latest.iter().filter(|k| !evict.contains(k)).copied().collect();
            latest.sort_by_key(|k| (k.epoch, k.seq));
            let mut extra = BTreeSet::new();
            for key in latest {
                extra.insert(key);
                let mut all = evict.clone();
                all.extend(&extra);
                if fits(&all) {
                    break;
                }
            }
            let mut all = evict.clone();
            all.extend(&extra);
            if !fits(&all) {
                return Err(SendError::QuotaFull { used: self.used, limit: self.limit, needed: len });
            }
            evict = all;
        }
        Ok(evict.into_iter().collect())
    }

    /// Count an entry in.
    pub(super) fn insert(&mut self, key: EntryKey, len: u64, expiry: Option<Expiry>) {
        if let Some(old) = self.entries.insert(key, len) {
            self.used -= old;
        }
        self.used += len;
        match key.stream.class() {
            StreamClass::LatestOnly => {
                self.latest.insert(key);
            }
            StreamClass::Expiring => {
                if let Some(expiry) = expiry {
                    self.expiring.insert(key, expiry);
                }
            }
            StreamClass::NeverDrop => {}
        }
    }

    /// Count an entry out.
    pub(super) fn remove(&mut self, key: &EntryKey) {
        if let Some(len) = self.entries.remove(key) {
            self.used -= len;
        }
        self.latest.remove(key);
        self.expiring.remove(key);
    }

    /// Count out every entry of (`dest`, `stream`, `epoch`) up to `seq`.
    pub(super) fn remove_up_to(&mut self, dest: VehicleId, stream: Stream, epoch: u32, seq: u64) {
        let lo = EntryKey { dest, stream, epoch, seq: 0 };
        let hi = EntryKey { dest, stream, epoch, seq };
        let keys: Vec<EntryKey> = self.entries.range(lo..=hi).map(|(k, _)| *k).collect();
        for key in keys {
            self.remove(&key);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(stream: Stream, seq: u64) -> EntryKey {
        EntryKey { dest: VehicleId(2), stream, epoch: 1, seq }
    }

    #[test]
    fn a_latest_only_entry_replaces_its_predecessor_even_with_room() {
        let mut q = Quota::new(1_000);
        q.insert(key(Stream::VehicleState, 1), 100, None);
        q.insert(key(Stream::Heartbeat, 1), 100, None);
        assert_eq!(q.plan(VehicleId(2), Stream::VehicleState, 100, 0).unwrap(), vec![key(Stream::VehicleState, 1)]);
        assert!(q.plan(VehicleId(3), Stream::VehicleState, 100, 0).unwrap().is_empty());
    }

    #[test]
    fn expired_then_latest_only_entries_make_room_then_sends_are_refused() {
        let mut q = Quota::new(400);
        q.insert(key(Stream::ScoutTask, 1), 100, Some(Expiry { created_us: 0, lifetime_us: 10 }));
        q.insert(key(Stream::Heartbeat, 1), 100, None);
        q.insert(key(Stream::Victims, 1), 200, None);
        assert_eq!(q.used(), 400);
        // At time 5 the scout task is fresh: only the heartbeat can go.
        assert_eq!(q.plan(VehicleId(2), Stream::Victims, 100, 5).unwrap(), vec![key(Stream::Heartbeat, 1)]);
        // At time 10 it has expired and goes first, wanted or not.
        assert_eq!(q.plan(VehicleId(2), Stream::Victims, 50, 10).unwrap(), vec![key(Stream::ScoutTask, 1)]);
        assert_eq!(
            q.plan(VehicleId(2), Stream::Victims, 200, 10).unwrap(),
            vec![key(Stream::ScoutTask, 1), key(Stream::Heartbeat, 1)]
        );
        assert_eq!(
            q.plan(VehicleId(2), Stream::Victims, 201, 10),
            Err(SendError::QuotaFull { used: 400, limit: 400, needed: 201 })
        );
        q.remove_up_to(VehicleId(2), Stream::Victims, 1, 1);
        assert_eq!(q.used(), 200);
    }
}
