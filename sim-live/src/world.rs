//! The `world` child: steps the simulated vehicle and its sensors on the wall clock.
//!
//! It stands in for the physical world, so it runs through the tree's safe state (an
//! escalation or `glide hold`): the cart goes on moving under whatever its PACMOD twin
//! applies, and the safe state's brake frames stop it with physics, as on the real cart.
//! Meanwhile the stopped pipeline is not fed (`senses = "direct"`): the vehicle's own pose
//! and LiDAR adapters, which it plays, are stopped too.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use glide_drive_by_wire::actor::DbwMsg;
use glide_drive_by_wire::core::{Mode, OperatorRequest};
use glide_heartbeat::StateBoard;
use glide_mapping::LidarWindow;
use glide_messages::grid::GridGeometry;
use glide_messages::Point2;
use glide_roles::ugv::UgvOutput;
use glide_runtime::config::UgvParams;
use glide_runtime::supervisor::{ChildSpec, PanelBoard, RestartType, StartError, TreeMode, TreeView};
use glide_sim::sensors::lidar_window;
use glide_sim::vehicle::{Actuation, BicycleModel};
use glide_sim::{TruthGrid, World};
use ractor::{Actor, ActorProcessingErr, ActorRef};
use tokio::task::JoinHandle;

use glide_drive_by_wire::actor::{DbwPeerMsg, SharedPacmod};
use glide_runtime::supervisor::Peer;

use crate::senses::{walls_of, SenseTargets, SensesSetup, SensesThread, Truth};
use crate::{LiveConfig, Senses};
use std::sync::atomic::{AtomicU64, Ordering};

/// The child's name in the tree (`ugv/world`).
pub const CHILD_NAME: &str = "world";

/// A step longer than this (a stalled runtime) is cut: the model must not jump.
const MAX_STEP: Duration = Duration::from_millis(100);
/// How often the world logs where the vehicle is.
const REPORT_PERIOD: Duration = Duration::from_secs(5);
/// How often the world asks to engage while PACMOD is not enabled.
const ENGAGE_PERIOD: Duration = Duration::from_secs(1);
/// How often the panel [`PANEL`] is refreshed.
const PANEL_PERIOD: Duration = Duration::from_millis(100);
/// The world's panel in `glide status`: the vehicle's true pose and the world's own judge.
pub const PANEL: &str = "world";

/// What outlives the world's incarnations: the world itself and where the vehicle is.
struct LiveShared {
    cfg: LiveConfig,
    world: World,
    truth: TruthGrid,
    vehicle: Mutex<BicycleModel>,
    pacmod: SharedPacmod,
    vehicle_out: VehicleOut,
    board: StateBoard,
    /// Victims the vehicle's centre has not yet come within the arrival radius of (the
    /// world's own judge, as in the lock-step mission; it only observes).
    remaining: Mutex<Vec<Point2>>,
    /// What the judge has seen: victims reached, contacts with obstacles.
    judged: Mutex<Judged>,
    arrival_radius_m: f64,
    /// `senses = "packets"`: what the senses thread needs, and what it shares with the tick.
    packets: Option<PacketSenses>,
    /// The cart as last stepped, for the senses thread.
    truth_now: Arc<Mutex<Option<Truth>>>,
    /// The pop-up box, once it is out.
    pop_up: Arc<Mutex<Option<Vec<Point2>>>>,
    /// Half the cart's length, metres.
    half_length_m: f64,
    /// World time stepped, microseconds (across restarts).
    clock_us: AtomicU64,
    /// The senses thread's CPU time, packets and NMEA sentences sent (across restarts).
    senses_cpu_us: Arc<AtomicU64>,
    packets_sent: Arc<AtomicU64>,
    sentences_sent: Arc<AtomicU64>,
}

/// `[live] senses = "packets"`: where the simulated receiver and LiDAR send, and what they
/// need to know of the vehicle.
#[derive(Debug, Clone)]
pub struct PacketSenses {
    /// The adapters' bound addresses (set by the `pose` and `lidar` children).
    pub targets: SenseTargets,
    /// The fleet datum the NMEA positions are about.
    pub datum: glide_params::Datum,
    /// Where the GNSS antenna sits on the cart (`[pose_source] antenna`).
    pub antenna: glide_pose::config::AntennaOffset,
    /// Where the LiDAR sits on the cart (`[lidar] mount_*`).
    pub mount: glide_lidar::pose::Mount,
}

