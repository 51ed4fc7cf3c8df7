//! The scout-tasking node handles inputs as the shell did: it keeps the latest plan, pose
//! and order, and a tick with a pose known sends the task when the tasker's rate allows.

use glide_messages::local::{Plan, PlanStatus};
use glide_messages::wire::ScoutTask;
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};
use glide_scout_tasking::node::{ScoutTaskingMsg, ScoutTaskingNode};
use glide_scout_tasking::ScoutTaskingConfig;

const T0_US: u64 = 100_000_000;

fn node() -> ScoutTaskingNode {
    ScoutTaskingNode::new(ScoutTaskingConfig::default(), VehicleId(1), 7, VehicleId(3))
}

fn straight() -> Plan {
    let poses = (0..=100).map(|k| Pose2::new(k as f64 * 0.5, 0.0, 0.0)).collect();
    Plan {
        seq: 1,
        stamp_us: 0,
        target: Point2::new(50.0, 0.0),
        goal: Point2::new(50.0, 0.0),
        status: PlanStatus::ReachesGoal,
        poses,
    }
}

fn handle(n: &mut ScoutTaskingNode, now_us: u64, msg: ScoutTaskingMsg) -> Vec<WireMessage> {
    let mut out = Vec::new();
    n.handle(now_us, msg, &mut |m| out.push(m));
    out
}

fn task(out: &[WireMessage]) -> &ScoutTask {
    let [WireMessage::ScoutTask(t)] = out else { panic!("one task: {out:?}") };
    t
}

#[test]
fn no_task_without_a_pose() {
    let mut n = node();
    assert!(handle(&mut n, T0_US, ScoutTaskingMsg::Plan(straight())).is_empty());
    assert!(handle(&mut n, T0_US, ScoutTaskingMsg::Order(Some(Point2::new(50.0, 0.0)), None)).is_empty());
    let period = n.period_us();
    for k in 0..20 {
        assert!(handle(&mut n, T0_US + k * period, ScoutTaskingMsg::Tick).is_empty());
    }
}

#[test]
fn the_first_due_tick_sends_a_task_and_the_rate_holds_the_next() {
    let mut n = node();
    let period = n.period_us();
    handle(&mut n, T0_US, ScoutTaskingMsg::Plan(straight()));
    assert!(handle(&mut n, T0_US, ScoutTaskingMsg::Pose(Pose2::new(5.0, 1.0, 0.0), 2.0)).is_empty());
    let out = handle(&mut n, T0_US, ScoutTaskingMsg::Tick);
    let t = task(&out);
    assert_eq!(
        (t.scout, t.meta.source, t.meta.boot_epoch, t.meta.seq, t.meta.stamp_us),
        (VehicleId(3), VehicleId(1), 7, 0, T0_US)
    );
    assert!(t.target.distance(Point2::new(20.0, 0.0)) < 1e-9, "{:?}", t.target);
    // 2 Hz: the three ticks within the next 0.5 s send nothing, the fourth sends.
    for k in 1..4 {
        assert!(handle(&mut n, T0_US + k * period, ScoutTaskingMsg::Tick).is_empty(), "tick {k}");
    }
    let out = handle(&mut n, T0_US + 4 * period, ScoutTaskingMsg::Tick);
    assert_eq!((task(&out).meta.seq, task(&out).meta.stamp_us), (1, T0_US + 500_000));
}

#[test]
fn the_tick_period_is_a_quarter_of_the_task_period() {
    let at = |rate_hz: f64| {
        ScoutTaskingNode::new(ScoutTaskingConfig { rate_hz, ..Default::default() }, VehicleId(1), 0, VehicleId(2))
    };
    assert_eq!(at(2.0).period_us(), 125_000);
    assert_eq!(at(3.0).period_us(), 83_333);
    assert_eq!(at(0.01).period_us(), 25_000_000);
}

#[test]
fn the_same_inputs_give_the_same_emissions() {
    let period = node().period_us();
    let mut inputs = vec![(T0_US, ScoutTaskingMsg::Tick), (T0_US, ScoutTaskingMsg::Plan(straight()))];
    for k in 1..100u64 {
        let now = T0_US + k * period;
        inputs.push((now, ScoutTaskingMsg::Pose(Pose2::new(k as f64 * 0.4, 0.2, 0.0), 1.6)));
        if k == 50 {
            inputs.push((now, ScoutTaskingMsg::Order(Some(Point2::new(50.0, 0.0)), Some(Point2::new(50.0, 30.0)))));
        }
        inputs.push((now, ScoutTaskingMsg::Tick));
    }
    let run = |inputs: &[(u64, ScoutTaskingMsg)]| {
        let mut n = node();
        let mut out = Vec::new();
        for (now, msg) in inputs {
            n.handle(*now, msg.clone(), &mut |m| out.push(m));
        }
        out
    };
    let (a, b) = (run(&inputs), run(&inputs));
    assert!(a.len() > 10, "{}", a.len());
    assert_eq!(a, b);
}
