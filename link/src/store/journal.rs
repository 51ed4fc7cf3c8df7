//! The receiver's journal: every never-drop message this vehicle was delivered, kept so
//! that a restarted process (or a restarted actor) is replayed what it had been told.
//!
//! Entries are the messages' `glide-messages` frames keyed by identity, committed with the
//! marks that acknowledge them: what was acknowledged is in the journal. The journal is
//! bounded: past its limit the oldest map evidence goes first (in (source, epoch, seq)
//! order); victims and recovery requests are never evicted.

use std::collections::BTreeMap;

use crate::identity::MessageId;
use crate::stream::Stream;

/// The journal's bytes against its limit.
#[derive(Debug, Clone)]
pub(crate) struct JournalBook {
    limit: u64,
    used: u64,
    entries: BTreeMap<MessageId, u64>,
}

impl JournalBook {
    pub(crate) fn new(limit: u64) -> Self {
        Self { limit, used: 0, entries: BTreeMap::new() }
    }

    /// Bytes held.
    pub(crate) fn used(&self) -> u64 {
        self.used
    }

    /// Count an entry in; returns the map entries to delete to stay within the limit.
    pub(crate) fn insert(&mut self, id: MessageId, len: u64) -> Vec<MessageId> {
        if let Some(old) = self.entries.insert(id, len) {
            self.used -= old;
        }
        self.used += len;
        let mut evict = Vec::new();
        if self.used <= self.limit {
            return evict;
        }
        let map: Vec<MessageId> = {
            let mut map: Vec<MessageId> = self.entries.keys().filter(|k| k.stream == Stream::Map).copied().collect();
            map.sort_by_key(|k| (k.source, k.epoch, k.seq));
            map
        };
        for key in map {
            if self.used <= self.limit {
                break;
            }
            if let Some(len) = self.entries.remove(&key) {
                self.used -= len;
                evict.push(key);
            }
        }
        evict
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::VehicleId;

    fn id(stream: Stream, seq: u64) -> MessageId {
        MessageId { source: VehicleId(2), epoch: 1, stream, seq }
    }

    #[test]
    fn past_the_limit_the_oldest_map_entries_go_and_victims_stay() {
        let mut book = JournalBook::new(300);
        assert!(book.insert(id(Stream::Victims, 1), 100).is_empty());
        assert!(book.insert(id(Stream::Map, 1), 100).is_empty());
        assert!(book.insert(id(Stream::Map, 2), 100).is_empty());
        assert_eq!(book.insert(id(Stream::Victims, 2), 100), vec![id(Stream::Map, 1)]);
        assert_eq!(book.insert(id(Stream::Victims, 3), 150), vec![id(Stream::Map, 2)]);
        // Only victims left: they stay, over the limit.
        assert!(book.insert(id(Stream::Victims, 4), 100).is_empty());
        assert_eq!(book.used(), 450);
    }
}
