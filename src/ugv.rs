//! The UGV's children and the live executor of its wiring.
//!
//! The data flow itself is [`glide_roles::ugv::UgvWiring`]: every actor's output goes to
//! [`UgvPeers::emit`], which routes it and delivers each input through the receiving
//! actor's stable handle (buffered across that actor's restarts).

pub(crate) mod senses;

use std::sync::atomic::{AtomicU64, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex, OnceLock};

use glide_drive_by_wire::actor::{self as dbw, DbwMsg, DbwPeerMsg, FirmwareMemory, SharedPacmod, UgvBrakeHold};
use glide_emergency_brake::actor::{BrakeShellCounters, EmergencyBrakeMsg};
use glide_mapping::actor::MappingMsg;
use glide_mapping::grid_service::GridOut;
use glide_messages::wire::WireMessage;
use glide_messages::{Area, Point2, VehicleId};
use glide_ordering::actor::OrderingMsg;
use glide_planner::actor::PlannerMsg;
use glide_recovery::actor::RecoveryMsg;
use glide_roles::ugv::{Delivery, UgvOutput, UgvWiring};
use glide_runtime::config::Role;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, Hardware, LookupError, PanelBoard, Peer, Registry, Severity};
use glide_scout_tasking::actor::ScoutTaskingMsg;
use glide_tracking::actor::TrackingMsg;
use glide_tracking::Arrival;

use crate::config::VehicleConfig;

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
    /// The emergency brake.
    pub(crate) emergency_brake: Peer<EmergencyBrakeMsg>,
    /// The role's wiring (its state: the latest window, the victim list).
    wiring: Arc<Mutex<UgvWiring>>,
    /// The host's grid service.
    grid_out: Arc<GridOut>,
    /// Victims reached.
    progress: MissionProgress,
    /// The fleet link.
    link: SharedLink,
    /// Sees the wiring's traffic (set once).
    tap: Arc<OnceLock<DeliveryTap>>,
}

