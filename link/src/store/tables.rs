//! The redb tables of a link store and their keys.

use glide_messages::VehicleId;
use redb::TableDefinition;

use crate::identity::{EntryKey, MessageId};
use crate::stream::Stream;

/// Counters that outlive a boot: `"epoch"`, the boot epoch of the last open.
pub(super) const META: TableDefinition<'_, &str, u64> = TableDefinition::new("meta");
/// The outbox: (destination, stream, epoch, seq) → the sealed frame.
pub(super) const OUTBOX: TableDefinition<'_, (u16, u8, u32, u64), &[u8]> = TableDefinition::new("outbox");
/// The receiver's high-water marks: (source, epoch, stream) → hwm.
pub(super) const MARKS: TableDefinition<'_, (u16, u32, u8), u64> = TableDefinition::new("marks");
/// The receiver's floors: source → its oldest live boot epoch.
pub(super) const FLOORS: TableDefinition<'_, u16, u32> = TableDefinition::new("floors");

/// The receiver's journal: (source, epoch, stream, seq) → the delivered message's frame.
pub(super) const JOURNAL: TableDefinition<'_, (u16, u32, u8, u64), &[u8]> = TableDefinition::new("journal");

/// The key under which a delivered message's identity is journaled.
pub(super) fn journal_key(id: &MessageId) -> (u16, u32, u8, u64) {
    (id.source.0, id.epoch, id.stream.code(), id.seq)
}

/// The key under which `key` is stored.
pub(super) fn outbox_key(key: &EntryKey) -> (u16, u8, u32, u64) {
    (key.dest.0, key.stream.code(), key.epoch, key.seq)
}

/// The entry key of a stored outbox key, if its stream code is known.
pub(super) fn entry_key((dest, stream, epoch, seq): (u16, u8, u32, u64)) -> Option<EntryKey> {
    Some(EntryKey { dest: VehicleId(dest), stream: Stream::from_code(stream)?, epoch, seq })
}
