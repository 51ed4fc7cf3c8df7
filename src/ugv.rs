//! The UGV's children and how their outputs reach each other.
//!
//! Data flow (each arrow a sink forwarding through the peer's stable handle):
//!
//! ```text
//! mapping ──grid──▶ planner, ordering, the host's grid service (iceoryx2)
//! ordering ──order──▶ planner (target), scout tasking (first and second victim)
//! planner ──plan──▶ tracking, scout tasking
//! planner ──plan status──▶ recovery (NoPath arms the no-path recovery)
//! mapping ──window──▶ clearance ahead/behind at each pose ──▶ recovery (back-off cap)
//! tracking ──command──▶ drive-by-wire (unless recovery overrides), recovery
//! tracking ──arrival──▶ ordering (the victim is done), the mission alarm
//! recovery ──override command──▶ drive-by-wire; blocking area ──▶ mapping
//! fleet link (inbox) ──obstacle reports, observed areas──▶ mapping; victims ──▶ ordering
//! pose (the live world under --simulate) ──▶ mapping, planner, ordering, tracking,
//!                                            scout tasking, recovery, heartbeat
//! ```

use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

use glide_drive_by_wire::actor::DbwMsg;
use glide_drive_by_wire::actor::FirmwareMemory;
use glide_mapping::actor::{GridUpdate, MappingMsg};
use glide_messages::grid::GridView;
use glide_messages::local::ControlCommand;
use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport};
use glide_messages::{Pose2, VehicleId};
use glide_ordering::actor::{OrderUpdate, OrderingMsg};
use glide_planner::actor::PlannerMsg;
use glide_recovery::actor::RecoveryMsg;
use glide_recovery::RecoveryStep;
use glide_runtime::config::{Role, UgvParams};
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{unix_us, AlarmBoard, ChildSpec, Hardware, LookupError, Registry, Severity};
use glide_scout_tasking::actor::ScoutTaskingMsg;
use glide_sim::vehicle::rear_axle_of;
use glide_tracking::actor::TrackingMsg;
use glide_tracking::Arrival;

use crate::config::VehicleConfig;
use crate::dbw::{self, DbwPeerMsg, SharedPacmod, UgvBrakeHold};
use crate::peer::Peer;

/// How long a recovery override command keeps tracking's commands from the actuator (a few
/// tracking periods: recovery answers every tracking command while it is active).
const OVERRIDE_HOLD: Duration = Duration::from_millis(300);

/// Every UGV actor's handle, bound after the tree is built.
#[derive(Clone)]
pub(crate) struct UgvPeers {
    /// Drive-by-wire.
    pub(crate) dbw: Peer<DbwPeerMsg>,
    /// Mapping.
    pub(crate) mapping: Peer<MappingMsg>,
    /// Planner.
    pub(crate) planner: Peer<PlannerMsg>,
    /// Ordering.
    pub(crate) ordering: Peer<OrderingMsg>,
    /// Scout tasking.
    pub(crate) scout: Peer<ScoutTaskingMsg>,
    /// Tracking.
    pub(crate) tracking: Peer<TrackingMsg>,
    /// Recovery.
    pub(crate) recovery: Peer<RecoveryMsg>,
    /// The latest planning window, for the recovery's clearance.
    grid: Arc<Mutex<Option<GridUpdate>>>,
    /// Body centre to either end, metres.
    half_len_m: f64,
    /// Vehicle limits and geometry (the rear axle's place).
    ugv: UgvParams,
}

impl UgvPeers {
    fn new(ugv: &UgvParams) -> Self {
        Self {
            dbw: Peer::named(dbw::CHILD_NAME),
            mapping: Peer::named("mapping"),
            planner: Peer::named("planner"),
            ordering: Peer::named("ordering"),
            scout: Peer::named("scout_tasking"),
            tracking: Peer::named("tracking"),
            recovery: Peer::named("recovery"),
            grid: Arc::new(Mutex::new(None)),
            half_len_m: ugv.length_m / 2.0,
            ugv: ugv.clone(),
        }
    }

    /// Bind every peer to its handle in `registry`.
    pub(crate) fn bind(&self, registry: &Registry) -> Result<(), LookupError> {
        self.dbw.bind(registry)?;
        self.mapping.bind(registry)?;
        self.planner.bind(registry)?;
        self.ordering.bind(registry)?;
        self.scout.bind(registry)?;
        self.tracking.bind(registry)?;
        self.recovery.bind(registry)
    }

