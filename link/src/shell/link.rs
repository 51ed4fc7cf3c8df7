//! [`ZenohLink`]: the runtime's [`Link`] over a Zenoh peer session, through the durable
//! outbox.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_messages::{VehicleId, WireMessage};
use glide_runtime::clock::monotonic_us;
use glide_runtime::link::{Link, LinkError, LinkReceipt, LinkReceiptResolver, LinkStats, Subscription};
use glide_runtime::supervisor::{AlarmBoard, PanelBoard, Severity};
use tokio::sync::{mpsc, oneshot};
use tokio::task::JoinHandle;

use crate::delivery::{Endpoint, EndpointSetup};
use crate::frame::SALT_LEN;
use crate::reject::RejectReason;
use crate::store::{LinkStore, SendError};
use crate::stream::{Stream, StreamClass};

use super::backlog::Backlog;
use super::error::ShellError;
use super::fanout::Fanout;
use super::report::{LinkReport, OutboxReport, PeerReport};
use super::setup::ShellSetup;
use super::shared::{lock, Event, PeerTrack, Shared, Snapshot, QUOTA_ALARM};
use super::task::Task;
use super::wire::{Wire, WireSetup};

/// Frames waiting for the endpoint task; past this the newest are dropped (the senders
/// resend them).
const INPUT_QUEUE: usize = 8192;
/// The name of the panel in `glide status`.
pub const PANEL: &str = "link";

/// A vehicle's link to the fleet over Zenoh, with the durable outbox (see the
/// [module](super) docs). Cheap to clone.
#[derive(Debug, Clone)]
pub struct ZenohLink {
    shared: Arc<Shared>,
    control: Arc<Control>,
}

/// The time of the previous report and each peer's (sent, received) bytes then.
type RateMark = (u64, BTreeMap<VehicleId, (u64, u64)>);

/// What stops the link.
#[derive(Debug)]
struct Control {
    stop: Mutex<Option<oneshot::Sender<()>>>,
    task: Mutex<Option<JoinHandle<()>>>,
    rates: Mutex<Option<RateMark>>,
}

