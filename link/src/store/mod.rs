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
//! What survives a crash (a kill, a power loss): every entry and mark whose receipt
//! resolved. What may not: writes whose receipts had not resolved; their sequence numbers
//! belonged to the boot that crashed and are never reused.

mod error;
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

use glide_messages::{VehicleId, WireMessage};
use redb::{Database, Durability, ReadableDatabase, ReadableTable};

use crate::delivery::{Composer, Floor, Mark, Persist, Restored};
use crate::frame::SALT_LEN;
use crate::identity::{EntryKey, Outgoing};
use crate::key::Keyring;
use crate::stream::{Stream, StreamClass};

use quota::Quota;
use tables::{entry_key, FLOORS, MARKS, META, OUTBOX};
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
    ops: Option<Sender<Op>>,
}

/// A vehicle's durable outbox and receiver marks (see the [module](self) docs).
#[derive(Debug)]
pub struct LinkStore {
    epoch: u32,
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
        let inner = Mutex::new(Inner { composer, quota, ops: Some(tx) });
        Ok((LinkStore { epoch, inner, poisoned, stats, writer: Some(writer) }, restored))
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
        let inner = self.lock();
        let (receipt, done) = Receipt::new();
        Self::submit(&inner, Op::Marks { marks: persist.marks.clone(), floors: persist.floors.clone(), done })?;
        Ok(receipt)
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
