//! The store's writer: one thread that owns every write and commits them in groups.
//!
//! Writes queue on a channel in the order they were issued. The writer takes the first,
//! then whatever else is already waiting (up to [`MAX_GROUP`]), applies them all in one
//! write transaction with `Durability::Immediate` and resolves their receipts once
//! `commit()` has returned: a burst of sends costs one disk sync, and no caller blocks on
//! one. After a failed commit every later write fails too (the store is poisoned), so a
//! stream's stored sequence numbers never have a gap.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;

use redb::{Database, Durability, ReadableTable};

use crate::delivery::{Floor, Mark};
use crate::identity::{EntryKey, MessageId};
use crate::stream::Stream;
use glide_messages::VehicleId;

use super::error::StoreError;
use super::receipt::Resolver;
use super::tables::{journal_key, outbox_key, FLOORS, JOURNAL, MARKS, OUTBOX};

/// Most writes in one commit.
pub(super) const MAX_GROUP: usize = 1024;

/// One write.
#[derive(Debug)]
pub(super) enum Op {
    /// Store a sealed entry, deleting the entries it evicts.
    Put { key: EntryKey, frame: Arc<[u8]>, evict: Vec<EntryKey>, done: Resolver },
    /// Delete every entry of (dest, stream, epoch) up to seq.
    DeleteUpTo { dest: VehicleId, stream: Stream, epoch: u32, seq: u64 },
    /// Delete one entry.
    Delete(EntryKey),
    /// Raise the receiver's marks and floors; journal the messages they acknowledge and
    /// delete the journal entries evicted to make room.
    Marks {
        marks: Vec<Mark>,
        floors: Vec<Floor>,
        journal: Vec<(MessageId, Vec<u8>)>,
        forget: Vec<MessageId>,
        done: Resolver,
    },
    /// Resolve once everything before it is durable.
    Flush(Resolver),
}

impl Op {
    fn into_resolver(self) -> Option<Resolver> {
        match self {
            Op::Put { done, .. } | Op::Marks { done, .. } | Op::Flush(done) => Some(done),
            Op::DeleteUpTo { .. } | Op::Delete(_) => None,
        }
    }
}

/// Counters the writer keeps.
#[derive(Debug, Default)]
pub(super) struct WriterStats {
    pub(super) commits: AtomicU64,
    pub(super) writes: AtomicU64,
}

/// Run the writer until every sender of `ops` is gone.
pub(super) fn run(db: Database, ops: Receiver<Op>, poisoned: Arc<AtomicBool>, stats: Arc<WriterStats>) {
    while let Ok(first) = ops.recv() {
        let mut group = vec![first];
        while group.len() < MAX_GROUP {
            match ops.try_recv() {
                Ok(op) => group.push(op),
                Err(_) => break,
            }
        }
        let result = if poisoned.load(Ordering::SeqCst) { Err(StoreError::Failed) } else { commit(&db, &group) };
        if result.is_err() {
            poisoned.store(true, Ordering::SeqCst);
        } else {
            stats.commits.fetch_add(1, Ordering::Relaxed);
            stats.writes.fetch_add(group.len() as u64, Ordering::Relaxed);
        }
        for op in group {
            if let Some(done) = op.into_resolver() {
                done.resolve(result.clone());
            }
        }
    }
}

fn commit(db: &Database, group: &[Op]) -> Result<(), StoreError> {
    let mut txn = db.begin_write().map_err(StoreError::db)?;
    txn.set_durability(Durability::Immediate).map_err(StoreError::db)?;
    {
        let mut outbox = txn.open_table(OUTBOX).map_err(StoreError::db)?;
        let mut marks = txn.open_table(MARKS).map_err(StoreError::db)?;
        let mut floors = txn.open_table(FLOORS).map_err(StoreError::db)?;
        let mut journaled = txn.open_table(JOURNAL).map_err(StoreError::db)?;
        for op in group {
            match op {
                Op::Put { key, frame, evict, .. } => {
                    for old in evict {
                        outbox.remove(outbox_key(old)).map_err(StoreError::db)?;
                    }
                    outbox.insert(outbox_key(key), &frame[..]).map_err(StoreError::db)?;
                }
                Op::DeleteUpTo { dest, stream, epoch, seq } => {
                    let (d, s) = (dest.0, stream.code());
                    outbox.retain_in((d, s, *epoch, 0)..=(d, s, *epoch, *seq), |_, _| false).map_err(StoreError::db)?;
                }
                Op::Delete(key) => {
                    outbox.remove(outbox_key(key)).map_err(StoreError::db)?;
                }
                Op::Marks { marks: new_marks, floors: new_floors, journal, forget, .. } => {
                    for (id, frame) in journal {
                        journaled.insert(journal_key(id), &frame[..]).map_err(StoreError::db)?;
                    }
                    for id in forget {
                        journaled.remove(journal_key(id)).map_err(StoreError::db)?;
                    }
                    for m in new_marks {
                        let key = (m.source.0, m.epoch, m.stream.code());
                        let old = marks.get(key).map_err(StoreError::db)?.map(|v| v.value()).unwrap_or(0);
                        if m.hwm > old {
                            marks.insert(key, m.hwm).map_err(StoreError::db)?;
                        }
                    }
                    for f in new_floors {
                        let old = floors.get(f.source.0).map_err(StoreError::db)?.map(|v| v.value()).unwrap_or(0);
                        if f.epoch > old {
                            floors.insert(f.source.0, f.epoch).map_err(StoreError::db)?;
                            let s = f.source.0;
                            marks.retain_in((s, 0, 0)..(s, f.epoch, 0), |_, _| false).map_err(StoreError::db)?;
                        }
                    }
                }
                Op::Flush(_) => {}
            }
        }
    }
    txn.commit().map_err(StoreError::db)
}
