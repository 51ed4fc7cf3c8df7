//! The UGV's wiring: every core output, and where it goes.

use glide_emergency_brake::{EmergencyBrakeMsg, ObstaclePoints};
use glide_mapping::node::{GridUpdate, MappingMsg};
use glide_mapping::LidarWindow;
use glide_messages::grid::GridView;
use glide_messages::local::PlanStatus;
use glide_messages::local::{ControlCommand, Plan};
use glide_messages::{Area, Point2, Pose2, WireMessage};
use glide_ordering::node::{OrderUpdate, OrderingMsg};
use glide_params::UgvParams;
use glide_planner::core::PlannerInput;
use glide_recovery::node::RecoveryMsg;
use glide_recovery::{RecoveryConfig, RecoveryStep};
use glide_scout_tasking::node::ScoutTaskingMsg;
use glide_tracking::node::TrackingMsg;
use glide_tracking::{Arrival, TrackingConfig};

use super::area_guard::keep_inside;
use super::clearance::clearance;
use super::departure::{Departure, DepartureState};
use super::victims::VictimList;
use crate::Edge;

/// An output of one of the UGV's cores or sources.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum UgvOutput {
    /// The pose source: the body-centre pose and the measured speed, m/s.
    Pose {
        /// Body-centre pose, fleet ENU.
        pose: Pose2,
        /// Measured speed, m/s.
        speed_mps: f64,
    },
    /// The LiDAR: a local occupancy window around the vehicle (for mapping, and its
    /// occupied cells as points for the emergency brake).
    Lidar(LidarWindow),
    /// The LiDAR: obstacle points, for the emergency brake only (a point cloud that does
    /// not feed the map).
    LidarPoints(ObstaclePoints),
    /// A message from another vehicle over the fleet link.
    Fleet(WireMessage),
    /// Victims known from the mission's start (a mission file, the simulated world).
    KnownVictims(Vec<Point2>),
    /// Mapping: the planning window after a change.
    Grid(GridUpdate),
    /// Ordering: a changed visit order.
    Order(OrderUpdate),
    /// Planner: a new plan (body-centre poses).
    Plan(Plan),
    /// Tracking: the command of one control period.
    Command(ControlCommand),
    /// Tracking: the plan's goal was reached.
    Arrival(Arrival),
    /// A core's message for the other vehicles (a recovery request, a scout task).
    Outbound(WireMessage),
    /// Recovery: its step answering one tracking command.
    Recovery {
        /// The tracking command the step answered.
        answered: ControlCommand,
        /// The step.
        step: RecoveryStep,
    },
    /// The emergency brake: the command drive-by-wire gets (the arbitrated one, or a full
    /// brake).
    Actuator(ControlCommand),
}

/// An input to one of the UGV's cores or sinks.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Delivery {
    /// To mapping.
    Mapping(MappingMsg),
    /// To the planner.
    Planner(PlannerInput),
    /// To ordering.
    Ordering(OrderingMsg),
    /// To scout tasking.
    ScoutTasking(ScoutTaskingMsg),
    /// To tracking.
    Tracking(TrackingMsg),
    /// To recovery.
    Recovery(RecoveryMsg),
    /// To the emergency brake (the arbitrated command among them).
    EmergencyBrake(EmergencyBrakeMsg),
    /// The emergency brake's command, to drive-by-wire.
    DriveByWire(ControlCommand),
    /// The planning window, to the host's grid service (and any viewer).
    GridService(GridUpdate),
    /// A victim reached, to the mission's progress.
    VictimReached(Arrival),
    /// A victim given up as unreachable, to the mission's progress.
    VictimUnreachable(Point2),
    /// A message for the other vehicles, to the fleet link.
    Link(WireMessage),
}

/// The command the actuator gets for one tracking command: recovery's override while it
/// owns the vehicle, tracking's command otherwise.
pub fn arbitrate(tracking: ControlCommand, step: &RecoveryStep) -> ControlCommand {
    step.command.unwrap_or(tracking)
}

