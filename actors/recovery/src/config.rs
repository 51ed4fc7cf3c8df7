//! The recovery section of the UGV config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Recovery settings. Reverse speed limit and footprint come from `UgvParams`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecoveryConfig {
    /// Y: how long motion must be commanded without progress, seconds.
    pub progress_window_s: f64,
    /// X: progress below this over the window means immobilised, metres.
    pub min_progress_m: f64,
    /// A commanded speed at least this large (and no brake request) counts as motion
    /// commanded, m/s.
    pub min_commanded_speed_mps: f64,
    /// How long the vehicle stands still before backing off, seconds.
    pub stop_hold_s: f64,
    /// Brake ratio while stopped during recovery.
    pub stop_brake: f64,
    /// How far to back off, metres (0 disables backing off).
    pub back_off_distance_m: f64,
    /// Reverse speed while backing off, m/s (capped at `UgvParams::max_reverse_speed_mps`).
    pub back_off_speed_mps: f64,
    /// Backing off ends after this long even if the distance was not reached, seconds.
    pub back_off_timeout_s: f64,
    /// From the pose's reference point (the rear axle centre) to the front bumper, metres.
    pub front_of_pose_m: f64,
    /// Depth of the blocking area beyond the bumper, metres.
    pub blocking_depth_m: f64,
    /// Extra width of the blocking area on each side of the vehicle, metres.
    pub blocking_margin_m: f64,
    /// A new `RecoveryRequest` is possible only after the vehicle has driven this far under
    /// tracking since it last asked (backing off does not count), metres.
    pub rearm_progress_m: f64,
    /// No-path trigger: the planner has reported `NoPath` this long while the vehicle stood
    /// (nearly) still, seconds. A wall closer than the turning radius leaves no forward path
    /// and the tracking controller then commands no motion, so the immobilisation watchdog
    /// never fires.
    pub no_path_s: f64,
    /// Moving farther than this from where the `NoPath` report found the vehicle restarts the
    /// no-path clock (it is not standing still), metres.
    pub no_path_stationary_m: f64,
    /// How far to back off straight in a no-path recovery, metres (0: stop and replan only).
    pub no_path_back_off_m: f64,
    /// A no-path back-off ends after this long even if the distance was not reached, seconds.
    pub no_path_back_off_timeout_s: f64,
    /// No-path recoveries per episode before giving up (the planner's `NoPath` then stands).
    /// An episode ends once the vehicle has driven `rearm_progress_m` under tracking.
    pub max_no_path_attempts: u32,
    /// Backing off stops (or never starts) once the free straight travel the shell reports in
    /// its direction (see `RecoveryWatchdog::set_clearance`) is this small, metres.
    pub min_back_off_clearance_m: f64,
    /// How long the area that immobilised the vehicle stays occupied in its map whatever the
    /// LiDAR reports meanwhile (the vehicle's own evidence: it could not pass), seconds.
    pub blocked_hold_s: f64,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        Self {
            progress_window_s: 5.0,
            min_progress_m: 0.5,
            min_commanded_speed_mps: 0.2,
            stop_hold_s: 1.0,
            stop_brake: 0.7,
            back_off_distance_m: 1.5,
            back_off_speed_mps: 0.5,
            back_off_timeout_s: 6.0,
            front_of_pose_m: 3.0,
            blocking_depth_m: 1.5,
            blocking_margin_m: 0.25,
            rearm_progress_m: 3.0,
            no_path_s: 2.0,
            no_path_stationary_m: 0.3,
            no_path_back_off_m: 3.0,
            no_path_back_off_timeout_s: 12.0,
            max_no_path_attempts: 3,
            min_back_off_clearance_m: 0.3,
            blocked_hold_s: 120.0,
        }
    }
}

impl Validate for RecoveryConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("progress_window_s", self.progress_window_s, 0.5, 600.0);
        v.range("min_progress_m", self.min_progress_m, 0.0, 100.0);
        v.range("min_commanded_speed_mps", self.min_commanded_speed_mps, 0.01, 10.0);
        v.range("stop_hold_s", self.stop_hold_s, 0.0, 60.0);
        v.range("stop_brake", self.stop_brake, 0.0, 1.0);
        v.range("back_off_distance_m", self.back_off_distance_m, 0.0, 20.0);
        v.range("back_off_speed_mps", self.back_off_speed_mps, 0.0, 5.0);
        v.range("back_off_timeout_s", self.back_off_timeout_s, 0.0, 120.0);
        v.range("front_of_pose_m", self.front_of_pose_m, -20.0, 20.0);
        v.range("blocking_depth_m", self.blocking_depth_m, 0.0, 20.0);
        v.range("blocking_margin_m", self.blocking_margin_m, 0.0, 5.0);
        v.range("rearm_progress_m", self.rearm_progress_m, 0.0, 1000.0);
        v.range("no_path_s", self.no_path_s, 0.1, 600.0);
        v.range("no_path_stationary_m", self.no_path_stationary_m, 0.0, 10.0);
        v.range("no_path_back_off_m", self.no_path_back_off_m, 0.0, 20.0);
        v.range("no_path_back_off_timeout_s", self.no_path_back_off_timeout_s, 0.0, 120.0);
        v.range("min_back_off_clearance_m", self.min_back_off_clearance_m, 0.0, 10.0);
        v.range("blocked_hold_s", self.blocked_hold_s, 0.0, 3600.0);
        v.check("max_no_path_attempts", self.max_no_path_attempts <= 100, "at most 100");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_toml_is_strict() {
        let mut v = Validator::new();
        RecoveryConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let c: RecoveryConfig = toml::from_str("progress_window_s = 8.0\nmin_progress_m = 0.3").unwrap();
        assert_eq!((c.progress_window_s, c.min_progress_m), (8.0, 0.3));
        assert!(toml::from_str::<RecoveryConfig>("window_s = 8.0").is_err());
        let mut v = Validator::new();
        RecoveryConfig { progress_window_s: 0.0, stop_brake: f64::NAN, ..Default::default() }.validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|p| p.0).collect();
        assert_eq!(keys, vec!["progress_window_s", "stop_brake"]);
        let mut v = Validator::new();
        RecoveryConfig { no_path_s: 0.0, no_path_back_off_m: -1.0, max_no_path_attempts: 1000, ..Default::default() }
            .validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|p| p.0).collect();
        assert_eq!(keys, vec!["no_path_s", "no_path_back_off_m", "max_no_path_attempts"]);
    }
}
