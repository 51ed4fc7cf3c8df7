//! The area that blocked the vehicle: a rectangle just beyond its bumper.

use glide_messages::grid::GridGeometry;
use glide_messages::{Point2, Pose2};

/// An oriented rectangle in ENU, corners counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlockingArea {
    /// Corners, metres.
    pub corners: [Point2; 4],
}

impl BlockingArea {
    /// The rectangle from `near_m` to `far_m` along the heading of `pose` (negative = behind
    /// it), `half_width_m` to each side.
    pub fn ahead_of(pose: Pose2, near_m: f64, far_m: f64, half_width_m: f64) -> Self {
        let (s, c) = pose.heading_rad.sin_cos();
        let at = |along: f64, left: f64| Point2::new(pose.x + c * along - s * left, pose.y + s * along + c * left);
        let (a, b) = if near_m <= far_m { (near_m, far_m) } else { (far_m, near_m) };
        Self { corners: [at(a, -half_width_m), at(b, -half_width_m), at(b, half_width_m), at(a, half_width_m)] }
    }

    /// True when `p` is inside or on the edge.
    pub fn contains(&self, p: Point2) -> bool {
        (0..4).all(|i| {
            let (a, b) = (self.corners[i], self.corners[(i + 1) % 4]);
            (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) >= -1e-9
        })
    }

    /// The cells of `geometry` whose centres lie inside: what the mapper marks occupied.
    pub fn cells(&self, geometry: &GridGeometry) -> Vec<(u32, u32)> {
        let (mut lo, mut hi) = (self.corners[0], self.corners[0]);
        for c in &self.corners[1..] {
            lo = Point2::new(lo.x.min(c.x), lo.y.min(c.y));
            hi = Point2::new(hi.x.max(c.x), hi.y.max(c.y));
        }
        if !(lo.is_finite() && hi.is_finite()) || geometry.is_empty() || geometry.resolution_m <= 0.0 {
            return Vec::new();
        }
        let r = geometry.resolution_m;
        let to_cell = |v: f64, o: f64, n: u32| ((v - o) / r).floor().clamp(0.0, f64::from(n) - 1.0) as u32;
        let (x0, x1) =
            (to_cell(lo.x, geometry.origin.x, geometry.width), to_cell(hi.x, geometry.origin.x, geometry.width));
        let (y0, y1) =
            (to_cell(lo.y, geometry.origin.y, geometry.height), to_cell(hi.y, geometry.origin.y, geometry.height));
        let mut out = Vec::new();
        for y in y0..=y1 {
            for x in x0..=x1 {
                if self.contains(geometry.center_of(x, y)) {
                    out.push((x, y));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_lies_ahead_of_the_bumper_and_lists_its_cells() {
        let area = BlockingArea::ahead_of(Pose2::new(10.0, 10.0, 0.0), 3.0, 4.5, 1.0);
        assert!(area.contains(Point2::new(13.5, 10.5)));
        assert!(!area.contains(Point2::new(12.5, 10.0)));
        assert!(!area.contains(Point2::new(13.5, 11.5)));
        let g = GridGeometry { origin: Point2::new(0.0, 0.0), resolution_m: 0.5, width: 60, height: 60 };
        let cells = area.cells(&g);
        // Centres 13.25, 13.75, 14.25 across 9.25 .. 10.75: 3 x 4.
        assert_eq!(cells.len(), 12, "{cells:?}");
        assert!(cells.iter().all(|&(x, y)| (26..=28).contains(&x) && (18..=21).contains(&y)));
        // Heading north: the area is north of the pose.
        let north = BlockingArea::ahead_of(Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2), 3.0, 4.5, 1.0);
        assert!(north.contains(Point2::new(0.0, 4.0)) && !north.contains(Point2::new(4.0, 0.0)));
        // Behind (reversing into something).
        let behind = BlockingArea::ahead_of(Pose2::new(0.0, 0.0, 0.0), -0.6, -2.1, 1.0);
        assert!(behind.contains(Point2::new(-1.5, 0.0)));
    }
}
