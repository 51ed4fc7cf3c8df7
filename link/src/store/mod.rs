//! The durable outbox and the receiver's marks, in one redb database per vehicle.
//!
//! [`LinkStore::send`] numbers and seals a message for one destination, checks the disk
//! quota, hands the sealed entry to the writer thread and returns at once with a
//! [`Receipt`]; the entry is durable (`Durability::Immediate`, committed in a group with
//! whatever else was waiting) when the receipt resolves, and only then may the endpoint
//! send it ([`Input::Queued`](crate::Input::Queued)). Entries are stored sealed, so what
//! is resent after a restart is the same bytes. Acknowledged, expired and evicted entries
//! are deleted. Each open increments the boot epoch (durably, before anything is sent).
//!
//! The receiver's high-water marks and floors live in the same database:
//! [`LinkStore::record`] commits an [`Output::Persist`](crate::Output::Persist), and its
//! receipt resolving is the endpoint's [`Input::Durable`](crate::Input::Durable).
//!
//! The receiver also journals every never-drop message it was delivered
//! ([`LinkStore::record_delivered`], in the same commit as the marks that acknowledge
//! them); [`LinkStore::journal`] is what a restarted vehicle replays to its cores.
//!
//! What survives a crash (a kill, a power loss): every entry and mark whose receipt
//! resolved. What may not: writes whose receipts had not resolved; their sequence numbers
//! belonged to the boot that crashed and are never reused.

mod error;
mod journal;
mod quota;
mod receipt;
mod tables;
mod writer;

pub use error::{SendError, StoreError};
pub use receipt::Receipt;

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use glide_messages::{decode_frame, encode_frame, VehicleId, WireMessage};
use redb::{Database, Durability, ReadableDatabase, ReadableTable};

use crate::delivery::{Composer, Delivered, Floor, Mark, Persist, Restored};
use crate::frame::SALT_LEN;
use crate::identity::{EntryKey, MessageId, Outgoing};
use crate::key::Keyring;
use crate::stream::{Stream, StreamClass};

pub(crate) use journal::JournalBook;
use quota::Quota;
use tables::{entry_key, FLOORS, JOURNAL, MARKS, META, OUTBOX};
use writer::{Op, WriterStats};

/// How a store is set up.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoreConfig {
    /// This vehicle.
    pub vehicle: VehicleId,
    /// Most bytes of sealed frames the outbox holds.
    pub quota_bytes: u64,
    /// The least boot epoch to open with. Giving the wall clock's seconds here keeps
    /// epochs rising even if the database is wiped and the counter starts over.
    pub min_epoch: u32,
    /// How long a scout task lives, microseconds on the sender's monotonic clock.
    pub scout_task_lifetime_us: u64,
    /// Most bytes of delivered never-drop messages the receiver's journal keeps (past it
    /// the oldest map evidence goes; victims and recovery requests stay).
    pub journal_bytes: u64,
}

impl StoreConfig {
    /// A store for `vehicle` with `quota_bytes` of outbox and the defaults otherwise: no
    /// least epoch, 10 s scout tasks, a 64 MiB journal.
    pub fn new(vehicle: VehicleId, quota_bytes: u64) -> StoreConfig {
        StoreConfig { vehicle, quota_bytes, min_epoch: 0, scout_task_lifetime_us: 10_000_000, journal_bytes: 64 << 20 }
    }
}

/// A message numbered, sealed and on its way to disk.
#[derive(Debug)]
pub struct Sent {
    /// The sealed entry: hand it to the endpoint once the receipt resolves.
    pub entry: Outgoing,
    /// Entries this one evicted or replaced: withdraw them from the endpoint.
    pub evicted: Vec<EntryKey>,
    /// Resolves when the entry is durable.
    pub receipt: Receipt,
}

/// Writer activity since open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StoreStats {
    /// Commits made.
    pub commits: u64,
    /// Writes those commits carried.
    pub writes: u64,
}