    /// A new pose (body centre) and speed, to every actor that follows the vehicle: the
    /// map, the planner, ordering and scout tasking work on the body centre; tracking (pure
    /// pursuit steers the rear axle) and recovery (its blocking area is measured from the
    /// rear axle) get the rear-axle pose, as in the lock-step mission.
    pub(crate) fn pose(&self, pose: Pose2, speed_mps: f64) {
        let rear = rear_axle_of(pose, &self.ugv);
        self.mapping.send(MappingMsg::Pose(pose));
        self.planner.send(PlannerMsg::Pose(pose));
        self.ordering.send(OrderingMsg::Pose(pose));
        self.tracking.send(TrackingMsg::Pose(rear, speed_mps));
        self.scout.send(ScoutTaskingMsg::Pose(pose, speed_mps));
        self.recovery.send(RecoveryMsg::Pose(rear));
        if let Some(g) = &*self.grid.lock().unwrap_or_else(|e| e.into_inner()) {
            let view = GridView { geometry: g.geometry, cells: &g.cells };
            let (ahead_m, behind_m) = crate::clearance::clearance(&view, pose, self.half_len_m);
            self.recovery.send(RecoveryMsg::Clearance { ahead_m, behind_m });
        }
    }
}

/// The mission's progress as `glide status` shows it (alarm `mission/victim-reached`).
#[derive(Clone, Default)]
pub(crate) struct MissionProgress {
    reached: Arc<AtomicU64>,
    alarms: Arc<Mutex<Option<AlarmBoard>>>,
}

impl MissionProgress {
    /// Report alarms on `board` from now on.
    pub(crate) fn attach(&self, board: AlarmBoard) {
        *self.alarms.lock().unwrap_or_else(|p| p.into_inner()) = Some(board);
    }

    fn reached(&self, a: &Arrival) {
        let n = self.reached.fetch_add(1, AtomicOrdering::Relaxed) + 1;
        tracing::info!(x = a.goal.x, y = a.goal.y, reached = n, "victim reached");
        if let Some(board) = &*self.alarms.lock().unwrap_or_else(|p| p.into_inner()) {
            board.raise(
                "mission/victim-reached",
                Severity::Info,
                format!("{n} victim(s) reached, last at ({:.1}, {:.1})", a.goal.x, a.goal.y),
            );
        }
    }
}

/// What building the UGV's part of the tree leaves for the rest.
pub(crate) struct UgvParts {
    /// The children, in start order.
    pub(crate) children: Vec<ChildSpec>,
    /// Their handles, to bind once the tree exists.
    pub(crate) peers: UgvPeers,
    /// The brake-hold safe state.
    pub(crate) brake_hold: UgvBrakeHold,
    /// Victims reached.
    pub(crate) progress: MissionProgress,
}

