//! A planner stuck at `NoPath` next to a standing vehicle yields one request, a straight
//! back-off in reverse and a replan, a bounded number of times; a path or motion yields none.

use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::wire::RecoveryReason;
use glide_messages::{Pose2, VehicleId, WireMessage};
use glide_params::UgvParams;
use glide_recovery::{RecoveryConfig, RecoveryPhase, RecoveryStep, RecoveryWatchdog};

const DT: f64 = 0.1;

/// What the tracking controller commands without a path: stand still, braked.
fn hold(now: f64) -> ControlCommand {
    ControlCommand::stop((now * 1e6) as u64, 0.3)
}

/// Run over `seconds`; the vehicle obeys recovery commands exactly, otherwise moves at
/// `speed_mps` (tracking commanding `speed_mps`, or holding when 0).
fn run(w: &mut RecoveryWatchdog, t0: f64, seconds: f64, pose: &mut Pose2, speed_mps: f64) -> Vec<(f64, RecoveryStep)> {
    let mut out = Vec::new();
    for k in 0..(seconds / DT).round() as usize {
        let now = t0 + k as f64 * DT;
        let tracking = if speed_mps == 0.0 {
            hold(now)
        } else {
            ControlCommand {
                stamp_us: (now * 1e6) as u64,
                target_speed_mps: speed_mps,
                road_wheel_angle_rad: 0.0,
                brake: 0.0,
            }
        };
        let step = w.step(now, *pose, &tracking);
        let v = step.command.map_or(speed_mps, |c| c.target_speed_mps);
        pose.x += v * pose.heading_rad.cos() * DT;
        pose.y += v * pose.heading_rad.sin() * DT;
        out.push((now, step));
    }
    out
}

fn no_path_requests(steps: &[(f64, RecoveryStep)]) -> usize {
    steps
        .iter()
        .filter(
            |(_, s)| matches!(&s.request, Some(WireMessage::RecoveryRequest(r)) if r.reason == RecoveryReason::NoPath),
        )
        .count()
}

#[test]
fn a_no_path_episode_yields_one_request_a_straight_reverse_back_off_and_a_replan() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 7);
    w.plan_status(PlanStatus::NoPath);
    let mut pose = Pose2::new(20.0, 5.0, std::f64::consts::FRAC_PI_2);
    let steps = run(&mut w, 50.0, 25.0, &mut pose, 0.0);

    let (t_req, first) = steps.iter().find(|(_, s)| s.request.is_some()).expect("a request");
    let Some(WireMessage::RecoveryRequest(r)) = &first.request else { panic!("a RecoveryRequest") };
    assert_eq!((r.reason, r.meta.source, r.meta.boot_epoch), (RecoveryReason::NoPath, VehicleId(1), 7));
    assert!((t_req - 50.0 - cfg.no_path_s).abs() < DT + 1e-9, "after no_path_s: {t_req}");
    assert_eq!(no_path_requests(&steps), 1, "one request per episode");
    assert!(steps.iter().all(|(_, s)| s.blocked.is_none()), "nothing is marked occupied for no path");

    let after: Vec<&RecoveryStep> = steps.iter().filter(|(t, _)| t >= t_req).map(|(_, s)| s).collect();
    let c0 = after[0].command.expect("recovery owns the vehicle");
    assert_eq!(c0.target_speed_mps, 0.0);
    assert!(c0.brake >= cfg.stop_brake);
    let reverse: Vec<ControlCommand> =
        after.iter().filter_map(|s| s.command).filter(|c| c.target_speed_mps < 0.0).collect();
    assert!(!reverse.is_empty(), "backs off");
    let limit = cfg.back_off_speed_mps.min(ugv.max_reverse_speed_mps);
    assert!(reverse.iter().all(|c| c.target_speed_mps >= -limit - 1e-12 && c.road_wheel_angle_rad == 0.0));
    assert!(reverse.iter().all(|c| c.brake == 0.0));
    let first_replan = after.iter().position(|s| s.replan).expect("a replan");
    let backed = 5.0 - pose.y.min(5.0);
    assert!(backed >= cfg.no_path_back_off_m - 0.1, "backed off straight south {backed} m: {pose:?}");
    assert!(first_replan as f64 * DT >= cfg.stop_hold_s + cfg.no_path_back_off_m / limit - DT - 1e-9);
    assert!((pose.x - 20.0).abs() < 1e-9, "straight: {pose:?}");
}

