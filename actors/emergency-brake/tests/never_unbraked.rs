//! The property that matters at the actuator: no command leaves the emergency brake
//! unbraked while an obstacle point lies inside the stopping envelope, or while its
//! evidence or pose is stale. The envelope here is computed independently of the crate's
//! closed form: the footprint is stepped along the steering arc in 2 cm steps for the
//! reaction, braking and margin distance at the measured speed (and for the margin in the
//! direction the command asks for), and a point that any step comes within its extent of
//! counts (where the vehicle stands within a point's extent already: a step 2 cm closer).

use glide_emergency_brake::{
    EmergencyBrakeConfig, EmergencyBrakeMsg, EmergencyBrakeNode, EmergencyBrakeOut, ObstaclePoints,
};
use glide_messages::local::ControlCommand;
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;
use proptest::prelude::*;

/// One period's inputs: the pose and the cloud may be missing (they go stale).
#[derive(Debug, Clone)]
struct Period {
    dt_ms: u64,
    pose: Option<(f64, f64, f64, f64)>,
    cloud: Option<Cloud>,
    cmd: (f64, f64, f64),
}

#[derive(Debug, Clone)]
struct Cloud {
    /// Points around the vehicle, metres from its body centre, ENU offsets.
    scattered: Vec<(f64, f64)>,
    /// A point planted inside the swept footprint: travel as a fraction of the reach, and a
    /// body-frame spot as fractions of the length and width.
    planted: Option<(f64, f64, f64)>,
    extent_m: f64,
}

fn period() -> impl Strategy<Value = Period> {
    let pose = (-50.0..50.0f64, -50.0..50.0f64, -3.2..3.2f64, -1.0..2.5f64);
    let cloud = (
        prop::collection::vec((-8.0..8.0f64, -8.0..8.0f64), 0..8),
        prop::option::of((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64)),
        prop_oneof![Just(0.0), Just(0.25), 0.0..0.5f64],
    )
        .prop_map(|(scattered, planted, extent_m)| Cloud { scattered, planted, extent_m });
    let cmd = (prop_oneof![Just(0.0), -1.0..2.0f64], -0.6..0.6f64, prop_oneof![Just(0.0), Just(0.3)]);
    (0..300u64, prop::option::weighted(0.85, pose), prop::option::weighted(0.85, cloud), cmd)
        .prop_map(|(dt_ms, pose, cloud, cmd)| Period { dt_ms, pose, cloud, cmd })
}

/// The rear-axle pose after `d` metres (signed) along the arc of `curvature` from `rear`.
fn along(rear: Pose2, curvature: f64, d: f64) -> Pose2 {
    let (s, c) = rear.heading_rad.sin_cos();
    let (fx, fy) = if curvature.abs() < 1e-9 {
        (d, 0.0)
    } else {
        let a = curvature * d;
        (a.sin() / curvature, (1.0 - a.cos()) / curvature)
    };
    Pose2::new(rear.x + fx * c - fy * s, rear.y + fx * s + fy * c, rear.heading_rad + curvature * d)
}

/// A body-frame spot (metres ahead of the rear axle, to the left) of the body at `rear`.
fn body_point(rear: Pose2, ahead: f64, left: f64) -> Point2 {
    let (s, c) = rear.heading_rad.sin_cos();
    Point2::new(rear.x + ahead * c - left * s, rear.y + ahead * s + left * c)
}

/// How far `p` lies outside the footprint at the rear-axle pose `rear`: the larger of its
/// distances beyond the bumpers and beyond the sides (negative inside).
fn outside(ugv: &UgvParams, rear: Pose2, p: Point2) -> f64 {
    let (s, c) = rear.heading_rad.sin_cos();
    let (dx, dy) = (p.x - rear.x, p.y - rear.y);
    let (x, y) = (dx * c + dy * s, -dx * s + dy * c);
    let centre = ugv.wheelbase_m / 2.0;
    ((x - centre).abs() - ugv.length_m / 2.0).max(y.abs() - ugv.width_m / 2.0)
}

/// The independent envelope: (direction sign, reach) of each motion.
fn motions(cfg: &EmergencyBrakeConfig, speed: f64, cmd: &ControlCommand) -> Vec<(f64, f64)> {
    let mut m = Vec::new();
    if speed.abs() >= 0.05 {
        let v = speed.abs();
        m.push((speed.signum(), v * cfg.reaction_s + v * v / (2.0 * cfg.decel_mps2) + cfg.margin_m));
    }
    if cmd.target_speed_mps.abs() >= 0.05 {
        m.push((cmd.target_speed_mps.signum(), cfg.margin_m));
    }
    m
}

