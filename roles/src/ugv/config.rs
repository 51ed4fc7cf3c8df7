//! The sections of the UGV's vehicle file its cores take.

use glide_emergency_brake::EmergencyBrakeConfig;
use glide_mapping::MappingConfig;
use glide_ordering::OrderingConfig;
use glide_params::{UgvParams, Validate, Validator};
use glide_planner::PlannerConfig;
use glide_recovery::RecoveryConfig;
use glide_scout_tasking::ScoutTaskingConfig;
use glide_tracking::TrackingConfig;
use serde::{Deserialize, Serialize};

use super::departure::DepartureConfig;

/// The cores' settings of a ground vehicle, as `config/ugv.toml` holds them (sections of the
/// same names; missing ones take their defaults).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct UgvConfig {
    /// Vehicle limits and geometry.
    pub ugv: UgvParams,
    /// The mission map and its planning window.
    pub mapping: MappingConfig,
    /// The lattice planner and its replan rule.
    pub planner: PlannerConfig,
    /// The victim visit order.
    pub ordering: OrderingConfig,
    /// The scout's tasks along the plan.
    pub scout_tasking: ScoutTaskingConfig,
    /// The path-tracking controller.
    pub tracking: TrackingConfig,
    /// The immobilisation watchdog and local recovery.
    pub recovery: RecoveryConfig,
    /// Emergency braking on the LiDAR, between arbitration and drive-by-wire.
    pub emergency_brake: EmergencyBrakeConfig,
    /// The departure check: waiting for the scout's first look before setting off.
    pub departure: DepartureConfig,
}

impl Validate for UgvConfig {
    fn validate(&self, v: &mut Validator) {
        v.section("ugv", &self.ugv);
        v.section("mapping", &self.mapping);
        v.section("planner", &self.planner);
        v.section("ordering", &self.ordering);
        v.section("scout_tasking", &self.scout_tasking);
        v.section("tracking", &self.tracking);
        v.section("recovery", &self.recovery);
        v.section("emergency_brake", &self.emergency_brake);
        v.section("departure", &self.departure);
    }
}