#[test]
fn attempts_are_bounded_and_then_the_no_path_stands() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    // The replan keeps finding no path: each attempt ~ 2 + 1 + 6 s; 120 s is plenty.
    let steps = run(&mut w, 0.0, 120.0, &mut pose, 0.0);
    assert_eq!(steps.iter().filter(|(_, s)| s.replan).count(), cfg.max_no_path_attempts as usize);
    assert_eq!(no_path_requests(&steps), 1, "still one request in the episode");
    assert_eq!(w.no_path_attempts(), cfg.max_no_path_attempts);
    assert_eq!(w.phase(), RecoveryPhase::Monitoring);
    let last = steps.iter().rev().position(|(_, s)| s.command.is_some()).expect("some recovery");
    assert!(last as f64 * DT > 30.0, "then it gives up: tracking's hold stands");

    // Driving on under a plan re-arms: a new episode asks again.
    w.plan_status(PlanStatus::ReachesGoal);
    let _ = run(&mut w, 120.0, 10.0, &mut pose, 1.0);
    assert_eq!(w.no_path_attempts(), 0);
    w.plan_status(PlanStatus::NoPath);
    let again = run(&mut w, 130.0, 5.0, &mut pose, 0.0);
    assert_eq!(no_path_requests(&again), 1);
}

#[test]
fn no_trigger_while_a_path_exists_or_while_moving() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams::default();
    // A path, standing still (waiting at a victim, say): nothing.
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::ReachesGoal);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let steps = run(&mut w, 0.0, 20.0, &mut pose, 0.0);
    assert!(steps.iter().all(|(_, s)| *s == RecoveryStep::default()));

    // No path, but still rolling under a (stale) command: the clock never completes.
    w.plan_status(PlanStatus::NoPath);
    let steps = run(&mut w, 20.0, 20.0, &mut pose, 0.5);
    assert!(steps.iter().all(|(_, s)| *s == RecoveryStep::default()), "moving");

    // No path, coasting slowly with no motion commanded: it moves more than
    // no_path_stationary_m within no_path_s, so no trigger either.
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    let mut steps = Vec::new();
    for k in 0..200 {
        let now = k as f64 * DT;
        steps.push(w.step(now, Pose2::new(0.3 * now, 0.0, 0.0), &hold(now)));
    }
    assert!(steps.iter().all(|s| *s == RecoveryStep::default()), "not stationary");

    // A path turns up before no_path_s: nothing.
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let _ = run(&mut w, 0.0, cfg.no_path_s - 0.5, &mut pose, 0.0);
    w.plan_status(PlanStatus::ReachesProxyGoal);
    let steps = run(&mut w, cfg.no_path_s - 0.5, 10.0, &mut pose, 0.0);
    assert!(steps.iter().all(|(_, s)| *s == RecoveryStep::default()));
}

#[test]
fn without_reverse_a_no_path_recovery_stops_and_replans_only() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams { max_reverse_speed_mps: 0.0, ..UgvParams::default() };
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let steps = run(&mut w, 0.0, 8.0, &mut pose, 0.0);
    assert!(steps.iter().filter_map(|(_, s)| s.command).all(|c| c.target_speed_mps == 0.0));
    assert!(steps.iter().any(|(_, s)| s.replan));
    assert_eq!(pose, Pose2::new(0.0, 0.0, 0.0));
}