fn curvature(ugv: &UgvParams, cmd: &ControlCommand) -> f64 {
    let lock = ugv.max_road_wheel_angle_deg.to_radians();
    cmd.road_wheel_angle_rad.clamp(-lock, lock).tan() / ugv.wheelbase_m
}

/// Whether a point of `cloud` counts: the footprint comes within the point's extent of it
/// along a motion, or, standing within that extent already, comes 2 cm closer (or stands
/// within 2 cm of it).
fn inside(
    ugv: &UgvParams,
    cfg: &EmergencyBrakeConfig,
    centre: Pose2,
    speed: f64,
    cmd: &ControlCommand,
    cloud: &ObstaclePoints,
) -> bool {
    let rear = ugv.rear_axle_of(centre);
    let k = curvature(ugv, cmd);
    let motions = motions(cfg, speed, cmd);
    cloud.points.iter().any(|p| {
        let now = outside(ugv, rear, *p);
        let within = if now > cloud.extent_m { cloud.extent_m } else { now - 0.02 };
        if now <= cloud.extent_m && now <= 0.02 && !motions.is_empty() {
            return true;
        }
        motions.iter().any(|&(sign, reach)| {
            let steps = (reach / 0.02).floor() as u32;
            (0..=steps).any(|i| outside(ugv, along(rear, k, sign * f64::from(i) * 0.02), *p) <= within)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn no_command_passes_with_an_obstacle_in_the_envelope(periods in prop::collection::vec(period(), 1..24)) {
        let ugv = UgvParams::default();
        let cfg = EmergencyBrakeConfig::default();
        let max_age_us = cfg.max_evidence_age_us();
        let mut node = EmergencyBrakeNode::new(cfg.clone(), &ugv);
        let mut now_us = 0u64;
        let mut pose: Option<(u64, Pose2, f64)> = None;
        let mut cloud: Option<(u64, ObstaclePoints)> = None;
        for p in periods {
            now_us += p.dt_ms * 1_000;
            let cmd = ControlCommand { stamp_us: now_us, target_speed_mps: p.cmd.0, road_wheel_angle_rad: p.cmd.1, brake: p.cmd.2 };
            if let Some((x, y, h, v)) = p.pose {
                let centre = Pose2::new(x, y, h);
                node.handle(now_us, EmergencyBrakeMsg::Pose { pose: centre, speed_mps: v }, &mut |_| {}).unwrap();
                pose = Some((now_us, centre, v));
            }
            if let (Some(c), Some((_, centre, v))) = (p.cloud, pose) {
                let mut points: Vec<Point2> = c.scattered.iter().map(|(dx, dy)| Point2::new(centre.x + dx, centre.y + dy)).collect();
                if let Some((travel, along_len, across)) = c.planted {
                    // Inside the swept footprint of the motion at the measured speed.
                    if let Some(&(sign, reach)) = motions(&cfg, v, &cmd).first() {
                        let at = along(ugv.rear_axle_of(centre), curvature(&ugv, &cmd), sign * travel * reach);
                        let ahead = ugv.wheelbase_m / 2.0 + (along_len - 0.5) * ugv.length_m;
                        points.push(body_point(at, ahead, (across - 0.5) * ugv.width_m));
                    }
                }
                let cloud_now = ObstaclePoints { captured_us: None, points, extent_m: c.extent_m };
                node.handle(now_us, EmergencyBrakeMsg::Obstacles(cloud_now.clone()), &mut |_| {}).unwrap();
                cloud = Some((now_us, cloud_now));
            }
            let mut out = Vec::new();
            node.handle(now_us, EmergencyBrakeMsg::Command(cmd), &mut |o| out.push(o)).unwrap();
            let sent: Vec<ControlCommand> = out.iter().filter_map(|o| match o { EmergencyBrakeOut::Command(c) => Some(*c), _ => None }).collect();
            prop_assert_eq!(sent.len(), 1);
            let sent = sent[0];
            let braked = sent.target_speed_mps == 0.0 && sent.brake == 1.0;
            let fresh = |t: u64| now_us - t <= max_age_us;
            match (pose.filter(|p| fresh(p.0)), cloud.as_ref().filter(|c| fresh(c.0))) {
                (Some((_, centre, v)), Some((_, c))) => {
                    if inside(&ugv, &cfg, centre, v, &cmd, c) {
                        prop_assert!(braked, "an obstacle inside the envelope, yet {:?} passed", sent);
                    } else if !braked {
                        prop_assert_eq!(sent, cmd, "a command that passes passes unchanged");
                    }
                }
                _ => prop_assert!(braked, "stale evidence or pose, yet {:?} passed", sent),
            }
        }
    }
}