/// The UGV's children for `cfg`, talking over `link`, in start order: the actuator first
/// (it brakes from its first period while nothing commands it), the live world under
/// `--simulate` (the simulated vehicle and its sensors), then the pipeline from map to
/// command (see `tree::child_names`).
pub(crate) fn children(
    cfg: &VehicleConfig,
    link: SharedLink,
    hardware: Hardware,
    boot_epoch: u64,
    board: glide_heartbeat::StateBoard,
) -> Result<UgvParts, crate::isolation::IsolationError> {
    let peers = UgvPeers::new(&cfg.ugv);
    let progress = MissionProgress::default();
    let memory = FirmwareMemory::default();
    let sim = (hardware == Hardware::Simulated).then(SharedPacmod::new);
    let me = link.vehicle();
    let scout = cfg.fleet.vehicles.iter().find(|v| v.role == Role::UavScout).map(|v| VehicleId(v.id)).unwrap_or(me);
    let override_until: Arc<Mutex<Option<Instant>>> = Arc::new(Mutex::new(None));

    let mut children = vec![dbw::child(cfg.drive_by_wire.clone(), cfg.ugv.clone(), memory.clone(), sim.clone())];
    if let Some(sim) = &sim {
        children.push(crate::live::child(cfg, sim.clone(), peers.clone(), board));
    }
    let p = peers.clone();
    let grid_out = crate::grid_out::GridOut::open(&cfg.vehicle.name, &cfg.shm);
    let grid = Arc::new(move |u: GridUpdate| {
        grid_out.publish(&u);
        p.ordering.send(OrderingMsg::Map { seq: u.change.seq, geometry: u.geometry, cells: u.cells.clone() });
        *p.grid.lock().unwrap_or_else(|e| e.into_inner()) = Some(u.clone());
        p.planner.send(PlannerMsg::Map(u));
    });
    children.push(glide_mapping::actor::child(cfg.mapping.clone(), cfg.ugv.clone(), grid));
    let p = peers.clone();
    let plans = Arc::new(move |plan: glide_messages::local::Plan| {
        p.scout.send(ScoutTaskingMsg::Plan(plan.clone()));
        p.recovery.send(RecoveryMsg::PlanStatus(plan.status));
        // The planner's poses are body-centre ones; pure pursuit follows them with the
        // rear axle.
        let mut rear = plan;
        for pose in &mut rear.poses {
            *pose = rear_axle_of(*pose, &p.ugv);
        }
        p.tracking.send(TrackingMsg::Plan(rear));
    });
    let isolated = crate::isolation::process_args(cfg, glide_planner::isolated::CHILD_NAME)?;
    children.push(glide_planner::actor::child(cfg.planner.clone(), cfg.ugv.clone(), plans, isolated));
    let p = peers.clone();
    let orders = Arc::new(move |o: OrderUpdate| {
        p.planner.send(PlannerMsg::Target(o.first_victim()));
        p.scout.send(ScoutTaskingMsg::Order(o.first_victim(), o.second_victim()));
    });
    children.push(glide_ordering::actor::child(cfg.ordering.clone(), cfg.ugv.clone(), orders));
    children.push(glide_scout_tasking::actor::child(cfg.scout_tasking.clone(), link.clone(), scout, boot_epoch));
    let (p, until) = (peers.clone(), override_until.clone());
    let commands = Arc::new(move |c: ControlCommand| {
        let overridden = until.lock().unwrap_or_else(|e| e.into_inner()).is_some_and(|t| Instant::now() < t);
        if !overridden {
            p.dbw.send(DbwPeerMsg::Input(DbwMsg::Command(c)));
        }
        p.recovery.send(RecoveryMsg::Command(c));
    });
    let (p, done, radius) = (peers.clone(), progress.clone(), cfg.tracking.arrival_radius_m);
    let arrivals = Arc::new(move |a: Arrival| {
        done.reached(&a);
        p.ordering.send(OrderingMsg::Arrived { goal: a.goal, max_m: radius });
    });
    children.push(glide_tracking::actor::child(cfg.tracking.clone(), cfg.ugv.clone(), commands, arrivals));
    let p = peers.clone();
    let seq = Arc::new(AtomicU64::new(0));
    let recovery = Arc::new(move |step: RecoveryStep| {
        if let Some(c) = step.command {
            *override_until.lock().unwrap_or_else(|e| e.into_inner()) = Some(Instant::now() + OVERRIDE_HOLD);
            p.dbw.send(DbwPeerMsg::Input(DbwMsg::Command(c)));
        }
        if let Some(area) = step.blocked {
            // The blocked cells enter the map as our own obstacle report: the planner's
            // window changes and the replan rule sees a new obstacle on the path.
            let meta = Meta {
                source: me,
                boot_epoch,
                seq: seq.fetch_add(1, AtomicOrdering::Relaxed),
                stamp_us: unix_us(SystemTime::now()),
            };
            let report =
                ObstacleReport { meta, footprint: area.corners.to_vec(), class: ObstacleClass::Other, confidence: 1.0 };
            p.mapping.send(MappingMsg::Obstacle(report));
        }
        if step.replan {
            tracing::info!("recovery done; the planner replans from here");
            p.planner.send(PlannerMsg::Replan);
        }
    });
    children.push(glide_recovery::actor::child(
        cfg.recovery.clone(),
        cfg.ugv.clone(),
        link.clone(),
        boot_epoch,
        recovery,
    ));
    let inbox = crate::inbox::InboxPeers { mapping: peers.mapping.clone(), ordering: peers.ordering.clone() };
    children.push(crate::inbox::child(link, inbox));
    let brake_hold = UgvBrakeHold::new(cfg.drive_by_wire.clone(), cfg.ugv.clone(), memory, sim);
    Ok(UgvParts { children, peers, brake_hold, progress })
}
