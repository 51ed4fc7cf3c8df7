//! The real store behind the protocol: a sender restarted from its redb outbox resends
//! what was not acknowledged, byte for byte, and a receiver restarted from its marks
//! delivers nothing twice that it had acknowledged.

mod support;

use std::path::Path;

use glide_link::{
    Delivered, DeliveryConfig, Endpoint, EndpointSetup, Input, LinkStore, Output, Restored, StoreConfig, Stream,
};
use glide_messages::VehicleId;

use support::messages;
use support::sim::fleet_keyring;

const UAV: VehicleId = VehicleId(1);
const UGV: VehicleId = VehicleId(3);

struct Vehicle {
    store: LinkStore,
    endpoint: Endpoint,
    delivered: Vec<Delivered>,
}

fn boot(id: VehicleId, path: &Path, now: u64) -> Vehicle {
    let config = StoreConfig { scout_task_lifetime_us: 1_000_000, ..StoreConfig::new(id, 1 << 22) };
    let (store, restored): (LinkStore, Restored) = LinkStore::open(path, config, fleet_keyring()).unwrap();
    let setup = EndpointSetup {
        vehicle: id,
        epoch: store.epoch(),
        peers: vec![UAV, UGV],
        config: DeliveryConfig::default(),
        salt: [store.epoch() as u8; 16],
    };
    let endpoint = Endpoint::new(setup, fleet_keyring(), restored, now);
    Vehicle { store, endpoint, delivered: Vec::new() }
}

/// Step `v` with `input`, doing what it asks of its store at once (waiting for each
/// commit), and return the frames it puts on the wire.
fn step(v: &mut Vehicle, now: u64, input: Input<'_>) -> Vec<Vec<u8>> {
    let mut wire = Vec::new();
    let mut pending = vec![v.endpoint.handle(now, input)];
    while let Some(outputs) = pending.pop() {
        let mut delivered = Vec::new();
        for output in outputs {
            match output {
                Output::Transmit { frame, .. } => wire.push(frame.to_vec()),
                Output::Deliver(d) => {
                    delivered.push(d.clone());
                    v.delivered.push(d);
                }
                Output::Persist(p) => {
                    v.store.record_delivered(&p, &delivered).unwrap().wait().unwrap();
                    pending.push(v.endpoint.handle(now, Input::Durable(p.token)));
                }
                Output::Acknowledged { dest, stream, epoch, cumulative } => {
                    v.store.acknowledge(dest, stream, epoch, cumulative).unwrap()
                }
                Output::Expired(key) => v.store.remove(key).unwrap(),
            }
        }
    }
    wire
}

fn send_victims(v: &mut Vehicle, now: u64, range: std::ops::Range<u64>) -> Vec<Vec<u8>> {
    let mut wire = Vec::new();
    for n in range {
        let sent = v.store.send(UGV, &messages::victim(UAV, n), now).unwrap();
        sent.receipt.wait().unwrap();
        wire.extend(step(v, now, Input::Queued(sent.entry)));
    }
    wire
}

/// Exchange frames between the two until both are quiet, ticking every 50 ms up to `until`.
fn exchange(uav: &mut Vehicle, ugv: &mut Vehicle, mut to_ugv: Vec<Vec<u8>>, now: &mut u64, until: u64) {
    let mut to_uav: Vec<Vec<u8>> = Vec::new();
    while *now < until {
        while !to_ugv.is_empty() || !to_uav.is_empty() {
            for f in std::mem::take(&mut to_ugv) {
                to_uav.extend(step(ugv, *now, Input::Received(&f)));
            }
            for f in std::mem::take(&mut to_uav) {
                to_ugv.extend(step(uav, *now, Input::Received(&f)));
            }
        }
        *now += 50_000;
        to_ugv.extend(step(uav, *now, Input::Tick));
        to_uav.extend(step(ugv, *now, Input::Tick));
    }
}

#[test]
fn restarts_from_the_real_store_lose_nothing_and_deliver_nothing_twice() {
    let dir = tempfile::tempdir().unwrap();
    let (uav_db, ugv_db) = (dir.path().join("uav.redb"), dir.path().join("ugv.redb"));
    let mut now = 1_000_000;
    let mut uav = boot(UAV, &uav_db, now);
    let mut ugv = boot(UGV, &ugv_db, now);

    // Ten victims cross; ten more are sent into a dead link.
    let wire = send_victims(&mut uav, now, 0..10);
    exchange(&mut uav, &mut ugv, wire, &mut now, 1_500_000);
    assert_eq!(ugv.delivered.len(), 10);
    assert_eq!(uav.store.depth(UGV, Stream::Victims), 0, "acknowledged entries are deleted");
    let lost = send_victims(&mut uav, now, 10..20);
    assert_eq!(lost.iter().filter(|f| f[1] == 1).count(), 10);

    // The UAV's process dies; it comes back from its store in a new boot and sends more.
    drop(uav);
    let mut uav = boot(UAV, &uav_db, now);
    assert_eq!(uav.endpoint.epoch(), 2);
    assert_eq!(uav.store.depth(UGV, Stream::Victims), 10);
    let wire = send_victims(&mut uav, now, 20..25);
    // The resent frames are the very bytes sent before the crash.
    let resent: Vec<&Vec<u8>> = wire.iter().filter(|f| f[1] == 1).collect();
    assert!(resent.iter().all(|f| lost.contains(f)), "a new boot's entries wait for the old boot's");
    exchange(&mut uav, &mut ugv, wire, &mut now, 4_000_000);

    let got: Vec<_> = ugv.delivered.iter().map(|d| d.message.clone()).collect();
    assert_eq!(got, (0..25).map(|n| messages::victim(UAV, n)).collect::<Vec<_>>(), "each once, in order");

    // The ground vehicle restarts too: what it acknowledged is not delivered again.
    let before = ugv.delivered.len();
    drop(ugv);
    let mut ugv = boot(UGV, &ugv_db, now);
    // What it had acknowledged is in its journal, in order, to replay to its cores.
    let journaled: Vec<_> = ugv.store.journal().iter().map(|d| d.message.clone()).collect();
    assert_eq!(journaled, (0..25).map(|n| messages::victim(UAV, n)).collect::<Vec<_>>());
    let wire = send_victims(&mut uav, now, 25..27);
    exchange(&mut uav, &mut ugv, wire, &mut now, 6_000_000);
    assert_eq!(before, 25);
    let got: Vec<_> = ugv.delivered.iter().map(|d| d.message.clone()).collect();
    assert_eq!(got, vec![messages::victim(UAV, 25), messages::victim(UAV, 26)]);
    assert_eq!(uav.store.len(), 0);
}
