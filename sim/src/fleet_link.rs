//! The lock-step fleet's link: the vehicles of one simulated mission share a [`FleetHub`].
//!
//! Every message is framed and decoded on the way (`glide_messages::encode_frame`,
//! `decode_frame`), so the simulated fleet exercises the same wire format and size bound as
//! the real link. A message reaches every other vehicle's inboxes at once, in the order it
//! was sent; an inbox holds messages that arrived after it was opened. Nothing here waits or
//! reads a clock: the mission loop drains the inboxes at its own steps, so a run is
//! reproducible to the bit.

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex, MutexGuard};

use glide_messages::{decode_frame, encode_frame, FrameError, VehicleId, WireMessage};

/// Messages an inbox may fall behind by; past that the oldest are dropped and counted.
pub const INBOX_CAPACITY: usize = 4096;

/// A message that arrived from another vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// The vehicle that sent it.
    pub from: VehicleId,
    /// What it sent.
    pub message: WireMessage,
}

#[derive(Debug, Default)]
struct Queue {
    messages: VecDeque<Received>,
    lagged: u64,
}

#[derive(Debug, Default)]
struct Hub {
    /// Each vehicle's inboxes, by vehicle.
    inboxes: BTreeMap<VehicleId, Vec<Queue>>,
}

/// The shared medium of a simulated fleet.
#[derive(Debug, Clone, Default)]
pub struct FleetHub {
    inner: Arc<Mutex<Hub>>,
}

impl FleetHub {
    /// A hub with no vehicles.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, Hub> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The link of vehicle `id` (the same vehicle if asked twice).
    pub fn endpoint(&self, id: VehicleId) -> FleetLink {
        self.lock().inboxes.entry(id).or_default();
        FleetLink { hub: self.clone(), id }
    }
}

/// One vehicle's end of a [`FleetHub`].
#[derive(Debug, Clone)]
pub struct FleetLink {
    hub: FleetHub,
    id: VehicleId,
}

impl FleetLink {
    /// This vehicle's id.
    pub fn vehicle(&self) -> VehicleId {
        self.id
    }

    /// Frame `msg` and deliver it to every other vehicle's inboxes.
    pub fn send(&self, msg: WireMessage) -> Result<(), FrameError> {
        let frame = encode_frame(&msg)?;
        let message = decode_frame(&frame)?;
        let mut hub = self.hub.lock();
        for (id, queues) in hub.inboxes.iter_mut() {
            if *id == self.id {
                continue;
            }
            for q in queues.iter_mut() {
                if q.messages.len() == INBOX_CAPACITY {
                    q.messages.pop_front();
                    q.lagged += 1;
                }
                q.messages.push_back(Received { from: self.id, message: message.clone() });
            }
        }
        Ok(())
    }

    /// An inbox for every message that arrives from now on.
    pub fn subscribe(&self) -> Inbox {
        let mut hub = self.hub.lock();
        let queues = hub.inboxes.entry(self.id).or_default();
        queues.push(Queue::default());
        Inbox { hub: self.hub.clone(), id: self.id, index: queues.len() - 1 }
    }
}

/// One subscriber's queue of arrived messages.
#[derive(Debug)]
pub struct Inbox {
    hub: FleetHub,
    id: VehicleId,
    index: usize,
}

impl Inbox {
    /// The next message if one is waiting.
    pub fn try_recv(&mut self) -> Option<Received> {
        self.hub.lock().inboxes.get_mut(&self.id)?.get_mut(self.index)?.messages.pop_front()
    }

    /// Messages this inbox lost because it fell more than [`INBOX_CAPACITY`] behind.
    pub fn lagged(&self) -> u64 {
        self.hub.lock().inboxes.get(&self.id).and_then(|q| q.get(self.index)).map_or(0, |q| q.lagged)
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
    fn delivers_to_others_not_self_in_order() {
        let hub = FleetHub::new();
        let a = hub.endpoint(VehicleId(1));
        let b = hub.endpoint(VehicleId(2));
        let mut sa = a.subscribe();
        let mut sb = b.subscribe();
        for seq in 0..3 {
            a.send(hb(1, seq)).unwrap();
        }
        let got: Vec<Received> = std::iter::from_fn(|| sb.try_recv()).collect();
        assert_eq!(got, (0..3).map(|seq| Received { from: VehicleId(1), message: hb(1, seq) }).collect::<Vec<_>>());
        assert!(sa.try_recv().is_none());
    }

    #[test]
    fn an_inbox_sees_only_what_arrives_after_it_opened() {
        let hub = FleetHub::new();
        let a = hub.endpoint(VehicleId(1));
        let b = hub.endpoint(VehicleId(2));
        a.send(hb(1, 0)).unwrap();
        let mut sb = b.subscribe();
        a.send(hb(1, 1)).unwrap();
        assert_eq!(sb.try_recv().unwrap().message.meta().seq, 1);
        assert!(sb.try_recv().is_none());
    }

    #[test]
    fn a_full_inbox_drops_the_oldest_and_counts_them() {
        let hub = FleetHub::new();
        let a = hub.endpoint(VehicleId(1));
        let mut sb = hub.endpoint(VehicleId(2)).subscribe();
        for seq in 0..(INBOX_CAPACITY as u64 + 2) {
            a.send(hb(1, seq)).unwrap();
        }
        assert_eq!(sb.lagged(), 2);
        assert_eq!(sb.try_recv().unwrap().message.meta().seq, 2);
    }
}
