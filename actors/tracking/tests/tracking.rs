//! Closed loop against a kinematic bicycle: the controller follows, slows and arrives.

use glide_messages::local::{ControlCommand, Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;
use glide_tracking::{TrackingConfig, TrackingController};

/// A kinematic bicycle whose speed follows the target at the vehicle's accel / decel
/// limits (the envelope's pedal loop, idealised) and whose road wheels follow the command.
struct Cart {
    pose: Pose2,
    speed: f64,
}

impl Cart {
    fn advance(&mut self, cmd: &ControlCommand, ugv: &UgvParams, dt: f64) {
        let target = if cmd.brake > 0.0 { cmd.target_speed_mps.min(self.speed) } else { cmd.target_speed_mps };
        let dv = (target - self.speed).clamp(-ugv.max_decel_mps2 * dt, ugv.max_accel_mps2 * dt);
        self.speed += dv;
        let (x, y, h) = (self.pose.x, self.pose.y, self.pose.heading_rad);
        self.pose = Pose2::new(
            x + self.speed * h.cos() * dt,
            y + self.speed * h.sin() * dt,
            h + self.speed / ugv.wheelbase_m * cmd.road_wheel_angle_rad.tan() * dt,
        );
    }
}

fn straight(seq: u64, to_x: f64) -> Plan {
    let n = (to_x / 0.5) as usize;
    let poses = (0..=n).map(|k| Pose2::new(k as f64 * 0.5, 0.0, 0.0)).collect();
    Plan {
        seq,
        stamp_us: 0,
        target: Point2::new(n as f64 * 0.5, 0.0),
        goal: Point2::new(n as f64 * 0.5, 0.0),
        status: PlanStatus::ReachesGoal,
        poses,
    }
}

#[test]
fn converges_onto_a_straight_path_and_arrives_once() {
    let ugv = UgvParams::default();
    let cfg = TrackingConfig::default();
    let mut c = TrackingController::new(cfg.clone(), &ugv);
    let plan = straight(1, 60.0);
    let mut cart = Cart { pose: Pose2::new(0.0, 1.5, 0.0), speed: 0.0 };
    let dt = 0.05;
    let mut arrivals = Vec::new();
    let mut max_offset_late: f64 = 0.0;
    let mut top_speed: f64 = 0.0;
    for k in 0..2400 {
        let now = k as f64 * dt;
        let cmd = c.step(now, cart.pose, cart.speed, Some(&plan));
        cart.advance(&cmd, &ugv, dt);
        top_speed = top_speed.max(cart.speed);
        if let Some(a) = c.take_arrival() {
            arrivals.push(a);
        }
        if cart.pose.x > 25.0 && cart.pose.x < 50.0 {
            max_offset_late = max_offset_late.max(cart.pose.y.abs());
        }
    }
    assert!(max_offset_late < 0.15, "lateral offset after convergence: {max_offset_late}");
    assert!(top_speed > 1.8, "reached cruise: {top_speed}");
    assert_eq!(arrivals.len(), 1, "{arrivals:?}");
    assert_eq!(arrivals[0].plan_seq, 1);
    // Arrival is judged from the body centre, half a wheelbase ahead of the rear axle.
    let centre = Point2::new(cart.pose.x + ugv.wheelbase_m / 2.0 * cart.pose.heading_rad.cos(), cart.pose.y);
    assert!(centre.distance(plan.target) <= cfg.arrival_radius_m + 0.5, "{centre:?}");
    assert!(cart.speed < 0.05, "stopped at the victim: {}", cart.speed);
    let hold = c.last_command();
    assert_eq!(hold.target_speed_mps, 0.0);
    assert!(hold.brake >= cfg.hold_brake);
    // A new plan releases the hold.
    let next = Plan { seq: 2, ..straight(2, 120.0) };
    let _ = c.step(200.0, cart.pose, 0.0, Some(&next));
    let go = c.step(200.5, cart.pose, 0.0, Some(&next));
    assert!(go.target_speed_mps > 0.0 && go.brake == 0.0, "{go:?}");
}

#[test]
fn slows_for_a_sharp_bend_and_near_the_end() {
    let ugv = UgvParams::default();
    let cfg = TrackingConfig::default();
    // 30 m east, then a 90° left turn of radius 6 m, then north.
    let mut poses: Vec<Pose2> = (0..=60).map(|k| Pose2::new(k as f64 * 0.5, 0.0, 0.0)).collect();
    let r = 6.0;
    for k in 1..=19 {
        let th = k as f64 / 19.0 * std::f64::consts::FRAC_PI_2;
        poses.push(Pose2::new(30.0 + r * th.sin(), r * (1.0 - th.cos()), th));
    }
    poses.extend((1..=40).map(|k| Pose2::new(30.0 + r, r + k as f64 * 0.5, 0.0)));
    let goal = Point2::new(30.0 + r, r + 20.0);
    // The plan is for the rear axle: the victim lies half a wheelbase beyond its end.
    let target = Point2::new(goal.x, goal.y + ugv.wheelbase_m / 2.0);
    let plan = Plan { seq: 1, stamp_us: 0, target, goal, status: PlanStatus::ReachesGoal, poses };
    let mut c = TrackingController::new(cfg.clone(), &ugv);
    let mut cart = Cart { pose: Pose2::new(0.0, 0.0, 0.0), speed: 0.0 };
    let dt = 0.05;
    let (mut on_straight, mut in_bend, mut near_end): (f64, f64, f64) = (0.0, f64::INFINITY, f64::INFINITY);
    for k in 0..2000 {
        let cmd = c.step(k as f64 * dt, cart.pose, cart.speed, Some(&plan));
        cart.advance(&cmd, &ugv, dt);
        let p = cart.pose;
        if p.x > 10.0 && p.x < 20.0 && p.y.abs() < 1.0 {
            on_straight = on_straight.max(cmd.target_speed_mps);
        }
        if p.x > 31.0 && p.y > 1.0 && p.y < 5.0 {
            in_bend = in_bend.min(cmd.target_speed_mps);
        }
        if p.y > goal.y - 3.0 && p.y < goal.y - 2.1 {
            near_end = near_end.min(cart.speed);
        }
        if c.take_arrival().is_some() {
            break;
        }
    }
    let bend_cap = (cfg.max_lateral_accel_mps2 * r).sqrt();
    println!("straight {on_straight:.3}, bend {in_bend:.3} (cap {bend_cap:.3}), near the end {near_end:.3}");
    assert!(on_straight > 1.9, "{on_straight}");
    assert!(in_bend <= bend_cap + 0.1, "bend {in_bend} vs cap {bend_cap}");
    assert!(near_end < 1.6, "slowing toward the victim: {near_end}");
}

#[test]
fn non_finite_inputs_brake_and_off_path_stops() {
    let ugv = UgvParams::default();
    let cfg = TrackingConfig::default();
    let mut c = TrackingController::new(cfg.clone(), &ugv);
    let plan = straight(1, 60.0);
    c.step(0.0, Pose2::new(0.0, 0.0, 0.0), 0.0, Some(&plan));
    let ok = c.step(0.1, Pose2::new(0.0, 0.0, 0.0), 0.0, Some(&plan));
    assert!(ok.target_speed_mps > 0.0);
    let nan = c.step(0.2, Pose2::new(f64::NAN, 0.0, 0.0), 1.0, Some(&plan));
    assert_eq!((nan.target_speed_mps, nan.brake), (0.0, cfg.fault_brake));
    let inf = c.step(0.3, Pose2::new(0.0, 0.0, 0.0), f64::INFINITY, Some(&plan));
    assert_eq!(inf.brake, cfg.fault_brake);
    let back = c.step(0.25, Pose2::new(0.0, 0.0, 0.0), 0.0, Some(&plan));
    assert_eq!(back.brake, cfg.fault_brake, "time ran backwards");
    let far = c.step(0.4, Pose2::new(10.0, 20.0, 0.0), 0.0, Some(&plan));
    assert_eq!(far.target_speed_mps, 0.0, "off the path: wait for a replan");
    let none = c.step(0.5, Pose2::new(0.0, 0.0, 0.0), 0.0, None);
    assert_eq!((none.target_speed_mps, none.brake), (0.0, cfg.hold_brake));
    assert_eq!(c.step(0.5, Pose2::new(0.0, 0.0, 0.0), 0.0, None), none, "same time, same command");
}

/// A plan from `(x0, 0)` heading east that turns right at once on a radius `r` arc for 90°,
/// then runs straight south; poses every ~0.5 m, and the same path sampled every 5 cm for
/// measuring the offset.
fn right_turn(seq: u64, x0: f64, r: f64) -> (Plan, Vec<Point2>) {
    let point = |s: f64| {
        let quarter = r * std::f64::consts::FRAC_PI_2;
        if s <= quarter {
            let th = s / r;
            Pose2::new(x0 + r * th.sin(), -r * (1.0 - th.cos()), -th)
        } else {
            Pose2::new(x0 + r, -r - (s - quarter), -std::f64::consts::FRAC_PI_2)
        }
    };
    let length = r * std::f64::consts::FRAC_PI_2 + 30.0;
    let poses: Vec<Pose2> = (0..=(length / 0.5) as usize).map(|k| point(k as f64 * 0.5)).collect();
    let dense = (0..=(length / 0.05) as usize).map(|k| point(k as f64 * 0.05).position()).collect();
    let goal = poses.last().unwrap().position();
    (Plan { seq, stamp_us: 0, target: goal, goal, status: PlanStatus::ReachesGoal, poses }, dense)
}

/// Drive 20 m of straight path at cruise, then hand over a plan that turns right at once:
/// the lowest target speed and the largest offset from the new path during the turn.
fn turn_after_straight(cfg: &TrackingConfig) -> (f64, f64) {
    let ugv = UgvParams::default();
    let mut c = TrackingController::new(cfg.clone(), &ugv);
    let first = straight(1, 40.0);
    let mut cart = Cart { pose: Pose2::new(0.0, 0.0, 0.0), speed: 0.0 };
    let dt = 0.05;
    let mut k = 0;
    while cart.pose.x < 20.0 {
        let cmd = c.step(k as f64 * dt, cart.pose, cart.speed, Some(&first));
        cart.advance(&cmd, &ugv, dt);
        k += 1;
    }
    assert!(cart.speed > 1.9, "at cruise before the turn: {}", cart.speed);
    let (turn, dense) = right_turn(2, cart.pose.x, 5.0);
    let (mut slowest, mut worst): (f64, f64) = (f64::INFINITY, 0.0);
    for _ in 0..400 {
        let cmd = c.step(k as f64 * dt, cart.pose, cart.speed, Some(&turn));
        cart.advance(&cmd, &ugv, dt);
        k += 1;
        if c.take_arrival().is_some() {
            break;
        }
        slowest = slowest.min(cmd.target_speed_mps);
        let offset = dense.iter().map(|p| p.distance(cart.pose.position())).fold(f64::INFINITY, f64::min);
        worst = worst.max(offset);
    }
    (slowest, worst)
}

#[test]
fn slows_while_the_steering_slews_and_drifts_less_for_it() {
    let cfg = TrackingConfig::default();
    let ugv = UgvParams::default();
    let (slowest, drift) = turn_after_straight(&cfg);
    // Without the cap (an allowance no slew can exceed) the cart enters the turn at the
    // curve's lateral-acceleration speed.
    let uncapped = TrackingConfig { steering_lag_error_m: 1e6, ..cfg.clone() };
    let (slowest_uncapped, drift_uncapped) = turn_after_straight(&uncapped);
    println!("capped: slowest {slowest:.2} m/s, drift {drift:.2} m; uncapped: {slowest_uncapped:.2} m/s, {drift_uncapped:.2} m");
    // The 5 m arc needs about 26° of road wheel from straight: 3 s of slew at 10°/s².
    let gap = (ugv.wheelbase_m / 5.0).atan();
    let a = ugv.max_steering_accel_dps2.to_radians();
    let cap = (3.0 * ugv.wheelbase_m * cfg.steering_lag_error_m / gap).sqrt() / (2.0 * (gap / a).sqrt());
    assert!(slowest <= cap + 0.05, "slowed to the steering's pace: {slowest} vs {cap}");
    assert!(slowest >= cfg.min_steering_speed_mps - 1e-9, "never below the floor: {slowest}");
    assert!(slowest_uncapped > 1.0, "{slowest_uncapped}");
    assert!(drift < 0.75 * drift_uncapped, "drift {drift} vs {drift_uncapped} uncapped");
}

/// Follow `plan` from the origin for 60 s; the arrivals reported and the cart's end.
fn follow(plan: &Plan) -> (Vec<glide_tracking::Arrival>, Cart) {
    let ugv = UgvParams::default();
    let mut c = TrackingController::new(TrackingConfig::default(), &ugv);
    let mut cart = Cart { pose: Pose2::new(0.0, 0.0, 0.0), speed: 0.0 };
    let mut arrivals = Vec::new();
    for k in 0..1200 {
        let cmd = c.step(k as f64 * 0.05, cart.pose, cart.speed, Some(plan));
        cart.advance(&cmd, &ugv, 0.05);
        arrivals.extend(c.take_arrival());
    }
    (arrivals, cart)
}

#[test]
fn at_the_end_of_a_plan_short_of_its_victim_it_arrives_at_a_standoff_within_the_limit() {
    let cfg = TrackingConfig::default();
    let ugv = UgvParams::default();
    // The plan (rear axle) ends at x = 30; the body centre then stands at 30 + wheelbase / 2.
    let centre_at_end = 30.0 + ugv.wheelbase_m / 2.0;
    let near = Plan { target: Point2::new(centre_at_end + 3.0, 1.0), ..straight(1, 30.0) };
    let (arrivals, cart) = follow(&near);
    assert_eq!(arrivals.len(), 1, "{arrivals:?}");
    let a = arrivals[0];
    assert_eq!(a.victim, near.target);
    assert!(a.standoff_m > cfg.arrival_radius_m && a.standoff_m <= cfg.max_standoff_m, "{a:?}");
    assert!(cart.speed.abs() < 0.05 && (cart.pose.x - 30.0).abs() < 0.6, "at rest at the end: {:?}", cart.pose);
    // Beyond the maximum standoff the end of the plan is no arrival: the cart holds there.
    let far = Plan { target: Point2::new(centre_at_end + cfg.max_standoff_m + 1.0, 0.0), ..straight(1, 30.0) };
    let (arrivals, cart) = follow(&far);
    assert!(arrivals.is_empty(), "{arrivals:?}");
    assert!(cart.speed.abs() < 0.05, "holding at the end");
}
