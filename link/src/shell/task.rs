//! The task that owns a vehicle's [`Endpoint`]: it feeds it the frames Zenoh delivers, the
//! store's durability events and the passing of time (waking at
//! [`Endpoint::next_deadline`]), and carries out what it returns — frames put to each
//! peer, deliveries to the subscribers, marks and journal entries to the store,
//! acknowledged and expired entries deleted from it. It never waits for a disk: commits
//! happen on the store's writer thread, which answers through the event queue.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::{Duration, SystemTime};

use glide_messages::VehicleId;
use glide_runtime::clock::monotonic_us;
use glide_runtime::supervisor::Severity;
use tokio::sync::{mpsc, oneshot};

use crate::delivery::{Endpoint, Input, Output};
use crate::store::LinkStore;

use super::backlog::Backlog;
use super::shared::{lock, Event, PeerTrack, Shared, Snapshot, STORE_ALARM};
use super::wire::Wire;

/// One thing for the endpoint to take.
enum Step {
    Event(Event),
    Frame(Vec<u8>),
    Tick,
}

/// The endpoint task's state.
pub(super) struct Task {
    pub(super) endpoint: Endpoint,
    pub(super) store: Arc<LinkStore>,
    pub(super) wire: Wire,
    pub(super) shared: Arc<Shared>,
    pub(super) backlog: Backlog,
    pub(super) peers: BTreeMap<VehicleId, PeerTrack>,
    pub(super) silence_us: u64,
}

fn unix_now_us() -> u64 {
    SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_micros() as u64)
}

/// Sleep until `deadline_us` on the vehicle's clock; forever when there is none.
async fn until(deadline_us: Option<u64>) {
    match deadline_us {
        Some(t) => tokio::time::sleep(Duration::from_micros(t.saturating_sub(monotonic_us()))).await,
        None => std::future::pending().await,
    }
}

impl Task {
    /// Run until `stop` fires (or its sender is dropped).
    pub(super) async fn run(
        mut self,
        mut frames: mpsc::Receiver<Vec<u8>>,
        mut events: mpsc::UnboundedReceiver<Event>,
        mut stop: oneshot::Receiver<()>,
    ) {
        // The first step sends the first keepalives.
        self.step(Step::Tick).await;
        let mut held: Option<Event> = None;
        loop {
            let deadline = self.endpoint.next_deadline(monotonic_us());
            let step = match held.take() {
                Some(event) => Step::Event(event),
                None => tokio::select! {
                    biased;
                    _ = &mut stop => break,
                    Some(event) = events.recv() => Step::Event(event),
                    Some(frame) = frames.recv() => Step::Frame(frame),
                    () = until(deadline) => Step::Tick,
                },
            };
            // Commits that completed together are acknowledged together: a token says every
            // earlier one is durable, so the newest of those already waiting stands for all.
            let step = match step {
                Step::Event(Event::Durable(mut token)) => {
                    while let Ok(next) = events.try_recv() {
                        match next {
                            Event::Durable(t) => token = token.max(t),
                            other => {
                                held = Some(other);
                                break;
                            }
                        }
                    }
                    Step::Event(Event::Durable(token))
                }
                other => other,
            };
            self.step(step).await;
        }
        lock(&self.shared.fanout).close();
        self.wire.close().await;
    }

    async fn step(&mut self, step: Step) {
        let now = monotonic_us();
        let outputs = match step {
            Step::Event(Event::Queued(entry)) => {
                self.backlog.add(entry.key, now);
                self.endpoint.handle(now, Input::Queued(entry))
            }
            Step::Event(Event::Withdrawn(key)) => {
                self.backlog.remove(key);
                self.endpoint.handle(now, Input::Withdrawn(key))
            }
            Step::Event(Event::Durable(token)) => self.endpoint.handle(now, Input::Durable(token)),
            Step::Event(Event::Failed(why)) => {
                self.store_failed(&why);
                return;
            }
            Step::Frame(bytes) => {
                // Counted by the source the frame claims (bytes 3..5 of every frame): a
                // rate, not a trust decision.
                if let Some(source) = bytes.get(3..5).map(|b| VehicleId(u16::from_le_bytes([b[0], b[1]]))) {
                    if let Some(p) = self.peers.get_mut(&source) {
                        p.rx_bytes += bytes.len() as u64;
                    }
                }
                self.endpoint.handle(now, Input::Received(&bytes))
            }
            Step::Tick => self.endpoint.handle(now, Input::Tick),
        };
        self.apply(outputs).await;
        self.snapshot(now);
    }

    async fn apply(&mut self, outputs: Vec<Output>) {
        let mut delivered = Vec::new();
        for output in outputs {
            match output {
                Output::Transmit { to, frame } => {
                    if let Some(p) = self.peers.get_mut(&to) {
                        p.tx_bytes += frame.len() as u64;
                    }
                    if let Some(publisher) = self.wire.publishers.get(&to) {
                        if let Err(e) = publisher.put(frame.to_vec()).await {
                            tracing::debug!(peer = %to, error = %e, "frame not put");
                        }
                    }
                }
                Output::Deliver(d) => {
                    lock(&self.shared.fanout).deliver(&d);
                    delivered.push(d);
                }
                Output::Persist(persist) => match self.store.record_delivered(&persist, &delivered) {
                    Ok(receipt) => {
                        let events = self.shared.events.clone();
                        let token = persist.token;
                        receipt.on_resolved(move |result| {
                            let _ = events.send(match result {
                                Ok(()) => Event::Durable(token),
                                Err(e) => Event::Failed(e.to_string()),
                            });
                        });
                    }
                    Err(e) => self.store_failed(&e.to_string()),
                },
                Output::Acknowledged { dest, stream, epoch, cumulative } => {
                    self.backlog.acknowledged(dest, stream, epoch, cumulative);
                    if let Err(e) = self.store.acknowledge(dest, stream, epoch, cumulative) {
                        self.store_failed(&e.to_string());
                    }
                }
                Output::Expired(key) => {
                    self.backlog.remove(key);
                    if let Err(e) = self.store.remove(key) {
                        self.store_failed(&e.to_string());
                    }
                }
            }
        }
    }

    fn store_failed(&self, why: &str) {
        tracing::error!(error = %why, "link store failed: nothing more is acknowledged or queued until restart");
        self.shared.raise(STORE_ALARM, Severity::Critical, format!("link store failed: {why}"));
    }

    fn snapshot(&mut self, now: u64) {
        for (id, track) in self.peers.iter_mut() {
            let heard = self.endpoint.last_heard(*id);
            let alive = heard.is_some_and(|t| now.saturating_sub(t) <= self.silence_us);
            track.last_heard_us = heard;
            if !alive {
                track.since_unix_us = None;
            } else if track.since_unix_us.is_none() {
                let ago = now.saturating_sub(heard.unwrap_or(now));
                track.since_unix_us = Some(unix_now_us().saturating_sub(ago));
            }
        }
        let snapshot =
            Snapshot { counters: *self.endpoint.counters(), peers: self.peers.clone(), depths: self.backlog.depths() };
        *lock(&self.shared.snapshot) = snapshot;
    }
}
