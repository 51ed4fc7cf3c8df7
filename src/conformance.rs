//! Conformance of the two executors of the UGV's flow, with in-memory twins only. Scripted
//! inputs applied to the live actor tree under tokio's paused clock (each at an instant of
//! its own, so every mailbox has been emptied before the next) and to the lock-step executor
//! at the same instants give every core the same inputs, in the same order, at the same
//! times; and each core's live log of (time, input), replayed through the bare core,
//! reproduces the outputs the live core gave, bit for bit.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use glide_heartbeat::StateBoard;
use glide_mapping::LidarWindow;
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{Meta, ObstacleClass, ObstacleReport};
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};
use glide_roles::lockstep::{Flow, LockStep};
use glide_roles::ugv::{Delivery, UgvConfig, UgvFlow, UgvNode, UgvOutput};
use glide_roles::Edge;
use glide_runtime::clock::monotonic_us;
use glide_runtime::link::{InProcessHub, SharedLink};
use glide_runtime::supervisor::{Hardware, SafeStateSet, Strategy, SupervisionTree, SupervisorSpec};
use glide_scout_tasking::actor::ScoutTaskingMsg;
use glide_tracking::actor::TrackingMsg;

use glide_emergency_brake::{EmergencyBrakeNode, EmergencyBrakeOut};
use glide_mapping::node::MappingNode;
use glide_ordering::node::OrderingNode;
use glide_planner::core::PlannerCore;
use glide_recovery::node::{RecoveryNode, RecoveryOut};
use glide_tracking::node::{TrackingNode, TrackingOut};

use crate::config::VehicleConfig;
use crate::ugv::Tapped;

/// What the live tree's wiring saw: every input delivered and every output routed, with the
/// vehicle clock's time.
#[derive(Default)]
struct Traffic {
    inputs: Vec<(u64, Delivery)>,
    outputs: Vec<(u64, UgvOutput)>,
}

/// The replayed outputs are the live ones, and there are some.
fn same(replayed: &[String], live: Vec<String>, core: &str) {
    assert!(!live.is_empty(), "{core} gave no outputs live");
    assert_eq!(replayed, live, "{core}: the bare core's outputs from the live inputs");
}

/// Replay each core's live inputs (and, for tracking, its ticks every period from `t0`)
/// through a fresh core and compare what it gives with what the live core gave.
fn replay_reproduces_the_live_outputs(traffic: &Traffic, cores: &UgvConfig, t0: u64, end: u64) {
    let live_of = |keep: &dyn Fn(&UgvOutput) -> bool| -> Vec<String> {
        traffic.outputs.iter().filter(|(t, o)| *t <= end && keep(o)).map(|(t, o)| format!("{:?}", (t, o))).collect()
    };
    let inputs = |node: UgvNode| traffic.inputs.iter().filter(move |(t, d)| *t <= end && UgvNode::of(d) == node);
    let mut replayed = Vec::new();

    let mut mapping = MappingNode::new(cores.mapping.clone(), &cores.ugv);
    for (t, d) in inputs(UgvNode::Mapping) {
        let Delivery::Mapping(m) = d.clone() else { unreachable!() };
        let _ = mapping.handle(*t, m, &mut |g| replayed.push(format!("{:?}", (t, UgvOutput::Grid(g)))));
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Grid(_))), "mapping");

    replayed.clear();
    let mut planner = PlannerCore::new(cores.planner.clone(), &cores.ugv);
    for (seq, (t, d)) in (1..).zip(inputs(UgvNode::Planner)) {
        let Delivery::Planner(input) = d.clone() else { unreachable!() };
        if let Some(plan) = planner.on(input, seq, *t) {
            replayed.push(format!("{:?}", (t, UgvOutput::Plan(plan))));
        }
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Plan(_))), "planner");

    replayed.clear();
    let mut ordering = OrderingNode::new(cores.ordering.clone(), &cores.ugv);
    for (t, d) in inputs(UgvNode::Ordering) {
        let Delivery::Ordering(m) = d.clone() else { unreachable!() };
        ordering.handle(*t, m, &mut |o| replayed.push(format!("{:?}", (t, UgvOutput::Order(o)))));
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Order(_))), "ordering");

    replayed.clear();
    let mut tracking = TrackingNode::new(cores.tracking.clone(), &cores.ugv);
    let period = tracking.period_us();
    let ticks = (1..).map(|k| (t0 + k * period, Delivery::Tracking(TrackingMsg::Tick))).take_while(|(t, _)| *t <= end);
    // At one instant the tick comes first: what it causes reaches tracking after it.
    let mut events: Vec<(u64, Delivery)> = ticks.collect();
    events.extend(inputs(UgvNode::Tracking).cloned());
    events.sort_by_key(|(t, _)| *t);
    for (t, d) in events {
        let Delivery::Tracking(m) = d else { unreachable!() };
        tracking.handle(t, m, &mut |o| {
            let out = match o {
                TrackingOut::Command(c) => UgvOutput::Command(c),
                TrackingOut::Arrival(a) => UgvOutput::Arrival(a),
            };
            replayed.push(format!("{:?}", (t, out)));
        });
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Command(_) | UgvOutput::Arrival(_))), "tracking");

    replayed.clear();
    let mut recovery = RecoveryNode::new(cores.recovery.clone(), &cores.ugv, VehicleId(1), 1);
    for (t, d) in inputs(UgvNode::Recovery) {
        let Delivery::Recovery(m) = d.clone() else { unreachable!() };
        recovery.handle(*t, m, &mut |o| {
            if let RecoveryOut::Step { answered, step } = o {
                replayed.push(format!("{:?}", (t, UgvOutput::Recovery { answered, step })));
            }
        });
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Recovery { .. })), "recovery");

    replayed.clear();
    let mut brake = EmergencyBrakeNode::new(cores.emergency_brake.clone(), &cores.ugv);
    for (t, d) in inputs(UgvNode::EmergencyBrake) {
        let Delivery::EmergencyBrake(m) = d.clone() else { unreachable!() };
        let _ = brake.handle(*t, m, &mut |o| {
            if let EmergencyBrakeOut::Command(c) = o {
                replayed.push(format!("{:?}", (t, UgvOutput::Actuator(c))));
            }
        });
    }
    same(&replayed, live_of(&|o| matches!(o, UgvOutput::Actuator(_))), "emergency brake");
}

