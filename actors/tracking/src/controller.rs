//! The tracking controller: one `step` per control tick.

use glide_messages::local::{ControlCommand, Plan, PlanStatus};
use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;

use crate::config::TrackingConfig;
use crate::path::TrackedPath;
use crate::speed::SpeedShaper;
use crate::steering::SteeringLimiter;

/// The vehicle reached the victim a plan led to: the order moves on.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Arrival {
    /// The plan that was followed.
    pub plan_seq: u64,
    /// Its target (the victim).
    pub victim: Point2,
    /// The distance from the body centre to the victim, metres: within the arrival radius,
    /// or up to the maximum standoff when the plan ended short of it.
    pub standoff_m: f64,
    /// When, seconds (the `now_s` of the step).
    pub at_s: f64,
}

/// What set the speed of the last command (for accounting where a mission's time goes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
pub enum SpeedLimit {
    /// Not tracking: stopped and holding (no plan, arrived, off the path, a fault).
    #[default]
    Holding,
    /// The cruise speed.
    Cruise,
    /// The lateral-acceleration cap for the curvature ahead.
    Curvature,
    /// The deceleration toward the plan's end.
    GoalApproach,
    /// The cap that lets the steering's slew keep up.
    Steering,
}

/// Why the controller is not tracking, when it is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hold {
    /// Nothing to track (no plan, no path, idle, arrived, off the path): stop and hold.
    Stop,
    /// An input is not finite: stop with the fault brake.
    Fault,
}

/// Pure pursuit + shaped speed, limited to the vehicle's envelope.
#[derive(Debug, Clone)]
pub struct TrackingController {
    config: TrackingConfig,
    ugv: UgvParams,
    steering: SteeringLimiter,
    speed: SpeedShaper,
    path: TrackedPath,
    plan_seq: Option<u64>,
    arrived_seq: Option<u64>,
    pending_arrival: Option<Arrival>,
    last_time_s: Option<f64>,
    last: ControlCommand,
    limit: SpeedLimit,
}

/// What a [`TrackingController`] carries from one tick to the next: the steering's angle
/// and rate, the speed loop, the path and the progress along it, the arrival bookkeeping
/// and the last command (the limits and gains are its config).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ControllerState {
    steering: (f64, f64),
    speed: SpeedShaper,
    path: TrackedPath,
    plan_seq: Option<u64>,
    arrived_seq: Option<u64>,
    pending_arrival: Option<Arrival>,
    last_time_s: Option<f64>,
    last: ControlCommand,
    limit: SpeedLimit,
}

impl TrackingController {
    /// What the controller carries between ticks (see [`ControllerState`]).
    pub fn snapshot(&self) -> ControllerState {
        ControllerState {
            steering: self.steering.state(),
            speed: self.speed,
            path: self.path.clone(),
            plan_seq: self.plan_seq,
            arrived_seq: self.arrived_seq,
            pending_arrival: self.pending_arrival,
            last_time_s: self.last_time_s,
            last: self.last,
            limit: self.limit,
        }
    }

    /// Take up `state` in place of what the controller carries; its config stays its own.
    pub fn restore(&mut self, state: ControllerState) {
        self.steering.set_state(state.steering);
        self.speed = state.speed;
        self.path = state.path;
        self.plan_seq = state.plan_seq;
        self.arrived_seq = state.arrived_seq;
        self.pending_arrival = state.pending_arrival;
        self.last_time_s = state.last_time_s;
        self.last = state.last;
        self.limit = state.limit;
    }

    /// A controller at rest, road wheels straight.
    pub fn new(config: TrackingConfig, ugv: &UgvParams) -> Self {
        let steering = SteeringLimiter::new(
            ugv.max_road_wheel_angle_deg.to_radians(),
            ugv.max_steering_rate_dps.to_radians(),
            ugv.max_steering_accel_dps2.to_radians(),
        );
        Self {
            config,
            ugv: ugv.clone(),
            steering,
            speed: SpeedShaper::default(),
            path: TrackedPath::default(),
            plan_seq: None,
            arrived_seq: None,
            pending_arrival: None,
            last_time_s: None,
            last: ControlCommand::stop(0, 0.0),
            limit: SpeedLimit::Holding,
        }
    }

