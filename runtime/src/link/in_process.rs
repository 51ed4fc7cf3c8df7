//! The in-process link: vehicles of one process (tests, a live fleet in one process) share a hub.
//!
//! Every message is framed and decoded on the way, so the in-process path exercises the
//! same wire format and size bound as the real link. A vehicle can be cut off
//! ([`InProcessHub::set_connected`]); what it sends meanwhile waits in its outbox and is
//! delivered, in order, when it reconnects, as the real link's durable outbox does.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};

use glide_messages::{decode_frame, encode_frame, VehicleId, WireMessage};
use tokio::sync::broadcast;

use super::{Delivery, Link, LinkError, LinkStats, Subscription};

/// Messages each vehicle's subscribers may fall behind by.
const INBOX_CAPACITY: usize = 4096;
/// Messages a disconnected vehicle may queue.
const OUTBOX_CAPACITY: usize = 100_000;

#[derive(Debug)]
struct Endpoint {
    inbox: broadcast::Sender<Delivery>,
    connected: bool,
    outbox: VecDeque<Vec<u8>>,
    stats: LinkStats,
}

#[derive(Debug, Default)]
struct Hub {
    endpoints: HashMap<VehicleId, Endpoint>,
}

impl Hub {
    fn deliver(&mut self, from: VehicleId, frame: &[u8]) {
        // The frame was made by `encode_frame` an instant ago: it decodes.
        let Ok(message) = decode_frame(frame) else { return };
        for (id, ep) in self.endpoints.iter_mut() {
            if *id != from && ep.connected {
                ep.stats.received += 1;
                let _ = ep.inbox.send(Delivery { from, message: message.clone(), id: None });
            }
        }
    }
}

/// The shared medium of an in-process fleet.
#[derive(Debug, Clone, Default)]
pub struct InProcessHub {
    inner: Arc<Mutex<Hub>>,
}

impl InProcessHub {
    /// A hub with no vehicles.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, Hub> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The link of vehicle `id` (the same endpoint if asked twice).
    pub fn endpoint(&self, id: VehicleId) -> InProcessLink {
        self.lock().endpoints.entry(id).or_insert_with(|| Endpoint {
            inbox: broadcast::channel(INBOX_CAPACITY).0,
            connected: true,
            outbox: VecDeque::new(),
            stats: LinkStats::default(),
        });
        InProcessLink { hub: self.clone(), id }
    }

    /// Cut vehicle `id` off the fleet or reconnect it; on reconnection its outbox drains
    /// in order.
    pub fn set_connected(&self, id: VehicleId, connected: bool) {
        let mut hub = self.lock();
        let Some(ep) = hub.endpoints.get_mut(&id) else { return };
        ep.connected = connected;
        if connected {
            let queued: Vec<_> = ep.outbox.drain(..).collect();
            ep.stats.queued = 0;
            for frame in queued {
                hub.deliver(id, &frame);
            }
        }
    }
}

/// One vehicle's end of an [`InProcessHub`].
#[derive(Debug, Clone)]
pub struct InProcessLink {
    hub: InProcessHub,
    id: VehicleId,
}

impl Link for InProcessLink {
    fn vehicle(&self) -> VehicleId {
        self.id
    }

    fn send(&self, msg: WireMessage) -> Result<(), LinkError> {
        let frame = encode_frame(&msg)?;
        let mut hub = self.hub.lock();
        let ep = hub.endpoints.get_mut(&self.id).ok_or(LinkError::Closed)?;
        if !ep.connected {
            if ep.outbox.len() >= OUTBOX_CAPACITY {
                return Err(LinkError::OutboxFull(ep.outbox.len()));
            }
            ep.outbox.push_back(frame);
            ep.stats.sent += 1;
            ep.stats.queued = ep.outbox.len() as u64;
            return Ok(());
        }
        ep.stats.sent += 1;
        hub.deliver(self.id, &frame);
        Ok(())
    }

    fn subscribe(&self) -> Subscription {
        let hub = self.hub.lock();
        let ep = hub.endpoints.get(&self.id).expect("endpoint exists for the link's lifetime");
        Subscription::new(ep.inbox.subscribe())
    }

    fn stats(&self) -> LinkStats {
        self.hub.lock().endpoints.get(&self.id).map(|ep| ep.stats).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::wire::{Heartbeat, Meta};

    fn hb(source: u16, seq: u64) -> WireMessage {
        WireMessage::Heartbeat(Heartbeat {
            meta: Meta { source: VehicleId(source), boot_epoch: 1, seq, stamp_us: 0 },
            uptime_s: 0,
            actors_running: 1,
            actors_total: 1,
            safe_state: false,
        })
    }

    #[test]
    fn delivers_to_others_not_self() {
        let hub = InProcessHub::new();
        let a = hub.endpoint(VehicleId(1));
        let b = hub.endpoint(VehicleId(2));
        let mut sa = a.subscribe();
        let mut sb = b.subscribe();
        a.send(hb(1, 0)).unwrap();
        assert_eq!(sb.try_recv().unwrap(), Delivery { from: VehicleId(1), message: hb(1, 0), id: None });
        assert!(sa.try_recv().is_none());
        assert_eq!(a.stats().sent, 1);
        assert_eq!(b.stats().received, 1);
    }

    #[test]
    fn disconnected_sender_queues_and_drains_in_order() {
        let hub = InProcessHub::new();
        let a = hub.endpoint(VehicleId(1));
        let mut sb = hub.endpoint(VehicleId(2)).subscribe();
        hub.set_connected(VehicleId(1), false);
        for seq in 0..5 {
            a.send(hb(1, seq)).unwrap();
        }
        assert!(sb.try_recv().is_none());
        assert_eq!(a.stats().queued, 5);
        hub.set_connected(VehicleId(1), true);
        let seqs: Vec<u64> = std::iter::from_fn(|| sb.try_recv()).map(|d| d.message.meta().seq).collect();
        assert_eq!(seqs, vec![0, 1, 2, 3, 4]);
        assert_eq!(a.stats().queued, 0);
    }

    #[tokio::test]
    async fn async_receive() {
        let hub = InProcessHub::new();
        let a = hub.endpoint(VehicleId(1));
        let mut sb = hub.endpoint(VehicleId(2)).subscribe();
        let task = tokio::spawn(async move { sb.recv().await });
        a.send(hb(1, 7)).unwrap();
        assert_eq!(task.await.unwrap().unwrap().message.meta().seq, 7);
    }
}
