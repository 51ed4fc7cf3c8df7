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
use glide_emergency_brake::EmergencyBrakeOut;
use glide_mapping::actor::MappingMsg;
use glide_mapping::grid_service::GridOut;
use glide_mapping::node::GridUpdate;
use glide_messages::local::Plan;
use glide_messages::wire::{VehicleMode, WireMessage};
use glide_messages::{Area, Point2, VehicleId};
use glide_ordering::actor::OrderingMsg;
use glide_ordering::node::OrderUpdate;
use glide_planner::actor::PlannerMsg;
use glide_recovery::actor::RecoveryMsg;
use glide_recovery::node::RecoveryOut;
use glide_roles::ugv::{Delivery, Departure, NodeState, UgvNode, UgvOutput, UgvWiring};
use glide_runtime::config::Role;
use glide_runtime::link::SharedLink;
use glide_runtime::supervisor::{AlarmBoard, ChildSpec, Hardware, LookupError, PanelBoard, Peer, Registry, Severity};
use glide_runtime::tap::CoreTap;
use glide_scout_tasking::actor::ScoutTaskingMsg;
use glide_tracking::actor::TrackingMsg;
use glide_tracking::Arrival;
use glide_tracking::TrackingOut;

use crate::config::VehicleConfig;
use crate::recording::live::LiveRecording;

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
    /// The flight recorder: what the sinks get and the sources inject.
    recording: Option<Arc<LiveRecording>>,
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
    fn new(
        cfg: &VehicleConfig,
        area: Option<Area>,
        progress: MissionProgress,
        link: SharedLink,
        recording: Option<Arc<LiveRecording>>,
    ) -> Self {
        Self {
            dbw: Peer::named(dbw::CHILD_NAME),
            mapping: Peer::named(glide_mapping::actor::CHILD_NAME),
            planner: Peer::named(glide_planner::actor::CHILD_NAME),
            ordering: Peer::named(glide_ordering::actor::CHILD_NAME),
            scout: Peer::named(glide_scout_tasking::actor::CHILD_NAME),
            tracking: Peer::named(glide_tracking::actor::CHILD_NAME),
            recovery: Peer::named(glide_recovery::actor::CHILD_NAME),
            emergency_brake: Peer::named(glide_emergency_brake::actor::CHILD_NAME),
            wiring: Arc::new(Mutex::new(
                UgvWiring::new(&cfg.ugv, &cfg.tracking, &cfg.recovery, area)
                    .with_departure(Departure::new(&cfg.departure, has_scout(cfg))),
            )),
            grid_out: Arc::new(GridOut::open(&cfg.vehicle.name, &cfg.shm)),
            progress,
            link,
            tap: Arc::default(),
            recording,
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

    /// Route one output of a source outside the flow (the pose, the LiDAR, the fleet link,
    /// the simulated world), recorded as the sources' input first.
    pub(crate) fn source(&self, out: UgvOutput) {
        if let Some(rec) = &self.recording {
            rec.source(glide_runtime::clock::monotonic_us(), &out);
        }
        self.emit(out);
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
        if let Some(rec) = &self.recording {
            // The cores' steps are recorded in their shells; the sinks' here.
            if matches!(
                delivery,
                Delivery::DriveByWire(_)
                    | Delivery::GridService(_)
                    | Delivery::VictimReached(_)
                    | Delivery::VictimUnreachable(_)
                    | Delivery::Link(_)
            ) {
                rec.sink(glide_runtime::clock::monotonic_us(), &delivery);
            }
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

/// The tap of `node` when the vehicle records: its inputs as the wiring delivers them, its
/// outputs as the lock-step flow emits them (`None`: left out, as the flow leaves out the
/// brake's engagements and releases, which are alarms), its core's state as `state` makes
/// it the node's part of the flow's.
fn tap_of<I: Send + 'static, O: 'static, S: 'static>(
    rec: Option<&Arc<LiveRecording>>,
    (node, state): (UgvNode, fn(S) -> NodeState),
    input: fn(I) -> Delivery,
    output: fn(&O) -> Option<UgvOutput>,
) -> CoreTap<I, O, S> {
    rec.and_then(|r| r.tap(node, input, output, state))
}

/// The planner shell's state as the planner's part of the flow's.
fn planner_state((state, plan_seq): glide_planner::actor::PlannerKeyframe) -> NodeState {
    NodeState::Planner { state, plan_seq }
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
    recording: Option<Arc<LiveRecording>>,
) -> Result<UgvParts, crate::isolation::IsolationError> {
    children_with(cfg, link, hardware, boot_epoch, board, true, recording)
}

/// What the vehicle state message says the cart is doing, from drive-by-wire's mode: by
/// wire under autonomy, a human driving after an override, standing by otherwise (the safe
/// state stops the heartbeat with the rest of the tree).
fn vehicle_mode(mode: glide_drive_by_wire::core::Mode) -> VehicleMode {
    use glide_drive_by_wire::core::Mode;
    match mode {
        Mode::Engaged => VehicleMode::Autonomous,
        Mode::Overridden => VehicleMode::Manual,
        Mode::AwaitingFirmware | Mode::FirmwareRejected | Mode::Standby | Mode::Resuming | Mode::Engaging => {
            VehicleMode::Standby
        }
    }
}

/// Whether the fleet has a terrain scout.
fn has_scout(cfg: &VehicleConfig) -> bool {
    cfg.fleet.vehicles.iter().any(|v| v.role == Role::UavScout)
}

/// The fleet's operating area (under `--simulate` without one, the simulated world's when
/// `world` runs) and the scout the UGV tasks (itself when the fleet has none).
fn area_and_scout(cfg: &VehicleConfig, hardware: Hardware, world: bool, me: VehicleId) -> (Option<Area>, VehicleId) {
    let simulated_world = hardware == Hardware::Simulated && world;
    let area = cfg.area().or_else(|| simulated_world.then(|| cfg.live.load_world().ok().map(|w| w.area)).flatten());
    let scout = cfg.fleet.vehicles.iter().find(|v| v.role == Role::UavScout).map(|v| VehicleId(v.id)).unwrap_or(me);
    (area, scout)
}

/// What the UGV's flow is built from, as the live tree builds it ([`children`]): the flight
/// recording's setup, from which `glide replay` builds the same cores.
pub(crate) fn flow_setup(
    cfg: &VehicleConfig,
    hardware: Hardware,
    me: VehicleId,
    boot_epoch: u64,
) -> glide_sim::record::FlowSetup {
    let (area, scout) = area_and_scout(cfg, hardware, true, me);
    glide_sim::record::FlowSetup {
        cores: cfg.ugv_cores(),
        me,
        boot_epoch,
        scout: Some(scout),
        area: area.map(|a| a.vertices().to_vec()),
        prior: glide_sim::record::MapPrior::default(),
    }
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
    recording: Option<Arc<LiveRecording>>,
) -> Result<UgvParts, crate::isolation::IsolationError> {
    let progress = MissionProgress::default();
    let me = link.vehicle();
    let (area, scout) = area_and_scout(cfg, hardware, world, me);
    let peers = UgvPeers::new(cfg, area.clone(), progress.clone(), link.clone(), recording.clone());
    let memory = FirmwareMemory::default();
    let sim = (hardware == Hardware::Simulated).then(SharedPacmod::new);

    let frames = recording.as_ref().and_then(|r| r.pacmod_frames());
    let modes: dbw::ModeObserver = {
        let board = board.clone();
        Arc::new(move |m| board.set_mode(vehicle_mode(m)))
    };
    let (dbw_cfg, ugv) = (cfg.drive_by_wire.clone(), cfg.ugv.clone());
    let mut children = vec![dbw::child(dbw_cfg, ugv, memory.clone(), sim.clone(), frames.clone(), Some(modes))];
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
        let engage = glide_sim_live::world::engage_in_process(peers.dbw.clone());
        let out = glide_sim_live::VehicleOut { senses: Arc::new(move |o| p.source(o)), engage };
        children.push(glide_sim_live::child(setup, sim.clone(), out, board.clone()));
    }
    if let Some(own) = own_senses {
        let p = peers.clone();
        // The vehicle state the heartbeat sends follows the pose source.
        children.extend(own.children(Arc::new(move |o| {
            if let UgvOutput::Pose { pose, speed_mps } = &o {
                let (sin, cos) = pose.heading_rad.sin_cos();
                board.set_motion(*pose, 0.0, [(speed_mps * cos) as f32, (speed_mps * sin) as f32, 0.0]);
            }
            p.source(o)
        })));
    }
    let p = peers.clone();
    let grid = Arc::new(move |u| p.emit(UgvOutput::Grid(u)));
    let rec = recording.as_ref();
    let tap = tap_of(rec, (UgvNode::Mapping, NodeState::Mapping), Delivery::Mapping, |u: &GridUpdate| {
        Some(UgvOutput::Grid(u.clone()))
    });
    children.push(glide_mapping::actor::child(cfg.mapping.clone(), cfg.ugv.clone(), area, grid, tap));
    let p = peers.clone();
    let plans = Arc::new(move |plan| p.emit(UgvOutput::Plan(plan)));
    let isolated = crate::isolation::process_args(cfg, glide_planner::isolated::CHILD_NAME)?;
    let tap =
        tap_of(rec, (UgvNode::Planner, planner_state), Delivery::Planner, |p: &Plan| Some(UgvOutput::Plan(p.clone())));
    children.push(glide_planner::actor::child(cfg.planner.clone(), cfg.ugv.clone(), plans, isolated, tap));
    let p = peers.clone();
    let orders = Arc::new(move |o| p.emit(UgvOutput::Order(o)));
    let recomputations = Arc::new(AtomicU64::new(0));
    let tap = tap_of(rec, (UgvNode::Ordering, NodeState::Ordering), Delivery::Ordering, |o: &OrderUpdate| {
        Some(UgvOutput::Order(o.clone()))
    });
    children.push(
        glide_ordering::actor::child(cfg.ordering.clone(), cfg.ugv.clone(), orders, recomputations.clone(), tap)
            .with_counter("recomputations", recomputations),
    );
    let tap =
        tap_of(rec, (UgvNode::ScoutTasking, NodeState::ScoutTasking), Delivery::ScoutTasking, |t: &WireMessage| {
            Some(UgvOutput::Outbound(t.clone()))
        });
    children.push(glide_scout_tasking::actor::child(cfg.scout_tasking.clone(), link.clone(), scout, boot_epoch, tap));
    let p = peers.clone();
    let commands = Arc::new(move |c| p.emit(UgvOutput::Command(c)));
    let p = peers.clone();
    let arrivals = Arc::new(move |a| p.emit(UgvOutput::Arrival(a)));
    let tap = tap_of(rec, (UgvNode::Tracking, NodeState::Tracking), Delivery::Tracking, |o: &TrackingOut| {
        Some(match o {
            TrackingOut::Command(c) => UgvOutput::Command(*c),
            TrackingOut::Arrival(a) => UgvOutput::Arrival(*a),
        })
    });
    children.push(glide_tracking::actor::child(cfg.tracking.clone(), cfg.ugv.clone(), commands, arrivals, tap));
    let p = peers.clone();
    let recovery = Arc::new(move |answered, step: glide_recovery::RecoveryStep| {
        if step.replan {
            tracing::info!("recovery done; the planner replans from here");
        }
        p.emit(UgvOutput::Recovery { answered, step });
    });
    let tap = tap_of(rec, (UgvNode::Recovery, NodeState::Recovery), Delivery::Recovery, |o: &RecoveryOut| {
        Some(match o {
            RecoveryOut::Request(msg) => UgvOutput::Outbound(msg.clone()),
            RecoveryOut::Step { answered, step } => UgvOutput::Recovery { answered: *answered, step: step.clone() },
        })
    });
    children.push(glide_recovery::actor::child(
        cfg.recovery.clone(),
        cfg.ugv.clone(),
        link.clone(),
        boot_epoch,
        recovery,
        tap,
    ));
    let p = peers.clone();
    let checked = Arc::new(move |c| p.emit(UgvOutput::Actuator(c)));
    children.push(glide_emergency_brake::actor::child(
        cfg.emergency_brake.clone(),
        cfg.ugv.clone(),
        checked,
        BrakeShellCounters::default(),
        tap_of(
            rec,
            (UgvNode::EmergencyBrake, NodeState::EmergencyBrake),
            Delivery::EmergencyBrake,
            |o: &EmergencyBrakeOut| match o {
                EmergencyBrakeOut::Command(c) => Some(UgvOutput::Actuator(*c)),
                EmergencyBrakeOut::Engaged(_) | EmergencyBrakeOut::Released(_) => None,
            },
        ),
    ));
    let p = peers.clone();
    children.push(crate::inbox::child(link, Arc::new(move |msg| p.source(UgvOutput::Fleet(msg)))));
    let brake_hold = UgvBrakeHold::new(cfg.drive_by_wire.clone(), cfg.ugv.clone(), memory, sim).observed(frames);
    Ok(UgvParts { children, peers, brake_hold, progress })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_drive_by_wire::core::Mode;

    #[test]
    fn the_vehicle_state_follows_drive_by_wire() {
        assert_eq!(vehicle_mode(Mode::Engaged), VehicleMode::Autonomous);
        assert_eq!(vehicle_mode(Mode::Overridden), VehicleMode::Manual);
        for m in [Mode::AwaitingFirmware, Mode::FirmwareRejected, Mode::Standby, Mode::Resuming, Mode::Engaging] {
            assert_eq!(vehicle_mode(m), VehicleMode::Standby, "{m:?}");
        }
    }
}