/// The world's judge's record, as the panel [`PANEL`] shows it.
#[derive(Debug, Default, Clone, serde::Serialize)]
struct Judged {
    /// Each victim reached: where, and after how many metres of driving.
    reached: Vec<Reached>,
    /// Times the vehicle's footprint came to touch an obstacle.
    collisions: u64,
}

/// One victim reached.
#[derive(Debug, Clone, serde::Serialize)]
struct Reached {
    x: f64,
    y: f64,
    driven_m: f64,
}

/// The panel's document.
#[derive(serde::Serialize)]
struct WorldPanel<'a> {
    world: &'a str,
    /// World time stepped so far, seconds (it advances while the safe state holds too).
    clock_s: f64,
    x: f64,
    y: f64,
    heading_rad: f64,
    speed_mps: f64,
    driven_m: f64,
    /// Drive-by-wire engaged (PACMOD enabled).
    enabled: bool,
    /// The brake PACMOD applies, 0..1.
    brake: f64,
    victims: usize,
    /// `direct` or `packets`.
    senses: Senses,
    /// `packets`: VLP-32C packets and NMEA sentences sent, and the CPU seconds the senses
    /// thread has used to encode and send them.
    packets_sent: u64,
    nmea_sentences_sent: u64,
    senses_cpu_s: f64,
    /// The pop-up obstacle is out.
    pop_up: bool,
    #[serde(flatten)]
    judged: &'a Judged,
}

/// Where the simulated vehicle's senses go (the role's wiring) and how the world engages
/// drive-by-wire as a safety driver would.
#[derive(Clone)]
pub struct VehicleOut {
    /// Pose, LiDAR windows and the world's victims, as the vehicle's sources report them.
    pub senses: Arc<dyn Fn(UgvOutput) + Send + Sync>,
    /// The safety driver's engage: asked every second while PACMOD is not enabled and the
    /// tree is not holding its safe state.
    pub engage: Engage,
}

/// The safety driver's engage request (it decides for itself whether to ask).
pub type Engage = Arc<dyn Fn() -> BoxFuture<'static, ()> + Send + Sync>;

/// A boxed future, as [`Engage`] returns.
pub type BoxFuture<'a, T> = std::pin::Pin<Box<dyn std::future::Future<Output = T> + Send + 'a>>;

/// The engage of a vehicle whose drive-by-wire actor runs in this process: once PACMOD's
/// firmware is known and drive-by-wire stands by, ask it to engage.
pub fn engage_in_process(dbw: Peer<DbwPeerMsg>) -> Engage {
    Arc::new(move || {
        let dbw = dbw.clone();
        Box::pin(async move {
            let Some(handle) = dbw.handle() else { return };
            match handle.call(DbwPeerMsg::Status, Duration::from_millis(200)).await {
                Ok(status) if status.mode == Mode::Standby => {
                    tracing::info!("live world: engaging drive-by-wire");
                    dbw.send(DbwPeerMsg::Input(DbwMsg::Request(OperatorRequest::Engage)));
                }
                Ok(_) => {}
                Err(e) => tracing::debug!(error = %e, "live world: no drive-by-wire status"),
            }
        })
    })
}

/// What the world is made of: the `[live]` section and the vehicle's own parameters.
#[derive(Debug, Clone)]
pub struct WorldSetup {
    /// The `[live]` section.
    pub live: LiveConfig,
    /// The vehicle's limits and geometry.
    pub ugv: UgvParams,
    /// The map's cell size, metres (the LiDAR's raster).
    pub resolution_m: f64,
    /// Tracking's arrival radius, metres (the world's own judge of arrival).
    pub arrival_radius_m: f64,
    /// `senses = "packets"`: where the packets go (required then; ignored with `direct`).
    pub packets: Option<PacketSenses>,
}

