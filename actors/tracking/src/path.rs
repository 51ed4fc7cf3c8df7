//! The plan as a polyline with arc lengths, and where the vehicle is along it.

use glide_messages::{Point2, Pose2};

/// How far past the last progress point the closest point is searched for, metres: far
/// more than the vehicle covers between two steps, far less than the way round a U-turn,
/// so a path passing near itself does not make the vehicle jump ahead.
const SEARCH_AHEAD_M: f64 = 10.0;

/// A plan's polyline with cumulative arc lengths, and the vehicle's progress along it.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct TrackedPath {
    points: Vec<Point2>,
    arc_m: Vec<f64>,
    progress_segment: usize,
    /// No progress yet on this path: search all of it (a new plan need not start where
    /// the vehicle is).
    fresh: bool,
}

/// Where the vehicle is relative to the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPosition {
    /// Arc length of the closest point, metres.
    pub arc_m: f64,
    /// Distance from the vehicle to that point, metres.
    pub offset_m: f64,
    /// Arc length left to the end, metres.
    pub remaining_m: f64,
}

impl TrackedPath {
    /// Replace the path with `poses` (reusing the buffers) and restart progress. Returns
    /// false, leaving the path empty, when a pose is not finite.
    pub fn reset(&mut self, poses: &[Pose2]) -> bool {
        self.points.clear();
        self.arc_m.clear();
        self.progress_segment = 0;
        self.fresh = true;
        if poses.iter().any(|p| !p.position().is_finite()) {
            return false;
        }
        let mut s = 0.0;
        for p in poses {
            if let Some(last) = self.points.last() {
                s += last.distance(p.position());
            }
            self.points.push(p.position());
            self.arc_m.push(s);
        }
        true
    }

    /// True when there is no point to track.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Total length, metres.
    pub fn length_m(&self) -> f64 {
        self.arc_m.last().copied().unwrap_or(0.0)
    }

    /// Advance progress to the closest point to `p` among the next segments.
    pub fn locate(&mut self, p: Point2) -> Option<PathPosition> {
        let first = *self.points.first()?;
        if self.points.len() == 1 {
            return Some(PathPosition { arc_m: 0.0, offset_m: first.distance(p), remaining_m: 0.0 });
        }
        let last_segment = self.points.len() - 2;
        let from = self.progress_segment.min(last_segment);
        let horizon = if self.fresh { f64::INFINITY } else { self.arc_m[from] + SEARCH_AHEAD_M };
        self.fresh = false;
        let mut best = (f64::INFINITY, from, 0.0);
        for k in (from..=last_segment).take_while(|&k| self.arc_m[k] <= horizon) {
            let (a, b) = (self.points[k], self.points[k + 1]);
            let len2 = (b.x - a.x).powi(2) + (b.y - a.y).powi(2);
            let t = if len2 > 0.0 {
                (((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = Point2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
            let d = q.distance(p);
            if d < best.0 {
                best = (d, k, t);
            }
        }
        let (offset_m, k, t) = best;
        self.progress_segment = k;
        let arc_m = self.arc_m[k] + t * (self.arc_m[k + 1] - self.arc_m[k]);
        Some(PathPosition { arc_m, offset_m, remaining_m: self.length_m() - arc_m })
    }

    /// The point at arc length `s`, clamped to the path.
    pub fn point_at(&self, s: f64) -> Option<Point2> {
        let n = self.points.len();
        if n == 0 {
            return None;
        }
        let k = self.arc_m.partition_point(|&a| a <= s).clamp(1, n.max(2) - 1);
        if n == 1 {
            return Some(self.points[0]);
        }
        let (a, b) = (self.points[k - 1], self.points[k]);
        let len = self.arc_m[k] - self.arc_m[k - 1];
        let t = if len > 0.0 { ((s - self.arc_m[k - 1]) / len).clamp(0.0, 1.0) } else { 1.0 };
        Some(Point2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)))
    }

    /// The largest curvature (turn angle per metre between successive segments) on the
    /// path between arc lengths `from_m` and `from_m + preview_m`, 1/m.
    pub fn max_curvature(&self, from_m: f64, preview_m: f64) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 1..self.points.len().saturating_sub(1) {
            if self.arc_m[k] < from_m {
                continue;
            }
            if self.arc_m[k] > from_m + preview_m {
                break;
            }
            let (a, b, c) = (self.points[k - 1], self.points[k], self.points[k + 1]);
            let (l1, l2) = (a.distance(b), b.distance(c));
            if l1 <= 1e-6 || l2 <= 1e-6 {
                continue;
            }
            let turn = ((b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x))
                .atan2((b.x - a.x) * (c.x - b.x) + (b.y - a.y) * (c.y - b.y));
            worst = worst.max(turn.abs() / (0.5 * (l1 + l2)));
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poses(points: &[(f64, f64)]) -> Vec<Pose2> {
        points.iter().map(|&(x, y)| Pose2::new(x, y, 0.0)).collect()
    }

    #[test]
    fn locates_along_an_l_and_measures_its_corner() {
        let mut p = TrackedPath::default();
        assert!(p.reset(&poses(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0), (2.0, 2.0)])));
        let at = p.locate(Point2::new(1.5, -0.5)).unwrap();
        assert!(
            (at.arc_m - 1.5).abs() < 1e-12 && (at.offset_m - 0.5).abs() < 1e-12 && (at.remaining_m - 2.5).abs() < 1e-12
        );
        assert_eq!(p.point_at(3.5), Some(Point2::new(2.0, 1.5)));
        assert_eq!(p.point_at(99.0), Some(Point2::new(2.0, 2.0)));
        assert_eq!(p.point_at(-1.0), Some(Point2::new(0.0, 0.0)));
        let k = p.max_curvature(0.0, 10.0);
        assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{k}");
        assert_eq!(p.max_curvature(2.5, 10.0), 0.0, "past the corner");
        assert!(!p.reset(&poses(&[(0.0, f64::NAN)])));
        assert!(p.is_empty());
    }

    #[test]
    fn progress_does_not_jump_to_a_nearby_later_leg() {
        // Out 30 m east, back 30 m west 1 m to the north: a U.
        let mut pts: Vec<(f64, f64)> = (0..=30).map(|x| (x as f64, 0.0)).collect();
        pts.extend((0..=30).rev().map(|x| (x as f64, 1.0)));
        let mut p = TrackedPath::default();
        p.reset(&poses(&pts));
        // Start on the way out, then at x = 5 but nearer the return leg: still on the way out.
        p.locate(Point2::new(1.0, 0.0)).unwrap();
        let at = p.locate(Point2::new(5.0, 0.6)).unwrap();
        assert!((at.arc_m - 5.0).abs() < 1e-9, "{at:?}");
    }
}
