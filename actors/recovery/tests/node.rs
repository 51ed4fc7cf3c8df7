//! The recovery node handles inputs as the shell did: every tracking command is answered
//! with a step naming it, and the request comes out once, before its step, for the link.

use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::wire::RecoveryReason;
use glide_messages::{Pose2, VehicleId, WireMessage};
use glide_params::UgvParams;
use glide_recovery::node::{RecoveryMsg, RecoveryNode, RecoveryOut};
use glide_recovery::{RecoveryConfig, RecoveryWatchdog};

const T0_US: u64 = 100_000_000;
const DT_US: u64 = 100_000;

fn node() -> RecoveryNode {
    RecoveryNode::new(RecoveryConfig::default(), &UgvParams::default(), VehicleId(2), 42)
}

fn drive(now_us: u64) -> ControlCommand {
    ControlCommand { stamp_us: now_us, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 }
}

fn handle(n: &mut RecoveryNode, now_us: u64, msg: RecoveryMsg) -> Vec<RecoveryOut> {
    let mut out = Vec::new();
    n.handle(now_us, msg, &mut |o| out.push(o));
    out
}

#[test]
fn pose_plan_status_and_clearance_emit_nothing() {
    let mut n = node();
    assert!(handle(&mut n, T0_US, RecoveryMsg::Pose(Pose2::new(1.0, 2.0, 0.0))).is_empty());
    assert!(handle(&mut n, T0_US, RecoveryMsg::PlanStatus(PlanStatus::NoPath)).is_empty());
    assert!(handle(&mut n, T0_US, RecoveryMsg::Clearance { ahead_m: 3.0, behind_m: 1.0 }).is_empty());
}

#[test]
fn every_command_is_answered_with_a_step_naming_it() {
    let mut n = node();
    let stop = ControlCommand::stop(0, 0.5);
    // Without a pose, then with one; motion, stops and a non-finite command alike.
    for k in 0..40u64 {
        let now = T0_US + k * DT_US;
        if k == 10 {
            handle(&mut n, now, RecoveryMsg::Pose(Pose2::new(k as f64, 0.0, 0.0)));
        }
        let cmd = match k % 3 {
            0 => drive(now),
            1 => stop,
            _ => ControlCommand { target_speed_mps: f64::NAN, ..drive(now) },
        };
        let out = handle(&mut n, now, RecoveryMsg::Command(cmd));
        let [RecoveryOut::Step { answered, ref step }] = out[..] else { panic!("one step: {out:?}") };
        let same_nan = cmd.target_speed_mps.is_nan()
            && answered.target_speed_mps.is_nan()
            && ControlCommand { target_speed_mps: 0.0, ..answered } == ControlCommand { target_speed_mps: 0.0, ..cmd };
        assert!(answered == cmd || same_nan, "{answered:?} answers {cmd:?}");
        assert!(step.request.is_none());
    }
}

