//! The tracking node handles inputs as the shell did: it keeps the latest plan and pose,
//! and each tick is one controller step (a command, then an arrival when there is one).

use glide_messages::local::{Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;
use glide_tracking::node::{TrackingMsg, TrackingNode, TrackingOut};
use glide_tracking::{TrackingConfig, TrackingController};

const T0_US: u64 = 100_000_000;

fn node() -> TrackingNode {
    TrackingNode::new(TrackingConfig::default(), &UgvParams::default())
}

fn straight(seq: u64) -> Plan {
    let poses = (0..=100).map(|k| Pose2::new(k as f64 * 0.5, 0.0, 0.0)).collect();
    Plan {
        seq,
        stamp_us: 0,
        target: Point2::new(50.0, 0.0),
        goal: Point2::new(50.0, 0.0),
        status: PlanStatus::ReachesGoal,
        poses,
    }
}

fn handle(n: &mut TrackingNode, now_us: u64, msg: TrackingMsg) -> Vec<TrackingOut> {
    let mut out = Vec::new();
    n.handle(now_us, msg, &mut |o| out.push(o));
    out
}

#[test]
fn a_tick_without_a_pose_brakes() {
    let mut n = node();
    let period = n.period_us();
    for k in 0..5 {
        let out = handle(&mut n, T0_US + k * period, TrackingMsg::Tick);
        let [TrackingOut::Command(c)] = out[..] else { panic!("one command: {out:?}") };
        assert_eq!(c.target_speed_mps, 0.0);
        assert!(c.brake > 0.0, "{c:?}");
        assert!(c.is_finite());
    }
}

#[test]
fn plan_and_pose_only_update_the_inputs() {
    let mut n = node();
    assert!(handle(&mut n, T0_US, TrackingMsg::Plan(straight(1))).is_empty());
    assert!(handle(&mut n, T0_US, TrackingMsg::Pose(Pose2::new(0.0, 0.0, 0.0), 0.0)).is_empty());
}

#[test]
fn plan_pose_and_ticks_drive_and_the_goal_is_one_arrival() {
    let mut n = node();
    let period = n.period_us();
    handle(&mut n, T0_US, TrackingMsg::Plan(straight(1)));
    handle(&mut n, T0_US, TrackingMsg::Pose(Pose2::new(0.0, 0.0, 0.0), 0.0));
    let mut now = T0_US;
    let mut moving = None;
    for _ in 0..100 {
        let out = handle(&mut n, now, TrackingMsg::Tick);
        let [TrackingOut::Command(c)] = out[..] else { panic!("one command: {out:?}") };
        if c.target_speed_mps > 0.0 {
            moving = Some(c);
            break;
        }
        now += period;
    }
    let c = moving.expect("told to move");
    assert!(c.is_finite() && c.target_speed_mps <= 2.0, "{c:?}");
    assert_eq!(c.stamp_us, now);

    // At the goal: the command first, then the arrival, once.
    handle(&mut n, now, TrackingMsg::Pose(Pose2::new(49.5, 0.0, 0.0), 0.5));
    now += period;
    let out = handle(&mut n, now, TrackingMsg::Tick);
    let [TrackingOut::Command(stop), TrackingOut::Arrival(a)] = out[..] else { panic!("command, arrival: {out:?}") };
    assert_eq!(stop.target_speed_mps, 0.0);
    assert_eq!((a.plan_seq, a.victim), (1, Point2::new(50.0, 0.0)));
    assert_eq!(a.at_s, now as f64 / 1e6);
    for _ in 0..10 {
        now += period;
        let out = handle(&mut n, now, TrackingMsg::Tick);
        assert!(matches!(out[..], [TrackingOut::Command(c)] if c.target_speed_mps == 0.0), "{out:?}");
    }
}

#[test]
fn each_tick_is_the_controller_step_on_the_latest_inputs() {
    let (cfg, ugv) = (TrackingConfig::default(), UgvParams::default());
    let mut n = TrackingNode::new(cfg.clone(), &ugv);
    let mut c = TrackingController::new(cfg, &ugv);
    let plan = straight(3);
    handle(&mut n, T0_US, TrackingMsg::Plan(plan.clone()));
    for k in 0..50u64 {
        let now = T0_US + k * 33_333;
        let pose = Pose2::new(k as f64 * 0.05, 0.1, 0.01);
        handle(&mut n, now, TrackingMsg::Pose(pose, 1.5));
        let out = handle(&mut n, now, TrackingMsg::Tick);
        let expected = c.step(now as f64 / 1e6, pose, 1.5, Some(&plan));
        assert_eq!(out, vec![TrackingOut::Command(expected)]);
    }
}

#[test]
fn the_period_is_the_rate_in_whole_microseconds() {
    let at = |rate_hz: f64| TrackingNode::new(TrackingConfig { rate_hz, ..Default::default() }, &UgvParams::default());
    assert_eq!(at(30.0).period_us(), 33_333);
    assert_eq!(at(100.0).period_us(), 10_000);
    assert_eq!(at(3.0).period_us(), 333_333);
    assert_eq!(at(1.5e6).period_us(), 1, "rounded");
    assert_eq!(at(1e9).period_us(), 1, "at least 1");
}

#[test]
fn the_same_inputs_give_the_same_emissions() {
    let period = node().period_us();
    let mut inputs = vec![(T0_US, TrackingMsg::Tick), (T0_US, TrackingMsg::Plan(straight(1)))];
    for k in 1..200u64 {
        let now = T0_US + k * period;
        let x = (k as f64 * 0.3).min(49.8);
        inputs.push((now, TrackingMsg::Pose(Pose2::new(x, 0.05 * (k as f64 * 0.1).sin(), 0.0), 1.8)));
        inputs.push((now, TrackingMsg::Tick));
        if k == 120 {
            inputs.push((now, TrackingMsg::Plan(straight(2))));
        }
    }
    let run = |inputs: &[(u64, TrackingMsg)]| {
        let mut n = node();
        let mut out = Vec::new();
        for (now, msg) in inputs {
            n.handle(*now, msg.clone(), &mut |o| out.push(o));
        }
        out
    };
    let (a, b) = (run(&inputs), run(&inputs));
    assert!(a.iter().any(|o| matches!(o, TrackingOut::Arrival(_))), "the run reaches the goal");
    assert_eq!(a, b);
}
