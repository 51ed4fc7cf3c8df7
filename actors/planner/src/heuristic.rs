//! The A* heuristics: the paper's, and the default combination with the distance field.

use std::f64::consts::PI;

use glide_messages::geometry::Point2;

use crate::lattice::wrap;

/// A heuristic bound to one goal, in seconds (the cost's unit): the paper's term
/// ([`Heuristic::paper`]) and its combination with a distance field's value, which the
/// caller reads from the field it keeps ([`Heuristic::with_field`]; the planner grows its
/// field lazily).
#[derive(Debug, Clone, Copy)]
pub struct Heuristic {
    lambda: f64,
    inv_speed: f64,
    goal: Point2,
    tolerance_m: f64,
}

impl Heuristic {
    /// A heuristic toward `goal` (reached within `tolerance_m`) at top speed `speed_mps`.
    pub fn new(lambda: f64, speed_mps: f64, goal: Point2, tolerance_m: f64) -> Self {
        Self { lambda, inv_speed: 1.0 / speed_mps.max(1e-3), goal, tolerance_m }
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

    /// The combined estimate ([`crate::HeuristicKind::Combined`]) at a pose given the
    /// field's distance of its cell, metres: the larger of the paper's term and the field's
    /// travel time (`None`: unreachable, the node is pruned).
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
