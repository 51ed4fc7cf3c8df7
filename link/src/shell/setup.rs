//! Everything a vehicle's Zenoh link is started from, and how a vehicle's config and fleet
//! file give it.

use std::path::PathBuf;
use std::time::SystemTime;

use glide_messages::VehicleId;
use glide_params::FleetConfig;

use crate::delivery::{Bandwidth, DeliveryConfig};
use crate::key::{KeyId, Keyring};
use crate::keyfile::load_key_file;
use crate::store::StoreConfig;

use super::config::LinkConfig;
use super::error::ShellError;
use super::routes::Routes;
use super::session::SessionSetup;

/// The delivery protocol's tunables over Zenoh's TCP transport, whose peer is taken as gone
/// after `lease_ms` of silence.
///
/// TCP loses nothing while a connection lives, so a frame goes missing only with its
/// connection, and everything in flight is resent at once when the peer is heard again:
/// the resend timer is a backstop, at least 250 ms, well above the receiver's commit
/// latency (an acknowledgement waits for the receiver's disk), so that a slow disk does not
/// cause spurious resends. 256 frames in flight per stream keep a backlog flowing while the
/// receiver's group commits make it durable.
pub fn delivery_over_tcp(lease_ms: u64) -> DeliveryConfig {
    DeliveryConfig {
        window: 256,
        initial_rto_us: 500_000,
        min_rto_us: 250_000,
        max_rto_us: 2_000_000,
        peer_silence_us: lease_ms * 1000,
        ..DeliveryConfig::default()
    }
}

/// A vehicle's Zenoh link, fully described.
#[derive(Debug, Clone)]
pub struct ShellSetup {
    /// The fleet's name (the key expressions' second part).
    pub fleet: String,
    /// This vehicle's id.
    pub vehicle: VehicleId,
    /// This vehicle's name.
    pub vehicle_name: String,
    /// The other vehicles: id and name.
    pub peers: Vec<(VehicleId, String)>,
    /// The Zenoh session.
    pub session: SessionSetup,
    /// The store's database file.
    pub store_path: PathBuf,
    /// The store.
    pub store: StoreConfig,
    /// The delivery protocol.
    pub delivery: DeliveryConfig,
    /// The fleet keys.
    pub keyring: Keyring,
    /// Who gets which messages.
    pub routes: Routes,
}

impl ShellSetup {
    /// The setup of vehicle `vehicle_name` of `fleet` from its `[link]` section (paths
    /// already resolved): loads the fleet key (and the previous one during a rotation),
    /// checking their files' permissions.
    pub fn from_config(link: &LinkConfig, fleet: &FleetConfig, vehicle_name: &str) -> Result<ShellSetup, ShellError> {
        let me = fleet
            .vehicle(vehicle_name)
            .ok_or_else(|| ShellError::Config(format!("`{vehicle_name}` is not one of the fleet's vehicles")))?;
        let vehicle = VehicleId(me.id);
        let key_file = link.key_file.as_ref().ok_or_else(|| ShellError::Config("`link.key_file` is not set".into()))?;
        let mut keyring = Keyring::new(KeyId(link.key_id), &load_key_file(key_file)?);
        if let Some(previous) = &link.previous_key_file {
            keyring = keyring.with_previous(KeyId(link.previous_key_id), &load_key_file(previous)?);
        }
        let peers: Vec<(VehicleId, String)> =
            fleet.vehicles.iter().filter(|v| v.id != me.id).map(|v| (VehicleId(v.id), v.name.clone())).collect();
        // Wall-clock seconds as the least epoch: epochs keep rising even if the store is wiped.
        let now_s = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let store = StoreConfig {
            min_epoch: u32::try_from(now_s).unwrap_or(u32::MAX),
            scout_task_lifetime_us: (link.scout_task_lifetime_s * 1e6) as u64,
            journal_bytes: link.journal_bytes,
            ..StoreConfig::new(vehicle, link.quota_bytes)
        };
        let bandwidth = (link.bandwidth_bytes_per_s > 0).then(|| Bandwidth {
            bytes_per_s: link.bandwidth_bytes_per_s,
            burst_bytes: link.bandwidth_bytes_per_s.clamp(2048, 1 << 20),
        });
        let delivery = DeliveryConfig { bandwidth, ..delivery_over_tcp(link.lease_ms) };
        Ok(ShellSetup {
            fleet: fleet.name.clone(),
            vehicle,
            vehicle_name: vehicle_name.to_string(),
            peers,
            session: SessionSetup {
                listen: link.listen.clone(),
                connect: link.connect.clone(),
                lease_ms: link.lease_ms,
            },
            store_path: link.outbox_path(&fleet.name, vehicle_name),
            store,
            delivery,
            keyring,
            routes: Routes::for_fleet(fleet, vehicle),
        })
    }
}
