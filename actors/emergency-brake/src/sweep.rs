//! The cart's footprint swept along a steering arc, exactly.
//!
//! With the road wheels held, the rear axle moves on a circle of curvature
//! `κ = tan(δ) / wheelbase` (a straight line when `κ = 0`), and the whole body turns about
//! that circle's centre. Seen from the vehicle, a fixed obstacle point therefore moves the
//! other way round the same centre, on a circle of its own: the footprint covers the point
//! at some travel `s` exactly when that circle, followed for `|κ|·s` radians, enters the
//! footprint's rectangle. The first entry is where the circle first crosses an edge (or at
//! 0 when the point is already inside), so the swept area is tested in closed form: no
//! sampling, no point between two samples left out.

use glide_messages::{Point2, Pose2};
use glide_params::UgvParams;

/// Below this curvature the arc is a straight line, 1/m (over the few metres of an
/// envelope the difference is below a micrometre).
const STRAIGHT_BELOW: f64 = 1e-6;

/// Slack on an edge's ends when a crossing is tested against them, metres.
const EDGE_SLACK_M: f64 = 1e-9;

/// The footprint's rectangle in the rear-axle frame (x forward, y to the left), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// The rear bumper's x (negative: behind the axle).
    pub rear_m: f64,
    /// The front bumper's x.
    pub front_m: f64,
    /// Half the width.
    pub half_width_m: f64,
}

impl Footprint {
    /// The cart's `length_m` × `width_m` body, centred half a wheelbase ahead of the rear
    /// axle (equal overhangs fore and aft, as the planner and the simulator place it).
    pub fn of(ugv: &UgvParams) -> Self {
        let centre = ugv.wheelbase_m / 2.0;
        Self {
            rear_m: centre - ugv.length_m / 2.0,
            front_m: centre + ugv.length_m / 2.0,
            half_width_m: ugv.width_m / 2.0,
        }
    }

    /// The rectangle grown by `by` metres on every side.
    pub fn grown(self, by: f64) -> Self {
        Self { rear_m: self.rear_m - by, front_m: self.front_m + by, half_width_m: self.half_width_m + by }
    }

    /// Whether the rear-axle-frame point `p` is inside or on the rectangle.
    pub fn contains(&self, p: Point2) -> bool {
        (self.rear_m..=self.front_m).contains(&p.x) && p.y.abs() <= self.half_width_m
    }

    /// How far the rear-axle-frame point `p` lies outside the rectangle, metres, by the
    /// larger of its distances beyond the bumpers and beyond the sides (negative inside):
    /// the rectangle grown by `d` is where this is at most `d`.
    pub fn clearance(&self, p: Point2) -> f64 {
        (self.rear_m - p.x).max(p.x - self.front_m).max(p.y.abs() - self.half_width_m)
    }
}

/// Which way the vehicle moves along its arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// Forward.
    Forward,
    /// In reverse.
    Reverse,
}

impl Direction {
    /// +1 forward, −1 in reverse.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Reverse => -1.0,
        }
    }
}

/// `world`, an ENU point, in the frame of the rear-axle pose `rear`.
pub fn to_vehicle_frame(rear: Pose2, world: Point2) -> Point2 {
    let (s, c) = rear.heading_rad.sin_cos();
    let (dx, dy) = (world.x - rear.x, world.y - rear.y);
    Point2::new(dx * c + dy * s, -dx * s + dy * c)
}

/// The rear axle's travel along the arc of `curvature` (1/m, positive to the left) in
/// `direction`, metres, after which `footprint` first covers the rear-axle-frame point `p`,
/// when that happens within `max_travel_m`; 0 when it covers `p` already.
pub fn first_contact(
    footprint: &Footprint,
    curvature: f64,
    direction: Direction,
    p: Point2,
    max_travel_m: f64,
) -> Option<f64> {
    if !(p.x.is_finite() && p.y.is_finite() && curvature.is_finite()) {
        return None;
    }
    if footprint.contains(p) {
        return Some(0.0);
    }
    let s = if curvature.abs() < STRAIGHT_BELOW {
        straight_contact(footprint, direction, p)
    } else {
        arc_contact(footprint, curvature, direction, p)
    };
    s.filter(|s| *s <= max_travel_m)
}

/// Straight motion: the point slides back (forward travel) or ahead (reverse) along its own
/// line; it is met by the front or the rear bumper, or never.
fn straight_contact(f: &Footprint, direction: Direction, p: Point2) -> Option<f64> {
    if p.y.abs() > f.half_width_m {
        return None;
    }
    match direction {
        Direction::Forward => (p.x > f.front_m).then_some(p.x - f.front_m),
        Direction::Reverse => (p.x < f.rear_m).then_some(f.rear_m - p.x),
    }
}

