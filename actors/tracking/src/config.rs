//! The tracking section of the UGV config. Vehicle limits (top speed, steering angle, rate
//! and acceleration, wheelbase) come from `UgvParams`, not from here.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Tracking controller settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingConfig {
    /// Control rate of the actor shell, hertz (PACMOD expects commands at about 30 Hz).
    pub rate_hz: f64,
    /// Pure-pursuit lookahead at standstill, metres.
    pub lookahead_min_m: f64,
    /// Extra lookahead per m/s of speed, seconds.
    pub lookahead_gain_s: f64,
    /// Largest lookahead, metres.
    pub lookahead_max_m: f64,
    /// Speed on straight, open path, m/s (capped at `UgvParams::max_speed_mps`).
    pub cruise_speed_mps: f64,
    /// Lateral acceleration allowed in curves: `v ≤ √(a / κ)`, m/s².
    pub max_lateral_accel_mps2: f64,
    /// How far ahead the path's curvature is looked at, metres.
    pub curvature_preview_m: f64,
    /// Lateral error allowed to build up while the steering slews to the angle pure pursuit
    /// asks for: the speed is capped so that the distance covered during the slew (at the
    /// vehicle's steering rate and acceleration limits) drifts no farther, metres.
    pub steering_lag_error_m: f64,
    /// The steering cap never asks for less than this, m/s (keep it above the recovery
    /// watchdog's `min_commanded_speed_mps`, so a slow slew still counts as motion).
    pub min_steering_speed_mps: f64,
    /// Deceleration planned toward the plan's end: `v ≤ √(2 a d)`, m/s².
    pub goal_decel_mps2: f64,
    /// With its body centre within this distance of a victim (a plan that reaches its goal)
    /// the vehicle has arrived, metres.
    pub arrival_radius_m: f64,
    /// At the end of a plan to a victim it cannot get within `arrival_radius_m` of (the
    /// victim lies inside an obstacle's margin), the vehicle has arrived at a standoff when
    /// the victim is at most this far from its body centre, metres.
    pub max_standoff_m: f64,
    /// Within this much of a plan's end, and below `standstill_mps`, the vehicle stands at
    /// its end, metres.
    pub end_of_path_m: f64,
    /// Farther than this from the plan, the vehicle stops and waits for a replan, metres.
    pub max_path_offset_m: f64,
    /// Speed PID: proportional gain on the speed error (m/s per m/s).
    pub speed_kp: f64,
    /// Speed PID: integral gain (m/s per m).
    pub speed_ki: f64,
    /// Speed PID: derivative gain on the measured speed (m/s per m/s²).
    pub speed_kd: f64,
    /// Largest correction the PID may add to or take from the shaped speed, m/s (also the
    /// anti-windup bound of the integral term).
    pub max_speed_correction_mps: f64,
    /// Speed above the shaped speed tolerated before an explicit brake request, m/s.
    pub overspeed_margin_mps: f64,
    /// Brake pedal ratio per m/s of speed beyond the margin.
    pub overspeed_brake_per_mps: f64,
    /// Brake ratio holding the vehicle once stopped at a goal or without a plan.
    pub hold_brake: f64,
    /// Below this speed the vehicle counts as stopped, m/s.
    pub standstill_mps: f64,
    /// Brake ratio when an input is not finite or time runs backwards (the envelope's
    /// deadman value).
    pub fault_brake: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            rate_hz: 30.0,
            lookahead_min_m: 3.0,
            lookahead_gain_s: 1.5,
            lookahead_max_m: 10.0,
            cruise_speed_mps: 2.0,
            max_lateral_accel_mps2: 0.5,
            curvature_preview_m: 6.0,
            steering_lag_error_m: 0.2,
            min_steering_speed_mps: 0.3,
            goal_decel_mps2: 0.5,
            arrival_radius_m: 2.0,
            max_standoff_m: 5.0,
            end_of_path_m: 0.5,
            max_path_offset_m: 5.0,
            speed_kp: 0.3,
            speed_ki: 0.1,
            speed_kd: 0.0,
            max_speed_correction_mps: 0.5,
            overspeed_margin_mps: 0.3,
            overspeed_brake_per_mps: 0.5,
            hold_brake: 0.3,
            standstill_mps: 0.1,
            fault_brake: 0.7,
        }
    }
}

impl Validate for TrackingConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("rate_hz", self.rate_hz, 1.0, 200.0);
        v.positive("lookahead_min_m", self.lookahead_min_m);
        v.range("lookahead_gain_s", self.lookahead_gain_s, 0.0, 20.0);
        v.range("lookahead_max_m", self.lookahead_max_m, 0.1, 100.0);
        v.check(
            "lookahead_max_m",
            self.lookahead_max_m >= self.lookahead_min_m,
            format!("{} is below lookahead_min_m ({})", self.lookahead_max_m, self.lookahead_min_m),
        );
        v.range("cruise_speed_mps", self.cruise_speed_mps, 0.0, 10.0);
        v.positive("max_lateral_accel_mps2", self.max_lateral_accel_mps2);
        v.range("curvature_preview_m", self.curvature_preview_m, 0.0, 100.0);
        v.positive("steering_lag_error_m", self.steering_lag_error_m);
        v.range("min_steering_speed_mps", self.min_steering_speed_mps, 0.0, 10.0);
        v.positive("goal_decel_mps2", self.goal_decel_mps2);
        v.positive("arrival_radius_m", self.arrival_radius_m);
        v.range("max_standoff_m", self.max_standoff_m, 0.0, 50.0);
        v.check(
            "max_standoff_m",
            self.max_standoff_m >= self.arrival_radius_m,
            format!("{} is below arrival_radius_m ({})", self.max_standoff_m, self.arrival_radius_m),
        );
        v.range("end_of_path_m", self.end_of_path_m, 0.05, 5.0);
        v.positive("max_path_offset_m", self.max_path_offset_m);
        v.range("speed_kp", self.speed_kp, 0.0, 10.0);
        v.range("speed_ki", self.speed_ki, 0.0, 10.0);
        v.range("speed_kd", self.speed_kd, 0.0, 10.0);
        v.range("max_speed_correction_mps", self.max_speed_correction_mps, 0.0, 5.0);
        v.range("overspeed_margin_mps", self.overspeed_margin_mps, 0.0, 5.0);
        v.range("overspeed_brake_per_mps", self.overspeed_brake_per_mps, 0.0, 10.0);
        v.range("hold_brake", self.hold_brake, 0.0, 1.0);
        v.range("standstill_mps", self.standstill_mps, 0.0, 1.0);
        v.range("fault_brake", self.fault_brake, 0.0, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_unknown_keys_are_rejected() {
        let mut v = Validator::new();
        TrackingConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let c: TrackingConfig = toml::from_str("arrival_radius_m = 1.5").unwrap();
        assert_eq!(c.arrival_radius_m, 1.5);
        assert!(toml::from_str::<TrackingConfig>("arrival_m = 1.5").is_err());
        let mut v = Validator::new();
        TrackingConfig { lookahead_max_m: 1.0, fault_brake: 2.0, ..Default::default() }.validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|p| p.0).collect();
        assert_eq!(keys, vec!["lookahead_max_m", "fault_brake"]);
    }
}
