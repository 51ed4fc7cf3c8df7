//! The generated survey: a lawn-mower over an area, east–west transects one footprint
//! spacing apart, flown back and forth.
//!
//! The area is first shrunk by the fence margin. Its height is cut into bands no taller
//! than the spacing; each band's transect runs along the band's centre line, clipped to the
//! area (one transect per piece where the line crosses the area more than once). Where the
//! area reaches further east or west within the band than the centre line does (a corner
//! between two lines), the transect starts or ends at that farthest point, so nothing of
//! the area is more than half a spacing from a transect: the centre line covers half a band
//! either side, and the leg to the corner covers the corner (proved for convex areas, and
//! property-tested). Where the straight leg to that point would leave an area that is not
//! convex, the transect follows the boundary there instead. Transects are joined nearest
//! first; a join that would leave the area goes round its reflex corners.

use glide_messages::{Area, Point2};

use crate::mission::geometry::{inset, leg_inside, way_inside};

/// Most transects a survey may have.
pub const MAX_TRANSECTS: usize = 2000;

/// A generated survey, in fleet ENU metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    /// The area the transects cover (the given one shrunk by the margin).
    pub inner: Area,
    /// The distance between neighbouring transects (at most the spacing asked for).
    pub line_spacing_m: f64,
    /// The transects in flight order, each in its flight direction.
    pub transects: Vec<Vec<Point2>>,
    /// Every waypoint in flight order: the transects and the corners of the joins that go
    /// round a reflex corner.
    pub path: Vec<Point2>,
}

/// Why no survey could be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurveyError {
    /// The spacing is not a positive number.
    #[error("transect spacing {0} m is not positive")]
    Spacing(f64),
    /// The margin leaves nothing of the area.
    #[error("the area is too narrow to stay {0} m inside its edges")]
    TooNarrow(f64),
    /// The area is very large for the spacing.
    #[error("{0} transects, more than {MAX_TRANSECTS}: fly higher, overlap less or survey a smaller area")]
    TooManyTransects(usize),
    /// No transect crosses the area (numerically degenerate).
    #[error("no transect crosses the area")]
    NoTransect,
    /// Two transects cannot be joined inside the area (numerically degenerate).
    #[error("no way inside the area between two transects")]
    NoWayInside,
}

#[derive(Clone, Copy)]
enum Side {
    West,
    East,
}

/// A lawn-mower over `area` with transects at most `spacing_m` apart, `margin_m` inside it.
pub fn lawnmower(area: &Area, spacing_m: f64, margin_m: f64) -> Result<Survey, SurveyError> {
    if !(spacing_m.is_finite() && spacing_m > 0.0) {
        return Err(SurveyError::Spacing(spacing_m));
    }
    let inner = inset(area, margin_m).ok_or(SurveyError::TooNarrow(margin_m))?;
    let (lo, hi) = inner.bounds();
    let height = hi.y - lo.y;
    let lines = (height / spacing_m).ceil().max(1.0);
    if lines > MAX_TRANSECTS as f64 {
        return Err(SurveyError::TooManyTransects(lines.min(usize::MAX as f64) as usize));
    }
    let lines = lines as usize;
    let band = height / lines as f64;
    let mut transects = Vec::new();
    for k in 0..lines {
        let y = lo.y + (k as f64 + 0.5) * band;
        let limits = (y - 0.5 * band, y + 0.5 * band);
        for pair in crossings(&inner, y).chunks_exact(2) {
            let (c0, c1) = (Point2::new(pair[0].0, y), Point2::new(pair[1].0, y));
            let mut t: Vec<Point2> = farthest(&inner, pair[0].1, c0, limits, Side::West);
            t.reverse();
            t.push(c0);
            if c1.distance(c0) > 1e-9 {
                t.push(c1);
            }
            t.extend(farthest(&inner, pair[1].1, c1, limits, Side::East));
            transects.push(t);
        }
        if transects.len() > MAX_TRANSECTS {
            return Err(SurveyError::TooManyTransects(transects.len()));
        }
    }
    let (transects, path) = join(&inner, transects)?;
    Ok(Survey { inner, line_spacing_m: band, transects, path })
}

/// Where the line at `y` crosses the boundary: x and the edge crossed, west to east.
fn crossings(area: &Area, y: f64) -> Vec<(f64, usize)> {
    let v = area.vertices();
    let n = v.len();
    let mut xs: Vec<(f64, usize)> = (0..n)
        .filter_map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            ((a.y > y) != (b.y > y)).then(|| (a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y), i))
        })
        .collect();
    xs.sort_by(|a, b| a.0.total_cmp(&b.0));
    xs
}

