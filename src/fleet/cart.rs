//! The ground vehicle's simulated hardware in the launcher: the cart and its PACMOD. A
//! supervised tree of the simulated PACMOD at the far end of the vehicle's CAN-over-UDP
//! tunnel (`[drive_by_wire] can_over_udp`, `pacmod-sim`) and the live world (`world`: the
//! cart model under what that PACMOD applies, its GNSS receiver and VLP-32C sending NMEA and
//! packets to the vehicle's pose source and LiDAR driver, the world's own judge). The vehicle
//! process reaches it as it reaches the cart, so killing it is losing the companion
//! computer: PACMOD stops hearing commands and reverts to manual within 100 ms.
//!
//! The launcher plays the safety driver: while PACMOD is not enabled it asks the vehicle to
//! engage (`glide engage`) once a second, as the world does for a vehicle in its own process.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_drive_by_wire::actor::SharedPacmod;
use glide_heartbeat::StateBoard;
use glide_runtime::control::{self, Request};
use glide_runtime::supervisor::{Hardware, SupervisionTree, SupervisorSpec};
use glide_sim_live::{Engage, PacketSenses, SenseTargets, VehicleOut, WorldSetup};

use crate::config::VehicleConfig;
use crate::fleet::twins::{NoSafeState, TwinError};

/// How long the engage request may take.
const ENGAGE_TIMEOUT: Duration = Duration::from_secs(2);

/// Where the cart's hardware and the vehicle meet, loopback addresses.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CartAddrs {
    /// The vehicle's end of the CAN tunnel (`can_over_udp.bind`).
    pub(crate) vehicle_can: SocketAddr,
    /// The simulated PACMOD's end (`can_over_udp.peer`).
    pub(crate) pacmod_can: SocketAddr,
    /// The vehicle's pose source (`pose_source.bind`, NMEA over UDP).
    pub(crate) nmea: SocketAddr,
    /// The vehicle's LiDAR driver (`lidar.bind`, VLP-32C packets).
    pub(crate) lidar: SocketAddr,
}

/// The cart's twin: its tree (`pacmod-sim`, `world`).
pub(crate) struct CartTwin {
    /// The tree; its panel `world` is the cart's true pose and the world's judge.
    pub(crate) tree: Arc<SupervisionTree>,
}

impl CartTwin {
    /// The world's panel (`None` before its first publication).
    pub(crate) fn world_panel(&self) -> Option<serde_json::Value> {
        self.tree.panels().snapshot().get(glide_sim_live::world::PANEL).cloned()
    }
}

/// The twin of the ground vehicle configured by `cfg` (its config with the run's settings),
/// meeting it at `addrs`, engaging it through its control socket `socket`.
pub(crate) fn build(cfg: &VehicleConfig, addrs: CartAddrs, socket: PathBuf) -> Result<CartTwin, TwinError> {
    let pacmod = SharedPacmod::new();
    let targets =
        SenseTargets { nmea: Arc::new(Mutex::new(Some(addrs.nmea))), lidar: Arc::new(Mutex::new(Some(addrs.lidar))) };
    let setup = WorldSetup {
        live: cfg.live.clone(),
        ugv: cfg.ugv.clone(),
        resolution_m: cfg.mapping.resolution_m,
        arrival_radius_m: cfg.tracking.arrival_radius_m,
        packets: Some(PacketSenses {
            targets,
            datum: cfg.fleet.datum,
            antenna: cfg.pose_source.antenna,
            mount: cfg.lidar.settings(cfg.mapping.resolution_m).mount,
        }),
    };
    let out = VehicleOut { senses: Arc::new(|_| {}), engage: engage_over(socket) };
    let spec = SupervisorSpec::new(glide_runtime::supervisor::Strategy::OneForOne)
        .child(glide_sim_live::pacmod_child(pacmod.clone(), addrs.pacmod_can, addrs.vehicle_can))
        .child(glide_sim_live::child(setup, pacmod, out, StateBoard::new()));
    let name = format!("{}-twin", cfg.vehicle.name);
    let tree = SupervisionTree::new(&name, spec, Arc::new(NoSafeState), Hardware::Simulated)
        .map_err(|e| TwinError::Tree(cfg.vehicle.name.clone(), e))?;
    Ok(CartTwin { tree: Arc::new(tree) })
}

/// The safety driver's engage of the vehicle whose control socket is `socket`.
fn engage_over(socket: PathBuf) -> Engage {
    Arc::new(move || {
        let socket = socket.clone();
        Box::pin(async move {
            let asked =
                tokio::task::spawn_blocking(move || control::request(&socket, &Request::Engage, ENGAGE_TIMEOUT));
            match asked.await {
                Ok(Ok(r)) if r.ok => tracing::info!("cart twin: the safety driver engaged the ground vehicle"),
                Ok(Ok(r)) => tracing::debug!(why = ?r.error, "cart twin: engage refused"),
                Ok(Err(e)) => tracing::debug!(error = %e, "cart twin: the ground vehicle does not answer"),
                Err(e) => tracing::debug!(error = %e, "cart twin: engage task"),
            }
        })
    })
}
