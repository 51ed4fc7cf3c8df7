//! The two vehicles of the soak and their messages.

use std::path::Path;

use glide_link::shell::session::SessionSetup;
use glide_link::shell::setup::delivery_over_tcp;
use glide_link::shell::{Routes, ShellSetup};
use glide_link::{FleetKey, KeyId, Keyring, StoreConfig};
use glide_messages::wire::{Meta, ObjectClass, VictimDetection};
use glide_messages::{Point2, VehicleId, WireMessage};
use glide_runtime::link::Delivery;

/// The sender.
pub(crate) const UAV: (u16, &str) = (2, "uav-search");
/// The receiver.
pub(crate) const UGV: (u16, &str) = (1, "ugv");

fn keyring() -> Keyring {
    Keyring::new(KeyId(1), &FleetKey::from_bytes([0x42; 32]))
}

/// A free loopback port, safe from a parallel `bind(0)` taking it first.
pub(crate) fn free_port() -> u16 {
    glide_runtime::ports::free_loopback_port().unwrap()
}

pub(crate) fn tcp(port: u16) -> String {
    format!("tcp/127.0.0.1:{port}")
}

/// Vehicle `me` of fleet `fleet`, its one peer `peer`, its store in `dir`.
pub(crate) fn setup(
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
        store: StoreConfig::new(vehicle, 256 << 20),
        delivery: delivery_over_tcp(1000),
        keyring: keyring(),
        routes: Routes::to_all(vec![VehicleId(peer.0)]),
    }
}

/// Detection number `n` (its position says which).
pub(crate) fn victim(n: u64) -> WireMessage {
    WireMessage::VictimDetection(VictimDetection {
        meta: Meta { source: VehicleId(UAV.0), boot_epoch: 1, seq: n, stamp_us: 1_700_000_000_000_000 + n },
        position: Point2::new(n as f64, -20.5),
        uncertainty_m: 1.5,
        class: ObjectClass::Person,
        confidence: 0.9,
        hits: 3,
    })
}

/// The number of a delivered detection.
pub(crate) fn number(d: &Delivery) -> Option<u64> {
    match &d.message {
        WireMessage::VictimDetection(v) => Some(v.position.x.round() as u64),
        _ => None,
    }
}
