//! The role trees: which actors each vehicle role runs, in start order, and what its safe
//! state is. Built from the vehicle's config; `glide run` starts the result.
//!
//! Every tree starts with the heartbeat, so the fleet knows the vehicle is alive from the
//! first second; then the hardware adapters, then the actors that depend on them
//! (children start in order and stop in reverse).

use std::sync::Arc;

use glide_heartbeat::{AnnounceSafeState, HeartbeatShared, StateBoard};
use glide_runtime::config::Role;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{
    ChildSpec, Hardware, LookupError, Readiness, SafeState, SafeStateSet, SupervisionTree, SupervisorSpec, TreeError,
};

use crate::config::VehicleConfig;
use crate::recording::live::{self as recorder, LiveRecording};

/// The children of `role`'s root supervisor, by name, in start order (config overrides in
/// `[supervisor.children.<name>]` must name one of them).
pub(crate) fn child_names(role: Role) -> &'static [&'static str] {
    use crate::uav::{STATE_CHILD, TASKS_CHILD};
    use glide_sim_live::{px4, world};
    const HEARTBEAT: &str = glide_heartbeat::shell::CHILD_NAME;
    const AUTOPILOT: &str = glide_autopilot::supervision::CHILD_NAME;
    const DETECTION: &str = glide_detection::host::CHILD_NAME;
    const CAMERA: &str = glide_camera::actor::CHILD_NAME;
    const GEOLOCATION: &str = glide_geolocation::actor::CHILD_NAME;
    const CAMERA_SIM: &str = glide_sim_live::camera::CHILD_NAME;
    const RECORDER: &str = recorder::CHILD_NAME;
    match role {
        // `recorder` runs when `[recorder] enabled`;
        // `world` runs only under --simulate (the simulated vehicle and its sensors); `pose`
        // and `lidar` on real hardware, and under --simulate unless `[live] senses = "direct"`.
        Role::Ugv => &[
            HEARTBEAT,
            RECORDER,
            glide_drive_by_wire::actor::CHILD_NAME,
            world::CHILD_NAME,
            crate::ugv::senses::POSE_CHILD,
            crate::ugv::senses::LIDAR_CHILD,
            glide_mapping::actor::CHILD_NAME,
            glide_planner::actor::CHILD_NAME,
            glide_ordering::actor::CHILD_NAME,
            glide_scout_tasking::actor::CHILD_NAME,
            glide_tracking::actor::CHILD_NAME,
            glide_recovery::actor::CHILD_NAME,
            glide_emergency_brake::actor::CHILD_NAME,
            crate::inbox::CHILD_NAME,
        ],
        // `px4-sim` runs only under --simulate (the simulated PX4 and airframe), and
        // `camera-sim` only under --simulate with `[live] camera`.
        // `camera` runs only when `[camera_source]` names a built-in source.
        // `geolocation` and `detection` run only when `[detection]` is enabled.
        Role::UavSearch => {
            &[HEARTBEAT, RECORDER, px4::CHILD_NAME, CAMERA_SIM, AUTOPILOT, STATE_CHILD, CAMERA, GEOLOCATION, DETECTION]
        }
        Role::UavScout => &[
            HEARTBEAT,
            RECORDER,
            px4::CHILD_NAME,
            CAMERA_SIM,
            AUTOPILOT,
            STATE_CHILD,
            TASKS_CHILD,
            CAMERA,
            GEOLOCATION,
            DETECTION,
        ],
    }
}

