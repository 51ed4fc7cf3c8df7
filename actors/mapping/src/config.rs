//! The mapping section of a vehicle's config.

use glide_params::{UgvParams, Validate, Validator};
use serde::{Deserialize, Serialize};

/// How the mission map accumulates evidence and how large the planning window is.
///
/// Log-odds defaults are OctoMap's (hit +0.85, miss −0.405, clamp [−2, 3.5]). A cell reads
/// occupied above `occupied_above_log_odds` (0.0, probability 0.5, OctoMap's threshold) and
/// free below `free_below_log_odds` (−0.4, one miss from unknown); in between, and never
/// observed, it reads unknown. With these numbers one obstacle hit marks an unknown cell
/// occupied and it survives two later misses (an aerial footprint that arrives just after the
/// obstacle report of the same capture does not erase it), while three misses without a new
/// hit release it. Over free belief a LiDAR hit marks the cell at once and aerial hits add up
/// (`aerial_hits_discard_free`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MappingConfig {
    /// Cell edge of the mission map and the planning window, metres.
    pub resolution_m: f64,
    /// Planning-window columns (300 in the paper; 20 for the 10 m *Local* window).
    pub window_width_cells: u32,
    /// Planning-window rows.
    pub window_height_cells: u32,
    /// The window is re-centred on the vehicle once it is this many cells (Chebyshev) off
    /// centre; re-centring rebuilds the whole window, so a little hysteresis saves work.
    pub recenter_threshold_cells: u32,
    /// Log-odds added by an obstacle observation.
    pub hit_log_odds: f64,
    /// Log-odds added by a free observation (negative).
    pub miss_log_odds: f64,
    /// Lower clamp of the log-odds.
    pub min_log_odds: f64,
    /// Upper clamp of the log-odds.
    pub max_log_odds: f64,
    /// A cell is occupied when its log-odds is above this.
    pub occupied_above_log_odds: f64,
    /// A cell is free when its log-odds is below this.
    pub free_below_log_odds: f64,
    /// Added to the vehicle's half-width when obstacles are dilated: aerial georeferencing,
    /// the vehicle's own localisation error and the tracking error about the planned body
    /// centre, metres (the lock-step ablation validates 0.5 m).
    pub localisation_margin_m: f64,
    /// Largest side of an accepted polygon's bounding box, metres; larger ones are rejected
    /// as malformed (a corrupt report must not make the mapper rasterise a continent).
    pub max_polygon_extent_m: f64,
    /// Whether an aerial obstacle hit discards the cell's free belief as a LiDAR hit does
    /// (off: aerial evidence adds up, so a cell reads occupied when about half the frames
    /// that saw it reported it; see the evidence rules).
    pub aerial_hits_discard_free: bool,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            resolution_m: 0.5,
            window_width_cells: 300,
            window_height_cells: 300,
            recenter_threshold_cells: 4,
            hit_log_odds: 0.85,
            miss_log_odds: -0.405,
            min_log_odds: -2.0,
            max_log_odds: 3.5,
            occupied_above_log_odds: 0.0,
            free_below_log_odds: -0.4,
            localisation_margin_m: 0.5,
            max_polygon_extent_m: 500.0,
            aerial_hits_discard_free: false,
        }
    }
}

impl MappingConfig {
    /// The dilation radius of obstacles in the planning window: half the vehicle's width plus
    /// the localisation margin, metres.
    pub fn inflation_radius_m(&self, ugv: &UgvParams) -> f64 {
        ugv.width_m / 2.0 + self.localisation_margin_m
    }
}

impl Validate for MappingConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("resolution_m", self.resolution_m, 0.05, 10.0);
        v.range("window_width_cells", f64::from(self.window_width_cells), 4.0, 4096.0);
        v.range("window_height_cells", f64::from(self.window_height_cells), 4.0, 4096.0);
        v.range("recenter_threshold_cells", f64::from(self.recenter_threshold_cells), 0.0, 64.0);
        v.range("hit_log_odds", self.hit_log_odds, 0.01, 10.0);
        v.range("miss_log_odds", self.miss_log_odds, -10.0, -0.01);
        v.range("min_log_odds", self.min_log_odds, -20.0, -0.01);
        v.range("max_log_odds", self.max_log_odds, 0.01, 20.0);
        v.check(
            "free_below_log_odds",
            self.min_log_odds < self.free_below_log_odds && self.free_below_log_odds <= self.occupied_above_log_odds,
            "must lie in min_log_odds < free_below_log_odds <= occupied_above_log_odds",
        );
        v.check(
            "occupied_above_log_odds",
            self.occupied_above_log_odds < self.max_log_odds && self.occupied_above_log_odds < self.hit_log_odds,
            "must be below max_log_odds and below hit_log_odds (one hit must mark a cell occupied)",
        );
        v.range("localisation_margin_m", self.localisation_margin_m, 0.0, 10.0);
        v.range("max_polygon_extent_m", self.max_polygon_extent_m, 1.0, 10_000.0);
        v.check(
            "recenter_threshold_cells",
            2 * self.recenter_threshold_cells < self.window_width_cells.min(self.window_height_cells),
            "must be less than half the window",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &MappingConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert!(problems(&MappingConfig::default()).is_empty());
        let bad = MappingConfig { free_below_log_odds: 1.0, resolution_m: 0.0, ..MappingConfig::default() };
        let keys: Vec<String> = problems(&bad).into_iter().map(|(k, _)| k).collect();
        assert!(keys.contains(&"resolution_m".to_owned()), "{keys:?}");
        assert!(keys.contains(&"free_below_log_odds".to_owned()), "{keys:?}");
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let r: Result<MappingConfig, _> = toml::from_str("resolution_m = 0.5\nbogus = 1\n");
        assert!(r.is_err());
        let ok: MappingConfig = toml::from_str("window_width_cells = 20\nwindow_height_cells = 20\n").unwrap();
        assert_eq!(ok.window_width_cells, 20);
        assert_eq!(ok.resolution_m, 0.5);
    }
}
