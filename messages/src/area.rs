//! The fleet's operating area: a simple polygon in fleet ENU that no vehicle leaves. The
//! ground vehicle's map reads everything outside it as non-traversable; the UAVs' geofence
//! defaults to it.

use crate::geometry::Point2;

/// Most vertices an area may have.
pub const MAX_AREA_VERTICES: usize = 256;

/// Why a ring of vertices is not an area.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AreaError {
    /// Fewer than three vertices, or more than [`MAX_AREA_VERTICES`].
    #[error("an area needs 3 to {MAX_AREA_VERTICES} vertices, got {0}")]
    VertexCount(usize),
    /// A vertex is not finite.
    #[error("vertex {0} is not finite")]
    NotFinite(usize),
    /// Two non-adjacent edges cross.
    #[error("the polygon intersects itself (edge {0} crosses edge {1})")]
    SelfIntersecting(usize, usize),
    /// The vertices enclose no area.
    #[error("the polygon encloses no area")]
    Degenerate,
}

/// A simple polygon (no self-intersections, either winding), in fleet ENU metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Area {
    vertices: Vec<Point2>,
    min: Point2,
    max: Point2,
}

impl Area {
    /// The area of `vertices` in order (the last not repeating the first).
    pub fn new(vertices: Vec<Point2>) -> Result<Self, AreaError> {
        if !(3..=MAX_AREA_VERTICES).contains(&vertices.len()) {
            return Err(AreaError::VertexCount(vertices.len()));
        }
        if let Some(i) = vertices.iter().position(|p| !p.is_finite()) {
            return Err(AreaError::NotFinite(i));
        }
        if let Some((i, j)) = self_intersection(&vertices) {
            return Err(AreaError::SelfIntersecting(i, j));
        }
        let n = vertices.len();
        let twice_area: f64 =
            (0..n).map(|i| vertices[i].x * vertices[(i + 1) % n].y - vertices[(i + 1) % n].x * vertices[i].y).sum();
        if twice_area.abs() < 1e-9 {
            return Err(AreaError::Degenerate);
        }
        let min = vertices
            .iter()
            .fold(Point2::new(f64::INFINITY, f64::INFINITY), |m, p| Point2::new(m.x.min(p.x), m.y.min(p.y)));
        let max = vertices
            .iter()
            .fold(Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY), |m, p| Point2::new(m.x.max(p.x), m.y.max(p.y)));
        Ok(Self { vertices, min, max })
    }

    /// The axis-aligned rectangle from `min` to `max`.
    pub fn rectangle(min: Point2, max: Point2) -> Result<Self, AreaError> {
        Self::new(vec![min, Point2::new(max.x, min.y), max, Point2::new(min.x, max.y)])
    }

    /// The vertices, in order.
    pub fn vertices(&self) -> &[Point2] {
        &self.vertices
    }

    /// The south-west and north-east corners of the bounding box.
    pub fn bounds(&self) -> (Point2, Point2) {
        (self.min, self.max)
    }

    /// Whether `p` is inside or on the boundary.
    pub fn contains(&self, p: Point2) -> bool {
        if !(p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y) {
            return false;
        }
        let n = self.vertices.len();
        let mut inside = false;
        for i in 0..n {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            if closest_on_segment(p, a, b).distance(p) < 1e-9 {
                return true;
            }
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                inside = !inside;
            }
        }
        inside
    }

    /// `p` itself when inside, else the nearest point of the boundary.
    pub fn clamp(&self, p: Point2) -> Point2 {
        if self.contains(p) {
            return p;
        }
        let n = self.vertices.len();
        (0..n)
            .map(|i| closest_on_segment(p, self.vertices[i], self.vertices[(i + 1) % n]))
            .min_by(|a, b| a.distance(p).total_cmp(&b.distance(p)))
            .unwrap_or(p)
    }

    /// The x coordinates where the horizontal line at `y` crosses the boundary, sorted, into
    /// `out` (cleared first): the area covers `[out[0], out[1]]`, `[out[2], out[3]]`, …
    pub fn crossings_at(&self, y: f64, out: &mut Vec<f64>) {
        out.clear();
        let n = self.vertices.len();
        for i in 0..n {
            let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
            if (a.y > y) != (b.y > y) {
                out.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        out.sort_by(f64::total_cmp);
    }
}

fn closest_on_segment(p: Point2, a: Point2, b: Point2) -> Point2 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len2 = dx * dx + dy * dy;
    if len2 == 0.0 {
        return a;
    }
    let t = (((p.x - a.x) * dx + (p.y - a.y) * dy) / len2).clamp(0.0, 1.0);
    Point2::new(a.x + t * dx, a.y + t * dy)
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// True when the closed segments `a0-a1` and `b0-b1` share a point.
pub fn segments_intersect(a0: Point2, a1: Point2, b0: Point2, b1: Point2) -> bool {
    let d1 = cross(b0, b1, a0);
    let d2 = cross(b0, b1, a1);
    let d3 = cross(a0, a1, b0);
    let d4 = cross(a0, a1, b1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    let on = |p: Point2, q: Point2, r: Point2, d: f64| {
        d == 0.0 && r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    on(b0, b1, a0, d1) || on(b0, b1, a1, d2) || on(a0, a1, b0, d3) || on(a0, a1, b1, d4)
}

/// The first pair of non-adjacent edges `(i, j)` of a ring that cross, if it is not simple.
pub fn self_intersection(ring: &[Point2]) -> Option<(usize, usize)> {
    let n = ring.len();
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if !adjacent && segments_intersect(ring[i], ring[(i + 1) % n], ring[j], ring[(j + 1) % n]) {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    /// An L: the square 0..20 without its north-east quarter.
    fn ell() -> Area {
        Area::new(vec![p(0.0, 0.0), p(20.0, 0.0), p(20.0, 10.0), p(10.0, 10.0), p(10.0, 20.0), p(0.0, 20.0)]).unwrap()
    }

    #[test]
    fn bad_rings_are_refused_with_their_reason() {
        assert_eq!(Area::new(vec![p(0.0, 0.0), p(1.0, 0.0)]), Err(AreaError::VertexCount(2)));
        assert_eq!(Area::new(vec![p(0.0, 0.0), p(1.0, f64::NAN), p(0.0, 1.0)]), Err(AreaError::NotFinite(1)));
        let bowtie = vec![p(0.0, 0.0), p(1.0, 1.0), p(1.0, 0.0), p(0.0, 1.0)];
        assert!(matches!(Area::new(bowtie), Err(AreaError::SelfIntersecting(..))));
        assert_eq!(Area::new(vec![p(0.0, 0.0), p(1.0, 1.0), p(2.0, 2.0)]), Err(AreaError::Degenerate));
    }

    #[test]
    fn an_l_contains_its_arms_not_its_notch_and_clamps_to_the_nearest_edge() {
        let a = ell();
        assert!(a.contains(p(5.0, 15.0)) && a.contains(p(15.0, 5.0)) && a.contains(p(20.0, 5.0)));
        assert!(!a.contains(p(15.0, 15.0)) && !a.contains(p(-0.1, 5.0)));
        assert_eq!(a.clamp(p(15.0, 12.0)), p(15.0, 10.0));
        assert_eq!(a.clamp(p(5.0, 5.0)), p(5.0, 5.0));
        let mut xs = Vec::new();
        a.crossings_at(15.0, &mut xs);
        assert_eq!(xs, vec![0.0, 10.0]);
        a.crossings_at(5.0, &mut xs);
        assert_eq!(xs, vec![0.0, 20.0]);
    }

    proptest! {
        #[test]
        fn clamped_points_are_inside(x in -50.0..70.0f64, y in -50.0..70.0f64) {
            let a = ell();
            let c = a.clamp(p(x, y));
            prop_assert!(a.contains(c));
            prop_assert!(a.contains(p(x, y)) == (c == p(x, y)));
        }
    }
}