/// The way from `c` (on `edge`) to the point of the boundary farthest to `side` that the
/// boundary reaches without leaving the band `limits`, when that point is further out than
/// `c`: the point alone when the straight leg from `c` stays inside, else the boundary's
/// corners on the way there. Ordered from `c` outward.
fn farthest(area: &Area, edge: usize, c: Point2, limits: (f64, f64), side: Side) -> Vec<Point2> {
    let v = area.vertices();
    let n = v.len();
    let further = |p: Point2, q: Point2| match side {
        Side::West => p.x < q.x - 1e-6,
        Side::East => p.x > q.x + 1e-6,
    };
    let mut best: Option<Vec<Point2>> = None;
    for forward in [true, false] {
        let mut walk = Vec::new();
        let mut prev = c;
        for step in 0..n {
            let q = if forward { v[(edge + 1 + step) % n] } else { v[(edge + n - step) % n] };
            let exits = q.y < limits.0 || q.y > limits.1;
            let q = if exits {
                let bound = if q.y > limits.1 { limits.1 } else { limits.0 };
                let t = (bound - prev.y) / (q.y - prev.y);
                Point2::new(prev.x + t * (q.x - prev.x), bound)
            } else {
                q
            };
            walk.push(q);
            let reach = best.as_ref().and_then(|b| b.last().copied()).unwrap_or(c);
            if further(q, reach) {
                best = Some(walk.clone());
            }
            if exits {
                break;
            }
            prev = q;
        }
    }
    match best {
        Some(way) => match way.last() {
            Some(&far) if leg_inside(area, c, far) => vec![far],
            _ => way,
        },
        None => Vec::new(),
    }
}

type Joined = (Vec<Vec<Point2>>, Vec<Point2>);

