//! Planar polygon helpers for the simulated world: containment, intersection, clipping.
//!
//! Polygons are `&[Point2]` rings (counter-clockwise in world files, the last vertex not
//! repeated). Everything here is exact double-precision geometry, no rasterisation.

pub use glide_messages::area::{segments_intersect, self_intersection};
use glide_messages::geometry::Point2;

/// Twice the signed area of a ring: positive when counter-clockwise.
pub fn signed_area2(poly: &[Point2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum()
}

/// The corners of a rectangle of `length` along `yaw_rad` and `width` across, centred on
/// `center`, counter-clockwise.
pub fn rectangle(center: Point2, length: f64, width: f64, yaw_rad: f64) -> Vec<Point2> {
    let (s, c) = yaw_rad.sin_cos();
    let (hl, hw) = (length / 2.0, width / 2.0);
    [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
        .into_iter()
        .map(|(u, v)| Point2::new(center.x + u * c - v * s, center.y + u * s + v * c))
        .collect()
}

/// True when `p` lies inside the ring (even-odd rule; points on an edge may go either way).
pub fn contains(poly: &[Point2], p: Point2) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Distance from `p` to the segment `a-b`.
pub fn segment_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p.x - a.x) * dx + (p.y - a.y) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(Point2::new(a.x + t * dx, a.y + t * dy))
}

/// Distance from `p` to the ring's boundary.
pub fn boundary_distance(poly: &[Point2], p: Point2) -> f64 {
    let n = poly.len();
    (0..n).map(|i| segment_distance(p, poly[i], poly[(i + 1) % n])).fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the polygon as a region: 0 inside.
pub fn region_distance(poly: &[Point2], p: Point2) -> f64 {
    if contains(poly, p) {
        0.0
    } else {
        boundary_distance(poly, p)
    }
}

/// True when two rings overlap (share interior or boundary points).
pub fn polygons_intersect(a: &[Point2], b: &[Point2]) -> bool {
    if !Aabb::of(a).overlaps(&Aabb::of(b)) {
        return false;
    }
    let (n, m) = (a.len(), b.len());
    for i in 0..n {
        for j in 0..m {
            if segments_intersect(a[i], a[(i + 1) % n], b[j], b[(j + 1) % m]) {
                return true;
            }
        }
    }
    contains(a, b[0]) || contains(b, a[0])
}

/// Clip `subject` to the axis-aligned box (Sutherland–Hodgman; the box is convex, so any
/// simple subject gives a correct, possibly degenerate-edged, result).
pub fn clip_to_box(subject: &[Point2], b: &Aabb) -> Vec<Point2> {
    let mut out = subject.to_vec();
    // Each edge: inside test and intersection with the boundary line.
    for edge in 0..4 {
        if out.is_empty() {
            break;
        }
        let input = std::mem::take(&mut out);
        let inside = |p: Point2| match edge {
            0 => p.x >= b.min.x,
            1 => p.x <= b.max.x,
            2 => p.y >= b.min.y,
            _ => p.y <= b.max.y,
        };
        let cut = |p: Point2, q: Point2| {
            let t = match edge {
                0 => (b.min.x - p.x) / (q.x - p.x),
                1 => (b.max.x - p.x) / (q.x - p.x),
                2 => (b.min.y - p.y) / (q.y - p.y),
                _ => (b.max.y - p.y) / (q.y - p.y),
            };
            Point2::new(p.x + t * (q.x - p.x), p.y + t * (q.y - p.y))
        };
        let n = input.len();
        for i in 0..n {
            let (cur, prev) = (input[i], input[(i + n - 1) % n]);
            match (inside(cur), inside(prev)) {
                (true, true) => out.push(cur),
                (true, false) => {
                    out.push(cut(prev, cur));
                    out.push(cur);
                }
                (false, true) => out.push(cut(prev, cur)),
                (false, false) => {}
            }
        }
    }
    out
}

/// Reduce a ring to at most `max` vertices by repeatedly dropping the vertex whose triangle
/// with its neighbours has the smallest area (Visvalingam–Whyatt): the wire carries at most
/// 32 vertices per polygon.
pub fn simplify_to(poly: &mut Vec<Point2>, max: usize) {
    while poly.len() > max.max(3) {
        let n = poly.len();
        let (k, _) = (0..n)
            .map(|i| (i, cross(poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]).abs()))
            .fold((0, f64::INFINITY), |best, c| if c.1 < best.1 { c } else { best });
        poly.remove(k);
    }
}

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// South-west corner.
    pub min: Point2,
    /// North-east corner.
    pub max: Point2,
}