#[derive(Debug)]
struct Inner {
    composer: Composer,
    quota: Quota,
    journal: JournalBook,
    ops: Option<Sender<Op>>,
}

/// A vehicle's durable outbox and receiver marks (see the [module](self) docs).
#[derive(Debug)]
pub struct LinkStore {
    epoch: u32,
    journaled: Vec<Delivered>,
    inner: Mutex<Inner>,
    poisoned: Arc<AtomicBool>,
    stats: Arc<WriterStats>,
    writer: Option<JoinHandle<()>>,
}

impl LinkStore {
    /// Open (or create) the store at `path`: increment the boot epoch, drop the previous
    /// boots' expiring entries (their lifetimes were on a clock that is gone), and return
    /// what the endpoint resumes from.
    pub fn open(path: &Path, config: StoreConfig, keyring: Keyring) -> Result<(LinkStore, Restored), StoreError> {
        let db =
            Database::create(path).map_err(|e| StoreError::Open { path: path.to_path_buf(), reason: e.to_string() })?;
        let epoch = begin_boot(&db, config.min_epoch)?;
        let restored = load(&db)?;
        let (journaled, sizes) = load_journal(&db)?;
        let mut journal = JournalBook::new(config.journal_bytes);
        for (id, len) in sizes {
            journal.insert(id, len);
        }
        let mut quota = Quota::new(config.quota_bytes);
        for entry in &restored.outbox {
            quota.insert(entry.key, entry.frame.len() as u64, entry.expiry);
        }
        let (tx, rx) = channel();
        let poisoned = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(WriterStats::default());
        let writer = {
            let (poisoned, stats) = (poisoned.clone(), stats.clone());
            std::thread::Builder::new()
                .name("link-store".into())
                .spawn(move || writer::run(db, rx, poisoned, stats))
                .map_err(|e| StoreError::Open { path: path.to_path_buf(), reason: e.to_string() })?
        };
        let composer = Composer::new(config.vehicle, epoch, keyring, config.scout_task_lifetime_us);
        let inner = Mutex::new(Inner { composer, quota, journal, ops: Some(tx) });
        Ok((LinkStore { epoch, journaled, inner, poisoned, stats, writer: Some(writer) }, restored))
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn submit(inner: &Inner, op: Op) -> Result<(), StoreError> {
        inner.ops.as_ref().ok_or(StoreError::Closed)?.send(op).map_err(|_| StoreError::Closed)
    }

    /// This boot's epoch.
    pub fn epoch(&self) -> u32 {
        self.epoch
    }

    /// Bytes of sealed entries held (and counted against the quota).
    pub fn used_bytes(&self) -> u64 {
        self.lock().quota.used()
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.lock().quota.len()
    }

    /// True when no entry is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entries held for (`dest`, `stream`).
    pub fn depth(&self, dest: VehicleId, stream: Stream) -> usize {
        self.lock().quota.depth(dest, stream)
    }

    /// Writer activity since open.
    pub fn stats(&self) -> StoreStats {
        StoreStats {
            commits: self.stats.commits.load(Ordering::Relaxed),
            writes: self.stats.writes.load(Ordering::Relaxed),
        }
    }

    /// Queue `msg` for `dest`, made at `now_us` on this vehicle's monotonic clock. Returns
    /// at once; the entry is durable when [`Sent::receipt`] resolves.
    pub fn send(&self, dest: VehicleId, msg: &WireMessage, now_us: u64) -> Result<Sent, SendError> {
        if self.poisoned.load(Ordering::SeqCst) {
            return Err(StoreError::Failed.into());
        }
        let mut inner = self.lock();
        let prepared = inner.composer.prepare(msg)?;
        let len = prepared.sealed_len() as u64;
        let evicted = inner.quota.plan(dest, prepared.stream(), len, now_us)?;
        let mut salt = [0u8; SALT_LEN];
        getrandom::fill(&mut salt).map_err(|e| StoreError::Database(format!("no random salt: {e}")))?;
        let entry = inner.composer.seal(dest, &prepared, now_us, salt)?;
        let (receipt, done) = Receipt::new();
        let op = Op::Put { key: entry.key, frame: entry.frame.clone(), evict: evicted.clone(), done };
        Self::submit(&inner, op)?;
        for key in &evicted {
            inner.quota.remove(key);
        }
        inner.quota.insert(entry.key, len, entry.expiry);
        Ok(Sent { entry, evicted, receipt })
    }

    /// `dest` has every entry of (`stream`, `epoch`) up to `cumulative`: delete them.
    pub fn acknowledge(&self, dest: VehicleId, stream: Stream, epoch: u32, cumulative: u64) -> Result<(), StoreError> {
        let mut inner = self.lock();
        Self::submit(&inner, Op::DeleteUpTo { dest, stream, epoch, seq: cumulative })?;
        inner.quota.remove_up_to(dest, stream, epoch, cumulative);
        Ok(())
    }

    /// Delete one entry (expired).
    pub fn remove(&self, key: EntryKey) -> Result<(), StoreError> {
        let mut inner = self.lock();
        Self::submit(&inner, Op::Delete(key))?;
        inner.quota.remove(&key);
        Ok(())
    }

    /// Commit the receiver's marks and floors of `persist`.
    pub fn record(&self, persist: &Persist) -> Result<Receipt, StoreError> {
        self.record_delivered(persist, &[])
    }

    /// Commit the receiver's marks and floors of `persist`, and journal the never-drop
    /// messages among `delivered` (those the endpoint delivered in the step that asked for
    /// `persist`) in the same commit.
    pub fn record_delivered(&self, persist: &Persist, delivered: &[Delivered]) -> Result<Receipt, StoreError> {
        let mut inner = self.lock();
        let mut journal = Vec::new();
        let mut forget = Vec::new();
        for d in delivered.iter().filter(|d| d.id.stream.class() == StreamClass::NeverDrop) {
            // A message the endpoint delivered was decoded from a frame: it encodes.
            let Ok(frame) = encode_frame(&d.message) else { continue };
            forget.extend(inner.journal.insert(d.id, frame.len() as u64));
            journal.push((d.id, frame));
        }
        journal.retain(|(id, _)| !forget.contains(id));
        let (receipt, done) = Receipt::new();
        let op = Op::Marks { marks: persist.marks.clone(), floors: persist.floors.clone(), journal, forget, done };
        Self::submit(&inner, op)?;
        Ok(receipt)
    }

    /// The never-drop messages this vehicle had been delivered (and acknowledged) when the
    /// store was opened, by identity: per (source, epoch, stream) in sequence order.
    pub fn journal(&self) -> &[Delivered] {
        &self.journaled
    }

    /// Bytes the journal holds.
    pub fn journal_bytes(&self) -> u64 {
        self.lock().journal.used()
    }

    /// A receipt that resolves once every write issued before it is durable.
    pub fn flush(&self) -> Result<Receipt, StoreError> {
        let inner = self.lock();
        let (receipt, done) = Receipt::new();
        Self::submit(&inner, Op::Flush(done))?;
        Ok(receipt)
    }
}

impl Drop for LinkStore {
    fn drop(&mut self) {
        self.lock().ops = None;
        if let Some(writer) = self.writer.take() {
            let _ = writer.join();
        }
    }
}

/// Increment the boot epoch durably; drop expiring entries of earlier boots.
fn begin_boot(db: &Database, min_epoch: u32) -> Result<u32, StoreError> {
    let mut txn = db.begin_write().map_err(StoreError::db)?;
    txn.set_durability(Durability::Immediate).map_err(StoreError::db)?;
    let epoch = {
        let mut meta = txn.open_table(META).map_err(StoreError::db)?;
        let last = meta.get("epoch").map_err(StoreError::db)?.map(|v| v.value()).unwrap_or(0);
        let next = u32::try_from(last + 1).map_err(|_| StoreError::Corrupt(format!("boot epoch {last} exhausted")))?;
        let epoch = next.max(min_epoch);
        meta.insert("epoch", u64::from(epoch)).map_err(StoreError::db)?;
        let mut outbox = txn.open_table(OUTBOX).map_err(StoreError::db)?;
        let code = Stream::ScoutTask.code();
        debug_assert_eq!(Stream::ScoutTask.class(), StreamClass::Expiring);
        outbox.retain(|(_, stream, _, _), _| stream != code).map_err(StoreError::db)?;
        txn.open_table(MARKS).map_err(StoreError::db)?;
        txn.open_table(FLOORS).map_err(StoreError::db)?;
        txn.open_table(JOURNAL).map_err(StoreError::db)?;
        epoch
    };
    txn.commit().map_err(StoreError::db)?;
    Ok(epoch)
}

/// Read what the endpoint resumes from.
fn load(db: &Database) -> Result<Restored, StoreError> {
    let txn = db.begin_read().map_err(StoreError::db)?;
    let mut restored = Restored::default();
    let outbox = txn.open_table(OUTBOX).map_err(StoreError::db)?;
    for item in outbox.iter().map_err(StoreError::db)? {
        let (key, frame) = item.map_err(StoreError::db)?;
        let stored = entry_key(key.value()).ok_or_else(|| StoreError::Corrupt(format!("key {:?}", key.value())))?;
        let entry = Outgoing::from_sealed(Arc::from(frame.value()))
            .map_err(|e| StoreError::Corrupt(format!("{stored:?}: {e}")))?;
        if entry.key != stored {
            return Err(StoreError::Corrupt(format!("{stored:?} holds the frame of {:?}", entry.key)));
        }
        restored.outbox.push(entry);
    }
    let marks = txn.open_table(MARKS).map_err(StoreError::db)?;
    for item in marks.iter().map_err(StoreError::db)? {
        let (key, hwm) = item.map_err(StoreError::db)?;
        let (source, epoch, stream) = key.value();
        let stream = Stream::from_code(stream).ok_or_else(|| StoreError::Corrupt(format!("mark stream {stream}")))?;
        restored.marks.push(Mark { source: VehicleId(source), epoch, stream, hwm: hwm.value() });
    }
    let floors = txn.open_table(FLOORS).map_err(StoreError::db)?;
    for item in floors.iter().map_err(StoreError::db)? {
        let (source, epoch) = item.map_err(StoreError::db)?;
        restored.floors.push(Floor { source: VehicleId(source.value()), epoch: epoch.value() });
    }
    Ok(restored)
}

/// The journal as read at open: the messages, and each entry's stored size.
type Journal = (Vec<Delivered>, Vec<(MessageId, u64)>);

/// Read the journal.
fn load_journal(db: &Database) -> Result<Journal, StoreError> {
    let txn = db.begin_read().map_err(StoreError::db)?;
    let table = txn.open_table(JOURNAL).map_err(StoreError::db)?;
    let (mut delivered, mut sizes) = (Vec::new(), Vec::new());
    for item in table.iter().map_err(StoreError::db)? {
        let (key, frame) = item.map_err(StoreError::db)?;
        let (source, epoch, stream, seq) = key.value();
        let stream =
            Stream::from_code(stream).ok_or_else(|| StoreError::Corrupt(format!("journal stream {stream}")))?;
        let id = MessageId { source: VehicleId(source), epoch, stream, seq };
        let message = decode_frame(frame.value()).map_err(|e| StoreError::Corrupt(format!("journal {id:?}: {e}")))?;
        sizes.push((id, frame.value().len() as u64));
        delivered.push(Delivered { id, message });
    }
    Ok((delivered, sizes))
}
