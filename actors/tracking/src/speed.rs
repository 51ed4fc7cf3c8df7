//! Speed setpoint shaping and the brake request.
//!
//! Split of duties: the drive-by-wire envelope closes the pedal loop on the target speed
//! we send. Here a PID on the measured speed *shapes that setpoint*: the target is the
//! desired speed plus a bounded correction, so a steady shortfall of the envelope's loop
//! (a grade, a soft surface) is made up by the integral term. Increases are ramped at the
//! vehicle's acceleration limit; decreases pass at once (slowing is never delayed). When the
//! vehicle runs faster than desired beyond a margin, an explicit brake ratio is requested,
//! proportional to the excess; at standstill with nothing to do, a holding brake.

use crate::config::TrackingConfig;

/// PID state of the speed setpoint.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpeedShaper {
    integral_m: f64,
    last_speed_mps: Option<f64>,
    last_target_mps: f64,
}

/// What the shaper asks of the envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCommand {
    /// Target speed, m/s, in `[0, max_speed]`.
    pub target_mps: f64,
    /// Extra brake ratio, `[0, 1]`.
    pub brake: f64,
}

impl SpeedShaper {
    /// Forget the integral and the ramp (after a stop or a fault).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// The command for `desired_mps` at measured `speed_mps` after `dt` seconds (both
    /// finite, `dt > 0`), the setpoint capped at `max_speed_mps` and ramped up at
    /// `max_accel_mps2`.
    pub fn step(
        &mut self,
        cfg: &TrackingConfig,
        desired_mps: f64,
        speed_mps: f64,
        dt: f64,
        max_speed_mps: f64,
        max_accel_mps2: f64,
    ) -> SpeedCommand {
        let desired = desired_mps.clamp(0.0, max_speed_mps);
        let overspeed = speed_mps - desired - cfg.overspeed_margin_mps;
        let mut brake = (cfg.overspeed_brake_per_mps * overspeed).clamp(0.0, 1.0);
        if desired <= 0.0 {
            self.reset();
            if speed_mps.abs() < cfg.standstill_mps {
                brake = brake.max(cfg.hold_brake);
            }
            return SpeedCommand { target_mps: 0.0, brake };
        }
        let error = desired - speed_mps;
        let bound = cfg.max_speed_correction_mps;
        let derivative = self.last_speed_mps.map_or(0.0, |last| -(speed_mps - last) / dt);
        self.last_speed_mps = Some(speed_mps);
        // Integrate, then clamp the integral's contribution: anti-windup.
        let mut integral = self.integral_m + error * dt;
        if cfg.speed_ki > 0.0 {
            integral = integral.clamp(-bound / cfg.speed_ki, bound / cfg.speed_ki);
        } else {
            integral = 0.0;
        }
        self.integral_m = integral;
        let correction =
            (cfg.speed_kp * error + cfg.speed_ki * integral + cfg.speed_kd * derivative).clamp(-bound, bound);
        let ramped_cap = self.last_target_mps + max_accel_mps2 * dt;
        let target = (desired + correction).clamp(0.0, max_speed_mps).min(ramped_cap);
        self.last_target_mps = target;
        SpeedCommand { target_mps: target, brake }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_makes_up_a_steady_shortfall_within_its_bound() {
        let cfg = TrackingConfig::default();
        let mut s = SpeedShaper::default();
        // The envelope delivers only 80 % of the target (a grade): the setpoint must rise.
        let mut speed = 0.0;
        let mut last = SpeedCommand { target_mps: 0.0, brake: 0.0 };
        for _ in 0..3000 {
            last = s.step(&cfg, 1.5, speed, 0.02, 2.0, 1.0);
            speed = 0.8 * last.target_mps;
        }
        assert!(last.target_mps > 1.5 + 0.2, "setpoint raised: {}", last.target_mps);
        assert!(last.target_mps <= 1.5 + cfg.max_speed_correction_mps + 1e-9);
        assert_eq!(last.brake, 0.0);
    }

    #[test]
    fn overspeed_brakes_stop_holds_and_the_ramp_limits_rises_only() {
        let cfg = TrackingConfig::default();
        let mut s = SpeedShaper::default();
        let c = s.step(&cfg, 1.0, 2.0, 0.1, 2.0, 1.0);
        assert!((c.brake - cfg.overspeed_brake_per_mps * (1.0 - cfg.overspeed_margin_mps)).abs() < 1e-12);
        let mut s = SpeedShaper::default();
        let c = s.step(&cfg, 2.0, 0.0, 0.1, 2.0, 1.0);
        assert!((c.target_mps - 0.1).abs() < 1e-12, "ramped: {}", c.target_mps);
        let stop = s.step(&cfg, 0.0, 0.05, 0.1, 2.0, 1.0);
        assert_eq!(stop, SpeedCommand { target_mps: 0.0, brake: cfg.hold_brake });
        let c = s.step(&cfg, 5.0, 1.9, 100.0, 2.0, 1.0);
        assert!(c.target_mps <= 2.0);
    }
}
