//! The UGV's flow for the lock-step executor: the role's wiring, every core as a node, and
//! the sinks towards the simulated hardware (the actuator's latest command, the fleet link's
//! outbox).

use glide_emergency_brake::{BrakeReason, EmergencyBrakeNode, EmergencyBrakeOut, EmergencyBrakeState};
use glide_mapping::node::{GridUpdate, MappingNode};
use glide_mapping::{MapInputError, MapperState};
use glide_messages::local::{ControlCommand, Plan};
use glide_messages::{VehicleId, WireMessage};
use glide_ordering::node::{OrderingNode, OrderingState};
use glide_planner::core::{PlannerCore, PlannerState};
use glide_recovery::node::{RecoveryNode, RecoveryOut, RecoveryState};
use glide_scout_tasking::node::{ScoutTaskingNode, ScoutTaskingState};
use glide_tracking::node::{TrackingNode, TrackingOut, TrackingState};
use glide_tracking::Arrival;

use super::{Delivery, Departure, UgvConfig, UgvOutput, UgvWiring, WiringState};
use crate::lockstep::Flow;
use crate::Edge;

/// The UGV's nodes, in rank order (the lock-step executor's canonical order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
pub enum UgvNode {
    /// The mapping core.
    Mapping,
    /// The planner core.
    Planner,
    /// The ordering core.
    Ordering,
    /// The scout-tasking core.
    ScoutTasking,
    /// The tracking controller.
    Tracking,
    /// The recovery watchdog.
    Recovery,
    /// The emergency brake.
    EmergencyBrake,
    /// The actuator's command (drive-by-wire).
    DriveByWire,
    /// The host's grid service.
    GridService,
    /// The mission's progress.
    Progress,
    /// The fleet link's outbox.
    Link,
}

impl UgvNode {
    /// Every node, in rank order.
    pub const ALL: [UgvNode; 11] = [
        UgvNode::Mapping,
        UgvNode::Planner,
        UgvNode::Ordering,
        UgvNode::ScoutTasking,
        UgvNode::Tracking,
        UgvNode::Recovery,
        UgvNode::EmergencyBrake,
        UgvNode::DriveByWire,
        UgvNode::GridService,
        UgvNode::Progress,
        UgvNode::Link,
    ];

    /// The node a delivery goes to.
    pub fn of(d: &Delivery) -> UgvNode {
        match d {
            Delivery::Mapping(_) => UgvNode::Mapping,
            Delivery::Planner(_) => UgvNode::Planner,
            Delivery::Ordering(_) => UgvNode::Ordering,
            Delivery::ScoutTasking(_) => UgvNode::ScoutTasking,
            Delivery::Tracking(_) => UgvNode::Tracking,
            Delivery::Recovery(_) => UgvNode::Recovery,
            Delivery::EmergencyBrake(_) => UgvNode::EmergencyBrake,
            Delivery::DriveByWire(_) => UgvNode::DriveByWire,
            Delivery::GridService(_) => UgvNode::GridService,
            Delivery::VictimReached(_) | Delivery::VictimUnreachable(_) => UgvNode::Progress,
            Delivery::Link(_) => UgvNode::Link,
        }
    }
}

/// What the flow's sinks hold for the simulated hardware and for an observer.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct UgvSinks {
    /// The actuator's latest command, as the emergency brake answered it (drive-by-wire takes it
    /// each period).
    pub command: Option<ControlCommand>,
    /// Messages for the fleet link, oldest first (the caller sends and clears them).
    pub outbox: Vec<WireMessage>,
    /// Arrivals tracking reported.
    pub arrivals: Vec<Arrival>,
    /// Victims given up as unreachable.
    pub unreachable: Vec<glide_messages::Point2>,
    /// The latest plan.
    pub plan: Option<Plan>,
    /// Plans made.
    pub plans: u32,
    /// Recovery requests sent to the fleet.
    pub recovery_requests: u32,
    /// Mapping inputs rejected.
    pub rejected: u64,
    /// Each time the emergency brake started braking: when (microseconds) and why.
    pub emergency_brakes: Vec<(u64, BrakeReason)>,
    /// Emergency-brake inputs rejected.
    pub brake_rejected: u64,
}

/// The UGV's flow: wiring, nodes and sinks.
#[derive(Debug)]
pub struct UgvFlow {
    wiring: UgvWiring,
    /// The mapping node.
    pub mapping: MappingNode,
    planner: PlannerCore,
    plan_seq: u64,
    /// The ordering node.
    pub ordering: OrderingNode,
    scout_tasking: Option<ScoutTaskingNode>,
    tracking: TrackingNode,
    /// The recovery node.
    pub recovery: RecoveryNode,
    /// The emergency-brake node.
    pub emergency_brake: EmergencyBrakeNode,
    /// What the sinks hold.
    pub sinks: UgvSinks,
}