/// The world child for `setup`, on the vehicle's simulated PACMOD. The world is loaded at
/// the first start (a bad file fails the child like a missing device); the vehicle keeps
/// its place across restarts of this child, as a real one would, and it runs through the
/// tree's safe state (see the module's documentation).
pub fn child(setup: WorldSetup, pacmod: SharedPacmod, out: VehicleOut, board: StateBoard) -> ChildSpec {
    let WorldSetup { live, ugv, resolution_m, arrival_radius_m, packets } = setup;
    let packets = packets.filter(|_| live.senses == Senses::Packets);
    let peers = out;
    let shared: Arc<Mutex<Option<Arc<LiveShared>>>> = Arc::new(Mutex::new(None));
    ChildSpec::new(CHILD_NAME, RestartType::Permanent, move |ctx| {
        let mut slot = shared.lock().unwrap_or_else(|p| p.into_inner());
        let s = match &*slot {
            Some(s) => s.clone(),
            None => {
                let s = Arc::new(load(
                    &live,
                    &ugv,
                    (resolution_m, arrival_radius_m),
                    &pacmod,
                    &peers,
                    &board,
                    packets.clone(),
                )?);
                *slot = Some(s.clone());
                s
            }
        };
        Ok((WorldActor, (s, ctx.panels().clone(), ctx.tree().clone())))
    })
    .runs_through_safe_state()
}

fn load(
    cfg: &LiveConfig,
    ugv: &UgvParams,
    (resolution_m, arrival_radius_m): (f64, f64),
    pacmod: &SharedPacmod,
    peers: &VehicleOut,
    board: &StateBoard,
    packets: Option<PacketSenses>,
) -> Result<LiveShared, StartError> {
    let world = cfg.load_world().map_err(|e| StartError::Factory(format!("live world: {e}")))?;
    let truth = TruthGrid::new(&world, resolution_m);
    // As in the lock-step mission: the world's start is the model's (rear-axle) pose.
    let vehicle = BicycleModel::new(ugv.clone(), world.start);
    tracing::info!(world = %world.name, victims = world.victims.len(), "live world loaded");
    Ok(LiveShared {
        cfg: cfg.clone(),
        remaining: Mutex::new(world.victims.clone()),
        judged: Mutex::default(),
        arrival_radius_m,
        world,
        truth,
        vehicle: Mutex::new(vehicle),
        pacmod: pacmod.clone(),
        vehicle_out: peers.clone(),
        board: board.clone(),
        packets,
        truth_now: Arc::default(),
        pop_up: Arc::default(),
        half_length_m: ugv.length_m / 2.0,
        clock_us: AtomicU64::new(0),
        senses_cpu_us: Arc::default(),
        packets_sent: Arc::default(),
        sentences_sent: Arc::default(),
    })
}

/// The world actor.
struct WorldActor;

/// Its messages.
#[derive(Debug)]
enum WorldMsg {
    /// One world step (the actor's own timer).
    Tick,
}

/// One incarnation's state.
struct WorldState {
    shared: Arc<LiveShared>,
    last: Instant,
    next_lidar: Instant,
    next_engage: Instant,
    next_report: Instant,
    next_panel: Instant,
    panels: PanelBoard,
    /// The tree's mode: the pipeline is not fed while the safe state holds.
    tree: TreeView,
    lidar: LidarWindow,
    colliding: bool,
    timer: JoinHandle<()>,
    /// `senses = "packets"`: the thread that encodes and sends them.
    senses: Option<SensesThread>,
    /// The heading at the last step, for the yaw rate.
    last_heading: Option<f64>,
}

impl Actor for WorldActor {
    type Msg = WorldMsg;
    type State = WorldState;
    type Arguments = (Arc<LiveShared>, PanelBoard, TreeView);

