//! The UAVs' children: the PX4 bridge (telemetry, and with `[autopilot.mission]` the survey
//! PX4 flies in AUTO.MISSION, for the search UAV; offboard flight for the scout, from the
//! `ScoutTask`s it receives over the link), the built-in camera source when
//! one is configured, the detector and georeferencing, and, under `--simulate`, the
//! simulated PX4 it talks MAVLink to over UDP.

use std::sync::Arc;

use glide_autopilot::actor::{AutopilotHandle, AutopilotMsg};
use glide_autopilot::hold::HoldPosition;
use glide_autopilot::signing::KeyFileError;
use glide_detection::actor::{DetectionArgs, DetectionSink};
use glide_geolocation::actor::{GeoInput, GeolocationArgs, GeolocationMsg};
use glide_geolocation::record::GeoSetup;
use glide_geolocation::{BoxKind, PixelBox};
use glide_messages::wire::ObstacleClass;
use glide_messages::wire::WireMessage;
use glide_messages::VehicleId;
use glide_runtime::config::Role;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{ChildSpec, Hardware, LookupError, Readiness, Registry, RestartType, SafeState};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

use glide_autopilot::clock::monotonic_us;
use glide_autopilot::{MissionPhase, OffboardPhase, ReturnState};
use glide_heartbeat::{StateBoard, StateSnapshot};
use glide_messages::wire::VehicleMode;
use glide_messages::Pose2;
use std::time::Duration;

/// How often the vehicle state is read from the autopilot's telemetry.
const STATE_PERIOD: Duration = Duration::from_millis(100);

use crate::config::VehicleConfig;
use crate::recording::live::LiveRecording;
use glide_runtime::supervisor::Peer;

/// The UAV's vehicle-state child (`uav-*/state`).
pub(crate) const STATE_CHILD: &str = "state";
/// The scout's task child (`uav-scout/tasks`).
pub(crate) const TASKS_CHILD: &str = "tasks";

/// The children of a UAV role after the heartbeat, with the role's safe state.
pub(crate) struct UavParts {
    /// In start order.
    pub(crate) children: Vec<ChildSpec>,
    /// Hold position (PX4 AUTO.LOITER), unless PX4 returns or lands.
    pub(crate) hold: Arc<dyn SafeState>,
    /// The scout's task forwarder's peer, to bind once the tree exists.
    pub(crate) autopilot: Peer<AutopilotMsg>,
    /// The detector's sink's peer, to bind once the tree exists.
    pub(crate) geolocation: Peer<GeolocationMsg>,
}