/// One core's input: when, to which node, what.
type Entry = (u64, UgvNode, String);

/// Deliveries that do not go through the wiring in the live tree: the cores' own timer ticks
/// and the fleet link (the shells send on it themselves).
fn compared(node: UgvNode, d: &Delivery) -> bool {
    !matches!(d, Delivery::Tracking(TrackingMsg::Tick) | Delivery::ScoutTasking(ScoutTaskingMsg::Tick))
        && node != UgvNode::Link
}

/// The UGV's flow, logging every delivery it handles.
struct Recording {
    flow: UgvFlow,
    log: Vec<Entry>,
}

impl Flow for Recording {
    type Delivery = Delivery;
    type Output = UgvOutput;
    fn node_count(&self) -> usize {
        self.flow.node_count()
    }
    fn node_of(&self, d: &Delivery) -> usize {
        self.flow.node_of(d)
    }
    fn route(&mut self, out: UgvOutput, deliver: &mut dyn FnMut(Edge, Delivery)) {
        self.flow.route(out, deliver);
    }
    fn handle(&mut self, now_us: u64, d: Delivery, emit: &mut dyn FnMut(UgvOutput)) {
        let node = UgvNode::of(&d);
        if compared(node, &d) {
            self.log.push((now_us, node, format!("{d:?}")));
        }
        self.flow.handle(now_us, d, emit);
    }
}

fn lidar(at: Point2) -> LidarWindow {
    let g = GridGeometry { origin: Point2::new(at.x - 5.0, at.y - 5.0), resolution_m: 0.5, width: 20, height: 20 };
    let mut w = LidarWindow::new(g);
    for y in 0..20 {
        for x in 0..20 {
            let c = w.geometry.center_of(x, y);
            let wall = (30.0..31.0).contains(&c.x) && (-3.0..3.0).contains(&c.y);
            w.set(x, y, if wall { CellState::Occupied } else { CellState::Free });
        }
    }
    w
}

/// The script: a victim, the LiDAR and the pose at 10 Hz while the vehicle moves 2 m and
/// then stands still whatever is commanded (a forced immobilisation), an obstacle report.
fn script() -> Vec<(u64, UgvOutput)> {
    // Whole milliseconds (tokio's timers' resolution), never on a tick of the 25 ms or
    // 125 ms clocks.
    let mut s = vec![(1_000, UgvOutput::KnownVictims(vec![Point2::new(60.0, 0.0)]))];
    for k in 0..120u64 {
        let x = (0.1 * k as f64).min(2.0);
        let at = Point2::new(x, 0.0);
        s.push((52_000 + 100_000 * k, UgvOutput::Lidar(lidar(at))));
        s.push((57_000 + 100_000 * k, UgvOutput::Pose { pose: Pose2::new(x, 0.0, 0.0), speed_mps: 0.0 }));
    }
    let meta = Meta { source: VehicleId(3), boot_epoch: 1, seq: 1, stamp_us: 0 };
    let square = vec![Point2::new(40.0, 5.0), Point2::new(42.0, 5.0), Point2::new(42.0, 7.0), Point2::new(40.0, 7.0)];
    let report = ObstacleReport { meta, footprint: square, class: ObstacleClass::Vehicle, confidence: 1.0 };
    s.push((2_511_000, UgvOutput::Fleet(WireMessage::ObstacleReport(report))));
    s.sort_by_key(|(t, _)| *t);
    s
}

fn by_node(log: &[Entry], node: UgvNode) -> Vec<&Entry> {
    log.iter().filter(|e| e.1 == node).collect()
}