    async fn pre_start(
        &self,
        myself: ActorRef<WorldMsg>,
        (shared, panels, tree): Self::Arguments,
    ) -> Result<WorldState, ActorProcessingErr> {
        let period = Duration::from_secs_f64(1.0 / shared.cfg.rate_hz);
        let timer = tokio::spawn(async move {
            let mut every = tokio::time::interval(period);
            every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            loop {
                every.tick().await;
                if myself.cast(WorldMsg::Tick).is_err() {
                    return;
                }
            }
        });
        // The victims, as the search UAV's detections would report them (unless they must
        // come from the fleet's own search).
        if shared.cfg.announce_victims {
            (shared.vehicle_out.senses)(UgvOutput::KnownVictims(shared.world.victims.clone()));
        }
        let senses = match &shared.packets {
            Some(p) => {
                let c = &shared.cfg;
                let setup = SensesSetup {
                    targets: p.targets.clone(),
                    datum: p.datum,
                    antenna: p.antenna,
                    mount: p.mount,
                    nmea_rate_hz: c.nmea_rate_hz,
                    quality: c.nmea_fix_quality,
                    fix_drop: c.fix_drop,
                    walls: walls_of(&shared.world.obstacles, c.obstacle_height_m),
                    pop_up: shared.pop_up.clone(),
                    obstacle_height_m: c.obstacle_height_m,
                    truth: shared.truth_now.clone(),
                    cpu_us: shared.senses_cpu_us.clone(),
                    packets: shared.packets_sent.clone(),
                    sentences: shared.sentences_sent.clone(),
                };
                Some(SensesThread::spawn(setup)?)
            }
            None => None,
        };
        let now = Instant::now();
        let empty = GridGeometry {
            origin: Point2::new(0.0, 0.0),
            resolution_m: shared.truth.resolution_m,
            width: 0,
            height: 0,
        };
        Ok(WorldState {
            shared,
            last: now,
            next_lidar: now,
            next_engage: now,
            next_report: now + REPORT_PERIOD,
            next_panel: now,
            panels,
            tree,
            lidar: LidarWindow::new(empty),
            colliding: false,
            timer,
            senses,
            last_heading: None,
        })
    }

    async fn post_stop(&self, _myself: ActorRef<WorldMsg>, st: &mut WorldState) -> Result<(), ActorProcessingErr> {
        st.timer.abort();
        st.senses.take();
        Ok(())
    }

    async fn handle(
        &self,
        _myself: ActorRef<WorldMsg>,
        msg: WorldMsg,
        st: &mut WorldState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            WorldMsg::Tick => {
                let now = Instant::now();
                let dt = now.duration_since(st.last).min(MAX_STEP).as_secs_f64();
                st.last = now;
                step(st, dt, now);
                let held = st.tree.mode() == TreeMode::SafeState;
                let enabled = st.shared.pacmod.lock().actuators().enabled;
                if st.shared.cfg.engage && !held && !enabled && now >= st.next_engage {
                    st.next_engage = now + ENGAGE_PERIOD;
                    (st.shared.vehicle_out.engage)().await;
                }
            }
        }
        Ok(())
    }
}

