//! The `[emergency_brake]` section of the UGV config. The footprint, the wheelbase, the
//! steering limit and the largest acceleration come from `UgvParams`, not from here.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Emergency-braking settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmergencyBrakeConfig {
    /// Check every command against the LiDAR; `false` passes every command through
    /// unchecked (the vehicle then has no emergency braking).
    pub enabled: bool,
    /// From an obstacle entering the LiDAR's view to the brake biting: the LiDAR's
    /// revolution, one command period, the brake actuator's response, seconds. The vehicle
    /// covers `v × reaction_s` before it starts to slow.
    pub reaction_s: f64,
    /// Deceleration the cart surely reaches at full brake on the worst ground it drives on,
    /// m/s²: the braking distance is `v² / (2 × decel_mps2)`.
    pub decel_mps2: f64,
    /// Distance kept beyond the reaction and braking distances, along the arc, metres.
    pub margin_m: f64,
    /// Braking is released only once the envelope of the command to resume has been clear
    /// this long without a break, seconds.
    pub clear_hold_s: f64,
    /// LiDAR evidence or a pose older than this brakes as an obstacle would (a LiDAR that
    /// has gone silent sees nothing), seconds.
    pub max_evidence_age_s: f64,
}

impl Default for EmergencyBrakeConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            reaction_s: 0.3,
            decel_mps2: 2.5,
            margin_m: 0.3,
            clear_hold_s: 1.0,
            max_evidence_age_s: 0.5,
        }
    }
}

impl EmergencyBrakeConfig {
    /// The envelope's length along the arc at speed `v` (m/s): reaction distance, braking
    /// distance and margin, metres.
    pub fn reach_m(&self, v: f64) -> f64 {
        let v = v.abs();
        v * self.reaction_s + v * v / (2.0 * self.decel_mps2) + self.margin_m
    }

    /// `clear_hold_s` in whole microseconds.
    pub fn clear_hold_us(&self) -> u64 {
        seconds_to_us(self.clear_hold_s)
    }

    /// `max_evidence_age_s` in whole microseconds.
    pub fn max_evidence_age_us(&self) -> u64 {
        seconds_to_us(self.max_evidence_age_s)
    }
}

/// Non-negative seconds to whole microseconds (validated values only).
fn seconds_to_us(s: f64) -> u64 {
    (s.max(0.0) * 1e6).round() as u64
}

impl Validate for EmergencyBrakeConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("reaction_s", self.reaction_s, 0.0, 5.0);
        v.range("decel_mps2", self.decel_mps2, 0.1, 15.0);
        v.range("margin_m", self.margin_m, 0.0, 10.0);
        v.range("clear_hold_s", self.clear_hold_s, 0.0, 60.0);
        v.range("max_evidence_age_s", self.max_evidence_age_s, 0.01, 10.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        let mut v = Validator::new();
        EmergencyBrakeConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let c: EmergencyBrakeConfig = toml::from_str("margin_m = 0.5\nenabled = false").unwrap();
        assert_eq!((c.margin_m, c.enabled), (0.5, false));
        assert!(toml::from_str::<EmergencyBrakeConfig>("decel = 3.0").is_err(), "unknown keys are errors");
        let mut v = Validator::new();
        EmergencyBrakeConfig { decel_mps2: 0.0, clear_hold_s: f64::NAN, ..Default::default() }.validate(&mut v);
        let problems = v.into_problems();
        let keys: Vec<&str> = problems.iter().map(|p| p.0.as_str()).collect();
        assert_eq!(keys, ["decel_mps2", "clear_hold_s"]);
        assert!(problems[0].1.contains("expected 0.1 ..= 15"), "{}", problems[0].1);
    }

    #[test]
    fn the_reach_is_reaction_braking_and_margin() {
        let c = EmergencyBrakeConfig { reaction_s: 0.5, decel_mps2: 2.0, margin_m: 0.25, ..Default::default() };
        // 2 m/s: 1.0 m while reacting, 1.0 m braking, 0.25 m kept.
        assert!((c.reach_m(2.0) - 2.25).abs() < 1e-12);
        assert!((c.reach_m(-2.0) - 2.25).abs() < 1e-12, "reversing reaches as far");
        assert_eq!(c.reach_m(0.0), 0.25);
    }
}