    /// The command for this tick.
    ///
    /// `now_s` is the vehicle's monotonic time in seconds (the command's stamp is it in
    /// microseconds); `speed_mps` the measured speed; `plan` the planner's latest plan.
    /// Guarantees, for any inputs: every output field is finite; `0 ≤ target_speed ≤
    /// max_speed_mps`; `0 ≤ brake ≤ 1`; `|road_wheel_angle| ≤ max_road_wheel_angle_deg`, and
    /// between two ticks whose times increase, the angle's rate and the change of that rate
    /// stay within `max_steering_rate_dps` and `max_steering_accel_dps2` (road wheel).
    ///
    /// A non-finite `now_s`, or time running backwards, returns a fault stop with the
    /// steering unchanged; the same `now_s` again returns the previous command. The first
    /// tick only starts the clock (a stop). Non-finite pose, speed or plan poses give a
    /// fault stop. A plan that reaches its goal is an [`Arrival`] (see
    /// [`Self::take_arrival`]) once the body centre is within `arrival_radius_m` of its
    /// target, or once the vehicle is at the plan's end with the target within
    /// `max_standoff_m` once it stands at the plan's end; the vehicle then holds until a plan with another
    /// sequence number comes.
    pub fn step(&mut self, now_s: f64, pose: Pose2, speed_mps: f64, plan: Option<&Plan>) -> ControlCommand {
        if !now_s.is_finite() || self.last_time_s.is_some_and(|t| now_s < t) {
            return self.fault_hold();
        }
        let Some(dt) = self.last_time_s.map(|t| now_s - t) else {
            self.last_time_s = Some(now_s);
            self.last = ControlCommand::stop(stamp_us(now_s), self.config.hold_brake);
            return self.last;
        };
        if dt <= 0.0 {
            return self.last;
        }
        self.last_time_s = Some(now_s);
        self.limit = SpeedLimit::Holding;
        let command = match self.track(now_s, pose, speed_mps, plan, dt) {
            Ok((angle, target, brake)) => ControlCommand {
                stamp_us: stamp_us(now_s),
                target_speed_mps: target,
                road_wheel_angle_rad: angle,
                brake,
            },
            Err(hold) => self.hold(now_s, hold, speed_mps, dt),
        };
        self.last = if command.is_finite() { command } else { self.hold(now_s, Hold::Fault, speed_mps, dt) };
        self.last
    }

    /// The arrival reported since the last call, if any (each arrival once).
    pub fn take_arrival(&mut self) -> Option<Arrival> {
        self.pending_arrival.take()
    }

    /// The last command made.
    pub fn last_command(&self) -> ControlCommand {
        self.last
    }

    /// What set the last command's speed.
    pub fn speed_limit(&self) -> SpeedLimit {
        self.limit
    }

    fn track(
        &mut self,
        now_s: f64,
        pose: Pose2,
        speed_mps: f64,
        plan: Option<&Plan>,
        dt: f64,
    ) -> Result<(f64, f64, f64), Hold> {
        if !pose.is_finite() || !speed_mps.is_finite() {
            return Err(Hold::Fault);
        }
        let plan = plan.ok_or(Hold::Stop)?;
        if !matches!(plan.status, PlanStatus::ReachesGoal | PlanStatus::ReachesProxyGoal) {
            return Err(Hold::Stop);
        }
        if self.plan_seq != Some(plan.seq) {
            self.plan_seq = Some(plan.seq);
            if !self.path.reset(&plan.poses) {
                self.plan_seq = None;
                return Err(Hold::Fault);
            }
        }
        if self.arrived_seq == Some(plan.seq) {
            return Err(Hold::Stop);
        }
        let here = pose.position();
        let at = self.path.locate(here);
        if plan.status == PlanStatus::ReachesGoal && plan.target.is_finite() {
            // `pose` is the rear axle; victims are judged from the body centre.
            let (s, c) = pose.heading_rad.sin_cos();
            let a = self.ugv.wheelbase_m / 2.0;
            let standoff_m = Point2::new(here.x + a * c, here.y + a * s).distance(plan.target);
            // At rest at the plan's end: as close as this plan gets.
            let at_end = speed_mps.abs() <= self.config.standstill_mps
                && at.is_some_and(|at| {
                    at.remaining_m <= self.config.end_of_path_m && at.offset_m <= self.config.max_path_offset_m
                });
            if standoff_m <= self.config.arrival_radius_m || (at_end && standoff_m <= self.config.max_standoff_m) {
                self.arrived_seq = Some(plan.seq);
                self.pending_arrival =
                    Some(Arrival { plan_seq: plan.seq, victim: plan.target, standoff_m, at_s: now_s });
                return Err(Hold::Stop);
            }
        }
        let at = at.ok_or(Hold::Stop)?;
        if at.offset_m > self.config.max_path_offset_m {
            return Err(Hold::Stop);
        }
        let cfg = &self.config;

        // Pure pursuit toward the point one lookahead ahead of the projection.
        let lookahead = (cfg.lookahead_min_m + cfg.lookahead_gain_s * speed_mps.abs()).min(cfg.lookahead_max_m);
        let aim = self.path.point_at(at.arc_m + lookahead).ok_or(Hold::Stop)?;
        let (dx, dy) = (aim.x - here.x, aim.y - here.y);
        let (s, c) = pose.heading_rad.sin_cos();
        let (ahead, left) = (c * dx + s * dy, -s * dx + c * dy);
        let distance = ahead.hypot(left);
        let curvature = if distance > 1e-3 { 2.0 * left / (distance * distance) } else { 0.0 };
        let desired_angle = (self.ugv.wheelbase_m * curvature).atan();
        let angle = self.steering.step(desired_angle, dt);

        // Speed: cruise, capped for the curvature ahead and commanded, and for the end.
        let bend = self.path.max_curvature(at.arc_m, cfg.curvature_preview_m).max(curvature.abs());
        let curve_cap = if bend > 1e-9 { (cfg.max_lateral_accel_mps2 / bend).sqrt() } else { f64::INFINITY };
        let end_cap = (2.0 * cfg.goal_decel_mps2 * at.remaining_m.max(0.0)).sqrt();
        let steer_cap = self.steering_cap(desired_angle, angle);
        let desired = cfg.cruise_speed_mps.min(curve_cap).min(end_cap).min(steer_cap);
        self.limit = [
            (curve_cap, SpeedLimit::Curvature),
            (end_cap, SpeedLimit::GoalApproach),
            (steer_cap, SpeedLimit::Steering),
        ]
        .into_iter()
        .find(|(cap, _)| *cap == desired)
        .map_or(SpeedLimit::Cruise, |(_, limit)| limit);
        let sc = self.speed.step(cfg, desired, speed_mps, dt, self.ugv.max_speed_mps, self.ugv.max_accel_mps2);
        Ok((angle, sc.target_mps, sc.brake))
    }