/// The UGV's wiring: routes every [`UgvOutput`] to the inputs it feeds. It keeps the state
/// the transformations need (the latest window for the clearance, the latest pose for the
/// area guard, the victim list), nothing else. The arbitrated, area-guarded command goes to
/// the emergency brake, and only the emergency brake's command to drive-by-wire.
#[derive(Debug, Clone)]
pub struct UgvWiring {
    ugv: UgvParams,
    arrival_radius_m: f64,
    guard_brake: f64,
    blocked_hold_us: u64,
    area: Option<Area>,
    pose: Option<(Pose2, f64)>,
    guarding: bool,
    grid: Option<GridUpdate>,
    victims: VictimList,
    departure: Departure,
}

/// What the wiring keeps between outputs: the latest pose (for the area guard) and whether
/// the guard is braking, the latest window (for the clearance), the victim list, the
/// departure check's count. The rest is the setup's (the vehicle, the area, the radii).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WiringState {
    pose: Option<(Pose2, f64)>,
    guarding: bool,
    grid: Option<GridUpdate>,
    victims: VictimList,
    /// A state without this field reads as let go.
    #[serde(default = "released")]
    departure: DepartureState,
}

fn released() -> DepartureState {
    Departure::none().snapshot()
}

impl UgvWiring {
    /// What the wiring keeps so far (see [`WiringState`]).
    pub fn snapshot(&self) -> WiringState {
        WiringState {
            pose: self.pose,
            guarding: self.guarding,
            grid: self.grid.clone(),
            victims: self.victims.clone(),
            departure: self.departure.snapshot(),
        }
    }

    /// Take up `state` in place of what the wiring keeps.
    pub fn restore(&mut self, state: WiringState) {
        self.pose = state.pose;
        self.guarding = state.guarding;
        self.grid = state.grid;
        self.victims = state.victims;
        self.departure.restore(state.departure);
    }

    /// The wiring for a vehicle of `ugv`'s geometry; victims count as reached within
    /// tracking's arrival radius, recovery's blocking area is held for its
    /// `blocked_hold_s`, and a command that would leave the operating `area` brakes with
    /// tracking's `fault_brake`.
    pub fn new(ugv: &UgvParams, tracking: &TrackingConfig, recovery: &RecoveryConfig, area: Option<Area>) -> Self {
        Self {
            ugv: ugv.clone(),
            arrival_radius_m: tracking.arrival_radius_m,
            guard_brake: tracking.fault_brake,
            blocked_hold_us: (recovery.blocked_hold_s * 1e6).round() as u64,
            area,
            pose: None,
            guarding: false,
            grid: None,
            victims: VictimList::default(),
            departure: Departure::none(),
        }
    }

    /// The wiring with `departure` checking the vehicle's first setting off (by default it
    /// never holds).
    pub fn with_departure(mut self, departure: Departure) -> Self {
        self.departure = departure;
        self
    }

    /// The actuator's command for `cmd`: itself, or a brake when it would carry the
    /// vehicle out of the operating area (logged when the guard starts and stops braking).
    fn guard(&mut self, cmd: ControlCommand) -> ControlCommand {
        let (Some(area), Some((pose, speed))) = (&self.area, self.pose) else { return cmd };
        let out = keep_inside(area, &self.ugv, pose, speed, cmd, self.guard_brake);
        let braking = out != cmd;
        if braking != self.guarding {
            self.guarding = braking;
            if braking {
                tracing::warn!(x = pose.x, y = pose.y, "braking: the command would leave the operating area");
            } else {
                tracing::info!("commands keep inside the operating area again");
            }
        }
        out
    }

    /// The victims known so far.
    pub fn victims(&self) -> &[Point2] {
        self.victims.all()
    }

