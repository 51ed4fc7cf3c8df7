//! The scout-tasking section of the UGV config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// The optional adaptive lead offset (the paper's future work). Off by default: the fixed
/// `lead_offset_m` applies.
///
/// `lead = clamp(lead_offset_m + speed_gain_s · |speed| + known_gain_m · known_fraction,
/// min_m, max_m)`, where `known_fraction` is the share of grid cells along the next
/// `lead_offset_m` of the plan that are already observed (free or occupied). A faster
/// vehicle needs its warning earlier; a stretch ahead that is already mapped gains nothing
/// from another look, so the scout moves on to what is still unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveLeadConfig {
    /// Use the adaptive lead offset.
    pub enabled: bool,
    /// Extra lead per m/s of vehicle speed, seconds.
    pub speed_gain_s: f64,
    /// Extra lead when the whole stretch ahead is already observed, metres.
    pub known_gain_m: f64,
    /// Smallest lead, metres.
    pub min_m: f64,
    /// Largest lead, metres.
    pub max_m: f64,
}

impl Default for AdaptiveLeadConfig {
    fn default() -> Self {
        Self { enabled: false, speed_gain_s: 5.0, known_gain_m: 15.0, min_m: 10.0, max_m: 40.0 }
    }
}

impl Validate for AdaptiveLeadConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("speed_gain_s", self.speed_gain_s, 0.0, 60.0);
        v.range("known_gain_m", self.known_gain_m, 0.0, 200.0);
        v.range("min_m", self.min_m, 0.0, 500.0);
        v.range("max_m", self.max_m, 0.0, 500.0);
        v.check("max_m", self.max_m >= self.min_m, format!("{} is below min_m ({})", self.max_m, self.min_m));
    }
}

/// Scout tasking settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScoutTaskingConfig {
    /// How far ahead of the vehicle along its plan the scout looks, metres.
    pub lead_offset_m: f64,
    /// How often a task is sent, hertz.
    pub rate_hz: f64,
    /// Flight altitude asked of the scout, metres above ground.
    pub altitude_m: f64,
    /// The optional adaptive lead offset.
    pub adaptive: AdaptiveLeadConfig,
}

impl Default for ScoutTaskingConfig {
    fn default() -> Self {
        Self { lead_offset_m: 15.0, rate_hz: 2.0, altitude_m: 15.0, adaptive: AdaptiveLeadConfig::default() }
    }
}

impl Validate for ScoutTaskingConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("lead_offset_m", self.lead_offset_m, 0.0, 500.0);
        v.range("rate_hz", self.rate_hz, 0.01, 50.0);
        v.range("altitude_m", self.altitude_m, 2.0, 120.0);
        v.section("adaptive", &self.adaptive);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &ScoutTaskingConfig) -> Vec<String> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems().into_iter().map(|p| p.0).collect()
    }

    #[test]
    fn defaults_are_the_paper_numbers_and_valid() {
        let c = ScoutTaskingConfig::default();
        assert_eq!((c.lead_offset_m, c.altitude_m, c.adaptive.enabled), (15.0, 15.0, false));
        assert!(problems(&c).is_empty());
    }

    #[test]
    fn toml_overrides_and_rejects_unknown_keys() {
        let c: ScoutTaskingConfig = toml::from_str("rate_hz = 1.0\n[adaptive]\nenabled = true").unwrap();
        assert_eq!(c.rate_hz, 1.0);
        assert!(c.adaptive.enabled);
        assert_eq!(c.adaptive.max_m, AdaptiveLeadConfig::default().max_m);
        assert!(toml::from_str::<ScoutTaskingConfig>("lead_m = 3").is_err());
        let bad = ScoutTaskingConfig {
            rate_hz: 0.0,
            adaptive: AdaptiveLeadConfig { min_m: 50.0, ..Default::default() },
            ..Default::default()
        };
        assert_eq!(problems(&bad), vec!["rate_hz", "adaptive.max_m"]);
    }
}