impl Aabb {
    /// The box of a non-empty ring.
    pub fn of(poly: &[Point2]) -> Aabb {
        let mut b =
            Aabb { min: Point2::new(f64::INFINITY, f64::INFINITY), max: Point2::new(-f64::INFINITY, -f64::INFINITY) };
        for p in poly {
            b.min.x = b.min.x.min(p.x);
            b.min.y = b.min.y.min(p.y);
            b.max.x = b.max.x.max(p.x);
            b.max.y = b.max.y.max(p.y);
        }
        b
    }

    /// A square of side `side` centred on `c`.
    pub fn square(c: Point2, side: f64) -> Aabb {
        let h = side / 2.0;
        Aabb { min: Point2::new(c.x - h, c.y - h), max: Point2::new(c.x + h, c.y + h) }
    }

    /// True when the boxes share a point.
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.min.x <= o.max.x && o.min.x <= self.max.x && self.min.y <= o.max.y && o.min.y <= self.max.y
    }

    /// The box grown by `r` on every side.
    pub fn expand(&self, r: f64) -> Aabb {
        Aabb { min: Point2::new(self.min.x - r, self.min.y - r), max: Point2::new(self.max.x + r, self.max.y + r) }
    }

    /// The corners, counter-clockwise from the south-west.
    pub fn corners(&self) -> Vec<Point2> {
        vec![self.min, Point2::new(self.max.x, self.min.y), self.max, Point2::new(self.min.x, self.max.y)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    #[test]
    fn rectangle_is_ccw_with_the_right_area() {
        let r = rectangle(p(5.0, 5.0), 4.0, 2.0, 0.7);
        assert!((signed_area2(&r) - 16.0).abs() < 1e-9);
        assert!(contains(&r, p(5.0, 5.0)));
        assert!(!contains(&r, p(8.0, 5.0)));
    }

    #[test]
    fn bowtie_self_intersects_square_does_not() {
        assert!(self_intersection(&[p(0.0, 0.0), p(1.0, 1.0), p(1.0, 0.0), p(0.0, 1.0)]).is_some());
        assert!(self_intersection(&Aabb::square(p(0.0, 0.0), 2.0).corners()).is_none());
    }

    #[test]
    fn clipping_keeps_the_overlap() {
        let r = rectangle(p(0.0, 0.0), 10.0, 2.0, 0.0);
        let c = clip_to_box(&r, &Aabb::square(p(5.0, 0.0), 4.0));
        assert!((signed_area2(&c) / 2.0 - 2.0 * 2.0).abs() < 1e-9, "{c:?}");
        assert!(clip_to_box(&r, &Aabb::square(p(50.0, 0.0), 4.0)).is_empty());
    }

    #[test]
    fn intersection_and_distance() {
        let a = rectangle(p(0.0, 0.0), 2.0, 2.0, 0.0);
        assert!(polygons_intersect(&a, &rectangle(p(1.5, 0.0), 2.0, 2.0, 0.3)));
        assert!(!polygons_intersect(&a, &rectangle(p(5.0, 0.0), 2.0, 2.0, 0.3)));
        assert!(polygons_intersect(&a, &rectangle(p(0.0, 0.0), 0.5, 0.5, 0.3)), "containment counts");
        assert!((region_distance(&a, p(3.0, 0.0)) - 2.0).abs() < 1e-9);
        assert_eq!(region_distance(&a, p(0.2, 0.1)), 0.0);
    }

    #[test]
    fn simplification_bounds_vertex_count() {
        let mut ring: Vec<Point2> =
            (0..100).map(|i| f64::from(i) * std::f64::consts::TAU / 100.0).map(|t| p(t.cos(), t.sin())).collect();
        simplify_to(&mut ring, 32);
        assert_eq!(ring.len(), 32);
        assert!(signed_area2(&ring) > 0.0);
    }
}