    /// Route `out` to every input it feeds, in a fixed order, through `deliver`.
    pub fn route(&mut self, out: UgvOutput, deliver: &mut dyn FnMut(Edge, Delivery)) {
        use Delivery as D;
        use Edge::{Event, Latest};
        match out {
            UgvOutput::Pose { pose, speed_mps } => {
                self.pose = Some((pose, speed_mps));
                let rear = self.ugv.rear_axle_of(pose);
                deliver(Latest, D::Mapping(MappingMsg::Pose(pose)));
                deliver(Latest, D::Planner(PlannerInput::Pose(pose)));
                deliver(Latest, D::Ordering(OrderingMsg::Pose(pose)));
                deliver(Latest, D::ScoutTasking(ScoutTaskingMsg::Pose(pose, speed_mps)));
                // Pure pursuit steers the rear axle; the blocking area is measured from it.
                deliver(Latest, D::Tracking(TrackingMsg::Pose(rear, speed_mps)));
                deliver(Latest, D::Recovery(RecoveryMsg::Pose(rear)));
                deliver(Latest, D::EmergencyBrake(EmergencyBrakeMsg::Pose { pose, speed_mps }));
                if let Some(g) = &self.grid {
                    let view = GridView { geometry: g.geometry, cells: &g.cells };
                    let (ahead_m, behind_m) = clearance(&view, pose, self.ugv.length_m / 2.0);
                    deliver(Latest, D::Recovery(RecoveryMsg::Clearance { ahead_m, behind_m }));
                }
            }
            UgvOutput::Lidar(w) => {
                // A window whose cells do not match its geometry is no evidence: the brake's
                // latest ages instead (mapping refuses the window itself).
                if let Some(view) = w.view() {
                    let points = ObstaclePoints::occupied_cells(&view);
                    deliver(Latest, D::EmergencyBrake(EmergencyBrakeMsg::Obstacles(points)));
                }
                deliver(Latest, D::Mapping(MappingMsg::Lidar(w)));
            }
            UgvOutput::LidarPoints(points) => deliver(Latest, D::EmergencyBrake(EmergencyBrakeMsg::Obstacles(points))),
            UgvOutput::Fleet(msg) => match msg {
                WireMessage::ObstacleReport(r) => deliver(Event, D::Mapping(MappingMsg::Obstacle(r))),
                WireMessage::ObservedArea(a) => {
                    self.departure.observed();
                    deliver(Event, D::Mapping(MappingMsg::Observed(a)));
                }
                WireMessage::VictimDetection(d) if self.victims.add_detection(&d) => {
                    tracing::info!(x = d.position.x, y = d.position.y, from = %d.meta.source, "victim reported by the fleet");
                    deliver(Event, D::Ordering(OrderingMsg::Victims(self.victims.all().to_vec())));
                }
                // Known victims again, heartbeats, vehicle states, recovery requests (for the
                // operator's tools).
                _ => {}
            },
            UgvOutput::KnownVictims(list) => {
                let mut added = false;
                for v in list {
                    added |= self.victims.add(v, 0.0);
                }
                if added {
                    deliver(Event, D::Ordering(OrderingMsg::Victims(self.victims.all().to_vec())));
                }
            }
            UgvOutput::Grid(update) => {
                // Every window carries its change box: the planner's replan rule and
                // ordering's leg check need each one, so these edges are events.
                deliver(Latest, D::GridService(update.clone()));
                deliver(
                    Event,
                    D::Ordering(OrderingMsg::Map {
                        change: update.change,
                        geometry: update.geometry,
                        cells: update.cells.clone(),
                    }),
                );
                deliver(Event, D::Planner(PlannerInput::Map(update.clone())));
                self.grid = Some(update);
            }
            UgvOutput::Order(o) => {
                deliver(Event, D::Planner(PlannerInput::Target(o.first_victim())));
                deliver(Latest, D::ScoutTasking(ScoutTaskingMsg::Order(o.first_victim(), o.second_victim())));
            }
            UgvOutput::Plan(plan) => {
                if plan.status == PlanStatus::Unreachable {
                    deliver(Event, D::Ordering(OrderingMsg::Unreachable(plan.target)));
                    deliver(Event, D::VictimUnreachable(plan.target));
                }
                deliver(Latest, D::ScoutTasking(ScoutTaskingMsg::Plan(plan.clone())));
                deliver(Event, D::Recovery(RecoveryMsg::PlanStatus(plan.status)));
                let mut rear = plan;
                for p in &mut rear.poses {
                    *p = self.ugv.rear_axle_of(*p);
                }
                deliver(Event, D::Tracking(TrackingMsg::Plan(rear)));
            }
            UgvOutput::Command(c) => {
                let c = self.departure.gate(c);
                deliver(Event, D::Recovery(RecoveryMsg::Command(c)));
            }
            UgvOutput::Actuator(c) => deliver(Latest, D::DriveByWire(c)),
            UgvOutput::Outbound(msg) => deliver(Event, D::Link(msg)),
            UgvOutput::Arrival(a) => {
                deliver(Event, D::Ordering(OrderingMsg::Arrived { goal: a.victim, max_m: self.arrival_radius_m }));
                deliver(Event, D::VictimReached(a));
            }
            UgvOutput::Recovery { answered, step } => {
                let command = self.guard(arbitrate(answered, &step));
                deliver(Latest, D::EmergencyBrake(EmergencyBrakeMsg::Command(command)));
                if let Some(area) = step.blocked {
                    let footprint = area.corners.to_vec();
                    deliver(Event, D::Mapping(MappingMsg::Blocked { footprint, hold_us: self.blocked_hold_us }));
                }
                if step.replan {
                    deliver(Event, D::Planner(PlannerInput::Replan));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::grid::{CellState, GridGeometry};
    use glide_recovery::BlockingArea;

    use super::*;

    fn wiring() -> UgvWiring {
        UgvWiring::new(&UgvParams::default(), &TrackingConfig::default(), &RecoveryConfig::default(), None)
    }

    fn route(w: &mut UgvWiring, out: UgvOutput) -> Vec<(Edge, Delivery)> {
        let mut got = Vec::new();
        w.route(out, &mut |e, d| got.push((e, d)));
        got
    }

    fn drive(speed: f64) -> ControlCommand {
        ControlCommand { stamp_us: 0, target_speed_mps: speed, road_wheel_angle_rad: 0.0, brake: 0.0 }
    }

    #[test]
    fn the_emergency_brake_gets_recoverys_override_and_tracking_otherwise() {
        let mut w = wiring();
        let pass = route(&mut w, UgvOutput::Recovery { answered: drive(1.5), step: RecoveryStep::default() });
        assert!(
            matches!(pass[..], [(Edge::Latest, Delivery::EmergencyBrake(EmergencyBrakeMsg::Command(c)))] if c == drive(1.5))
        );
        let area = BlockingArea::ahead_of(Pose2::new(0.0, 0.0, 0.0), 3.0, 4.5, 1.0);
        let step = RecoveryStep { command: Some(drive(-0.5)), blocked: Some(area), replan: true, request: None };
        let over = route(&mut w, UgvOutput::Recovery { answered: drive(1.5), step });
        assert!(
            matches!(over[0], (Edge::Latest, Delivery::EmergencyBrake(EmergencyBrakeMsg::Command(c))) if c == drive(-0.5))
        );
        let hold = (RecoveryConfig::default().blocked_hold_s * 1e6) as u64;
        assert!(matches!(&over[1], (Edge::Event, Delivery::Mapping(MappingMsg::Blocked { footprint, hold_us }))
            if footprint[..] == area.corners[..] && *hold_us == hold));
        assert!(matches!(over[2], (Edge::Event, Delivery::Planner(PlannerInput::Replan))));
    }

    #[test]
    fn only_the_emergency_brake_commands_the_actuator_and_only_recovery_commands_it() {
        let mut w = wiring();
        let plan = Plan {
            seq: 1,
            stamp_us: 0,
            status: PlanStatus::ReachesGoal,
            target: Point2::new(10.0, 0.0),
            goal: Point2::new(10.0, 0.0),
            poses: vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(10.0, 0.0, 0.0)],
        };
        let outputs = [
            UgvOutput::Pose { pose: Pose2::new(1.0, 2.0, 0.5), speed_mps: 1.0 },
            UgvOutput::Plan(plan),
            UgvOutput::Command(drive(2.0)),
            UgvOutput::KnownVictims(vec![Point2::new(5.0, 5.0)]),
            UgvOutput::Arrival(Arrival { plan_seq: 1, victim: Point2::new(5.0, 5.0), standoff_m: 1.0, at_s: 3.0 }),
            UgvOutput::LidarPoints(ObstaclePoints::default()),
        ];
        for out in outputs {
            let got = route(&mut w, out);
            assert!(
                !got.iter().any(|(_, d)| matches!(
                    d,
                    Delivery::DriveByWire(_) | Delivery::EmergencyBrake(EmergencyBrakeMsg::Command(_))
                )),
                "{got:?}"
            );
        }
        let got = route(&mut w, UgvOutput::Actuator(drive(1.0)));
        assert!(matches!(got[..], [(Edge::Latest, Delivery::DriveByWire(c))] if c == drive(1.0)));
    }

    #[test]
    fn the_emergency_brake_sees_the_lidars_occupied_cells_and_the_body_centre() {
        let mut w = wiring();
        let g = GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 0.5, width: 4, height: 4 };
        let mut window = LidarWindow::new(g);
        window.set(2, 1, CellState::Occupied);
        window.set(0, 0, CellState::Free);
        let got = route(&mut w, UgvOutput::Lidar(window.clone()));
        assert!(matches!(&got[0], (Edge::Latest, Delivery::EmergencyBrake(EmergencyBrakeMsg::Obstacles(p)))
            if p.points == [Point2::new(1.25, 0.75)] && p.extent_m == 0.25));
        assert!(matches!(&got[1], (Edge::Latest, Delivery::Mapping(MappingMsg::Lidar(l))) if *l == window));
        // A window whose cells do not match its geometry reaches mapping (which refuses it)
        // and not the brake.
        let broken = LidarWindow { geometry: g, cells: vec![0; 3] };
        let got = route(&mut w, UgvOutput::Lidar(broken));
        assert!(matches!(got[..], [(_, Delivery::Mapping(_))]), "{got:?}");
        let pose = Pose2::new(3.0, 4.0, 1.0);
        let got = route(&mut w, UgvOutput::Pose { pose, speed_mps: -0.4 });
        assert!(got.iter().any(|(e, d)| *e == Edge::Latest
            && matches!(d, Delivery::EmergencyBrake(EmergencyBrakeMsg::Pose { pose: p, speed_mps }) if *p == pose && *speed_mps == -0.4)));
    }

    #[test]
    fn tracking_and_recovery_work_on_the_rear_axle_the_rest_on_the_body_centre() {
        let ugv = UgvParams::default();
        let mut w = wiring();
        let pose = Pose2::new(10.0, 5.0, std::f64::consts::FRAC_PI_2);
        let rear = ugv.rear_axle_of(pose);
        assert!((rear.y - (5.0 - ugv.wheelbase_m / 2.0)).abs() < 1e-12 && (rear.x - 10.0).abs() < 1e-12);
        for (_, d) in route(&mut w, UgvOutput::Pose { pose, speed_mps: 0.5 }) {
            match d {
                Delivery::Tracking(TrackingMsg::Pose(p, _)) | Delivery::Recovery(RecoveryMsg::Pose(p)) => {
                    assert_eq!(p, rear)
                }
                Delivery::Mapping(MappingMsg::Pose(p)) | Delivery::Planner(PlannerInput::Pose(p)) => {
                    assert_eq!(p, pose)
                }
                _ => {}
            }
        }
        let plan = Plan {
            seq: 2,
            stamp_us: 0,
            status: PlanStatus::ReachesGoal,
            target: Point2::new(10.0, 20.0),
            goal: Point2::new(10.0, 20.0),
            poses: vec![pose],
        };
        let got = route(&mut w, UgvOutput::Plan(plan));
        assert!(got.iter().any(|(e, d)| *e == Edge::Event
            && matches!(d, Delivery::Tracking(TrackingMsg::Plan(p)) if p.poses == vec![rear])));
    }

    #[test]
    fn a_command_that_would_leave_the_area_brakes_before_the_emergency_brake() {
        let area = Area::rectangle(Point2::new(0.0, 0.0), Point2::new(60.0, 60.0)).unwrap();
        let ugv = UgvParams::default();
        let tracking = TrackingConfig::default();
        let mut w = UgvWiring::new(&ugv, &tracking, &RecoveryConfig::default(), Some(area));
        let actuator = |got: Vec<(Edge, Delivery)>| {
            got.into_iter()
                .find_map(|(_, d)| match d {
                    Delivery::EmergencyBrake(EmergencyBrakeMsg::Command(c)) => Some(c),
                    _ => None,
                })
                .unwrap()
        };
        // The front bumper a metre from the east edge, heading east at 2 m/s (it needs 0.67 m
        // to stop, plus the guard's margin).
        let _ = route(
            &mut w,
            UgvOutput::Pose { pose: Pose2::new(60.0 - ugv.length_m / 2.0 - 1.0, 30.0, 0.0), speed_mps: 2.0 },
        );
        let out = actuator(route(&mut w, UgvOutput::Recovery { answered: drive(2.0), step: RecoveryStep::default() }));
        assert_eq!((out.target_speed_mps, out.brake), (0.0, tracking.fault_brake));
        // Heading west, the same command passes.
        let _ = route(&mut w, UgvOutput::Pose { pose: Pose2::new(55.0, 30.0, std::f64::consts::PI), speed_mps: 2.0 });
        let out = actuator(route(&mut w, UgvOutput::Recovery { answered: drive(2.0), step: RecoveryStep::default() }));
        assert_eq!(out, drive(2.0));
    }

    #[test]
    fn an_unreachable_target_is_given_up_by_ordering_and_reported() {
        let mut w = wiring();
        let victim = Point2::new(30.0, 10.0);
        let plan =
            Plan { seq: 4, stamp_us: 0, status: PlanStatus::Unreachable, target: victim, goal: victim, poses: vec![] };
        let got = route(&mut w, UgvOutput::Plan(plan));
        assert!(got
            .iter()
            .any(|(e, d)| *e == Edge::Event
                && matches!(d, Delivery::Ordering(OrderingMsg::Unreachable(v)) if *v == victim)));
        assert!(got.iter().any(|(_, d)| matches!(d, Delivery::VictimUnreachable(v) if *v == victim)));
    }

    #[test]
    fn a_victim_reported_twice_reaches_ordering_once() {
        let mut w = wiring();
        let first = route(&mut w, UgvOutput::KnownVictims(vec![Point2::new(5.0, 5.0), Point2::new(5.3, 5.0)]));
        assert!(matches!(&first[..], [(Edge::Event, Delivery::Ordering(OrderingMsg::Victims(v)))] if v.len() == 1));
        assert!(route(&mut w, UgvOutput::KnownVictims(vec![Point2::new(5.0, 5.4)])).is_empty());
        assert_eq!(w.victims(), &[Point2::new(5.0, 5.0)]);
    }
}