#[test]
fn a_stuck_vehicle_asks_once_then_recovers_locally() {
    let mut n = node();
    handle(&mut n, T0_US, RecoveryMsg::Pose(Pose2::new(10.0, 10.0, 0.0)));
    let mut out = Vec::new();
    let mut answered = 0;
    let mut recovering_at_request = None;
    // 20 s against a pose that never changes: detection, stop, back-off (timed out), replan,
    // and a second detection that is not re-armed for another request.
    for k in 0..200u64 {
        let now = T0_US + k * DT_US;
        let before = out.len();
        n.handle(now, RecoveryMsg::Command(drive(now)), &mut |o| out.push(o));
        answered += 1;
        if out[before..].iter().any(|o| matches!(o, RecoveryOut::Request(_))) {
            assert!(recovering_at_request.is_none(), "a second request");
            recovering_at_request = Some(n.recovering());
        }
    }
    assert_eq!(recovering_at_request, Some(true), "one request, and recovery owns the vehicle");
    let requests: Vec<usize> =
        out.iter().enumerate().filter(|(_, o)| matches!(o, RecoveryOut::Request(_))).map(|(i, _)| i).collect();
    assert_eq!(requests.len(), 1, "exactly one request");
    let RecoveryOut::Request(WireMessage::RecoveryRequest(r)) = &out[requests[0]] else { panic!("a RecoveryRequest") };
    assert_eq!(
        (r.reason, r.meta.source, r.meta.boot_epoch, r.meta.seq),
        (RecoveryReason::Immobilised, VehicleId(2), 42, 0)
    );
    // The request comes right before the step it was taken from: a stop, with the blocking area.
    let RecoveryOut::Step { step, .. } = &out[requests[0] + 1] else { panic!("the step after the request") };
    assert!(step.command.is_some_and(|c| c.target_speed_mps == 0.0) && step.blocked.is_some());
    assert_eq!(r.meta.stamp_us, step.command.unwrap().stamp_us);

    let steps: Vec<_> = out
        .iter()
        .filter_map(|o| match o {
            RecoveryOut::Step { answered, step } => Some((answered, step)),
            RecoveryOut::Request(_) => None,
        })
        .collect();
    assert_eq!(steps.len(), answered, "every command is answered");
    assert!(steps.iter().all(|(_, s)| s.request.is_none()), "the request is taken out of the step");
    let local = steps.iter().filter(|(_, s)| s.command.is_some()).count();
    assert!(local > 10, "local recovery steps follow: {local}");
    assert!(steps.iter().any(|(_, s)| s.command.is_some_and(|c| c.target_speed_mps < 0.0)), "it backs off");
    assert!(steps.iter().any(|(_, s)| s.replan), "and asks for a replan");
}

#[test]
fn each_command_is_the_watchdog_step_on_the_latest_pose() {
    let (cfg, ugv) = (RecoveryConfig::default(), UgvParams::default());
    let mut n = RecoveryNode::new(cfg.clone(), &ugv, VehicleId(2), 42);
    let mut w = RecoveryWatchdog::new(cfg, &ugv, VehicleId(2), 42);
    let pose = Pose2::new(3.0, 4.0, 0.5);
    handle(&mut n, T0_US, RecoveryMsg::Pose(pose));
    for k in 0..120u64 {
        let now = T0_US + k * DT_US;
        let cmd = drive(now);
        let mut expected = w.step(now as f64 / 1e6, pose, &cmd);
        let mut want = Vec::new();
        if let Some(r) = expected.request.take() {
            want.push(RecoveryOut::Request(r));
        }
        want.push(RecoveryOut::Step { answered: cmd, step: expected });
        assert_eq!(handle(&mut n, now, RecoveryMsg::Command(cmd)), want);
        assert_eq!(n.recovering(), w.recovering());
    }
}

#[test]
fn the_same_inputs_give_the_same_emissions() {
    let mut inputs = vec![(T0_US, RecoveryMsg::Command(drive(T0_US)))];
    for k in 1..300u64 {
        let now = T0_US + k * DT_US;
        // Stuck for a while, then free, then a planner with no path while standing.
        let x = if k < 100 { 0.0 } else { ((k - 100) as f64 * 0.1).min(10.0) };
        inputs.push((now, RecoveryMsg::Pose(Pose2::new(x, 0.0, 0.0))));
        inputs.push((now, RecoveryMsg::Clearance { ahead_m: 5.0, behind_m: 0.5 + k as f64 * 0.01 }));
        if k == 220 {
            inputs.push((now, RecoveryMsg::PlanStatus(PlanStatus::NoPath)));
        }
        let cmd = if k < 200 { drive(now) } else { ControlCommand::stop(now, 0.3) };
        inputs.push((now, RecoveryMsg::Command(cmd)));
    }
    let run = |inputs: &[(u64, RecoveryMsg)]| {
        let mut n = node();
        let mut out = Vec::new();
        for (now, msg) in inputs {
            n.handle(*now, msg.clone(), &mut |o| out.push(o));
        }
        out
    };
    let (a, b) = (run(&inputs), run(&inputs));
    assert!(a.iter().filter(|o| matches!(o, RecoveryOut::Request(_))).count() >= 2, "both kinds of recovery ran");
    assert_eq!(a, b);
}
