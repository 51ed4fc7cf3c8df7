//! The A* heuristics: the paper's, and the default combination with the distance field.

use std::f64::consts::PI;

use glide_messages::geometry::Point2;

use crate::lattice::wrap;
use crate::{DistanceField, HeuristicKind};

/// A heuristic bound to one goal, in seconds (the cost's unit).
#[derive(Debug, Clone, Copy)]
pub struct Heuristic<'a> {
    kind: HeuristicKind,
    lambda: f64,
    inv_speed: f64,
    goal: Point2,
    tolerance_m: f64,
    field: Option<&'a DistanceField>,
}

impl<'a> Heuristic<'a> {
    /// A heuristic toward `goal` (reached within `tolerance_m`) at top speed `speed_mps`.
    /// [`HeuristicKind::Combined`] reads `field`, which must have been computed from the
    /// goal's cell over the same grid; without a field it acts as [`HeuristicKind::Paper`].
    pub fn new(
        kind: HeuristicKind,
        lambda: f64,
        speed_mps: f64,
        goal: Point2,
        tolerance_m: f64,
        field: Option<&'a DistanceField>,
    ) -> Self {
        let field = if kind == HeuristicKind::Combined { field } else { None };
        Self { kind, lambda, inv_speed: 1.0 / speed_mps.max(1e-3), goal, tolerance_m, field }
    }

    /// The kind in use.
    pub fn kind(&self) -> HeuristicKind {
        self.kind
    }

    /// The paper's h = ‖(x, y) − g‖ + λ·Δθ/π, Δθ the heading's error toward the goal
    /// (0 once within the tolerance), divided by the top speed.
    pub fn paper(&self, x: f64, y: f64, heading_rad: f64) -> f64 {
        let (dx, dy) = (self.goal.x - x, self.goal.y - y);
        let d = (dx * dx + dy * dy).sqrt();
        if d <= self.tolerance_m {
            return 0.0;
        }
        let dtheta = wrap(heading_rad - dy.atan2(dx)).abs();
        (d + self.lambda * dtheta / PI) * self.inv_speed
    }

    /// The estimate at a pose; `None` when the field says the goal cannot be reached from
    /// its cell (the node is pruned).
    pub fn estimate(&self, x: f64, y: f64, heading_rad: f64) -> Option<f64> {
        match self.field {
            None => Some(self.paper(x, y, heading_rad)),
            Some(f) => self.with_field(x, y, heading_rad, f.metres_at(Point2::new(x, y))),
        }
    }

    /// The combined estimate at a pose given the field's distance of its cell, metres
    /// (`None`: unreachable, the node is pruned): what [`Heuristic::estimate`] returns with
    /// a field, for a caller that reads the field itself (the planner's lazily grown one).
    pub fn with_field(&self, x: f64, y: f64, heading_rad: f64, field_m: Option<f64>) -> Option<f64> {
        let m = field_m?;
        let field = (m - self.tolerance_m).max(0.0) * self.inv_speed;
        // The paper's term is at most (d + λ) / v (Δθ ≤ π): skip its arctangent when the
        // field's term is larger (with a margin far above rounding: the same value).
        let (dx, dy) = (self.goal.x - x, self.goal.y - y);
        let d = (dx * dx + dy * dy).sqrt();
        if d <= self.tolerance_m || field > (d + self.lambda) * self.inv_speed * (1.0 + 1e-9) {
            return Some(field.max(0.0));
        }
        Some(self.paper(x, y, heading_rad).max(field))
    }
}