impl ZenohLink {
    /// Open the store, the Zenoh session, its subscriber and one publisher per peer, and
    /// start the endpoint task. The store's first commit (the boot epoch) runs on a
    /// blocking thread.
    pub async fn start(setup: ShellSetup) -> Result<ZenohLink, ShellError> {
        if let Some(dir) = setup.store_path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| ShellError::OutboxDir { path: dir.to_path_buf(), source })?;
        }
        let (path, store_config, keyring) = (setup.store_path.clone(), setup.store.clone(), setup.keyring.clone());
        let (store, restored) = tokio::task::spawn_blocking(move || LinkStore::open(&path, store_config, keyring))
            .await
            .map_err(|e| ShellError::Config(format!("store open task: {e}")))??;
        let store = Arc::new(store);
        let now = monotonic_us();
        let mut backlog = Backlog::default();
        for entry in &restored.outbox {
            backlog.add(entry.key, now);
        }
        let mut salt = [0u8; SALT_LEN];
        getrandom::fill(&mut salt).map_err(|e| ShellError::Config(format!("no random salt: {e}")))?;
        let endpoint = Endpoint::new(
            EndpointSetup {
                vehicle: setup.vehicle,
                epoch: store.epoch(),
                peers: setup.peers.iter().map(|(id, _)| *id).collect(),
                config: setup.delivery.clone(),
                salt,
            },
            setup.keyring.clone(),
            restored,
            now,
        );

        let (frames_tx, frames_rx) = mpsc::channel::<Vec<u8>>(INPUT_QUEUE);
        let dropped_at_input = Arc::new(AtomicU64::new(0));
        let wire_setup = WireSetup {
            session: setup.session.clone(),
            fleet: setup.fleet.clone(),
            me: setup.vehicle_name.clone(),
            peers: setup.peers.clone(),
            frames: frames_tx,
            dropped: dropped_at_input.clone(),
        };
        let wire = Wire::open(&wire_setup).await?;

        let (events_tx, events_rx) = mpsc::unbounded_channel();
        let names: BTreeMap<VehicleId, String> = setup.peers.iter().cloned().collect();
        let shared = Arc::new(Shared {
            me: setup.vehicle,
            epoch: store.epoch(),
            names: names.clone(),
            routes: setup.routes.clone(),
            quota_bytes: setup.store.quota_bytes,
            store: Mutex::new(Some(store.clone())),
            events: events_tx,
            fanout: Mutex::new(Fanout::new(store.journal(), setup.store.journal_bytes)),
            snapshot: Mutex::new(Snapshot::default()),
            alarms: Mutex::new(None),
            queued: AtomicU64::new(0),
            refused_quota: AtomicU64::new(0),
            dropped_at_input,
        });
        let task = Task {
            endpoint,
            store,
            wire,
            shared: shared.clone(),
            backlog,
            peers: names.keys().map(|id| (*id, PeerTrack::default())).collect(),
            silence_us: setup.delivery.peer_silence_us,
        };
        let (stop_tx, stop_rx) = oneshot::channel();
        let handle = tokio::spawn(task.run(frames_rx, events_rx, stop_rx));
        tracing::info!(
            vehicle = %setup.vehicle_name,
            epoch = shared.epoch,
            listen = ?setup.session.listen,
            connect = ?setup.session.connect,
            outbox = %setup.store_path.display(),
            "link up (zenoh)"
        );
        let control =
            Control { stop: Mutex::new(Some(stop_tx)), task: Mutex::new(Some(handle)), rates: Mutex::new(None) };
        Ok(ZenohLink { shared, control: Arc::new(control) })
    }

    /// This boot's epoch.
    pub fn epoch(&self) -> u32 {
        self.shared.epoch
    }

    /// Raise the link's alarms on `alarms` and publish its operator view as the panel
    /// `link` on `panels` once a second, from now on (call inside the tokio runtime).
    pub fn attach(&self, alarms: AlarmBoard, panels: PanelBoard) {
        *lock(&self.shared.alarms) = Some(alarms);
        let link = self.clone();
        let weak = Arc::downgrade(&self.shared);
        tokio::spawn(async move {
            let mut every = tokio::time::interval(Duration::from_secs(1));
            loop {
                every.tick().await;
                if weak.upgrade().is_none() || lock(&link.control.stop).is_none() {
                    break;
                }
                panels.publish(PANEL, &link.report());
            }
        });
    }

    /// The operator view now; rates are over the time since the previous call.
    pub fn report(&self) -> LinkReport {
        let snap = lock(&self.shared.snapshot).clone();
        let now = monotonic_us();
        let mut rates = lock(&self.control.rates);
        let previous = rates.replace((now, snap.peers.iter().map(|(id, p)| (*id, (p.tx_bytes, p.rx_bytes))).collect()));
        let rate = |id: &VehicleId, p: &PeerTrack| -> (f64, f64) {
            let Some((at, bytes)) = &previous else { return (0.0, 0.0) };
            let dt = now.saturating_sub(*at) as f64 / 1e6;
            let (tx, rx) = bytes.get(id).copied().unwrap_or((0, 0));
            if dt <= 0.0 {
                return (0.0, 0.0);
            }
            (p.tx_bytes.saturating_sub(tx) as f64 / dt, p.rx_bytes.saturating_sub(rx) as f64 / dt)
        };
        let peers = snap
            .peers
            .iter()
            .map(|(id, p)| {
                let (tx, rx) = rate(id, p);
                let name = self.shared.names.get(id).cloned().unwrap_or_else(|| id.to_string());
                let report = PeerReport {
                    id: id.0,
                    connected: p.since_unix_us.is_some(),
                    since_unix_us: p.since_unix_us,
                    connected_for_s: p.since_unix_us.map(|t| unix_now_us().saturating_sub(t) as f64 / 1e6),
                    last_heard_s: p.last_heard_us.map(|t| now.saturating_sub(t) as f64 / 1e6),
                    tx_bytes_per_s: tx,
                    rx_bytes_per_s: rx,
                    tx_bytes: p.tx_bytes,
                    rx_bytes: p.rx_bytes,
                };
                (name, report)
            })
            .collect();
        let outbox = snap
            .depths
            .iter()
            .map(|((peer, stream), d)| {
                let name = self.shared.names.get(peer).cloned().unwrap_or_else(|| peer.to_string());
                let report =
                    OutboxReport { depth: d.entries, oldest_unacked_s: now.saturating_sub(d.oldest_us) as f64 / 1e6 };
                (format!("{name}/{stream}"), report)
            })
            .collect();
        let by_reason = |counts: &crate::reject::RejectCounts| -> BTreeMap<String, u64> {
            counts.iter().map(|(r, n)| (r.to_string(), n)).collect()
        };
        let c = &snap.counters;
        LinkReport {
            transport: "zenoh".into(),
            epoch: self.shared.epoch,
            peers,
            outbox,
            outbox_bytes: self.shared.store().map_or(0, |s| s.used_bytes()),
            quota_bytes: self.shared.quota_bytes,
            store_commits: self.shared.store().map_or(0, |s| s.stats().commits),
            store_writes: self.shared.store().map_or(0, |s| s.stats().writes),
            replay_messages: lock(&self.shared.fanout).replay_len() as u64,
            queued: self.shared.queued.load(Ordering::Relaxed),
            sent: c.frames_sent,
            resent: c.frames_resent,
            control_sent: c.control_sent,
            frames_received: c.frames_received,
            acknowledged: c.acknowledged,
            delivered: c.delivered,
            expired_unsent: c.expired_unsent,
            refused_quota_full: self.shared.refused_quota.load(Ordering::Relaxed),
            dropped_at_input: self.shared.dropped_at_input.load(Ordering::Relaxed),
            rejected: by_reason(&c.rejected),
            rejected_by_peers: by_reason(&c.rejected_by_peers),
        }
    }

    /// Stop the endpoint task and its Zenoh session, and close the store (its writer
    /// finishes what was issued). Sends fail with [`LinkError::Closed`] from now on; subscriptions
    /// end.
    pub async fn close(&self) {
        let stop = lock(&self.control.stop).take();
        if let Some(stop) = stop {
            let _ = stop.send(());
        }
        let task = lock(&self.control.task).take();
        if let Some(task) = task {
            let _ = task.await;
        }
        let store = lock(&self.shared.store).take();
        if let Some(store) = store {
            // The last reference: dropping it joins the writer, which may wait for a disk.
            let _ = tokio::task::spawn_blocking(move || drop(store)).await;
        }
    }
}

