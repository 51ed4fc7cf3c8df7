//! In-vehicle messages between the actors of one process.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::geometry::{CellBox, Point2, Pose2};
use crate::grid::GridGeometry;

/// What the tracking controller asks of the drive-by-wire actor. Road-wheel terms; the
/// drive-by-wire envelope clamps and rate-limits every field before it reaches the bus.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ControlCommand {
    /// When the command was made, microseconds of the vehicle's monotonic clock.
    pub stamp_us: u64,
    /// Target speed, m/s (negative = reverse).
    pub target_speed_mps: f64,
    /// Road-wheel angle, radians, positive = left.
    pub road_wheel_angle_rad: f64,
    /// Extra brake request, pedal ratio 0..1 (0 lets the speed loop decide).
    pub brake: f64,
}

impl ControlCommand {
    /// A command that stops the vehicle with the given brake ratio.
    pub const fn stop(stamp_us: u64, brake: f64) -> Self {
        Self { stamp_us, target_speed_mps: 0.0, road_wheel_angle_rad: 0.0, brake }
    }

    /// True when every field is finite.
    pub fn is_finite(&self) -> bool {
        self.target_speed_mps.is_finite() && self.road_wheel_angle_rad.is_finite() && self.brake.is_finite()
    }
}

/// Why a plan is what it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PlanStatus {
    /// A path to the goal itself.
    ReachesGoal,
    /// A path to a proxy goal on the planning window's boundary.
    ReachesProxyGoal,
    /// No collision-free path exists on the current map: a reported state, not a failure.
    NoPath,
    /// The target has not been joined to the vehicle at all (at any heading) for a while,
    /// on windows that enclose the whole operating area: more of the map cannot open a way
    /// (unknown cells are already planned as free), so the target is given up.
    Unreachable,
    /// Nothing to plan for.
    Idle,
}

/// A path the planner published, for the tracking controller and scout tasking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Increases with every new plan.
    pub seq: u64,
    /// When it was planned, microseconds of the vehicle's monotonic clock.
    pub stamp_us: u64,
    /// The victim the plan is for (the vehicle's own position when idle).
    pub target: Point2,
    /// The goal planned to: the victim, the closest drivable point to it, or its proxy on
    /// the window boundary.
    pub goal: Point2,
    /// Outcome.
    pub status: PlanStatus,
    /// Poses from the vehicle to the goal, about one cell apart.
    pub poses: Vec<Pose2>,
}

impl Plan {
    /// Length of the path, metres.
    pub fn length_m(&self) -> f64 {
        self.poses.windows(2).map(|w| w[0].position().distance(w[1].position())).sum()
    }
}

/// The mapper's notice that the planning window changed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MapChange {
    /// Grid sequence number after the change.
    pub seq: u64,
    /// The cells that changed, in window coordinates.
    pub changed: CellBox,
    /// True when some cell became occupied (only these can invalidate a path).
    pub new_obstacles: bool,
}

/// A published planning window: where it lies, its cells and what changed. Mapping emits
/// it; the planner, recovery and the grid service read it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridUpdate {
    /// Where the window lies.
    pub geometry: GridGeometry,
    /// The cell codes (shared, so fan-out to several readers copies nothing).
    pub cells: Arc<[u8]>,
    /// What changed since the previous update.
    pub change: MapChange,
    /// The window covers the whole operating area: no cell outside it is drivable, so a
    /// plan that fails on it fails on any larger map.
    pub encloses_area: bool,
}
