//! The polygon geometry a survey needs: an area shrunk by a margin, whether a straight leg
//! stays inside, and the shortest way inside between two points when it does not.

use glide_messages::{Area, Point2};

/// Points closer than this to the boundary count as on it, metres.
const ON_BOUNDARY_M: f64 = 1e-6;
/// A leg is checked for leaving the area at least this often along it, metres.
const LEG_SAMPLE_M: f64 = 0.25;

/// Twice the signed area (positive counter-clockwise).
pub(crate) fn twice_signed_area(v: &[Point2]) -> f64 {
    let n = v.len();
    (0..n).map(|i| v[i].x * v[(i + 1) % n].y - v[(i + 1) % n].x * v[i].y).sum()
}

fn cross(o: Point2, a: Point2, b: Point2) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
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

/// Distance from `p` to the segment `a`–`b`.
pub fn distance_to_segment(p: Point2, a: Point2, b: Point2) -> f64 {
    closest_on_segment(p, a, b).distance(p)
}

fn edges(area: &Area) -> impl Iterator<Item = (Point2, Point2)> + '_ {
    let v = area.vertices();
    (0..v.len()).map(move |i| (v[i], v[(i + 1) % v.len()]))
}

/// Distance from `p` to the area's boundary.
pub fn distance_to_boundary(area: &Area, p: Point2) -> f64 {
    edges(area).map(|(a, b)| distance_to_segment(p, a, b)).fold(f64::INFINITY, f64::min)
}

/// Inside, or on the boundary within a micrometre.
pub fn inside(area: &Area, p: Point2) -> bool {
    area.contains(p) || distance_to_boundary(area, p) < ON_BOUNDARY_M
}

/// Whether the straight leg `a`–`b` (both inside) stays inside: it crosses no edge and
/// every point sampled along it is inside.
pub fn leg_inside(area: &Area, a: Point2, b: Point2) -> bool {
    let scale = 1e-9 * (1.0 + a.distance(b));
    for (c, d) in edges(area) {
        let (o1, o2) = (cross(c, d, a), cross(c, d, b));
        let (o3, o4) = (cross(a, b, c), cross(a, b, d));
        if o1 * o2 < -scale && o3 * o4 < -scale {
            return false;
        }
    }
    let n = (a.distance(b) / LEG_SAMPLE_M).ceil().clamp(1.0, 100_000.0) as usize;
    (1..n).all(|k| {
        let t = k as f64 / n as f64;
        inside(area, Point2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)))
    })
}

/// The area with every edge moved `margin` inward, or `None` when it is too narrow for
/// that (an edge would turn round, or a vertex leave the area).
pub fn inset(area: &Area, margin: f64) -> Option<Area> {
    if margin <= 0.0 {
        return Some(area.clone());
    }
    let mut v: Vec<Point2> = Vec::with_capacity(area.vertices().len());
    for &p in area.vertices() {
        if v.last().is_none_or(|q: &Point2| q.distance(p) > ON_BOUNDARY_M) {
            v.push(p);
        }
    }
    while v.len() > 1 && v[0].distance(v[v.len() - 1]) <= ON_BOUNDARY_M {
        v.pop();
    }
    let n = v.len();
    if n < 3 {
        return None;
    }
    let sign = twice_signed_area(&v).signum();
    // The inward normal of each edge i (v[i] → v[i+1]).
    let normal = |i: usize| {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let len = a.distance(b);
        Point2::new(-sign * (b.y - a.y) / len, sign * (b.x - a.x) / len)
    };
    let moved: Vec<Point2> = (0..n)
        .map(|i| {
            let (prev, next) = ((i + n - 1) % n, i);
            let (n0, n1) = (normal(prev), normal(next));
            let d0 = Point2::new(v[i].x - v[prev].x, v[i].y - v[prev].y);
            let d1 = Point2::new(v[(i + 1) % n].x - v[i].x, v[(i + 1) % n].y - v[i].y);
            let p0 = Point2::new(v[i].x + margin * n0.x, v[i].y + margin * n0.y);
            let p1 = Point2::new(v[i].x + margin * n1.x, v[i].y + margin * n1.y);
            let denom = d0.x * d1.y - d0.y * d1.x;
            if denom.abs() < 1e-9 * d0.x.hypot(d0.y) * d1.x.hypot(d1.y) {
                return p0;
            }
            let t = ((p1.x - p0.x) * d1.y - (p1.y - p0.y) * d1.x) / denom;
            Point2::new(p0.x + t * d0.x, p0.y + t * d0.y)
        })
        .collect();
    let shrunk = Area::new(moved.clone()).ok()?;
    let same_turn = twice_signed_area(&moved).signum() == sign;
    let edges_kept = (0..n).all(|i| {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let (c, d) = (moved[i], moved[(i + 1) % n]);
        (b.x - a.x) * (d.x - c.x) + (b.y - a.y) * (d.y - c.y) > 0.0
    });
    let clear = moved.iter().all(|&p| area.contains(p) && distance_to_boundary(area, p) >= margin * (1.0 - 1e-6));
    (same_turn && edges_kept && clear).then_some(shrunk)
}