/// The transects in flight order (nearest next, either direction) and the whole path.
fn join(area: &Area, mut left: Vec<Vec<Point2>>) -> Result<Joined, SurveyError> {
    if left.is_empty() {
        return Err(SurveyError::NoTransect);
    }
    let first = left.remove(0);
    let mut path = first.clone();
    let mut ordered = vec![first];
    while let Some(&at) = path.last() {
        if left.is_empty() {
            break;
        }
        let mut ends: Vec<(f64, usize, bool)> = Vec::with_capacity(2 * left.len());
        for (i, t) in left.iter().enumerate() {
            if let (Some(s), Some(e)) = (t.first(), t.last()) {
                ends.push((s.distance(at), i, false));
                ends.push((e.distance(at), i, true));
            }
        }
        ends.sort_by(|a, b| a.0.total_cmp(&b.0));
        let start = |&(_, i, reversed): &(f64, usize, bool)| {
            let t: &Vec<Point2> = &left[i];
            if reversed {
                t[t.len() - 1]
            } else {
                t[0]
            }
        };
        let pick = ends.iter().find(|e| leg_inside(area, at, start(e))).or(ends.first()).copied();
        let Some((_, i, reversed)) = pick else { return Err(SurveyError::NoTransect) };
        let mut t = left.remove(i);
        if reversed {
            t.reverse();
        }
        path.extend(way_inside(area, at, t[0]).ok_or(SurveyError::NoWayInside)?);
        path.extend(t.iter().copied());
        ordered.push(t);
    }
    path.dedup_by(|a, b| a.distance(*b) < 1e-6);
    Ok((ordered, path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::geometry::{distance_to_segment, inside};
    use proptest::prelude::*;

    fn p(x: f64, y: f64) -> Point2 {
        Point2::new(x, y)
    }

    /// Distance from `q` to the nearest transect.
    fn to_transects(s: &Survey, q: Point2) -> f64 {
        s.transects
            .iter()
            .flat_map(|t| {
                let single = (t.len() == 1).then(|| t[0].distance(q));
                t.windows(2).map(move |w| distance_to_segment(q, w[0], w[1])).chain(single)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Every waypoint and every leg inside `area`, and points of the covered area (sampled
    /// on a grid) within half a spacing of a transect.
    fn check(area: &Area, s: &Survey, spacing: f64) -> Result<(), String> {
        if let Some(w) = s.path.iter().find(|&&w| !inside(area, w)) {
            return Err(format!("waypoint {w:?} outside"));
        }
        if let Some(l) = s.path.windows(2).find(|l| !leg_inside(area, l[0], l[1])) {
            return Err(format!("leg {l:?} leaves the area"));
        }
        let (lo, hi) = s.inner.bounds();
        for i in 0..=40 {
            for j in 0..=40 {
                let q = p(lo.x + (hi.x - lo.x) * i as f64 / 40.0, lo.y + (hi.y - lo.y) * j as f64 / 40.0);
                let d = to_transects(s, q);
                if inside(&s.inner, q) && d > 0.5 * spacing + 1e-6 {
                    return Err(format!("{q:?} is {d:.3} m from every transect (spacing {spacing})"));
                }
            }
        }
        Ok(())
    }

    #[test]
    fn a_rectangle_is_flown_back_and_forth_on_band_centres() {
        let area = Area::rectangle(p(0.0, 0.0), p(40.0, 30.0)).unwrap();
        let s = lawnmower(&area, 10.0, 0.0).unwrap();
        assert_eq!(s.path, vec![p(0.0, 5.0), p(40.0, 5.0), p(40.0, 15.0), p(0.0, 15.0), p(0.0, 25.0), p(40.0, 25.0)]);
        // 2 m inside: 36 × 26 m, three bands of 26/3 m.
        let s = lawnmower(&area, 10.0, 2.0).unwrap();
        assert_eq!(s.path.len(), 6);
        assert!((s.line_spacing_m - 26.0 / 3.0).abs() < 1e-9 && s.path[0] == p(2.0, 2.0 + 13.0 / 3.0));
        check(&area, &s, 10.0).unwrap();
        assert_eq!(lawnmower(&area, 10.0, 20.0), Err(SurveyError::TooNarrow(20.0)));
        assert_eq!(lawnmower(&area, 0.0, 0.0), Err(SurveyError::Spacing(0.0)));
        assert!(matches!(lawnmower(&area, 0.001, 0.0), Err(SurveyError::TooManyTransects(_))));
    }

    #[test]
    fn a_u_is_covered_and_its_notch_flown_round() {
        let u = Area::new(vec![
            p(0.0, 0.0),
            p(60.0, 0.0),
            p(60.0, 80.0),
            p(40.0, 80.0),
            p(40.0, 20.0),
            p(20.0, 20.0),
            p(20.0, 80.0),
            p(0.0, 80.0),
        ])
        .unwrap();
        let s = lawnmower(&u, 8.0, 1.0).unwrap();
        check(&u, &s, 8.0).unwrap();
        assert!(s.transects.len() > 10, "{}", s.transects.len());
    }

    #[test]
    fn a_pointed_corner_between_two_lines_is_reached() {
        // A flat diamond: its west and east tips lie between the two transect lines.
        let d = Area::new(vec![p(0.0, 0.0), p(100.0, 7.0), p(0.0, 20.0), p(-100.0, 13.0)]).unwrap();
        let s = lawnmower(&d, 10.0, 0.0).unwrap();
        check(&d, &s, 10.0).unwrap();
        assert!(s.path.contains(&p(-100.0, 13.0)) && s.path.contains(&p(100.0, 7.0)), "{:?}", s.path);
    }

    /// A convex polygon: `n` points on an ellipse, rotated.
    fn convex() -> impl Strategy<Value = Area> {
        (prop::collection::vec(0.0..std::f64::consts::TAU, 3..12), 10.0..150.0f64, 10.0..150.0f64, 0.0..3.2f64)
            .prop_filter_map("degenerate", |(mut angles, a, b, rot)| {
                angles.sort_by(f64::total_cmp);
                angles.dedup_by(|x, y| (*x - *y).abs() < 0.05);
                let pts = angles
                    .iter()
                    .map(|t| {
                        let (x, y) = (a * t.cos(), b * t.sin());
                        p(x * rot.cos() - y * rot.sin(), x * rot.sin() + y * rot.cos())
                    })
                    .collect();
                Area::new(pts).ok()
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn every_point_of_a_convex_area_is_within_half_a_spacing_of_a_transect(
            area in convex(), spacing in 4.0..40.0f64, margin in 0.0..3.0f64,
        ) {
            let s = match lawnmower(&area, spacing, margin) {
                Err(SurveyError::TooNarrow(_)) => return Ok(()),
                other => other.unwrap(),
            };
            prop_assert!(s.line_spacing_m <= spacing + 1e-9);
            if let Err(e) = check(&area, &s, spacing) {
                prop_assert!(false, "{}", e);
            }
        }
    }
}