/// What a tap sees: every output the wiring routes and every input it delivers, in order.
#[derive(Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) enum Tapped<'a> {
    /// An output of a core or a source, before it is routed.
    Output(&'a UgvOutput),
    /// An input, before it is delivered.
    Delivery(&'a Delivery),
}

/// Something that sees the wiring's traffic (see [`Tapped`]).
pub(crate) type DeliveryTap = Arc<dyn Fn(Tapped<'_>) + Send + Sync>;

impl UgvPeers {
    fn new(cfg: &VehicleConfig, area: Option<Area>, progress: MissionProgress, link: SharedLink) -> Self {
        Self {
            dbw: Peer::named(dbw::CHILD_NAME),
            mapping: Peer::named(glide_mapping::actor::CHILD_NAME),
            planner: Peer::named(glide_planner::actor::CHILD_NAME),
            ordering: Peer::named(glide_ordering::actor::CHILD_NAME),
            scout: Peer::named(glide_scout_tasking::actor::CHILD_NAME),
            tracking: Peer::named(glide_tracking::actor::CHILD_NAME),
            recovery: Peer::named(glide_recovery::actor::CHILD_NAME),
            emergency_brake: Peer::named(glide_emergency_brake::actor::CHILD_NAME),
            wiring: Arc::new(Mutex::new(UgvWiring::new(&cfg.ugv, &cfg.tracking, &cfg.recovery, area))),
            grid_out: Arc::new(GridOut::open(&cfg.vehicle.name, &cfg.shm)),
            progress,
            link,
            tap: Arc::default(),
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
        self.recovery.bind(registry)?;
        self.emergency_brake.bind(registry)
    }

    /// Route one output of an actor (or a source) and deliver what it feeds.
    pub(crate) fn emit(&self, out: UgvOutput) {
        if let Some(tap) = self.tap.get() {
            tap(Tapped::Output(&out));
        }
        self.progress.observe(&out);
        let mut wiring = self.wiring.lock().unwrap_or_else(|e| e.into_inner());
        wiring.route(out, &mut |_edge, delivery| self.deliver(delivery));
    }

    /// Let `tap` see the wiring's traffic from now on (once; a second tap is ignored).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn tap(&self, tap: DeliveryTap) {
        let _ = self.tap.set(tap);
    }

    fn deliver(&self, delivery: Delivery) {
        if let Some(tap) = self.tap.get() {
            tap(Tapped::Delivery(&delivery));
        }
        match delivery {
            Delivery::Mapping(m) => self.mapping.send(m),
            Delivery::Planner(input) => self.planner.send(PlannerMsg::Input(input)),
            Delivery::Ordering(m) => self.ordering.send(m),
            Delivery::ScoutTasking(m) => self.scout.send(m),
            Delivery::Tracking(m) => self.tracking.send(m),
            Delivery::Recovery(m) => self.recovery.send(m),
            Delivery::EmergencyBrake(m) => self.emergency_brake.send(m),
            Delivery::DriveByWire(c) => self.dbw.send(DbwPeerMsg::Input(DbwMsg::Command(c))),
            Delivery::GridService(u) => self.grid_out.publish(&u),
            Delivery::VictimReached(a) => self.progress.reached(&a),
            Delivery::VictimUnreachable(v) => self.progress.unreachable(v),
            Delivery::Link(msg) => {
                if let Err(e) = self.link.send(msg) {
                    tracing::warn!("message for the fleet not sent: {e}");
                }
            }
        }
    }
}

/// The mission's progress as `glide status` shows it: the panel [`MISSION_PANEL`] and the
/// alarms `mission/victim-reached` and `mission/victim-unreachable`.
#[derive(Clone, Default)]
pub(crate) struct MissionProgress {
    reached: Arc<AtomicU64>,
    unreachable: Arc<AtomicU64>,
    alarms: Arc<Mutex<Option<AlarmBoard>>>,
    panel: Arc<Mutex<(MissionPanel, Option<PanelBoard>)>>,
}

/// The UGV's mission panel in `glide status`.
pub(crate) const MISSION_PANEL: &str = "mission";

/// What the panel [`MISSION_PANEL`] shows: the victims the vehicle was told of (by the
/// fleet's detections or known from the start), the obstacle reports it received, the plans
/// it made, what it reached.
#[derive(Debug, Clone, Default, serde::Serialize)]
struct MissionPanel {
    /// Every victim position the wiring received, in order (a re-detection of one victim
    /// is listed again).
    victims: Vec<Point2>,
    /// Obstacle reports received from the fleet.
    obstacles: u64,
    /// Plans made (the first and every replan).
    plans: u64,
    /// Victims reached.
    reached: u64,
    /// Victims given up as unreachable.
    unreachable: u64,
}

impl MissionProgress {
    /// Report alarms on `board` and the panel on `panels` from now on.
    pub(crate) fn attach(&self, board: AlarmBoard, panels: PanelBoard) {
        *self.alarms.lock().unwrap_or_else(|p| p.into_inner()) = Some(board);
        let mut panel = self.panel.lock().unwrap_or_else(|p| p.into_inner());
        panels.publish(MISSION_PANEL, &panel.0);
        panel.1 = Some(panels);
    }

    /// Count what the wiring routes that the panel shows.
    fn observe(&self, out: &UgvOutput) {
        match out {
            UgvOutput::Fleet(WireMessage::VictimDetection(d)) => self.update(|p| p.victims.push(d.position)),
            UgvOutput::Fleet(WireMessage::ObstacleReport(_)) => self.update(|p| p.obstacles += 1),
            UgvOutput::KnownVictims(v) => self.update(|p| p.victims.extend(v)),
            UgvOutput::Plan(_) => self.update(|p| p.plans += 1),
            _ => {}
        }
    }

    /// Change the panel with `f` and republish it.
    fn update(&self, f: impl FnOnce(&mut MissionPanel)) {
        let mut panel = self.panel.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut panel.0);
        if let Some(board) = &panel.1 {
            board.publish(MISSION_PANEL, &panel.0);
        }
    }

    fn reached(&self, a: &Arrival) {
        self.update(|p| p.reached += 1);
        let n = self.reached.fetch_add(1, AtomicOrdering::Relaxed) + 1;
        let (x, y) = (a.victim.x, a.victim.y);
        tracing::info!(x, y, standoff_m = a.standoff_m, reached = n, "victim reached");
        self.raise(
            "mission/victim-reached",
            Severity::Info,
            format!("{n} victim(s) reached, last at ({x:.1}, {y:.1}) from {:.1} m", a.standoff_m),
        );
    }

    fn unreachable(&self, v: Point2) {
        self.update(|p| p.unreachable += 1);
        let n = self.unreachable.fetch_add(1, AtomicOrdering::Relaxed) + 1;
        self.raise(
            "mission/victim-unreachable",
            Severity::Warning,
            format!("{n} victim(s) unreachable inside the operating area, last at ({:.1}, {:.1})", v.x, v.y),
        );
    }

    fn raise(&self, key: &str, severity: Severity, text: String) {
        if let Some(board) = &*self.alarms.lock().unwrap_or_else(|p| p.into_inner()) {
            board.raise(key, severity, text);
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
/// `--simulate` (the simulated vehicle and its sensors), the vehicle's own senses (`pose`,
/// `lidar`: see [`senses`]), then the pipeline from map to
/// command, the emergency brake last before the fleet inbox (see `tree::child_names`).
pub(crate) fn children(
    cfg: &VehicleConfig,
    link: SharedLink,
    hardware: Hardware,
    boot_epoch: u64,
    board: glide_heartbeat::StateBoard,
) -> Result<UgvParts, crate::isolation::IsolationError> {
    children_with(cfg, link, hardware, boot_epoch, board, true)
}

/// [`children`], with the live world under simulated hardware only when `world` (a test
/// drives the senses itself).
pub(crate) fn children_with(
    cfg: &VehicleConfig,
    link: SharedLink,
    hardware: Hardware,
    boot_epoch: u64,
    board: glide_heartbeat::StateBoard,
    world: bool,
) -> Result<UgvParts, crate::isolation::IsolationError> {
    let progress = MissionProgress::default();
    // The fleet's operating area; under `--simulate` without one, the simulated world's.
    let simulated_world = hardware == Hardware::Simulated && world;
    let area = cfg.area().or_else(|| simulated_world.then(|| cfg.live.load_world().ok().map(|w| w.area)).flatten());
    let peers = UgvPeers::new(cfg, area.clone(), progress.clone(), link.clone());
    let memory = FirmwareMemory::default();
    let sim = (hardware == Hardware::Simulated).then(SharedPacmod::new);
    let me = link.vehicle();
    let scout = cfg.fleet.vehicles.iter().find(|v| v.role == Role::UavScout).map(|v| VehicleId(v.id)).unwrap_or(me);

    let mut children = vec![dbw::child(cfg.drive_by_wire.clone(), cfg.ugv.clone(), memory.clone(), sim.clone())];
    let own_senses = senses::plan(cfg, hardware, world);
    if let (Some(sim), true) = (&sim, world) {
        let setup = glide_sim_live::WorldSetup {
            live: cfg.live.clone(),
            ugv: cfg.ugv.clone(),
            resolution_m: cfg.mapping.resolution_m,
            arrival_radius_m: cfg.tracking.arrival_radius_m,
            packets: own_senses.as_ref().and_then(|o| o.packets.clone()),
        };
        let p = peers.clone();
        let out = glide_sim_live::VehicleOut { senses: Arc::new(move |o| p.emit(o)), dbw: peers.dbw.clone() };
        children.push(glide_sim_live::child(setup, sim.clone(), out, board));
    }
    if let Some(own) = own_senses {
        let p = peers.clone();
        children.extend(own.children(Arc::new(move |o| p.emit(o))));
    }
    let p = peers.clone();
    let grid = Arc::new(move |u| p.emit(UgvOutput::Grid(u)));
    children.push(glide_mapping::actor::child(cfg.mapping.clone(), cfg.ugv.clone(), area, grid));
    let p = peers.clone();
    let plans = Arc::new(move |plan| p.emit(UgvOutput::Plan(plan)));
    let isolated = crate::isolation::process_args(cfg, glide_planner::isolated::CHILD_NAME)?;
    children.push(glide_planner::actor::child(cfg.planner.clone(), cfg.ugv.clone(), plans, isolated));
    let p = peers.clone();
    let orders = Arc::new(move |o| p.emit(UgvOutput::Order(o)));
    let recomputations = Arc::new(AtomicU64::new(0));
    children.push(
        glide_ordering::actor::child(cfg.ordering.clone(), cfg.ugv.clone(), orders, recomputations.clone())
            .with_counter("recomputations", recomputations),
    );
    children.push(glide_scout_tasking::actor::child(cfg.scout_tasking.clone(), link.clone(), scout, boot_epoch));
    let p = peers.clone();
    let commands = Arc::new(move |c| p.emit(UgvOutput::Command(c)));
    let p = peers.clone();
    let arrivals = Arc::new(move |a| p.emit(UgvOutput::Arrival(a)));
    children.push(glide_tracking::actor::child(cfg.tracking.clone(), cfg.ugv.clone(), commands, arrivals));
    let p = peers.clone();
    let recovery = Arc::new(move |answered, step: glide_recovery::RecoveryStep| {
        if step.replan {
            tracing::info!("recovery done; the planner replans from here");
        }
        p.emit(UgvOutput::Recovery { answered, step });
    });
    children.push(glide_recovery::actor::child(
        cfg.recovery.clone(),
        cfg.ugv.clone(),
        link.clone(),
        boot_epoch,
        recovery,
    ));
    let p = peers.clone();
    let checked = Arc::new(move |c| p.emit(UgvOutput::Actuator(c)));
    children.push(glide_emergency_brake::actor::child(
        cfg.emergency_brake.clone(),
        cfg.ugv.clone(),
        checked,
        BrakeShellCounters::default(),
    ));
    let p = peers.clone();
    children.push(crate::inbox::child(link, Arc::new(move |msg| p.emit(UgvOutput::Fleet(msg)))));
    let brake_hold = UgvBrakeHold::new(cfg.drive_by_wire.clone(), cfg.ugv.clone(), memory, sim);
    Ok(UgvParts { children, peers, brake_hold, progress })
}