fn unix_now_us() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_micros() as u64)
}

/// Resolves one [`LinkReceipt`] once every destination's entry is durable.
struct Join {
    remaining: AtomicUsize,
    resolver: Mutex<Option<LinkReceiptResolver>>,
}

impl Join {
    fn done(&self, result: Result<(), LinkError>) {
        let last = self.remaining.fetch_sub(1, Ordering::AcqRel) == 1;
        if result.is_err() || last {
            if let Some(r) = lock(&self.resolver).take() {
                r.resolve(result);
            }
        }
    }
}

impl Link for ZenohLink {
    fn vehicle(&self) -> VehicleId {
        self.shared.me
    }

    fn send(&self, msg: WireMessage) -> Result<(), LinkError> {
        self.send_with_receipt(msg).map(|_| ())
    }

    /// Number, seal and hand `msg` to the store's writer for each vehicle it is for, and
    /// return at once; each entry goes to the endpoint (and the wire) once durable. A
    /// message refused for one destination may have been queued for those before it.
    fn send_with_receipt(&self, msg: WireMessage) -> Result<LinkReceipt, LinkError> {
        let store = self.shared.store()?;
        let dests = self.shared.routes.of(&msg);
        if dests.is_empty() {
            return Ok(LinkReceipt::ready(Ok(())));
        }
        let (receipt, resolver) = LinkReceipt::pending();
        let join = Arc::new(Join { remaining: AtomicUsize::new(dests.len()), resolver: Mutex::new(Some(resolver)) });
        let now = monotonic_us();
        let never_drop = Stream::of(msg.kind()).class() == StreamClass::NeverDrop;
        for dest in dests {
            let sent = match store.send(dest, &msg, now) {
                Ok(sent) => sent,
                Err(SendError::QuotaFull { used, limit, needed }) => {
                    let refused = self.shared.refused();
                    let text = format!(
                        "outbox quota full ({used} of {limit} bytes): {refused} message(s) refused, the last a {:?} for vehicle {dest}",
                        msg.kind()
                    );
                    self.shared.raise(QUOTA_ALARM, Severity::Critical, text);
                    return Err(LinkError::QuotaFull { used, limit, needed });
                }
                Err(SendError::Compose(e)) => return Err(LinkError::Store(e.to_string())),
                Err(SendError::Store(e)) => return Err(LinkError::Store(e.to_string())),
            };
            let (events, join) = (self.shared.events.clone(), join.clone());
            let (entry, evicted) = (sent.entry, sent.evicted);
            sent.receipt.on_resolved(move |result| match result {
                Ok(()) => {
                    for key in evicted {
                        let _ = events.send(Event::Withdrawn(key));
                    }
                    let _ = events.send(Event::Queued(entry));
                    join.done(Ok(()));
                }
                Err(e) => join.done(Err(LinkError::Store(e.to_string()))),
            });
        }
        if never_drop {
            self.shared.clear(QUOTA_ALARM);
        }
        self.shared.queued.fetch_add(1, Ordering::Relaxed);
        Ok(receipt)
    }

    fn subscribe(&self) -> Subscription {
        lock(&self.shared.fanout).subscribe()
    }

    fn stats(&self) -> LinkStats {
        let snap = lock(&self.shared.snapshot);
        LinkStats {
            sent: self.shared.queued.load(Ordering::Relaxed),
            received: snap.counters.delivered,
            queued: snap.depths.iter().map(|(_, d)| d.entries).sum(),
            duplicates: snap.counters.rejected.get(RejectReason::Duplicate),
            lagged: 0,
        }
    }
}
