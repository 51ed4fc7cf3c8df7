//! When to replan: on a new victim, on a new obstacle on the path, when off the path, and
//! when a proxy goal is nearly reached; never merely because the map changed.
//!
//! Replanning on every map update makes a vehicle oscillate between near-equal routes (a
//! known Nav2 complaint); a path that is still collision-free is kept.

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridView};
use glide_messages::local::{MapChange, Plan, PlanStatus};

use crate::PlannerConfig;

/// Why the planner should plan again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplanReason {
    /// There is no current plan (or it said `NoPath` and the map changed).
    NoPlan,
    /// The victim set changed.
    VictimAdded,
    /// A new obstacle lies on the remaining path.
    PathBlocked,
    /// The vehicle is farther from the path than the threshold.
    OffPath,
    /// The plan ends at a proxy goal and little of it remains.
    ProxyNearlyReached,
    /// Recovery moved the vehicle (backed off, blocked cells added) and asks for a new plan.
    Recovery,
    /// The plan ends at the closest drivable point to a victim inside an obstacle's
    /// margin, and the map now allows a closer one.
    CloserGoal,
}

/// The replan rule, with its thresholds from [`PlannerConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplanRule {
    off_path_m: f64,
    clearance_m: f64,
    proxy_remaining_m: f64,
    escape_radius_m: f64,
}

/// The index of the pose of `plan` nearest to `p`, and its distance; `None` for an empty
/// plan.
pub fn nearest_pose(poses: &[Pose2], p: Point2) -> Option<(usize, f64)> {
    poses.iter().map(|q| q.position().distance(p)).enumerate().min_by(|a, b| a.1.total_cmp(&b.1))
}

impl ReplanRule {
    /// The rule of a config.
    pub fn new(config: &PlannerConfig) -> Self {
        Self {
            off_path_m: config.replan_off_path_m,
            clearance_m: config.replan_clearance_m,
            proxy_remaining_m: config.replan_proxy_remaining_m,
            escape_radius_m: config.start_escape_radius_m,
        }
    }

    /// A victim was added: always replan.
    pub fn on_victim_added(&self) -> ReplanReason {
        ReplanReason::VictimAdded
    }

    /// The map changed. Replan only when the change brought new obstacles and one of the
    /// changed cells is now occupied on the remaining path (from the pose nearest the
    /// vehicle on), or within `replan_clearance_m` of it (0 by default). The window is dilated by the vehicle's
    /// half-width, so an occupied cell under the centre line is the swept footprint touching
    /// an obstacle. While the vehicle stands inside a dilation (the start-escape case), the
    /// poses within the escape radius are not checked: they were planned through it.
    pub fn on_map_change(
        &self,
        plan: Option<&Plan>,
        vehicle: Pose2,
        change: &MapChange,
        view: &GridView<'_>,
    ) -> Option<ReplanReason> {
        let Some(plan) = plan else {
            return Some(ReplanReason::NoPlan);
        };
        if plan.status == PlanStatus::NoPath || plan.poses.is_empty() {
            // The map is what stopped it: any change may open a way.
            return Some(ReplanReason::NoPlan);
        }
        if !change.new_obstacles || change.changed.is_empty() {
            return None;
        }
        let g = view.geometry;
        let (from, _) = nearest_pose(&plan.poses, vehicle.position())?;
        let inside_margin = view.state_at(vehicle.position()) == CellState::Occupied;
        let r = (self.clearance_m / g.resolution_m).ceil() as i64;
        for pose in &plan.poses[from..] {
            let p = pose.position();
            if inside_margin && p.distance(vehicle.position()) <= self.escape_radius_m {
                continue;
            }
            let Some((cx, cy)) = g.cell_of(p) else {
                continue;
            };
            for dy in -r..=r {
                for dx in -r..=r {
                    let (x, y) = (i64::from(cx) + dx, i64::from(cy) + dy);
                    if x < 0 || y < 0 || x >= i64::from(g.width) || y >= i64::from(g.height) {
                        continue;
                    }
                    let (x, y) = (x as u32, y as u32);
                    if r > 0 && g.center_of(x, y).distance(p) > self.clearance_m + g.resolution_m / 2.0 {
                        continue;
                    }
                    if change.changed.contains(x, y) && view.state(x, y) == CellState::Occupied {
                        return Some(ReplanReason::PathBlocked);
                    }
                }
            }
        }
        None
    }

    /// The vehicle moved. Replan when it is farther than `replan_off_path_m` from the path,
    /// or when the plan ends at a proxy goal and less than `replan_proxy_remaining_m` of it
    /// remains.
    pub fn on_pose(&self, plan: Option<&Plan>, vehicle: Pose2) -> Option<ReplanReason> {
        let Some(plan) = plan else {
            return Some(ReplanReason::NoPlan);
        };
        let Some((i, d)) = nearest_pose(&plan.poses, vehicle.position()) else {
            return (plan.status != PlanStatus::Idle).then_some(ReplanReason::NoPlan);
        };
        if d > self.off_path_m {
            return Some(ReplanReason::OffPath);
        }
        if plan.status == PlanStatus::ReachesProxyGoal {
            let remaining: f64 = plan.poses[i..].windows(2).map(|w| w[0].position().distance(w[1].position())).sum();
            if remaining < self.proxy_remaining_m {
                return Some(ReplanReason::ProxyNearlyReached);
            }
        }
        None
    }
}
