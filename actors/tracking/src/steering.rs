//! Road-wheel angle limiting: angle, rate and acceleration, for any step length.
//!
//! The limiter keeps the invariant `rate² / (2 a) ≤` the distance left to the angle limit
//! in the direction of motion. Every step it picks the rate closest to the one that reaches
//! the desired angle without overshoot, inside `[rate − a·dt, rate + a·dt] ∩ [−r_max, r_max]`
//! and below the largest rate from which it can still stop before the angle limit. With
//! the invariant, decelerating by `a·dt` is always admissible, so that set is never empty
//! and the angle limit is never crossed — whatever the sequence of step lengths.

/// Stateful limiter of the commanded road-wheel angle (radians, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringLimiter {
    max_angle: f64,
    max_rate: f64,
    max_accel: f64,
    angle: f64,
    rate: f64,
}

impl SteeringLimiter {
    /// The commanded angle (rad) and its rate (rad/s) now: the limiter's state, its limits
    /// being its config.
    pub fn state(&self) -> (f64, f64) {
        (self.angle, self.rate)
    }

    /// Take up an angle and rate [`SteeringLimiter::state`] gave, in place of its own.
    pub fn set_state(&mut self, (angle, rate): (f64, f64)) {
        self.angle = angle;
        self.rate = rate;
    }

    /// A limiter at angle 0, at rest. Limits are magnitudes; non-positive or non-finite
    /// ones are treated as 0 (the angle then stays at 0).
    pub fn new(max_angle_rad: f64, max_rate_rps: f64, max_accel_rps2: f64) -> Self {
        let sane = |x: f64| if x.is_finite() && x > 0.0 { x } else { 0.0 };
        Self {
            max_angle: sane(max_angle_rad),
            max_rate: sane(max_rate_rps),
            max_accel: sane(max_accel_rps2),
            angle: 0.0,
            rate: 0.0,
        }
    }

    /// The angle last commanded, radians.
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// The rate of the last step, rad/s.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    /// Largest rate `r ≥ 0` with `r·dt + r²/(2a) ≤ d`: moving at `r` for this step and then
    /// braking at `a` stays within `d`.
    fn stopping_rate(&self, d: f64, dt: f64) -> f64 {
        let a = self.max_accel;
        if a <= 0.0 {
            return 0.0;
        }
        (a * ((dt * dt + 2.0 * d.max(0.0) / a).sqrt() - dt)).max(0.0)
    }

    /// Move toward `desired` (radians; NaN holds the current angle) over `dt` seconds and
    /// return the new angle. A non-positive or non-finite `dt` changes nothing.
    pub fn step(&mut self, desired: f64, dt: f64) -> f64 {
        if !(dt.is_finite() && dt > 0.0) {
            return self.angle;
        }
        let target = if desired.is_finite() { desired.clamp(-self.max_angle, self.max_angle) } else { self.angle };
        let e = target - self.angle;
        let toward = e.signum() * self.stopping_rate(e.abs(), dt);
        let dv = self.max_accel * dt;
        let upper = self.max_rate.min(self.rate + dv).min(self.stopping_rate(self.max_angle - self.angle, dt));
        let lower = (-self.max_rate).max(self.rate - dv).max(-self.stopping_rate(self.max_angle + self.angle, dt));
        // Never empty by the invariant; rounding could make it a hair so, then slow down.
        let rate = if lower <= upper { toward.clamp(lower, upper) } else { 0.5 * (lower + upper) };
        let angle = (self.angle + rate * dt).clamp(-self.max_angle, self.max_angle);
        self.rate = (angle - self.angle) / dt;
        self.angle = angle;
        self.angle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ANGLE: f64 = std::f64::consts::FRAC_PI_6; // 30°
    const RATE: f64 = 0.6981; // 40°/s
    const ACCEL: f64 = 0.1745; // 10°/s²

    #[test]
    fn a_step_demand_ramps_with_bounded_acceleration_and_settles_without_overshoot() {
        let mut s = SteeringLimiter::new(ANGLE, RATE, ACCEL);
        let dt = 0.02;
        let (mut prev_angle, mut prev_rate) = (0.0, 0.0);
        let mut max_angle: f64 = 0.0;
        for _ in 0..1000 {
            let a = s.step(0.3, dt);
            let rate = (a - prev_angle) / dt;
            assert!(rate.abs() <= RATE + 1e-9);
            assert!((rate - prev_rate).abs() / dt <= ACCEL + 1e-6);
            max_angle = max_angle.max(a);
            (prev_angle, prev_rate) = (a, rate);
        }
        assert!(max_angle <= 0.3 + 1e-9, "no overshoot: {max_angle}");
        assert!((s.angle() - 0.3).abs() < 1e-6, "settled at {}", s.angle());
        // 0.3 rad at 10°/s² from rest: bang-bang takes 2·√(0.3/a) ≈ 2.6 s in continuous
        // time; discrete steps may gain a few steps on it, no more (the ramp really is limited).
        let mut fresh = SteeringLimiter::new(ANGLE, RATE, ACCEL);
        let t_at = (1..=1000).find(|_| (fresh.step(0.3, dt) - 0.3).abs() < 1e-3).unwrap() as f64 * dt;
        assert!(t_at >= 2.0 * (0.29 / ACCEL).sqrt() - 5.0 * dt, "{t_at}");
    }

    #[test]
    fn never_crosses_the_angle_limit_even_with_long_steps() {
        let mut s = SteeringLimiter::new(ANGLE, RATE, ACCEL);
        for dt in [0.01, 3.0, 0.5, 10.0, 0.001, 2.0] {
            let a = s.step(10.0, dt);
            assert!(a <= ANGLE);
        }
        assert!(s.step(f64::NAN, 0.1).is_finite());
        let held = s.angle();
        assert_eq!(s.step(-1.0, 0.0), held);
        assert_eq!(s.step(-1.0, f64::NAN), held);
    }
}