    /// The speed cap that keeps the lateral error the steering's lag causes within
    /// `steering_lag_error_m`: slewing a gap `Δ` (road wheel, rad) takes `t(Δ)` within the
    /// steering's rate and acceleration limits, during which the curvature error falls from
    /// `Δ / L` to 0 and the vehicle drifts about `Δ d² / (3 L)` sideways over the distance `d`
    /// it covers, so `d ≤ √(3 L e / Δ)` and `v ≤ d / t(Δ)` (never below
    /// `min_steering_speed_mps`).
    fn steering_cap(&self, desired: f64, angle: f64) -> f64 {
        let cfg = &self.config;
        let max = self.ugv.max_road_wheel_angle_deg.to_radians();
        let gap = (desired.clamp(-max, max) - angle).abs();
        let a = self.ugv.max_steering_accel_dps2.to_radians();
        let r = self.ugv.max_steering_rate_dps.to_radians();
        if gap <= 1e-6 || a <= 0.0 || r <= 0.0 {
            return f64::INFINITY;
        }
        let t = if gap <= r * r / a { 2.0 * (gap / a).sqrt() } else { gap / r + r / a };
        let d = (3.0 * self.ugv.wheelbase_m * cfg.steering_lag_error_m / gap).sqrt();
        (d / t).max(cfg.min_steering_speed_mps)
    }

    /// A stop: steering held (its rate brought to rest within limits), speed 0.
    fn hold(&mut self, now_s: f64, hold: Hold, speed_mps: f64, dt: f64) -> ControlCommand {
        let angle = self.steering.step(self.steering.angle(), dt);
        let brake = match hold {
            Hold::Fault => {
                self.speed.reset();
                self.config.fault_brake
            }
            Hold::Stop => {
                let speed = if speed_mps.is_finite() { speed_mps } else { 0.0 };
                let sc = self.speed.step(&self.config, 0.0, speed, dt, self.ugv.max_speed_mps, self.ugv.max_accel_mps2);
                sc.brake
            }
        };
        ControlCommand { stamp_us: stamp_us(now_s), target_speed_mps: 0.0, road_wheel_angle_rad: angle, brake }
    }

    fn fault_hold(&mut self) -> ControlCommand {
        self.speed.reset();
        self.last = ControlCommand {
            stamp_us: self.last.stamp_us,
            target_speed_mps: 0.0,
            road_wheel_angle_rad: self.steering.angle(),
            brake: self.config.fault_brake,
        };
        self.last
    }
}

/// Seconds to microseconds, saturating (negative → 0).
fn stamp_us(now_s: f64) -> u64 {
    if now_s > 0.0 {
        (now_s * 1e6).round() as u64
    } else {
        0
    }
}