/// Move the vehicle `dt` under what PACMOD applies, and publish pose and LiDAR.
fn step(st: &mut WorldState, dt: f64, now: Instant) {
    let s = &st.shared;
    let clock_us = s.clock_us.fetch_add((dt * 1e6) as u64, Ordering::Relaxed) + (dt * 1e6) as u64;
    // The pose and LiDAR adapters the world plays are stopped while the safe state holds.
    let feed = st.tree.mode() != TreeMode::SafeState;
    let (pose, speed, footprint, enabled, driven_m, brake) = {
        let mut pacmod = s.pacmod.lock();
        let a = pacmod.actuators();
        let act = Actuation::of_pacmod(&a);
        let mut v = s.vehicle.lock().unwrap_or_else(|p| p.into_inner());
        v.step(dt, &act);
        // PACMOD's vehicle speed report comes from the wheels.
        pacmod.script.speed_mps = Some(v.speed_mps);
        (v.centre_pose(), v.speed_mps, v.footprint(), a.enabled, v.odometer_m, a.brake)
    };
    let yaw_rate = match st.last_heading {
        Some(h) if dt > 0.0 => glide_sim::vehicle::wrap(pose.heading_rad - h) / dt,
        _ => 0.0,
    };
    st.last_heading = Some(pose.heading_rad);
    if s.packets.is_some() {
        let t_us = glide_runtime::clock::monotonic_us();
        *s.truth_now.lock().unwrap_or_else(|p| p.into_inner()) =
            Some(Truth { t_us, pose, speed_mps: speed, yaw_rate, driven_m });
        pop_up(s, pose, driven_m, &footprint);
    } else if feed {
        (s.vehicle_out.senses)(UgvOutput::Pose { pose, speed_mps: speed });
    }
    if s.packets.is_none() {
        // The world is the vehicle's pose source; with packets the pose source reports.
        // The mode is drive-by-wire's.
        let (sin, cos) = pose.heading_rad.sin_cos();
        s.board.set_motion(pose, 0.0, [(speed * cos) as f32, (speed * sin) as f32, 0.0]);
    }
    if s.packets.is_none() && feed && now >= st.next_lidar {
        st.next_lidar = now + Duration::from_secs_f64(1.0 / s.cfg.lidar_rate_hz);
        lidar_window(&s.truth, pose.position(), s.cfg.lidar_window_m, &mut st.lidar);
        (s.vehicle_out.senses)(UgvOutput::Lidar(st.lidar.clone()));
    }
    if now >= st.next_report {
        st.next_report = now + REPORT_PERIOD;
        tracing::info!(
            x = pose.x,
            y = pose.y,
            heading_rad = pose.heading_rad,
            speed_mps = speed,
            enabled,
            "live world"
        );
    }
    let mut judged = s.judged.lock().unwrap_or_else(|p| p.into_inner());
    let mut remaining = s.remaining.lock().unwrap_or_else(|p| p.into_inner());
    remaining.retain(|v| {
        let far = v.distance(pose.position()) > s.arrival_radius_m;
        if !far {
            judged.reached.push(Reached { x: v.x, y: v.y, driven_m });
        }
        far
    });
    if judged.reached.last().is_some_and(|r| r.driven_m == driven_m) {
        tracing::info!(driven_m, left = remaining.len(), "live world: the vehicle's centre reached a victim");
    }
    drop(remaining);
    let popped = s.pop_up.lock().unwrap_or_else(|p| p.into_inner()).clone();
    let colliding = s.world.collides(&footprint)
        || popped.as_ref().is_some_and(|ring| glide_sim::geometry::polygons_intersect(ring, &footprint));
    if colliding && !st.colliding {
        judged.collisions += 1;
        tracing::warn!(x = pose.x, y = pose.y, "live world: the vehicle touches an obstacle");
    }
    st.colliding = colliding;
    if now >= st.next_panel {
        st.next_panel = now + PANEL_PERIOD;
        let panel = WorldPanel {
            world: &s.world.name,
            clock_s: clock_us as f64 * 1e-6,
            x: pose.x,
            y: pose.y,
            heading_rad: pose.heading_rad,
            speed_mps: speed,
            driven_m,
            enabled,
            brake,
            victims: s.world.victims.len(),
            senses: s.cfg.senses,
            packets_sent: s.packets_sent.load(Ordering::Relaxed),
            nmea_sentences_sent: s.sentences_sent.load(Ordering::Relaxed),
            senses_cpu_s: s.senses_cpu_us.load(Ordering::Relaxed) as f64 * 1e-6,
            pop_up: popped.is_some(),
            judged: &judged,
        };
        st.panels.publish(PANEL, &panel);
    }
}

