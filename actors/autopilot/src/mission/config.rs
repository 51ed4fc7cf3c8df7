//! `[autopilot.mission]`: the goal searcher's survey, flown by PX4 in AUTO.MISSION.

use std::path::{Path, PathBuf};

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::mission::plan::{Plan, PlanError};

/// Where the mission comes from, how it is uploaded and started.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionConfig {
    /// Upload a mission and fly it in AUTO.MISSION (the goal-searching role). Exclusive with
    /// `offboard.enabled`.
    pub enabled: bool,
    /// A QGroundControl `.plan` file, relative to the config file. None: a lawn-mower survey
    /// generated over the geofence (`offboard.geofence_enu_m`, else the fleet's area).
    pub plan: Option<PathBuf>,
    /// The generated survey's altitude above the take-off point, metres.
    pub altitude_m: f64,
    /// Lowest altitude a mission item may ask for (plan or generated), metres.
    pub min_altitude_m: f64,
    /// Highest altitude a mission item may ask for, metres.
    pub max_altitude_m: f64,
    /// Overlap of neighbouring transects' camera footprints (the `[camera]`'s horizontal field
    /// of view at `altitude_m`), as a fraction of the footprint's width.
    pub side_overlap: f64,
    /// The generated survey stays this far inside the geofence, metres.
    pub fence_margin_m: f64,
    /// A generated waypoint counts as reached this close (MAV_CMD_NAV_WAYPOINT param 2), metres.
    pub acceptance_radius_m: f64,
    /// Arm the vehicle once PX4 is in AUTO.MISSION. Off: the pilot arms (and PX4 starts the
    /// mission when armed).
    pub auto_arm: bool,
    /// Send MISSION_CLEAR_ALL before the upload.
    pub clear_first: bool,
    /// Wait this long for the autopilot's next request or acknowledgement before resending
    /// what was sent last, seconds.
    pub item_timeout_s: f64,
    /// Resends of one message before the upload fails.
    pub max_retries: u32,
    /// Resend an unconfirmed mode or arm command after this long, seconds.
    pub command_retry_s: f64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            plan: None,
            altitude_m: 15.0,
            min_altitude_m: 5.0,
            max_altitude_m: 30.0,
            side_overlap: 0.2,
            fence_margin_m: 2.0,
            acceptance_radius_m: 2.0,
            auto_arm: false,
            clear_first: false,
            item_timeout_s: 1.5,
            max_retries: 5,
            command_retry_s: 1.0,
        }
    }
}

impl MissionConfig {
    /// This config with a relative `plan` path taken relative to `dir` (the config file's).
    pub fn resolved(mut self, dir: &Path) -> Self {
        if let Some(p) = self.plan.as_mut().filter(|p| p.is_relative()) {
            *p = dir.join(&*p);
        }
        self
    }
}

impl Validate for MissionConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("min_altitude_m", self.min_altitude_m, 1.0, 120.0);
        v.range("max_altitude_m", self.max_altitude_m, 1.0, 120.0);
        v.check("max_altitude_m", self.max_altitude_m >= self.min_altitude_m, "must be >= min_altitude_m");
        v.range("altitude_m", self.altitude_m, self.min_altitude_m, self.max_altitude_m);
        v.range("side_overlap", self.side_overlap, 0.0, 0.9);
        v.range("fence_margin_m", self.fence_margin_m, 0.0, 50.0);
        v.range("acceptance_radius_m", self.acceptance_radius_m, 0.5, 20.0);
        v.range("item_timeout_s", self.item_timeout_s, 0.1, 30.0);
        v.range("max_retries", f64::from(self.max_retries), 0.0, 100.0);
        v.range("command_retry_s", self.command_retry_s, 0.1, 10.0);
        if let (true, Some(path)) = (self.enabled, &self.plan) {
            match Plan::load(path) {
                Ok(plan) if plan.items.is_empty() => v.fail("plan", format!("{}: no mission items", path.display())),
                Ok(_) => {}
                Err(e @ PlanError::Read { .. }) => v.fail("plan", e.to_string()),
                Err(e) => v.fail("plan", format!("{}: {e}", path.display())),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &MissionConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn the_plan_is_relative_to_the_config_file_and_checked_when_enabled() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = MissionConfig { enabled: true, plan: Some("survey.plan".into()), ..Default::default() };
        let cfg = cfg.resolved(dir.path());
        assert_eq!(cfg.plan.as_deref(), Some(dir.path().join("survey.plan").as_path()));
        let absolute = MissionConfig { plan: Some("/etc/glide/s.plan".into()), ..Default::default() };
        assert_eq!(absolute.clone().resolved(dir.path()), absolute);

        let missing = problems(&cfg);
        assert!(missing.len() == 1 && missing[0].0 == "plan" && missing[0].1.contains("cannot read"), "{missing:?}");
        std::fs::write(dir.path().join("survey.plan"), r#"{"fileType": "Plan", "mission": {"items": []}}"#).unwrap();
        assert!(problems(&cfg)[0].1.ends_with("survey.plan: no mission items"), "{:?}", problems(&cfg));
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/survey.plan"),
            dir.path().join("survey.plan"),
        )
        .unwrap();
        assert!(problems(&cfg).is_empty());
        std::fs::write(
            dir.path().join("survey.plan"),
            r#"{"fileType": "Plan", "mission": {"items": [{"type": "X"}]}}"#,
        )
        .unwrap();
        let bad = problems(&cfg);
        assert!(bad[0].1.contains("survey.plan: mission.items[0]: item type `X`"), "{bad:?}");
        // Not flown: not read.
        assert!(problems(&MissionConfig { enabled: false, ..cfg }).is_empty());
    }

    #[test]
    fn defaults_are_valid_and_bad_values_named() {
        assert!(problems(&MissionConfig::default()).is_empty());
        let c = MissionConfig { altitude_m: 3.0, side_overlap: 0.95, acceptance_radius_m: 0.0, ..Default::default() };
        let keys: Vec<String> = problems(&c).into_iter().map(|p| p.0).collect();
        assert_eq!(keys, ["altitude_m", "side_overlap", "acceptance_radius_m"]);
    }
}