/// Why a vehicle's tree could not be built.
#[derive(Debug, thiserror::Error)]
pub(crate) enum BuildError {
    /// The supervision tree refused the spec.
    #[error(transparent)]
    Tree(#[from] TreeError),
    /// A sink names a peer that is not in the tree.
    #[error("wiring: {0}")]
    Wiring(#[from] LookupError),
    /// A process-isolated child cannot be started as configured.
    #[error("isolation: {0}")]
    Isolation(#[from] crate::isolation::IsolationError),
    /// The UAV's children.
    #[error(transparent)]
    Uav(#[from] crate::uav::UavError),
    /// The flight recorder cannot start.
    #[error("recorder: {0}")]
    Recorder(#[from] glide_recorder::RecordError),
}

/// A vehicle's tree and what its actors share outside it.
pub(crate) struct VehicleTree {
    /// The supervision tree (not started).
    pub(crate) tree: Arc<SupervisionTree>,
    /// The latest vehicle state, written by pose/tracking/autopilot actors.
    #[allow(dead_code)]
    pub(crate) board: StateBoard,
    /// What the vehicle waits for before it reports ready (a warming detector).
    pub(crate) readiness: Readiness,
    /// The flight recording, to close once the tree has stopped.
    pub(crate) recording: Option<Arc<LiveRecording>>,
    /// The ground vehicle's drive-by-wire, which the operator's engage goes to.
    pub(crate) dbw: Option<glide_runtime::supervisor::Peer<glide_drive_by_wire::actor::DbwPeerMsg>>,
}

/// Build the tree of `cfg`'s vehicle, talking over `link`, with real or simulated hardware.
pub(crate) fn build(
    cfg: &VehicleConfig,
    link: SharedLink,
    hardware: Hardware,
    boot_epoch: u64,
) -> Result<VehicleTree, BuildError> {
    let role = cfg.role();
    let board = StateBoard::new();
    let readiness = Readiness::new();
    let heartbeat = HeartbeatShared::new(link.clone(), boot_epoch, board.clone(), cfg.heartbeat.clone());
    let mut spec: SupervisorSpec = cfg.supervisor.root_spec();
    let mut children: Vec<ChildSpec> = vec![glide_heartbeat::child(heartbeat.clone())];
    let setup = (role == Role::Ugv).then(|| crate::ugv::flow_setup(cfg, hardware, link.vehicle(), boot_epoch));
    let recording = LiveRecording::open(cfg, setup.as_ref())?;
    if let Some(rec) = &recording {
        // The UGV's messages from the fleet are its flow's sources, recorded as such.
        let received = (role != Role::Ugv).then(|| link.clone());
        children.push(recorder::child(rec.clone(), board.clone(), received));
    }
    let mut hooks: Vec<Arc<dyn SafeState>> = Vec::new();
    let mut ugv = None;
    let mut uav: Option<crate::uav::UavParts> = None;
    match role {
        Role::Ugv => {
            let parts =
                crate::ugv::children(cfg, link.clone(), hardware, boot_epoch, board.clone(), recording.clone())?;
            children.extend(parts.children);
            hooks.push(Arc::new(parts.brake_hold));
            ugv = Some((parts.peers, parts.progress));
        }
        Role::UavSearch | Role::UavScout => {
            // A UAV's messages to the fleet are recorded as its actors send them.
            let link = match &recording {
                Some(rec) => crate::recording::link::RecordedLink::wrap(link.clone(), rec.clone()),
                None => link.clone(),
            };
            let mut parts =
                crate::uav::children(cfg, link, hardware, board.clone(), &readiness, boot_epoch, recording.clone())?;
            children.append(&mut parts.children);
            hooks.push(parts.hold.clone());
            uav = Some(parts);
        }
    }
    for child in children.drain(..) {
        spec.push(cfg.supervisor.apply(child));
    }
    let tree = SupervisionTree::new(&cfg.vehicle.name, spec, safe_state(hooks, heartbeat), hardware)?;
    let mut dbw = None;
    if let Some((peers, progress)) = ugv {
        peers.bind(tree.registry())?;
        progress.attach(tree.alarms().clone(), tree.panels().clone());
        dbw = Some(peers.dbw);
    }
    if let Some(parts) = &uav {
        parts.bind(tree.registry())?;
    }
    Ok(VehicleTree { tree: Arc::new(tree), board, readiness, recording, dbw })
}

/// The role's safe state: every role announces it to the fleet, next to the role's own
/// `hooks` (the UGV's brake hold, the UAVs' hold position).
fn safe_state(mut hooks: Vec<Arc<dyn SafeState>>, heartbeat: HeartbeatShared) -> Arc<dyn SafeState> {
    hooks.push(Arc::new(AnnounceSafeState::new(heartbeat)));
    Arc::new(SafeStateSet::new(hooks))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::VehicleId;
    use glide_runtime::link::InProcessHub;

    #[test]
    fn every_role_starts_with_the_heartbeat() {
        let dir = tempfile::tempdir().unwrap();
        for (name, role) in [("ugv", Role::Ugv), ("uav-search", Role::UavSearch), ("uav-scout", Role::UavScout)] {
            let text = format!("[vehicle]\nname = \"{name}\"\n[recorder]\ndir = {:?}\n", dir.path().join(name));
            let cfg = VehicleConfig::parse(&text).unwrap();
            assert_eq!(cfg.role(), role);
            let link: SharedLink = Arc::new(InProcessHub::new().endpoint(VehicleId(1)));
            let t = build(&cfg, link, Hardware::Simulated, 1).unwrap();
            let paths = t.tree.registry().paths();
            assert_eq!(paths[1], format!("{name}/heartbeat"));
            assert_eq!(paths[2], format!("{name}/recorder"));
            // Every child but the UAVs' `camera-sim`, `camera`, `geolocation` and `detection`
            // (not configured here); the UGV's own `pose` and `lidar` run on the world's packets.
            let expected = child_names(role).len() - 4 * usize::from(role != Role::Ugv);
            assert_eq!(paths.len(), 1 + expected);
            t.recording.unwrap().close().unwrap();
        }
    }

    #[test]
    fn a_built_in_camera_source_starts_before_the_detector() {
        let mut cfg = VehicleConfig::parse(
            "[vehicle]\nname = \"uav-search\"\n[camera_source]\nkind = \"folder\"\n[camera_source.folder]\npath = \"frames\"\n[detection]\nenabled = true\nmodel = \"m.onnx\"\n[recorder]\nenabled = false\n",
        )
        .unwrap();
        // The detector's process is started with the config file's path.
        cfg.source = Some(std::path::PathBuf::from("uav-search.toml"));
        let link: SharedLink = Arc::new(InProcessHub::new().endpoint(VehicleId(2)));
        let t = build(&cfg, link, Hardware::Real, 1).unwrap();
        let paths = t.tree.registry().paths();
        let at = |name: &str| paths.iter().position(|p| *p == format!("uav-search/{name}")).unwrap();
        assert!(at("state") < at("camera") && at("camera") < at("geolocation") && at("camera") < at("detection"));
    }
}
