//! Shared by the Zenoh shell's tests: vehicles on loopback, a TCP proxy that cuts
//! connections, waiting with deadlines.

#![allow(dead_code, unreachable_pub)]

pub mod proxy;

use std::path::Path;
use std::time::Duration;

use glide_link::shell::session::SessionSetup;
use glide_link::shell::setup::delivery_over_tcp;
use glide_link::shell::{Routes, ShellSetup, ZenohLink};
use glide_link::{FleetKey, KeyId, Keyring, StoreConfig};
use glide_messages::VehicleId;
use glide_runtime::link::{Delivery, Subscription};

pub const UAV: (u16, &str) = (2, "uav-search");
pub const UGV: (u16, &str) = (1, "ugv");

/// Generous for a shared 2-core machine.
pub const DEADLINE: Duration = Duration::from_secs(90);

pub fn keyring() -> Keyring {
    Keyring::new(KeyId(1), &FleetKey::from_bytes([0x42; 32]))
}

/// A free loopback port, safe from a parallel `bind(0)` taking it first.
pub fn free_port() -> u16 {
    glide_runtime::ports::free_loopback_port().unwrap()
}

pub fn tcp(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// Vehicle `me` of fleet `fleet` (its peer being `peer`), its store in `dir`.
pub fn setup(
    fleet: &str,
    me: (u16, &str),
    peer: (u16, &str),
    listen: Vec<String>,
    connect: Vec<String>,
    dir: &Path,
) -> ShellSetup {
    let vehicle = VehicleId(me.0);
    ShellSetup {
        fleet: fleet.to_string(),
        vehicle,
        vehicle_name: me.1.to_string(),
        peers: vec![(VehicleId(peer.0), peer.1.to_string())],
        session: SessionSetup { listen, connect, lease_ms: 1000 },
        store_path: dir.join(format!("{}.redb", me.1)),
        store: StoreConfig::new(vehicle, 16 << 20),
        delivery: delivery_over_tcp(1000),
        keyring: keyring(),
        routes: Routes::to_all(vec![VehicleId(peer.0)]),
    }
}

pub async fn start(setup: ShellSetup) -> ZenohLink {
    ZenohLink::start(setup).await.expect("link starts")
}

/// Receive until `done` says the deliveries so far are enough; panics at the deadline.
pub async fn receive_until(sub: &mut Subscription, got: &mut Vec<Delivery>, done: impl Fn(&[Delivery]) -> bool) {
    let end = tokio::time::Instant::now() + DEADLINE;
    while !done(got) {
        match tokio::time::timeout_at(end, sub.recv()).await {
            Ok(Some(d)) => got.push(d),
            Ok(None) => panic!("the subscription ended after {} deliveries", got.len()),
            Err(_) => panic!("deadline passed with {} deliveries", got.len()),
        }
    }
}

/// Poll `cond` every 20 ms until it holds; panics at the deadline.
pub async fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let end = tokio::time::Instant::now() + DEADLINE;
    while !cond() {
        assert!(tokio::time::Instant::now() < end, "deadline passed waiting for {what}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The victim numbers of `got` (the victims' x position is 10 + n).
pub fn victim_numbers(got: &[Delivery]) -> Vec<u64> {
    got.iter()
        .filter_map(|d| match &d.message {
            glide_messages::WireMessage::VictimDetection(v) => Some((v.position.x - 10.0).round() as u64),
            _ => None,
        })
        .collect()
}
