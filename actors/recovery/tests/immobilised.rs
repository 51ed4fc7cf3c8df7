//! Immobilisation yields exactly one RecoveryRequest and a replan; progress yields none.

use glide_messages::local::ControlCommand;
use glide_messages::wire::RecoveryReason;
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};
use glide_params::UgvParams;
use glide_recovery::{RecoveryConfig, RecoveryPhase, RecoveryStep, RecoveryWatchdog};

const DT: f64 = 0.1;

fn forward(now: f64) -> ControlCommand {
    ControlCommand { stamp_us: (now * 1e6) as u64, target_speed_mps: 1.0, road_wheel_angle_rad: 0.0, brake: 0.0 }
}

/// Run the watchdog over `seconds`; the vehicle obeys recovery commands exactly and, when
/// tracking drives, moves at `forward_progress_mps` (0 = stuck against something).
fn run(
    w: &mut RecoveryWatchdog,
    t0: f64,
    seconds: f64,
    pose: &mut Pose2,
    forward_progress_mps: f64,
) -> Vec<(f64, RecoveryStep)> {
    let mut out = Vec::new();
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let now = t0 + k as f64 * DT;
        let step = w.step(now, *pose, &forward(now));
        let speed = match &step.command {
            Some(c) => c.target_speed_mps,
            None => forward_progress_mps,
        };
        pose.x += speed * pose.heading_rad.cos() * DT;
        pose.y += speed * pose.heading_rad.sin() * DT;
        out.push((now, step));
    }
    out
}

fn requests(steps: &[(f64, RecoveryStep)]) -> Vec<&WireMessage> {
    steps.iter().filter_map(|(_, s)| s.request.as_ref()).collect()
}

#[test]
fn immobilisation_yields_one_request_a_local_recovery_and_one_replan() {
    let cfg = RecoveryConfig::default();
    let ugv = UgvParams::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &ugv, VehicleId(2), 42);
    let mut pose = Pose2::new(10.0, 10.0, 0.0);
    // 12 s: detection at 5 s, 1 s stop, 3 s back-off, replan; before a second detection.
    let steps = run(&mut w, 100.0, 12.0, &mut pose, 0.0);

    let reqs = requests(&steps);
    assert_eq!(reqs.len(), 1, "exactly one RecoveryRequest");
    let WireMessage::RecoveryRequest(r) = reqs[0] else { panic!("a RecoveryRequest") };
    assert_eq!(
        (r.reason, r.meta.source, r.meta.boot_epoch, r.meta.seq),
        (RecoveryReason::Immobilised, VehicleId(2), 42, 0)
    );
    assert_eq!(r.pose.position(), Point2::new(10.0, 10.0));
    let (t_detect, detect) = steps.iter().find(|(_, s)| s.request.is_some()).unwrap();
    assert!((t_detect - 100.0 - cfg.progress_window_s).abs() < DT + 1e-9, "detected after the window: {t_detect}");
    assert_eq!(r.meta.stamp_us, (t_detect * 1e6).round() as u64);

    // The blocking cells lie ahead of the bumper.
    let area = detect.blocked.expect("blocking area at detection");
    assert!(area.contains(Point2::new(10.0 + cfg.front_of_pose_m + 0.5 * cfg.blocking_depth_m, 10.0)));
    assert!(!area.contains(Point2::new(10.0, 10.0)));
    assert_eq!(steps.iter().filter(|(_, s)| s.blocked.is_some()).count(), 1);

    // Stop first, then reverse, then exactly one replan.
    let after: Vec<&RecoveryStep> = steps.iter().filter(|(t, _)| t >= t_detect).map(|(_, s)| s).collect();
    assert_eq!(after[0].command.unwrap().target_speed_mps, 0.0);
    assert!(after[0].command.unwrap().brake >= cfg.stop_brake);
    let first_reverse =
        after.iter().position(|s| s.command.is_some_and(|c| c.target_speed_mps < 0.0)).expect("backs off");
    assert!(first_reverse as f64 * DT >= cfg.stop_hold_s - 1e-9);
    assert!(after.iter().all(|s| s.command.is_none_or(|c| c.target_speed_mps >= -ugv.max_reverse_speed_mps)));
    let replans: Vec<usize> = after.iter().enumerate().filter(|(_, s)| s.replan).map(|(i, _)| i).collect();
    assert_eq!(replans.len(), 1, "one replan per recovery (the vehicle stays stuck, no new request)");
    assert!(replans[0] > first_reverse);
    assert!((pose.x - (10.0 - cfg.back_off_distance_m)).abs() < 0.1, "backed off: {}", pose.x);
    assert_eq!(w.phase(), RecoveryPhase::Monitoring);
}

#[test]
fn stuck_again_at_the_same_spot_recovers_again_without_asking_again_until_rearmed() {
    let cfg = RecoveryConfig::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &UgvParams::default(), VehicleId(2), 1);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let a = run(&mut w, 0.0, 12.0, &mut pose, 0.0);
    assert_eq!(requests(&a).len(), 1);
    // Still stuck right there: local recovery repeats, the fleet is not asked again.
    let b = run(&mut w, 12.0, 12.0, &mut pose, 0.0);
    assert_eq!(requests(&b).len(), 0);
    assert!(b.iter().any(|(_, s)| s.replan));
    // Drive on (a recovery may still be finishing first), then get stuck again: a second
    // request, with the next sequence number.
    let _ = run(&mut w, 24.0, 10.0, &mut pose, 1.0);
    let c = run(&mut w, 34.0, 12.0, &mut pose, 0.0);
    let reqs = requests(&c);
    assert_eq!(reqs.len(), 1);
    assert_eq!(reqs[0].meta().seq, 1);
}

#[test]
fn progress_or_no_motion_commanded_raises_nothing() {
    let cfg = RecoveryConfig::default();
    let mut w = RecoveryWatchdog::new(cfg.clone(), &UgvParams::default(), VehicleId(2), 1);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    // Slow but real progress: 0.2 m/s is 1 m per 5 s window, above the 0.5 m threshold.
    let s = run(&mut w, 0.0, 30.0, &mut pose, 0.2);
    assert!(s.iter().all(|(_, s)| *s == RecoveryStep::default()));
    // Standing still without motion commanded (braking): nothing.
    for k in 0..300 {
        let now = 30.0 + k as f64 * DT;
        let step = w.step(now, pose, &ControlCommand::stop(0, 0.3));
        assert_eq!(step, RecoveryStep::default());
    }
    // NaN pose: nothing, and no stale history afterwards.
    assert_eq!(w.step(100.0, Pose2::new(f64::NAN, 0.0, 0.0), &forward(100.0)), RecoveryStep::default());
}

#[test]
fn no_reverse_in_the_vehicle_model_skips_backing_off() {
    let ugv = UgvParams { max_reverse_speed_mps: 0.0, ..Default::default() };
    let mut w = RecoveryWatchdog::new(RecoveryConfig::default(), &ugv, VehicleId(2), 1);
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let s = run(&mut w, 0.0, 10.0, &mut pose, 0.0);
    assert_eq!(requests(&s).len(), 1);
    assert!(s.iter().all(|(_, s)| s.command.is_none_or(|c| c.target_speed_mps >= 0.0)));
    assert_eq!(s.iter().filter(|(_, s)| s.replan).count(), 1);
}