#[tokio::test(start_paused = true)]
async fn live_and_lock_step_give_every_core_the_same_inputs() {
    let prefix = format!("glide/conformance-{}/ugv", std::process::id());
    // Tracking at 40 Hz: a whole-millisecond period, as tokio's timers keep it exactly.
    let cfg = VehicleConfig::parse(&format!(
        "[vehicle]\nname = \"ugv\"\n[tracking]\nrate_hz = 40.0\n[shm]\nprefix = \"{prefix}\"\n"
    ))
    .unwrap();
    let hub = InProcessHub::new();
    let link: SharedLink = Arc::new(hub.endpoint(VehicleId(1)));
    let parts = crate::ugv::children_with(&cfg, link, Hardware::Simulated, 1, StateBoard::new(), false, None).unwrap();
    let live: Arc<Mutex<Vec<Entry>>> = Arc::default();
    let traffic: Arc<Mutex<Traffic>> = Arc::default();
    let (tap, tapped) = (live.clone(), traffic.clone());
    parts.peers.tap(Arc::new(move |t| {
        let now = monotonic_us();
        match t {
            Tapped::Delivery(d) => {
                let node = UgvNode::of(d);
                if compared(node, d) {
                    tap.lock().unwrap().push((now, node, format!("{d:?}")));
                }
                tapped.lock().unwrap().inputs.push((now, d.clone()));
            }
            Tapped::Output(o) => tapped.lock().unwrap().outputs.push((now, o.clone())),
        }
    }));
    let mut spec = SupervisorSpec::new(Strategy::OneForOne);
    for child in parts.children {
        spec = spec.child(child);
    }
    let tree = SupervisionTree::new("ugv", spec, Arc::new(SafeStateSet::new(Vec::new())), Hardware::Simulated).unwrap();
    parts.peers.bind(tree.registry()).unwrap();
    tree.start().await.unwrap();
    let t0 = monotonic_us();

    let cores = cfg.ugv_cores();
    let flow = UgvFlow::new(&cores, VehicleId(1), 1, Some(VehicleId(3)), cfg.area());
    let (tracking_us, tasking_us) = (flow.tracking_period_us(), flow.scout_tasking_period_us().unwrap());
    let mut ex = LockStep::new(Recording { flow, log: Vec::new() });
    let script = script();
    let end = t0 + script.last().unwrap().0 + 200_000;
    // The lock-step executor: the scripted outputs and both cores' ticks (every period from
    // the start, as the shells' timers), in time order.
    let mut events: Vec<(u64, Option<UgvOutput>, Option<Delivery>)> =
        script.iter().map(|(t, o)| (t0 + t, Some(o.clone()), None)).collect();
    events.extend(
        (1..)
            .map(|k| t0 + k * tracking_us)
            .take_while(|t| *t <= end)
            .map(|t| (t, None, Some(Delivery::Tracking(TrackingMsg::Tick)))),
    );
    events.extend(
        (1..)
            .map(|k| t0 + k * tasking_us)
            .take_while(|t| *t <= end)
            .map(|t| (t, None, Some(Delivery::ScoutTasking(ScoutTaskingMsg::Tick)))),
    );
    events.sort_by_key(|e| e.0);
    for (t, out, tick) in events {
        ex.advance(t);
        if let Some(o) = out {
            ex.inject(100, o);
        }
        if let Some(d) = tick {
            ex.deliver(103, d);
        }
        ex.settle().unwrap();
    }
    // The live tree: each scripted output at its instant; the ticks come from the shells.
    for (offset_us, out) in script {
        let now = monotonic_us();
        assert!(t0 + offset_us >= now, "the live tree ran late: {now} us past {}", t0 + offset_us);
        tokio::time::sleep(Duration::from_micros(t0 + offset_us - now)).await;
        assert_eq!(monotonic_us(), t0 + offset_us, "woken at the scripted instant");
        parts.peers.emit(out);
    }
    tokio::time::sleep(Duration::from_micros(end - monotonic_us())).await;
    tree.shutdown().await.unwrap();

    let live = live.lock().unwrap().clone();
    let lock_step = &ex.flow().log;
    let live: Vec<Entry> = live.into_iter().filter(|e| e.0 <= end).collect();
    for node in UgvNode::ALL {
        let (a, b) = (by_node(&live, node), by_node(lock_step, node));
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert!(
            a.len() == b.len() && first.is_none(),
            "{node:?}: live {} inputs, lock-step {}; first difference at {first:?}:\n live {:?}\n lock {:?}",
            a.len(),
            b.len(),
            first.and_then(|i| a.get(i)).map(|e| (e.0 - t0, &e.2[..e.2.len().min(300)])),
            first.and_then(|i| b.get(i)).map(|e| (e.0 - t0, &e.2[..e.2.len().min(300)])),
        );
    }
    let traffic = traffic.lock().unwrap();
    replay_reproduces_the_live_outputs(&traffic, &cores, t0, end);
    let count = |n: UgvNode| by_node(lock_step, n).len();
    assert!(count(UgvNode::Planner) > 20 && count(UgvNode::DriveByWire) > 100, "the flow ran");
    assert!(lock_step.iter().any(|e| e.2.contains("Blocked")), "the forced immobilisation reached mapping");
}