#[test]
fn backing_off_stops_short_of_what_the_map_knows_behind() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    // Something 1.0 m behind the rear bumper at x = -1.0 (the pose starts at x = 0).
    let wall_m = 1.0;
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let mut replanned = false;
    for k in 0..300 {
        let now = k as f64 * DT;
        w.set_clearance(f64::INFINITY, wall_m + pose.x);
        let step = w.step(now, pose, &hold(now));
        pose.x += step.command.map_or(0.0, |c| c.target_speed_mps) * DT;
        replanned |= step.replan;
        if replanned {
            break;
        }
    }
    assert!(replanned, "the recovery ends with a replan");
    assert!(pose.x < -0.5, "it did back off: {pose:?}");
    assert!(wall_m + pose.x >= cfg.min_back_off_clearance_m - 0.05 - 1e-9, "short of the wall: {pose:?}");

    // No room at all: no reverse command, straight to the replan.
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
    w.plan_status(PlanStatus::NoPath);
    let mut any_reverse = false;
    for k in 0..100 {
        let now = k as f64 * DT;
        w.set_clearance(5.0, f64::NAN);
        let step = w.step(now, Pose2::new(0.0, 0.0, 0.0), &hold(now));
        any_reverse |= step.command.is_some_and(|c| c.target_speed_mps < 0.0);
    }
    assert!(!any_reverse);
}

mod invariants {
    use super::*;
    use proptest::prelude::*;

    fn status(k: u8) -> PlanStatus {
        match k % 4 {
            0 => PlanStatus::NoPath,
            1 => PlanStatus::ReachesGoal,
            2 => PlanStatus::ReachesProxyGoal,
            _ => PlanStatus::Idle,
        }
    }

    proptest! {
        /// Whatever the plan statuses, clearances and small pose noise: every recovery command
        /// is within the vehicle's limits and straight while moving, and a vehicle that never
        /// drives under tracking sends at most one no-path request and at most
        /// `max_no_path_attempts` no-path replans.
        #[test]
        fn recovery_commands_stay_in_limits_and_no_path_requests_stay_single(
            events in proptest::collection::vec((0u8..8, -0.05f64..0.05, 0.0f64..6.0), 1..60),
            reverse_mps in 0.0f64..2.0,
        ) {
            let cfg = RecoveryConfig::default();
            let ugv = UgvParams { max_reverse_speed_mps: reverse_mps, ..UgvParams::default() };
            let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(1), 1);
            let mut pose = Pose2::new(0.0, 0.0, 0.3);
            let (mut requests, mut replans, mut now) = (0, 0, 0.0);
            for (k, noise, clearance) in events {
                // Mostly NoPath, so that episodes happen.
                w.plan_status(if k < 5 { PlanStatus::NoPath } else { status(k) });
                w.set_clearance(clearance, clearance);
                for _ in 0..40 {
                    let step = w.step(now, Pose2::new(pose.x + noise, pose.y, pose.heading_rad), &hold(now));
                    if let Some(c) = step.command {
                        prop_assert!(c.target_speed_mps >= -ugv.max_reverse_speed_mps - 1e-12);
                        prop_assert!(c.target_speed_mps <= ugv.max_speed_mps + 1e-12);
                        prop_assert!(c.target_speed_mps == 0.0 || (c.road_wheel_angle_rad == 0.0 && c.brake == 0.0));
                        pose.x += c.target_speed_mps * pose.heading_rad.cos() * DT;
                        pose.y += c.target_speed_mps * pose.heading_rad.sin() * DT;
                    }
                    requests += usize::from(step.request.is_some());
                    replans += usize::from(step.replan);
                    prop_assert!(step.blocked.is_none());
                    now += DT;
                }
            }
            prop_assert!(requests <= 1, "{requests} requests");
            prop_assert!(replans <= cfg.max_no_path_attempts as usize, "{replans} replans");
        }
    }
}
