//! What the link's handles and its endpoint task share.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use glide_messages::VehicleId;
use glide_runtime::link::LinkError;
use glide_runtime::supervisor::{AlarmBoard, Severity};
use tokio::sync::mpsc;

use crate::delivery::Counters;
use crate::identity::{EntryKey, Outgoing};
use crate::store::LinkStore;
use crate::stream::Stream;

use super::backlog::Depth;
use super::fanout::Fanout;
use super::routes::Routes;

/// The alarm raised while sends are refused for a full quota.
pub const QUOTA_ALARM: &str = "link/quota-full";
/// The alarm raised once the store failed a commit (it refuses writes until restarted).
pub const STORE_ALARM: &str = "link/store-failed";

/// What the store tells the endpoint task, from the store's writer thread or a sender.
#[derive(Debug)]
pub(super) enum Event {
    /// An entry is durable: send it.
    Queued(Outgoing),
    /// An entry was evicted: stop sending it.
    Withdrawn(EntryKey),
    /// Marks up to this token are durable.
    Durable(u64),
    /// A commit of the receiver's marks failed.
    Failed(String),
}

/// One peer, as the task last saw it.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PeerTrack {
    pub(super) since_unix_us: Option<u64>,
    pub(super) last_heard_us: Option<u64>,
    pub(super) tx_bytes: u64,
    pub(super) rx_bytes: u64,
}

/// The endpoint's state after its latest step.
#[derive(Debug, Clone, Default)]
pub(super) struct Snapshot {
    pub(super) counters: Counters,
    pub(super) peers: BTreeMap<VehicleId, PeerTrack>,
    pub(super) depths: Vec<((VehicleId, Stream), Depth)>,
}

/// Shared between the [`ZenohLink`](super::ZenohLink) handles and the endpoint task.
#[derive(Debug)]
pub(super) struct Shared {
    pub(super) me: VehicleId,
    pub(super) epoch: u32,
    pub(super) names: BTreeMap<VehicleId, String>,
    pub(super) routes: Routes,
    pub(super) quota_bytes: u64,
    pub(super) store: Mutex<Option<Arc<LinkStore>>>,
    pub(super) events: mpsc::UnboundedSender<Event>,
    pub(super) fanout: Mutex<Fanout>,
    pub(super) snapshot: Mutex<Snapshot>,
    pub(super) alarms: Mutex<Option<AlarmBoard>>,
    pub(super) queued: AtomicU64,
    pub(super) refused_quota: AtomicU64,
    pub(super) dropped_at_input: Arc<AtomicU64>,
}

/// Lock, ignoring a poisoned lock (every value here stays consistent across a panic).
pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Shared {
    /// The store, while the link is open.
    pub(super) fn store(&self) -> Result<Arc<LinkStore>, LinkError> {
        lock(&self.store).clone().ok_or(LinkError::Closed)
    }

    /// Raise an alarm on the tree's board, once the link is attached to one.
    pub(super) fn raise(&self, key: &str, severity: Severity, message: String) {
        if let Some(board) = &*lock(&self.alarms) {
            board.raise(key, severity, message);
        }
    }

    /// Clear an alarm.
    pub(super) fn clear(&self, key: &str) {
        if let Some(board) = &*lock(&self.alarms) {
            board.clear(key);
        }
    }

    /// Count a send refused for the quota.
    pub(super) fn refused(&self) -> u64 {
        self.refused_quota.fetch_add(1, Ordering::Relaxed) + 1
    }
}