/// The points to fly through between `a` and `b` (both inside) so that every leg stays
/// inside: none when the straight leg does, else the shortest way round the area's reflex
/// corners. `None` when there is no way inside (not for a simple polygon).
pub fn way_inside(area: &Area, a: Point2, b: Point2) -> Option<Vec<Point2>> {
    if leg_inside(area, a, b) {
        return Some(Vec::new());
    }
    let v = area.vertices();
    let n = v.len();
    let sign = twice_signed_area(v).signum();
    let mut nodes = vec![a, b];
    nodes.extend((0..n).filter(|&i| sign * cross(v[(i + n - 1) % n], v[i], v[(i + 1) % n]) < 0.0).map(|i| v[i]));
    // Dijkstra over the visibility graph, legs checked as they are needed.
    let m = nodes.len();
    let mut dist = vec![f64::INFINITY; m];
    let mut from = vec![usize::MAX; m];
    let mut done = vec![false; m];
    dist[0] = 0.0;
    loop {
        let u = (0..m).filter(|&i| !done[i]).min_by(|&i, &j| dist[i].total_cmp(&dist[j]))?;
        if !dist[u].is_finite() {
            return None;
        }
        if u == 1 {
            break;
        }
        done[u] = true;
        for w in 0..m {
            let d = dist[u] + nodes[u].distance(nodes[w]);
            if !done[w] && d < dist[w] && leg_inside(area, nodes[u], nodes[w]) {
                dist[w] = d;
                from[w] = u;
            }
        }
    }
    let mut way = Vec::new();
    let mut at = from[1];
    while at != 0 {
        way.push(nodes[at]);
        at = from[at];
    }
    way.reverse();
    Some(way)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    /// A U open to the north: two arms 0..10 and 20..30, joined below y = 10.
    fn u_shape() -> Area {
        Area::new(vec![
            p(0.0, 0.0),
            p(30.0, 0.0),
            p(30.0, 40.0),
            p(20.0, 40.0),
            p(20.0, 10.0),
            p(10.0, 10.0),
            p(10.0, 40.0),
            p(0.0, 40.0),
        ])
        .unwrap()
    }

    #[test]
    fn a_leg_across_the_notch_leaves_and_the_way_round_does_not() {
        let u = u_shape();
        let (a, b) = (p(5.0, 35.0), p(25.0, 35.0));
        assert!(!leg_inside(&u, a, b));
        assert!(leg_inside(&u, p(5.0, 35.0), p(5.0, 5.0)));
        // Along the boundary counts as inside.
        assert!(leg_inside(&u, p(0.0, 0.0), p(0.0, 40.0)));
        let way = way_inside(&u, a, b).unwrap();
        assert_eq!(way, vec![p(10.0, 10.0), p(20.0, 10.0)]);
    }

    #[test]
    fn inset_moves_every_edge_by_the_margin_or_refuses() {
        let square = Area::rectangle(p(0.0, 0.0), p(20.0, 10.0)).unwrap();
        let inner = inset(&square, 2.0).unwrap();
        assert_eq!(inner.bounds(), (p(2.0, 2.0), p(18.0, 8.0)));
        let inner_u = inset(&u_shape(), 1.0).unwrap();
        assert_eq!(inner_u.bounds(), (p(1.0, 1.0), p(29.0, 39.0)));
        // Convex corners move 1 m from both edges, the notch's corners √2 m off diagonally.
        assert!(inner_u.vertices().iter().all(|&q| distance_to_boundary(&u_shape(), q) >= 1.0 - 1e-9));
        assert!(inner_u.vertices().contains(&p(21.0, 9.0)) && inner_u.vertices().contains(&p(9.0, 9.0)));
        assert!(inset(&square, 5.0).is_none(), "10 m wide cannot lose 5 m on both sides");
        assert!(inset(&u_shape(), 6.0).is_none(), "the 10 m arms are too narrow");
    }
}
