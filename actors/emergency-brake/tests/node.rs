//! The node's behaviour over time: it brakes at once for an obstacle in the envelope, holds
//! the wheels, lets go only once the envelope has been clear for the configured time, and
//! brakes when its evidence or pose goes stale.

use glide_emergency_brake::{
    BrakeReason, EmergencyBrakeConfig, EmergencyBrakeMsg, EmergencyBrakeNode, EmergencyBrakeOut, InputError,
    ObstaclePoints,
};
use glide_messages::local::ControlCommand;
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;

const MS: u64 = 1_000;

fn drive(v: f64, angle: f64) -> ControlCommand {
    ControlCommand { stamp_us: 42, target_speed_mps: v, road_wheel_angle_rad: angle, brake: 0.0 }
}

fn cloud(points: &[Point2]) -> EmergencyBrakeMsg {
    EmergencyBrakeMsg::Obstacles(ObstaclePoints { captured_us: None, points: points.to_vec(), extent_m: 0.0 })
}

/// Heading east, body centre at the origin (front bumper at x = 1.8).
fn pose(speed_mps: f64) -> EmergencyBrakeMsg {
    EmergencyBrakeMsg::Pose { pose: Pose2::new(0.0, 0.0, 0.0), speed_mps }
}

fn step(node: &mut EmergencyBrakeNode, now_us: u64, msg: EmergencyBrakeMsg) -> Vec<EmergencyBrakeOut> {
    let mut out = Vec::new();
    node.handle(now_us, msg, &mut |o| out.push(o)).unwrap();
    out
}

fn command(out: &[EmergencyBrakeOut]) -> ControlCommand {
    let cmds: Vec<ControlCommand> =
        out.iter().filter_map(|o| if let EmergencyBrakeOut::Command(c) = o { Some(*c) } else { None }).collect();
    assert_eq!(cmds.len(), 1, "one command per command: {out:?}");
    cmds[0]
}

fn braked(c: &ControlCommand) -> bool {
    c.target_speed_mps == 0.0 && c.brake == 1.0
}

#[test]
fn an_obstacle_ahead_brakes_at_once_with_the_wheels_held_and_says_why() {
    let cfg = EmergencyBrakeConfig::default();
    let mut node = EmergencyBrakeNode::new(cfg.clone(), &UgvParams::default());
    step(&mut node, 0, pose(2.0));
    step(&mut node, 0, cloud(&[]));
    assert_eq!(command(&step(&mut node, 0, EmergencyBrakeMsg::Command(drive(2.0, 0.1)))), drive(2.0, 0.1));
    // A point 1.0 m ahead of the bumper, inside the 2 m/s envelope (0.6 + 0.8 + 0.3 m).
    step(&mut node, 10 * MS, cloud(&[Point2::new(2.8, 0.2)]));
    let out = step(&mut node, 10 * MS, EmergencyBrakeMsg::Command(drive(2.0, -0.2)));
    let c = command(&out);
    assert!(braked(&c), "{c:?}");
    assert_eq!((c.road_wheel_angle_rad, c.stamp_us), (0.1, 42), "the wheels stay where they were");
    let Some(EmergencyBrakeOut::Engaged(reason)) = out.last() else { panic!("{out:?}") };
    let BrakeReason::Obstacle { distance_m, speed_mps, .. } = *reason else { panic!("{reason:?}") };
    // 1.0 m straight ahead; a little less along the commanded right-hand arc.
    assert!(speed_mps == 2.0 && distance_m > 0.9 && distance_m < 1.0, "{reason:?}");
    let text = reason.to_string();
    assert!(text.contains("m ahead") && text.contains("2.00 m/s"), "{text}");
    assert_eq!(node.counters().engagements, 1);
}