/// The state of every node of the flow at one instant between deliveries: the wiring's, each
/// core's, the plan counter and the sinks'. What the nodes are built from (the cores'
/// settings, the vehicle ids, the area) is not in it: a flow built from the same setup and
/// given this state ([`UgvFlow::restore`]) emits what the original would have for the same
/// inputs, bit for bit; a flow built with a changed setting shows where that setting makes
/// the cores part. Every part serialises deterministically (no hash-ordered tables), so
/// the same state is the same bytes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct UgvFlowState {
    /// The wiring's.
    pub wiring: WiringState,
    /// Mapping's (map and window).
    pub mapping: MapperState,
    /// The planner's.
    pub planner: PlannerState,
    /// The last plan number taken.
    pub plan_seq: u64,
    /// Ordering's.
    pub ordering: OrderingState,
    /// Scout tasking's, when the flow tasks a scout.
    pub scout_tasking: Option<ScoutTaskingState>,
    /// Tracking's.
    pub tracking: TrackingState,
    /// Recovery's.
    pub recovery: RecoveryState,
    /// The emergency brake's.
    pub emergency_brake: EmergencyBrakeState,
    /// The sinks'.
    pub sinks: UgvSinks,
}

/// Why a flow could not take up a [`UgvFlowState`]: it was taken from a flow of another
/// shape. The flow is left as it was.
#[derive(Debug, Clone, PartialEq)]
pub enum RestoreError {
    /// The map or window does not fit this flow's mapping settings.
    Mapping(MapInputError),
    /// The state has scout tasking and this flow not, or the other way round.
    ScoutTasking {
        /// Whether the state has scout tasking.
        in_state: bool,
    },
}

impl std::fmt::Display for RestoreError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RestoreError::Mapping(e) => write!(f, "mapping: {e}"),
            RestoreError::ScoutTasking { in_state: true } => f.write_str("the state tasks a scout, the flow has none"),
            RestoreError::ScoutTasking { in_state: false } => f.write_str("the flow tasks a scout, the state has none"),
        }
    }
}

impl std::error::Error for RestoreError {}

impl UgvFlow {
    /// The state of every node now (see [`UgvFlowState`]).
    pub fn snapshot(&self) -> UgvFlowState {
        UgvFlowState {
            wiring: self.wiring.snapshot(),
            mapping: self.mapping.snapshot(),
            planner: self.planner.snapshot(),
            plan_seq: self.plan_seq,
            ordering: self.ordering.snapshot(),
            scout_tasking: self.scout_tasking.as_ref().map(ScoutTaskingNode::snapshot),
            tracking: self.tracking.snapshot(),
            recovery: self.recovery.snapshot(),
            emergency_brake: self.emergency_brake.snapshot(),
            sinks: self.sinks.clone(),
        }
    }

    /// Take up `state` in every node, in place of what they hold; the nodes keep their
    /// settings. A state of a flow of another shape is refused and the flow left as it was.
    pub fn restore(&mut self, state: UgvFlowState) -> Result<(), RestoreError> {
        if state.scout_tasking.is_some() != self.scout_tasking.is_some() {
            return Err(RestoreError::ScoutTasking { in_state: state.scout_tasking.is_some() });
        }
        self.mapping.restore(state.mapping).map_err(RestoreError::Mapping)?;
        self.wiring.restore(state.wiring);
        self.planner.restore(state.planner);
        self.plan_seq = state.plan_seq;
        self.ordering.restore(state.ordering);
        if let (Some(node), Some(s)) = (&mut self.scout_tasking, state.scout_tasking) {
            node.restore(s);
        }
        self.tracking.restore(state.tracking);
        self.recovery.restore(state.recovery);
        self.emergency_brake.restore(state.emergency_brake);
        self.sinks = state.sinks;
        Ok(())
    }