/// Motion on a circle about `(0, 1/κ)`: the point turns about the same centre the other
/// way; the first edge crossing along its turn is the contact.
fn arc_contact(f: &Footprint, curvature: f64, direction: Direction, p: Point2) -> Option<f64> {
    let cy = 1.0 / curvature;
    let r2 = p.x * p.x + (p.y - cy) * (p.y - cy);
    let start = (p.y - cy).atan2(p.x);
    // Forward on a left turn (κ > 0) the body turns anticlockwise, so the point, seen from
    // the body, turns clockwise.
    let clockwise = curvature * direction.sign() > 0.0;
    let rate = curvature.abs();
    let mut best: Option<f64> = None;
    let mut crossing = |x: f64, y: f64| {
        let at = (y - cy).atan2(x);
        let turn = if clockwise { start - at } else { at - start };
        let s = turn.rem_euclid(std::f64::consts::TAU) / rate;
        if best.is_none_or(|b| s < b) {
            best = Some(s);
        }
    };
    // The bumpers: x fixed, y along the width.
    for x in [f.rear_m, f.front_m] {
        let h2 = r2 - x * x;
        if h2 >= 0.0 {
            for y in [cy - h2.sqrt(), cy + h2.sqrt()] {
                if y.abs() <= f.half_width_m + EDGE_SLACK_M {
                    crossing(x, y);
                }
            }
        }
    }
    // The sides: y fixed, x along the length.
    for y in [-f.half_width_m, f.half_width_m] {
        let h2 = r2 - (y - cy) * (y - cy);
        if h2 >= 0.0 {
            for x in [-h2.sqrt(), h2.sqrt()] {
                if (f.rear_m - EDGE_SLACK_M..=f.front_m + EDGE_SLACK_M).contains(&x) {
                    crossing(x, y);
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cart() -> Footprint {
        Footprint::of(&UgvParams::default())
    }

    /// Where the body is after `s` metres of rear-axle travel on the arc, and whether it
    /// covers `p` then (sampled, for comparison).
    fn covers_at(f: &Footprint, curvature: f64, dir: Direction, p: Point2, s: f64) -> bool {
        let d = dir.sign() * s;
        let pose = if curvature.abs() < STRAIGHT_BELOW {
            Pose2::new(d, 0.0, 0.0)
        } else {
            let a = curvature * d;
            Pose2::new(a.sin() / curvature, (1.0 - a.cos()) / curvature, a)
        };
        f.contains(to_vehicle_frame(pose, p))
    }

    #[test]
    fn the_footprint_is_centred_half_a_wheelbase_ahead_of_the_rear_axle() {
        let f = cart();
        assert!((f.rear_m - (1.21 - 1.8)).abs() < 1e-12 && (f.front_m - (1.21 + 1.8)).abs() < 1e-12);
        assert_eq!(f.half_width_m, 0.75);
        let g = f.grown(0.25);
        assert!((g.front_m - f.front_m - 0.25).abs() < 1e-12 && g.half_width_m == 1.0);
        assert!((f.clearance(Point2::new(f.front_m + 0.4, 0.9)) - 0.4).abs() < 1e-12, "beyond the bumper");
        assert!((f.clearance(Point2::new(1.0, -1.0)) - 0.25).abs() < 1e-12, "beside");
        assert!((f.clearance(Point2::new(1.0, 0.5)) + 0.25).abs() < 1e-12, "inside");
        assert!(
            g.contains(Point2::new(f.front_m + 0.25, 0.9)) && f.clearance(Point2::new(f.front_m + 0.25, 0.9)) <= 0.25
        );
    }

    #[test]
    fn straight_ahead_the_front_bumper_meets_a_point_in_its_lane_only() {
        let f = cart();
        let ahead = Point2::new(f.front_m + 1.2, 0.5);
        let s = first_contact(&f, 0.0, Direction::Forward, ahead, 2.0).unwrap();
        assert!((s - 1.2).abs() < 1e-12, "{s}");
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, ahead, 1.1), None, "beyond the reach");
        // Just outside the side of the sweep: ignored however far the vehicle goes.
        let beside = Point2::new(f.front_m + 1.0, f.half_width_m + 0.01);
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, beside, 100.0), None);
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, Point2::new(f.rear_m - 0.5, 0.0), 100.0), None, "behind");
        // Inside already.
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, Point2::new(1.0, 0.2), 0.0), Some(0.0));
    }

    #[test]
    fn reversing_the_rear_bumper_meets_what_is_behind() {
        let f = cart();
        let behind = Point2::new(f.rear_m - 0.8, -0.7);
        let s = first_contact(&f, 0.0, Direction::Reverse, behind, 1.0).unwrap();
        assert!((s - 0.8).abs() < 1e-12, "{s}");
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, behind, 10.0), None, "not when going forward");
        // Reversing with the wheels turned left, the rear goes left (the body turns
        // clockwise about a centre on the left): a point behind and to the left, beside the
        // straight lane, is met; its mirror on the right is not.
        let k = 1.0 / 4.5;
        let left = Point2::new(f.rear_m - 1.0, 1.0);
        let right = Point2::new(left.x, -left.y);
        let sl = first_contact(&f, k, Direction::Reverse, left, 3.0).expect("the rear swings into it");
        assert!(covers_at(&f, k, Direction::Reverse, left, sl + 1e-6));
        assert!(!covers_at(&f, k, Direction::Reverse, left, sl - 1e-3));
        assert_eq!(first_contact(&f, k, Direction::Reverse, right, 3.0), None, "the rear swings away from it");
    }

    #[test]
    fn a_left_turn_sweeps_the_left_and_misses_the_right() {
        let f = cart();
        // Full lock (30°): R = 4.19 m about (0, 4.19).
        let k = 30f64.to_radians().tan() / 2.42;
        // A point ahead and to the left, off the straight lane but on the arc.
        let left = Point2::new(f.front_m + 1.0, 1.5);
        assert_eq!(first_contact(&f, 0.0, Direction::Forward, left, 10.0), None, "straight on, it is beside the lane");
        let s = first_contact(&f, k, Direction::Forward, left, 5.0).expect("turning left, the body swings into it");
        assert!(covers_at(&f, k, Direction::Forward, left, s + 1e-6), "covered just after the contact");
        assert!(!covers_at(&f, k, Direction::Forward, left, s - 1e-3), "and not before");
        // Its mirror on the right is never met turning left, and is met turning right.
        let right = Point2::new(left.x, -left.y);
        assert_eq!(first_contact(&f, k, Direction::Forward, right, 5.0), None);
        let sr = first_contact(&f, -k, Direction::Forward, right, 5.0).unwrap();
        assert!((sr - s).abs() < 1e-9, "mirror images: {sr} vs {s}");
    }

    #[test]
    fn on_a_curve_the_outer_front_corner_swings_out_past_the_half_width() {
        // Turning right at full lock, the front-left corner runs on the widest circle of
        // the body: farther out than half a width beside the body centre's own arc. A point
        // just inside that circle ahead of the corner is met, one just outside never is.
        let ugv = UgvParams::default();
        let f = cart();
        let k = -(ugv.max_road_wheel_angle_deg.to_radians().tan() / ugv.wheelbase_m);
        let cy = 1.0 / k;
        let corner = Point2::new(f.front_m, f.half_width_m);
        let outer = corner.x.hypot(corner.y - cy);
        let centre_path = (ugv.wheelbase_m / 2.0).hypot(cy);
        assert!(outer - centre_path > f.half_width_m + 0.5, "{outer} against {centre_path}");
        // 20° further round (clockwise, the way the corner goes turning right).
        let at = (corner.y - cy).atan2(corner.x) - 20f64.to_radians();
        let point = |radius: f64| Point2::new(radius * at.cos(), cy + radius * at.sin());
        assert!(first_contact(&f, k, Direction::Forward, point(outer - 0.01), 3.0).is_some());
        assert_eq!(first_contact(&f, k, Direction::Forward, point(outer + 0.01), 100.0), None, "just outside");
    }

    #[test]
    fn the_closed_form_agrees_with_a_sampled_sweep() {
        let f = cart().grown(0.25);
        let mut checked = 0;
        for (i, k) in [-0.24, -0.1, -1e-7, 0.0, 0.05, 0.2385].into_iter().enumerate() {
            for dir in [Direction::Forward, Direction::Reverse] {
                for n in 0..400 {
                    // Points on a grid around the vehicle, out to 8 m.
                    let p =
                        Point2::new(-6.0 + f64::from(n % 20) * 0.7 + 0.01 * i as f64, -7.0 + f64::from(n / 20) * 0.7);
                    let exact = first_contact(&f, k, dir, p, 4.0);
                    let sampled = (0..=4000).map(|j| f64::from(j) * 1e-3).find(|s| covers_at(&f, k, dir, p, *s));
                    match (exact, sampled) {
                        (Some(e), Some(s)) => assert!((e - s).abs() < 2e-3, "κ {k} {dir:?} {p:?}: {e} vs {s}"),
                        (None, None) => {}
                        (e, s) => panic!("κ {k} {dir:?} {p:?}: exact {e:?}, sampled {s:?}"),
                    }
                    checked += usize::from(exact.is_some());
                }
            }
        }
        assert!(checked > 300, "the grid exercises contacts: {checked}");
    }
}