#[test]
fn stopped_short_it_may_start_again_at_a_speed_it_can_stop_from() {
    let mut node = EmergencyBrakeNode::new(EmergencyBrakeConfig::default(), &UgvParams::default());
    // 0.6 m ahead of the front bumper: inside the 2 m/s envelope, outside the 0.41 m one of
    // a start from rest.
    let wall = Point2::new(2.4, 0.0);
    step(&mut node, 0, pose(2.0));
    step(&mut node, 0, cloud(&[wall]));
    assert!(braked(&command(&step(&mut node, 0, EmergencyBrakeMsg::Command(drive(2.0, 0.0))))));
    let mut t = 0;
    let released = loop {
        t += 33 * MS;
        step(&mut node, t, pose(0.0));
        step(&mut node, t, cloud(&[wall]));
        if !braked(&command(&step(&mut node, t, EmergencyBrakeMsg::Command(drive(2.0, 0.0))))) {
            break t;
        }
    };
    assert!((1_000 * MS..1_100 * MS).contains(&released), "after the 1 s hold: {released} us");
    // Rolling again at 1 m/s, the wall is inside the envelope: braked at once.
    step(&mut node, t, pose(1.0));
    assert!(braked(&command(&step(&mut node, t, EmergencyBrakeMsg::Command(drive(2.0, 0.0))))));
}

#[test]
fn braking_lets_go_only_after_the_envelope_has_been_clear_for_the_hold() {
    let cfg = EmergencyBrakeConfig { clear_hold_s: 1.0, ..Default::default() };
    let mut node = EmergencyBrakeNode::new(cfg, &UgvParams::default());
    // 0.2 m ahead of the front bumper (at x = 1.8).
    let wall = Point2::new(2.0, 0.0);
    let mut t = 0;
    step(&mut node, t, pose(1.0));
    step(&mut node, t, cloud(&[wall]));
    assert!(braked(&command(&step(&mut node, t, EmergencyBrakeMsg::Command(drive(1.0, 0.0))))));
    // Standing, it could start at no more than 0.3 m/s (1 m/s² for 0.3 s), whose envelope
    // (0.41 m) still reaches the wall: it stays braked however long it stands.
    for _ in 0..100 {
        t += 33 * MS;
        step(&mut node, t, pose(0.0));
        step(&mut node, t, cloud(&[wall]));
        assert!(braked(&command(&step(&mut node, t, EmergencyBrakeMsg::Command(drive(2.0, 0.0))))), "at {t} us");
    }
    // The obstacle moves off; 0.99 s of a clear envelope is not enough, a brief return of
    // the obstacle starts the hold again.
    let clear_from = t + 33 * MS;
    let mut released_at = None;
    while released_at.is_none() {
        t += 33 * MS;
        let back = (t - clear_from) / MS == 495;
        step(&mut node, t, pose(0.0));
        let seen: &[Point2] = if back { &[wall] } else { &[] };
        step(&mut node, t, cloud(seen));
        let out = step(&mut node, t, EmergencyBrakeMsg::Command(drive(2.0, 0.0)));
        if !braked(&command(&out)) {
            assert!(matches!(out[0], EmergencyBrakeOut::Released(r) if r.braked_s > 4.0), "{out:?}");
            released_at = Some(t);
        }
    }
    // Clear again from the next command on: released at the first command a whole hold later.
    let clear_again = clear_from + 528 * MS;
    let released = released_at.unwrap();
    assert!(
        released >= clear_again + 1_000 * MS && released < clear_again + 1_033 * MS,
        "released {} ms after the envelope cleared again",
        (released - clear_again) / MS
    );
    assert!(!node.braking());
}

