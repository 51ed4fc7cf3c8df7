//! For any input sequence, NaN and infinity included, the outputs stay within every limit.

use glide_messages::local::{ControlCommand, Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;
use glide_tracking::{TrackingConfig, TrackingController};
use proptest::prelude::*;

fn wild_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -50.0f64..50.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(0.0),
    ]
}

fn wild_dt() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 0.001f64..0.2,
        1 => 0.2f64..20.0,
        1 => Just(0.0),
        1 => -1.0f64..0.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

fn wild_plan() -> impl Strategy<Value = Option<Plan>> {
    let status = prop_oneof![
        Just(PlanStatus::ReachesGoal),
        Just(PlanStatus::ReachesProxyGoal),
        Just(PlanStatus::NoPath),
        Just(PlanStatus::Idle)
    ];
    let poses =
        prop::collection::vec((wild_f64(), wild_f64(), wild_f64()).prop_map(|(x, y, h)| Pose2::new(x, y, h)), 0..12);
    let plan = (0u64..4, status, poses, wild_f64(), wild_f64()).prop_map(|(seq, status, poses, gx, gy)| Plan {
        seq,
        stamp_us: 0,
        target: Point2::new(gx, gy),
        goal: Point2::new(gx, gy),
        status,
        poses,
    });
    prop_oneof![1 => Just(None), 4 => plan.prop_map(Some)]
}

/// A plan the vehicle can really follow, so that the limits are also met while tracking
/// hard (sharp zig-zags), not only in fault stops.
fn zigzag_plan() -> Plan {
    let poses = (0..80).map(|k| Pose2::new(k as f64 * 0.5, if (k / 6) % 2 == 0 { 0.0 } else { 2.5 }, 0.0)).collect();
    Plan {
        seq: 9,
        stamp_us: 0,
        target: Point2::new(39.5, 0.0),
        goal: Point2::new(39.5, 0.0),
        status: PlanStatus::ReachesProxyGoal,
        poses,
    }
}

#[derive(Debug, Clone)]
struct Tick {
    dt: f64,
    pose: (f64, f64, f64),
    speed: f64,
    plan: Option<Plan>,
    zigzag: bool,
}

fn tick() -> impl Strategy<Value = Tick> {
    (wild_dt(), (wild_f64(), wild_f64(), wild_f64()), wild_f64(), wild_plan(), any::<bool>())
        .prop_map(|(dt, pose, speed, plan, zigzag)| Tick { dt, pose, speed, plan, zigzag })
}

fn check(
    cmd: &ControlCommand,
    prev: Option<(f64, f64, f64)>,
    now: f64,
    ugv: &UgvParams,
) -> Result<Option<f64>, TestCaseError> {
    prop_assert!(cmd.is_finite(), "{cmd:?}");
    prop_assert!(cmd.target_speed_mps >= 0.0 && cmd.target_speed_mps <= ugv.max_speed_mps, "{cmd:?}");
    prop_assert!((0.0..=1.0).contains(&cmd.brake), "{cmd:?}");
    prop_assert!(cmd.road_wheel_angle_rad.abs() <= ugv.max_road_wheel_angle_deg.to_radians() + 1e-12, "{cmd:?}");
    let Some((t0, a0, r0)) = prev else { return Ok(None) };
    if !(now.is_finite() && now > t0) {
        prop_assert_eq!(cmd.road_wheel_angle_rad, a0, "steering moved without time advancing");
        return Ok(None);
    }
    let dt = now - t0;
    let rate = (cmd.road_wheel_angle_rad - a0) / dt;
    let max_rate = ugv.max_steering_rate_dps.to_radians();
    let max_accel = ugv.max_steering_accel_dps2.to_radians();
    prop_assert!(rate.abs() <= max_rate * (1.0 + 1e-9) + 1e-12, "rate {rate} over dt {dt}");
    prop_assert!(
        ((rate - r0) / dt).abs() <= max_accel * (1.0 + 1e-6) + 1e-9,
        "accel {} over dt {dt}",
        (rate - r0) / dt
    );
    Ok(Some(rate))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn outputs_stay_within_every_limit(ticks in prop::collection::vec(tick(), 1..120)) {
        let ugv = UgvParams::default();
        let mut c = TrackingController::new(TrackingConfig::default(), &ugv);
        let zig = zigzag_plan();
        let mut now = 1000.0;
        // (time, angle, rate) at the last tick whose time advanced.
        let mut prev: Option<(f64, f64, f64)> = None;
        for t in &ticks {
            let candidate = now + t.dt;
            let sent = if t.dt.is_nan() { f64::NAN } else { candidate };
            let (pose, plan) = if t.zigzag {
                // Follow the zig-zag near its start with finite inputs.
                (Pose2::new(t.pose.0.rem_euclid(5.0), t.pose.1.rem_euclid(2.0), t.pose.2.rem_euclid(6.3)), Some(&zig))
            } else {
                (Pose2::new(t.pose.0, t.pose.1, t.pose.2), t.plan.as_ref())
            };
            let speed = if t.zigzag { t.speed.rem_euclid(2.5) } else { t.speed };
            let cmd = c.step(sent, pose, speed, plan);
            let advanced = sent.is_finite() && prev.is_none_or(|p| sent > p.0);
            match check(&cmd, prev, sent, &ugv)? {
                Some(rate) => prev = Some((sent, cmd.road_wheel_angle_rad, rate)),
                None if advanced => prev = Some((sent, cmd.road_wheel_angle_rad, 0.0)),
                None => {}
            }
            if sent.is_finite() && sent > now {
                now = sent;
            }
        }
    }
}