    /// The flow of vehicle `me` under `cfg`, tasking scout `scout` when there is one, kept
    /// inside the fleet's operating `area` when there is one.
    pub fn new(
        cfg: &UgvConfig,
        me: VehicleId,
        boot_epoch: u64,
        scout: Option<VehicleId>,
        area: Option<glide_messages::Area>,
    ) -> Self {
        Self {
            wiring: UgvWiring::new(&cfg.ugv, &cfg.tracking, &cfg.recovery, area.clone())
                .with_departure(Departure::new(&cfg.departure, scout.is_some())),
            mapping: MappingNode::new(cfg.mapping.clone(), &cfg.ugv).with_area(area),
            planner: PlannerCore::new(cfg.planner.clone(), &cfg.ugv),
            plan_seq: 0,
            ordering: OrderingNode::new(cfg.ordering.clone(), &cfg.ugv),
            scout_tasking: scout.map(|s| ScoutTaskingNode::new(cfg.scout_tasking.clone(), me, boot_epoch, s)),
            tracking: TrackingNode::new(cfg.tracking.clone(), &cfg.ugv),
            recovery: RecoveryNode::new(cfg.recovery.clone(), &cfg.ugv, me, boot_epoch),
            emergency_brake: EmergencyBrakeNode::new(cfg.emergency_brake.clone(), &cfg.ugv),
            sinks: UgvSinks::default(),
        }
    }

    /// What set the speed of tracking's last command.
    pub fn tracking_speed_limit(&self) -> glide_tracking::SpeedLimit {
        self.tracking.speed_limit()
    }

    /// Tracking's tick period, microseconds.
    pub fn tracking_period_us(&self) -> u64 {
        self.tracking.period_us()
    }

    /// Scout tasking's tick period, microseconds (`None` without a scout).
    pub fn scout_tasking_period_us(&self) -> Option<u64> {
        self.scout_tasking.as_ref().map(ScoutTaskingNode::period_us)
    }

    /// The victims known so far.
    pub fn victims(&self) -> &[glide_messages::Point2] {
        self.wiring.victims()
    }
}

impl Flow for UgvFlow {
    type Delivery = Delivery;
    type Output = UgvOutput;

    fn node_count(&self) -> usize {
        UgvNode::ALL.len()
    }

    fn node_of(&self, d: &Delivery) -> usize {
        UgvNode::of(d) as usize
    }

    fn route(&mut self, out: UgvOutput, deliver: &mut dyn FnMut(Edge, Delivery)) {
        self.wiring.route(out, deliver);
    }

    fn handle(&mut self, now_us: u64, d: Delivery, emit: &mut dyn FnMut(UgvOutput)) {
        match d {
            Delivery::Mapping(m) => {
                if self.mapping.handle(now_us, m, &mut |g: GridUpdate| emit(UgvOutput::Grid(g))).is_err() {
                    self.sinks.rejected += 1;
                }
            }
            Delivery::Planner(input) => {
                // As the planner's shell: every input takes the next plan number.
                self.plan_seq += 1;
                if let Some(plan) = self.planner.on(input, self.plan_seq, now_us) {
                    self.sinks.plans += 1;
                    self.sinks.plan = Some(plan.clone());
                    emit(UgvOutput::Plan(plan));
                }
            }
            Delivery::Ordering(m) => self.ordering.handle(now_us, m, &mut |o| emit(UgvOutput::Order(o))),
            Delivery::ScoutTasking(m) => {
                if let Some(node) = &mut self.scout_tasking {
                    node.handle(now_us, m, &mut |task| emit(UgvOutput::Outbound(task)));
                }
            }
            Delivery::Tracking(m) => self.tracking.handle(now_us, m, &mut |o| match o {
                TrackingOut::Command(c) => emit(UgvOutput::Command(c)),
                TrackingOut::Arrival(a) => emit(UgvOutput::Arrival(a)),
            }),
            Delivery::Recovery(m) => {
                let requests = &mut self.sinks.recovery_requests;
                self.recovery.handle(now_us, m, &mut |o| match o {
                    RecoveryOut::Request(msg) => {
                        *requests += 1;
                        emit(UgvOutput::Outbound(msg));
                    }
                    RecoveryOut::Step { answered, step } => emit(UgvOutput::Recovery { answered, step }),
                });
            }
            Delivery::EmergencyBrake(m) => {
                let brakes = &mut self.sinks.emergency_brakes;
                let handled = self.emergency_brake.handle(now_us, m, &mut |o| match o {
                    EmergencyBrakeOut::Command(c) => emit(UgvOutput::Actuator(c)),
                    EmergencyBrakeOut::Engaged(reason) => brakes.push((now_us, reason)),
                    EmergencyBrakeOut::Released(_) => {}
                });
                if handled.is_err() {
                    self.sinks.brake_rejected += 1;
                }
            }
            Delivery::DriveByWire(c) => self.sinks.command = Some(c),
            Delivery::GridService(_) => {}
            Delivery::VictimReached(a) => self.sinks.arrivals.push(a),
            Delivery::VictimUnreachable(v) => self.sinks.unreachable.push(v),
            Delivery::Link(msg) => self.sinks.outbox.push(msg),
        }
    }
}