/// Why the UAV's children cannot be declared.
#[derive(Debug, thiserror::Error)]
pub(crate) enum UavError {
    /// The autopilot's MAVLink signing key.
    #[error("autopilot: {0}")]
    SigningKey(#[from] KeyFileError),
    /// The detector's child process.
    #[error("detection: {0}")]
    Detection(#[from] crate::isolation::IsolationError),
    /// The camera's calibration.
    #[error("camera: {0}")]
    Camera(#[from] glide_geolocation::calibration::CalibrationError),
    /// The simulated world the rendered camera draws.
    #[error("[live] world: {0}")]
    World(String),
    /// The survey mission.
    #[error("autopilot.mission: {0}")]
    Mission(#[from] glide_autopilot::mission::MissionError),
}

impl UavParts {
    /// Bind the late-bound peers.
    pub(crate) fn bind(&self, registry: &Registry) -> Result<(), LookupError> {
        self.autopilot.bind(registry)?;
        if registry.paths().iter().any(|p| p.ends_with(&format!("/{GEOLOCATION}"))) {
            self.geolocation.bind(registry)?;
        }
        Ok(())
    }
}

/// The UAV children for `cfg`: `px4-sim` (simulated only), `autopilot`, `state` (the
/// autopilot's pose to the heartbeat), and for the scout `tasks` (link to autopilot).
pub(crate) fn children(
    cfg: &VehicleConfig,
    link: SharedLink,
    hardware: Hardware,
    board: StateBoard,
    readiness: &Readiness,
    boot_epoch: u64,
    recording: Option<Arc<LiveRecording>>,
) -> Result<UavParts, UavError> {
    let vehicle = link.vehicle();
    let handle = AutopilotHandle::new(cfg.autopilot.clone(), &cfg.fleet.datum)?;
    if cfg.autopilot.mission.enabled {
        handle.set_mission(mission(cfg)?);
    }
    // The hold reads the bridge's core: a return in progress is not overridden by loiter.
    // The recorder sees what the bridge and the hold send PX4.
    let commands = recording.as_ref().and_then(|r| r.px4_commands());
    let hold = HoldPosition::new(cfg.autopilot.clone())?.with_core(handle.clone()).observed(commands.clone());
    let hold: Arc<dyn SafeState> = Arc::new(hold);
    let mut children = Vec::new();
    if hardware == Hardware::Simulated {
        // The simulated flight controller answers as the system the config names.
        let system_id = cfg.autopilot.target_system_id.max(1);
        let tap = cfg.live.camera.then(glide_sim_live::airframe_tap);
        let (connection, live) = (cfg.autopilot.connection.clone(), &cfg.live);
        let gnss = glide_autopilot::sim::GnssNoise::default();
        let px4 = glide_sim_live::px4_child(
            connection,
            cfg.fleet.datum,
            (live.start, live.airborne_m),
            system_id,
            (gnss, live.battery.clone()),
            tap.clone(),
        );
        children.push(px4);
        if let Some(tap) = tap {
            children.push(rendered_camera_child(cfg, tap)?);
        }
    }
    children.push(glide_autopilot::supervision::child(cfg.autopilot.clone(), vehicle, handle.clone(), commands));
    children.push(state_child(handle.clone(), board));
    let autopilot = Peer::named(glide_autopilot::supervision::CHILD_NAME);
    if cfg.role() == Role::UavScout {
        children.push(tasks_child(link.clone(), vehicle, autopilot.clone()));
    }
    if cfg.camera_source.runs_a_source() {
        children.push(camera_child(cfg));
    }
    let geolocation = Peer::named(GEOLOCATION);
    if cfg.detection.enabled {
        let camera = cfg.camera.model()?;
        let setup = GeoSetup { geolocation: cfg.geolocation.clone(), camera };
        let tap = recording.as_ref().and_then(|r| r.geolocation_tap(setup));
        children.push(glide_geolocation::actor::child(GeolocationArgs {
            config: cfg.geolocation.clone(),
            camera,
            autopilot: handle,
            link: link.clone(),
            boot_epoch,
            seq: Arc::new(std::sync::atomic::AtomicU64::new(0)),
            counters: Default::default(),
            tap,
        }));
        children.push(detection_child(cfg, readiness, geolocation.clone(), recording)?);
    }
    Ok(UavParts { children, hold, autopilot, geolocation })
}

/// The mission `[autopilot.mission]` asks for: its plan file, else a survey over the
/// geofence (the UAV's own, else the fleet's area) spaced by the `[camera]`'s footprint.
fn mission(cfg: &VehicleConfig) -> Result<glide_autopilot::Mission, UavError> {
    let i = cfg.camera.model()?.intrinsics;
    let hfov_rad = 2.0 * (f64::from(i.width) / (2.0 * i.fx)).atan();
    let fence = cfg.autopilot.offboard.geofence();
    let m = glide_autopilot::mission::load(&cfg.autopilot.mission, fence.as_ref(), hfov_rad, &cfg.fleet.datum)?;
    let source = cfg.autopilot.mission.plan.as_ref().map_or("generated survey".into(), |p| p.display().to_string());
    tracing::info!(items = m.count(), %source, "mission ready: uploaded once PX4 answers");
    Ok(m)
}

/// The geolocation child's name.
const GEOLOCATION: &str = glide_geolocation::actor::CHILD_NAME;

/// `camera-sim` (`[live] camera`, `--simulate` only): the world rendered from the simulated
/// airframe's true pose with the `[camera]` intrinsics, into the camera service.
pub(crate) fn rendered_camera_child(
    cfg: &VehicleConfig,
    tap: glide_sim_live::AirframeTap,
) -> Result<ChildSpec, UavError> {
    let model = cfg.camera.model()?;
    if model.distortion != glide_geolocation::calibration::Distortion::None {
        tracing::warn!("the rendered camera is an ideal pinhole: the [camera] lens distortion is not drawn");
    }
    let i = model.intrinsics;
    let camera =
        glide_sim::camera::RenderCamera { width: i.width, height: i.height, fx: i.fx, fy: i.fy, cx: i.cx, cy: i.cy };
    let world = cfg.live.load_world().map_err(|e| UavError::World(e.to_string()))?;
    Ok(glide_sim_live::camera_child(
        glide_sim_live::RenderedCamera {
            world,
            camera,
            shm: cfg.shm.clone(),
            rate_hz: cfg.live.camera_rate_hz,
            victim_size_m: cfg.live.victim_size_m,
        },
        tap,
    ))
}

/// `camera`: the built-in frame source `[camera_source]` names, publishing into the camera
/// service the detector reads (started before it). Under `--simulate` it runs as configured:
/// a folder replay is simulated input already, and a V4L2 camera is the real one.
fn camera_child(cfg: &VehicleConfig) -> ChildSpec {
    glide_camera::actor::child(glide_camera::actor::CameraArgs {
        source: cfg.camera_source.clone(),
        shm: cfg.shm.clone(),
        node_name: format!("glide-{}-camera", cfg.vehicle.name),
        counters: Default::default(),
    })
}

/// How long after a failed model load the detector tries again.
const DETECTION_RETRY: Duration = Duration::from_secs(30);

/// `detection`: the detector in its own process, on the camera service's frames. Each
/// frame's boxes with a label go to geolocation: victims for the goal searcher, obstacles
/// for the scout (the class map in `[detection.classes]` says which).
fn detection_child(
    cfg: &VehicleConfig,
    readiness: &Readiness,
    geolocation: Peer<GeolocationMsg>,
    recording: Option<Arc<LiveRecording>>,
) -> Result<ChildSpec, crate::isolation::IsolationError> {
    let name = glide_detection::host::CHILD_NAME;
    let process = crate::isolation::process_args(cfg, name)?.expect("the detector always runs in its own process");
    let labelled = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let count = labelled.clone();
    let sink: DetectionSink = Arc::new(move |f: &glide_detection::FrameDetections| {
        if let Some(rec) = &recording {
            rec.detections(f);
        }
        let boxes: Vec<_> = f.detections.iter().filter_map(geo_box).collect();
        count.fetch_add(boxes.len() as u64, std::sync::atomic::Ordering::Relaxed);
        geolocation.send(GeolocationMsg::Frame(GeoInput {
            frame_id: f.frame_id,
            capture_us: f.capture_time_ns / 1000,
            boxes,
        }));
    });
    let args = DetectionArgs {
        process,
        config: cfg.detection.clone(),
        sink,
        readiness: readiness.clone(),
        counters: Default::default(),
        retry: DETECTION_RETRY,
    };
    Ok(glide_detection::actor::child(args).with_counter("labelled", labelled))
}

/// A labelled detection as geolocation takes it (`None`: a class the vehicle ignores).
fn geo_box(d: &glide_detection::LabelledDetection) -> Option<PixelBox> {
    let kind = match d.label? {
        glide_detection::Label::Victim => BoxKind::Victim,
        glide_detection::Label::Obstacle => BoxKind::Obstacle(ObstacleClass::Other),
    };
    Some(PixelBox { kind, score: d.score, bbox: d.bbox })
}

/// The scout's task forwarder: `ScoutTask`s for this vehicle from the link to the
/// autopilot (which flies them offboard). A restart resubscribes; tasks sent meanwhile are
/// superseded by the next one (the UGV sends them at a fixed rate).
fn tasks_child(link: SharedLink, vehicle: VehicleId, autopilot: Peer<AutopilotMsg>) -> ChildSpec {
    ChildSpec::new(TASKS_CHILD, RestartType::Permanent, move |_ctx| {
        Ok((TasksActor, (link.clone(), vehicle, autopilot.clone())))
    })
}

struct TasksActor;

impl Actor for TasksActor {
    type Msg = ();
    type State = JoinHandle<()>;
    type Arguments = (SharedLink, VehicleId, Peer<AutopilotMsg>);

    async fn pre_start(
        &self,
        myself: ActorRef<()>,
        (link, vehicle, autopilot): Self::Arguments,
    ) -> Result<JoinHandle<()>, ActorProcessingErr> {
        let mut inbox = link.subscribe();
        Ok(tokio::spawn(async move {
            while let Some(d) = inbox.recv().await {
                if let WireMessage::ScoutTask(task) = d.message {
                    if task.scout == vehicle {
                        autopilot.send(AutopilotMsg::Task(task));
                    }
                }
            }
            // The link closed: fail, so the supervisor resubscribes.
            let _ = myself.cast(());
        }))
    }

    async fn handle(
        &self,
        _myself: ActorRef<()>,
        _msg: (),
        _st: &mut JoinHandle<()>,
    ) -> Result<(), ActorProcessingErr> {
        Err("the link's subscription closed".into())
    }

    async fn post_stop(&self, _myself: ActorRef<()>, task: &mut JoinHandle<()>) -> Result<(), ActorProcessingErr> {
        task.abort();
        Ok(())
    }
}

/// The mode the heartbeat reports for the autopilot's offboard and mission phases and its
/// low-battery return (`[autopilot.battery]`). A UAV sent home on a low battery (or
/// grounded by one) is in its safe state for its peers: it flies no more tasks, whatever
/// the offboard or mission phase still says.
fn vehicle_mode(offboard: OffboardPhase, mission: MissionPhase, battery: ReturnState) -> VehicleMode {
    match (offboard, mission, battery) {
        (_, _, ReturnState::Commanding | ReturnState::Returning | ReturnState::LowOnGround) => VehicleMode::SafeState,
        (OffboardPhase::Active, _, _) | (_, MissionPhase::Flying, _) => VehicleMode::Autonomous,
        (OffboardPhase::Released, _, _) | (_, MissionPhase::Released, _) => VehicleMode::Manual,
        _ => VehicleMode::Standby,
    }
}

/// `state`: the vehicle state the heartbeat sends, from the autopilot's telemetry (pose at
/// now, velocity from successive positions, mode from the offboard or mission phase and the
/// battery, [`vehicle_mode`]). Nothing is written while the telemetry cannot answer (no link
/// yet, too old to extrapolate).
fn state_child(handle: AutopilotHandle, board: StateBoard) -> ChildSpec {
    ChildSpec::new(STATE_CHILD, RestartType::Permanent, move |_ctx| Ok((StateActor, (handle.clone(), board.clone()))))
}

struct StateActor;

impl Actor for StateActor {
    type Msg = ();
    type State = JoinHandle<()>;
    type Arguments = (AutopilotHandle, StateBoard);

    async fn pre_start(
        &self,
        _myself: ActorRef<()>,
        (handle, board): Self::Arguments,
    ) -> Result<JoinHandle<()>, ActorProcessingErr> {
        Ok(tokio::spawn(async move {
            let mut every = tokio::time::interval(STATE_PERIOD);
            let mut last: Option<(u64, nalgebra::Vector3<f64>)> = None;
            loop {
                every.tick().await;
                let now = monotonic_us();
                let Ok(p) = handle.pose_at(now) else { continue };
                let at = p.position_enu_m;
                let velocity = match last {
                    Some((t, prev)) if now > t => (at - prev) / ((now - t) as f64 * 1e-6),
                    _ => nalgebra::Vector3::zeros(),
                };
                last = Some((now, at));
                let (_, _, yaw) = p.attitude.euler_angles();
                let (offboard, mission, battery) =
                    handle.inspect(|c| (c.offboard().phase(), c.mission().phase(), c.battery().state()));
                let mode = vehicle_mode(offboard, mission, battery);
                board.set(StateSnapshot {
                    pose: Pose2::new(at.x, at.y, yaw),
                    altitude_m: p.height_above_ground_m as f32,
                    velocity_mps: [velocity.x as f32, velocity.y as f32, velocity.z as f32],
                    mode,
                });
            }
        }))
    }

    async fn post_stop(&self, _myself: ActorRef<()>, task: &mut JoinHandle<()>) -> Result<(), ActorProcessingErr> {
        task.abort();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use glide_runtime::link::InProcessHub;

    use super::*;

    /// Liveness deadline on the real clock (UDP between the bridge and the simulated PX4).
    const DEADLINE: Duration = Duration::from_secs(30);

    #[test]
    fn a_low_battery_is_the_safe_state_whatever_the_flight_phase() {
        let (active, flying) = (OffboardPhase::Active, MissionPhase::Flying);
        let waiting = (OffboardPhase::Waiting, MissionPhase::Waiting);
        assert_eq!(vehicle_mode(active, MissionPhase::Waiting, ReturnState::Normal), VehicleMode::Autonomous);
        assert_eq!(vehicle_mode(OffboardPhase::Waiting, flying, ReturnState::Dipping), VehicleMode::Autonomous);
        assert_eq!(vehicle_mode(waiting.0, waiting.1, ReturnState::Normal), VehicleMode::Standby);
        assert_eq!(vehicle_mode(OffboardPhase::Released, waiting.1, ReturnState::Normal), VehicleMode::Manual);
        for low in [ReturnState::Commanding, ReturnState::Returning, ReturnState::LowOnGround] {
            assert_eq!(vehicle_mode(active, flying, low), VehicleMode::SafeState);
            assert_eq!(vehicle_mode(OffboardPhase::Released, MissionPhase::Released, low), VehicleMode::SafeState);
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_simulated_uav_reports_where_its_px4_is() {
        // A free port for the bridge to listen on.
        let port = glide_runtime::ports::free_loopback_port().unwrap();
        let cfg = VehicleConfig::parse(&format!(
            "[vehicle]\nname = \"uav-search\"\n[autopilot]\nconnection = \"udpin:127.0.0.1:{port}\"\n[live]\nstart = [12.0, 34.0, 0.0]\n[recorder]\nenabled = false\n"
        ))
        .unwrap();
        let link: glide_runtime::link::SharedLink = std::sync::Arc::new(InProcessHub::new().endpoint(VehicleId(2)));
        let v = crate::tree::build(&cfg, link, Hardware::Simulated, 1).unwrap();
        assert_eq!(
            v.tree.registry().paths(),
            ["uav-search", "uav-search/heartbeat", "uav-search/px4-sim", "uav-search/autopilot", "uav-search/state"]
        );
        v.tree.start().await.unwrap();
        let end = Instant::now() + DEADLINE;
        // The board starts at the origin; the simulated PX4 stands at [live] start.
        let s = loop {
            let s = v.board.get();
            if s.pose.x != 0.0 {
                break s;
            }
            assert!(Instant::now() < end, "no telemetry-based state within {DEADLINE:?}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        };
        assert!((s.pose.x - 12.0).abs() < 0.5 && (s.pose.y - 34.0).abs() < 0.5, "{s:?}");
        assert!(s.altitude_m.abs() < 0.5, "{s:?}");
        assert_eq!(s.mode, VehicleMode::Standby, "offboard is off for the search UAV");
        v.tree.shutdown().await.unwrap();
    }
}