#[test]
fn silence_from_the_lidar_or_the_pose_brakes() {
    let cfg = EmergencyBrakeConfig { max_evidence_age_s: 0.5, clear_hold_s: 0.0, ..Default::default() };
    let mut node = EmergencyBrakeNode::new(cfg, &UgvParams::default());
    let go = EmergencyBrakeMsg::Command(drive(1.0, 0.0));
    let out = step(&mut node, 0, go.clone());
    assert!(braked(&command(&out)));
    assert!(matches!(out[1], EmergencyBrakeOut::Engaged(BrakeReason::NoPose { age_s: None })), "{out:?}");
    step(&mut node, 0, pose(0.5));
    step(&mut node, 0, cloud(&[]));
    assert!(!braked(&command(&step(&mut node, 100 * MS, go.clone()))), "fresh: it passes");
    step(&mut node, 400 * MS, pose(0.5));
    assert!(!braked(&command(&step(&mut node, 500 * MS, go.clone()))), "0.5 s old evidence still counts");
    let out = step(&mut node, 501 * MS, go.clone());
    assert!(braked(&command(&out)));
    let Some(EmergencyBrakeOut::Engaged(r @ BrakeReason::NoEvidence { age_s: Some(a) })) = out.last() else {
        panic!("{out:?}")
    };
    assert!((a - 0.501).abs() < 1e-9 && r.to_string().contains("LiDAR"), "{r}");
    // A cloud captured long ago is no fresher: with no hold, only stale evidence keeps it
    // braking.
    let old = ObstaclePoints { captured_us: Some(0), points: vec![], extent_m: 0.0 };
    step(&mut node, 600 * MS, EmergencyBrakeMsg::Obstacles(old));
    assert!(braked(&command(&step(&mut node, 600 * MS, go.clone()))));
    step(&mut node, 600 * MS, cloud(&[]));
    assert!(!braked(&command(&step(&mut node, 600 * MS, go.clone()))), "fresh evidence, a 0.2 s old pose");
    let out = step(&mut node, 901 * MS, go);
    assert!(braked(&command(&out)));
    assert!(matches!(out.last(), Some(EmergencyBrakeOut::Engaged(BrakeReason::NoPose { age_s: Some(_) }))), "{out:?}");
}

#[test]
fn refused_inputs_leave_the_latest_to_age_and_are_counted() {
    let mut node = EmergencyBrakeNode::new(EmergencyBrakeConfig::default(), &UgvParams::default());
    let bad_pose = EmergencyBrakeMsg::Pose { pose: Pose2::new(f64::NAN, 0.0, 0.0), speed_mps: 0.0 };
    assert_eq!(node.handle(0, bad_pose, &mut |_| {}), Err(InputError::BadPose));
    let bad = ObstaclePoints { captured_us: None, points: vec![], extent_m: -1.0 };
    assert!(matches!(node.handle(0, EmergencyBrakeMsg::Obstacles(bad), &mut |_| {}), Err(InputError::Evidence(_))));
    assert_eq!(node.counters().rejected, 2);
    let out = step(&mut node, 0, EmergencyBrakeMsg::Command(drive(1.0, 0.0)));
    assert!(braked(&command(&out)), "neither counted as evidence");
    // A command that is not finite never passes.
    step(&mut node, 0, pose(0.0));
    step(&mut node, 0, cloud(&[]));
    let nan = ControlCommand { target_speed_mps: f64::NAN, ..drive(1.0, 0.0) };
    let mut fresh = EmergencyBrakeNode::new(EmergencyBrakeConfig::default(), &UgvParams::default());
    step(&mut fresh, 0, pose(0.0));
    step(&mut fresh, 0, cloud(&[]));
    let out = step(&mut fresh, 0, EmergencyBrakeMsg::Command(nan));
    assert!(braked(&command(&out)) && matches!(out[1], EmergencyBrakeOut::Engaged(BrakeReason::BadCommand)));
}

#[test]
fn disabled_it_passes_everything() {
    let cfg = EmergencyBrakeConfig { enabled: false, ..Default::default() };
    let mut node = EmergencyBrakeNode::new(cfg, &UgvParams::default());
    step(&mut node, 0, pose(2.0));
    step(&mut node, 0, cloud(&[Point2::new(2.0, 0.0)]));
    assert_eq!(
        step(&mut node, 0, EmergencyBrakeMsg::Command(drive(2.0, 0.0))),
        [EmergencyBrakeOut::Command(drive(2.0, 0.0))]
    );
}