/// Put the pop-up box in front of the cart once it has driven `[live] pop_up.after_m`.
fn pop_up(s: &LiveShared, pose: glide_messages::Pose2, driven_m: f64, footprint: &[Point2]) {
    let Some(p) = s.cfg.pop_up.filter(|p| driven_m >= p.after_m) else { return };
    let mut slot = s.pop_up.lock().unwrap_or_else(|p| p.into_inner());
    if slot.is_some() {
        return;
    }
    let (sin, cos) = pose.heading_rad.sin_cos();
    let ahead = s.half_length_m + p.ahead_m + p.length_m / 2.0;
    let centre = Point2::new(pose.x + ahead * cos, pose.y + ahead * sin);
    let ring = glide_sim::geometry::rectangle(centre, p.length_m, p.width_m, pose.heading_rad);
    debug_assert!(!glide_sim::geometry::polygons_intersect(&ring, footprint));
    tracing::info!(x = centre.x, y = centre.y, driven_m, "live world: an obstacle appears in front of the cart");
    *slot = Some(ring);
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_drive_by_wire::actor::{FirmwareMemory, UgvBrakeHold};
    use glide_drive_by_wire::DriveByWireConfig;
    use glide_messages::local::ControlCommand;
    use glide_runtime::clock::monotonic_us;
    use glide_runtime::supervisor::{Hardware, Strategy, SupervisionTree, SupervisorSpec};

    /// Liveness deadline on the real clock: generous, never a speed assertion.
    const DEADLINE: Duration = Duration::from_secs(60);

    /// The world panel's clock (seconds) and the cart's speed (m/s).
    fn clock_and_speed(tree: &SupervisionTree) -> Option<(f64, f64)> {
        let panels = tree.panels().snapshot();
        let p = panels.get(PANEL)?;
        Some((p["clock_s"].as_f64()?, p["speed_mps"].as_f64()?))
    }

    /// Poll the world's panel until `done` holds.
    async fn until(tree: &SupervisionTree, what: &str, mut done: impl FnMut(f64, f64) -> bool) -> (f64, f64) {
        let end = Instant::now() + DEADLINE;
        loop {
            if let Some((clock, speed)) = clock_and_speed(tree) {
                if done(clock, speed) {
                    return (clock, speed);
                }
            }
            assert!(Instant::now() < end, "{what}: not within {DEADLINE:?} ({:?})", clock_and_speed(tree));
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn under_a_hold_the_world_runs_on_and_the_cart_brakes_to_a_stop() {
        let (pacmod, memory) = (SharedPacmod::new(), FirmwareMemory::default());
        let (dbw_cfg, ugv) = (DriveByWireConfig::default(), UgvParams::default());
        let dbw = Peer::<DbwPeerMsg>::named(glide_drive_by_wire::actor::CHILD_NAME);
        let setup = WorldSetup {
            live: LiveConfig { senses: Senses::Direct, ..LiveConfig::default() },
            ugv: ugv.clone(),
            resolution_m: 0.2,
            arrival_radius_m: 1.0,
            packets: None,
        };
        let out = VehicleOut { senses: Arc::new(|_| {}), engage: engage_in_process(dbw.clone()) };
        let spec = SupervisorSpec::new(Strategy::OneForOne)
            .child(glide_drive_by_wire::actor::child(
                dbw_cfg.clone(),
                ugv.clone(),
                memory.clone(),
                Some(pacmod.clone()),
                None,
                None,
            ))
            .child(child(setup, pacmod.clone(), out, StateBoard::new()));
        let brake_hold = UgvBrakeHold::new(dbw_cfg, ugv, memory, Some(pacmod.clone()));
        let tree = SupervisionTree::new("ugv", spec, Arc::new(brake_hold), Hardware::Simulated).unwrap();
        dbw.bind(tree.registry()).unwrap();
        tree.start().await.unwrap();
        // The world engages drive-by-wire; tracking's commands (here the test's) drive the cart.
        let driving = {
            let dbw = dbw.clone();
            tokio::spawn(async move {
                let mut every = tokio::time::interval(Duration::from_millis(50));
                loop {
                    every.tick().await;
                    let command = ControlCommand {
                        stamp_us: monotonic_us(),
                        target_speed_mps: 3.0,
                        road_wheel_angle_rad: 0.0,
                        brake: 0.0,
                    };
                    dbw.send(DbwPeerMsg::Input(DbwMsg::Command(command)));
                }
            })
        };
        until(&tree, "the cart at speed", |_, speed| speed > 2.0).await;
        tree.hold().await.unwrap();
        driving.abort();
        let (held_at, speed_at_hold) = clock_and_speed(&tree).unwrap();
        assert!(speed_at_hold > 1.5, "{speed_at_hold}");
        // The world steps on: the brake hold's frames bring the cart to rest with physics,
        // the speed never rising on the way, and it stays at rest while the clock runs.
        let mut last = speed_at_hold;
        let (stopped_at, _) = until(&tree, "the cart at rest", |_, speed| {
            assert!(speed.abs() <= last.abs() + 1e-3, "the speed rose under the brake: {last} → {speed}");
            last = speed;
            speed.abs() < 0.01
        })
        .await;
        assert!(stopped_at > held_at, "the cart stopped in world time ({held_at} → {stopped_at} s)");
        let (later, speed) = until(&tree, "the clock running on", |clock, _| clock > stopped_at + 1.0).await;
        assert!(speed.abs() < 0.01, "moved again at {later} s: {speed} m/s");
        assert!(pacmod.lock().actuators().brake > 0.0, "PACMOD brakes for the hold");
        assert_eq!(tree.registry().status_of(CHILD_NAME).unwrap().incarnation, 1);
        tree.shutdown().await.unwrap();
    }
}
