//! The planner section of a vehicle's config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Which A* heuristic the planner uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeuristicKind {
    /// The paper's h = ‖(x, y) − g‖ + λ·Δθ/π alone (Δθ: heading error toward the goal),
    /// divided by the top speed to be in seconds like the cost.
    Paper,
    /// The default: the larger of the paper's term and the 2D obstacle-aware distance from a
    /// Dijkstra field grown from the goal over the window (Nav2 Smac's "obstacle heuristic").
    /// The field sees walls the straight line does not, so a U-trap is not flooded; cells it
    /// cannot reach are pruned, and an unreachable start is a `NoPath` without a search.
    Combined,
}

/// How the SE(2) A* searches and when the vehicle replans.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerConfig {
    /// Heading bins of the (x, y, heading) lattice; 16 or more (72 = 5°).
    pub heading_bins: u32,
    /// λ of the paper's heuristic: 1.0 (hardware) or 2.5 (simulation).
    pub lambda: f64,
    /// Which heuristic.
    pub heuristic: HeuristicKind,
    /// The distance field of the combined heuristic is grown on the window coarsened by
    /// this factor (1 = full resolution; 2, the default, as Nav2 Smac does: 4x less work, at
    /// about a metre of heuristic error, never pruning a reachable cell).
    pub field_downsample: u32,
    /// Allow reverse primitives (off by default: the paper drives forward only).
    pub allow_reverse: bool,
    /// Road-wheel angle kept in reserve: arcs are planned for the body centre at
    /// `max_road_wheel_angle_deg` minus this, degrees, so the tracker has steering left to
    /// catch up with a path it lags behind (0 plans at full lock).
    pub steering_reserve_deg: f64,
    /// Travel time of a reverse motion relative to the same motion forward at the reverse
    /// speed limit.
    pub reverse_cost_factor: f64,
    /// Travel time of an arc relative to a straight of the same length: a small premium
    /// that breaks ties between equal-time routes toward straighter ones (1.0 = pure time).
    pub turn_cost_factor: f64,
    /// The goal counts as reached within this distance, metres (within a cell for a goal
    /// moved out of an obstacle's margin).
    pub goal_tolerance_m: f64,
    /// A goal inside an (inflated) obstacle moves to the nearest non-occupied cell within
    /// this radius, metres; none there means `NoPath`.
    pub goal_search_radius_m: f64,
    /// When the vehicle's own cell reads occupied (it is inside an obstacle's dilation), the
    /// first motions may pass occupied cells within this distance of the start, metres, so
    /// the vehicle can back out of a margin instead of freezing.
    pub start_escape_radius_m: f64,
    /// Give up (`NoPath`) after this many expansions.
    pub max_expansions: u32,
    /// Replan when the vehicle is farther than this from its path, metres.
    pub replan_off_path_m: f64,
    /// A new obstacle within this distance of the remaining path forces a replan, metres.
    /// 0 by default: the window is already dilated by the half-width plus the localisation
    /// margin, so an occupied cell under the centre line *is* the swept footprint touching
    /// an obstacle. A positive margin also fires for changes beside a path that hugs an old
    /// obstacle, which brings back the replan oscillation this rule exists to avoid.
    pub replan_clearance_m: f64,
    /// While heading for a proxy goal, replan when less than this much path remains,
    /// metres (the window has moved on and the real goal is farther).
    pub replan_proxy_remaining_m: f64,
    /// While no path exists, plan again at most this often, seconds (every new window and
    /// pose would otherwise start a search that fails again).
    pub no_path_replan_s: f64,
    /// A target not joined to the vehicle at all (no drivable point near it, or no way to it
    /// at any heading) for this long, on windows that enclose the whole operating area, is
    /// reported `Unreachable`, seconds. A target merely out of reach of the current pose
    /// (facing a wall too closely to turn) stays `NoPath`: recovery backs off.
    pub unreachable_after_s: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            heading_bins: 16,
            lambda: 1.0,
            heuristic: HeuristicKind::Combined,
            field_downsample: 2,
            allow_reverse: false,
            steering_reserve_deg: 3.0,
            reverse_cost_factor: 2.0,
            turn_cost_factor: 1.05,
            goal_tolerance_m: 1.0,
            goal_search_radius_m: 4.0,
            start_escape_radius_m: 1.5,
            max_expansions: 400_000,
            replan_off_path_m: 2.0,
            replan_clearance_m: 0.0,
            replan_proxy_remaining_m: 15.0,
            no_path_replan_s: 1.0,
            unreachable_after_s: 5.0,
        }
    }
}

impl Validate for PlannerConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("heading_bins", f64::from(self.heading_bins), 16.0, 360.0);
        v.range("lambda", self.lambda, 0.0, 100.0);
        v.range("field_downsample", f64::from(self.field_downsample), 1.0, 8.0);
        v.range("steering_reserve_deg", self.steering_reserve_deg, 0.0, 20.0);
        v.range("reverse_cost_factor", self.reverse_cost_factor, 1.0, 100.0);
        v.range("turn_cost_factor", self.turn_cost_factor, 1.0, 10.0);
        v.range("goal_tolerance_m", self.goal_tolerance_m, 0.05, 20.0);
        v.range("goal_search_radius_m", self.goal_search_radius_m, 0.0, 50.0);
        v.range("start_escape_radius_m", self.start_escape_radius_m, 0.0, 20.0);
        v.range("max_expansions", f64::from(self.max_expansions), 1.0, 1e8);
        v.positive("replan_off_path_m", self.replan_off_path_m);
        v.range("replan_clearance_m", self.replan_clearance_m, 0.0, 20.0);
        v.range("replan_proxy_remaining_m", self.replan_proxy_remaining_m, 0.0, 1000.0);
        v.range("no_path_replan_s", self.no_path_replan_s, 0.0, 60.0);
        v.range("unreachable_after_s", self.unreachable_after_s, 0.0, 600.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_keys_parse() {
        let mut v = Validator::new();
        PlannerConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let c: PlannerConfig = toml::from_str("heading_bins = 72\nlambda = 2.5\nheuristic = \"paper\"\n").unwrap();
        assert_eq!((c.heading_bins, c.lambda, c.heuristic), (72, 2.5, HeuristicKind::Paper));
        assert!(toml::from_str::<PlannerConfig>("bins = 3\n").is_err());
        let mut v = Validator::new();
        PlannerConfig { heading_bins: 8, ..Default::default() }.validate(&mut v);
        assert_eq!(v.into_problems()[0].0, "heading_bins");
    }
}
