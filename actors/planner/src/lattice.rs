//! The SE(2) state lattice: heading bins and the motion primitives between them.
//!
//! Headings are kept exactly on bins; positions are continuous (a hybrid-A* lattice, as in
//! Nav2's Smac Hybrid planner): each node stores the pose it was reached at, and nodes are
//! told apart by (cell, heading bin). Primitives are a straight and a left and a right arc
//! at the body centre's minimum turning radius (full lock less `steering_reserve_deg`),
//! each turning by `k` bins, with `k` the least number that makes the arc at least a cell
//! diagonal long (so every primitive leaves its cell: 1 bin at 16 bins, 2 bins at 72 with
//! the GEM e6's 4.36 m radius and 0.5 m cells). The straight has
//! the arc's length, so every primitive costs about the same time. Reverse copies of the
//! three are added when allowed.
//!
//! Collision checking walks each primitive's centre line at half-cell steps. That is enough
//! because the mapping's planning window dilates every obstacle by the vehicle's half-width
//! plus a localisation margin (`glide_mapping::PlanningWindow`): a centre line through
//! non-occupied cells keeps the vehicle's body off the obstacles.

use std::f64::consts::{PI, TAU};

use glide_messages::geometry::{Point2, Pose2};
use glide_messages::grid::{CellState, GridView};
use glide_params::UgvParams;

use crate::PlannerConfig;

/// One sample along a primitive, relative to its start pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// East offset, metres.
    pub dx: f64,
    /// North offset, metres.
    pub dy: f64,
    /// Heading at the sample, radians.
    pub heading_rad: f64,
    /// Distance travelled from the start of the primitive, metres.
    pub s_m: f64,
}

/// A motion from a heading bin.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Heading bin it ends in.
    pub end_bin: u16,
    /// Travel time, seconds (with the turn or reverse premium).
    pub cost_s: f64,
    /// Path length, metres.
    pub length_m: f64,
    /// Signed curvature, 1/m (positive = left; negative speed for reverse flips the turn).
    pub curvature: f64,
    /// True when driven backwards.
    pub reverse: bool,
    /// Centre-line samples at most half a cell apart, the last at the end pose.
    pub samples: Vec<Sample>,
}

/// What one primitive from a node leads to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Successor {
    /// Which primitive of the start bin (index into [`Lattice::primitives`]).
    pub primitive: u16,
    /// End pose (x, y) and heading bin.
    pub x: f64,
    /// North of the end pose, metres.
    pub y: f64,
    /// Heading bin of the end pose.
    pub bin: u16,
    /// Travel time to it, seconds.
    pub cost_s: f64,
    /// Samples of the primitive used: all of them, or fewer when the goal was reached
    /// part-way (the motion stops there).
    pub samples_used: u16,
    /// True when the successor lies within the goal tolerance.
    pub reaches_goal: bool,
}

/// The lattice of one (config, vehicle, resolution): primitives for every heading bin.
#[derive(Debug, Clone)]
pub struct Lattice {
    bins: u16,
    resolution_m: f64,
    turning_radius_m: f64,
    primitives: Vec<Vec<Primitive>>,
}

/// A lattice node's pose: continuous position, heading on a bin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticePose {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Heading bin.
    pub bin: u16,
}

/// Where the search is going and how near counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalRegion {
    /// The goal point.
    pub point: Point2,
    /// Reached within this distance, metres.
    pub tolerance_m: f64,
    /// The final pose's spine: this far ahead of and behind the body centre along its
    /// heading must be clear too, metres (see [`spine_clear`]).
    pub spine_m: f64,
}

/// Whether the spine of a body centred at `(x, y)` heading `heading_rad` is clear on
/// `view`: every point up to `spine_m` ahead and behind, half a cell apart, lies in a
/// non-occupied cell (off the window counts as clear, as unknown does). The window is
/// dilated by the half-width, so a clear spine of half the length less half the width is a
/// clear footprint; along a path the centre sweeps the spine itself, at its end it does
/// not (a path ending head-on at an obstacle's margin would leave the bumper in it).
pub fn spine_clear(view: &GridView<'_>, x: f64, y: f64, heading_rad: f64, spine_m: f64) -> bool {
    let step = view.geometry.resolution_m / 2.0;
    let n = (spine_m / step).ceil() as i32;
    let (s, c) = heading_rad.sin_cos();
    (-n..=n).all(|i| {
        let d = (f64::from(i) * step).clamp(-spine_m, spine_m);
        view.state_at(Point2::new(x + c * d, y + s * d)) != CellState::Occupied
    })
}

/// Where collisions are forgiven: within `radius_m` of `centre` (the start-escape rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Escape {
    /// The start position.
    pub centre: Point2,
    /// Radius, metres.
    pub radius_m: f64,
}

impl Lattice {
    /// Build the primitives for `config.heading_bins` bins, the vehicle's minimum turning
    /// radius and speeds, and cells of `resolution_m`.
    pub fn new(config: &PlannerConfig, ugv: &UgvParams, resolution_m: f64) -> Self {
        let bins = config.heading_bins.clamp(1, u32::from(u16::MAX)) as u16;
        // The poses are the body centre's: its radius, at full lock less the reserve.
        let lock_deg = (ugv.max_road_wheel_angle_deg - config.steering_reserve_deg).max(1.0);
        let radius = ugv.centre_turning_radius_m(lock_deg);
        let bin_rad = TAU / f64::from(bins);
        let k = ((2f64.sqrt() * resolution_m) / (radius * bin_rad)).ceil().max(1.0) as u16;
        let dtheta = f64::from(k) * bin_rad;
        let length = radius * dtheta;
        let step = resolution_m / 2.0;
        let n = (length / step).ceil().max(1.0) as usize;
        let mut primitives = Vec::with_capacity(bins as usize);
        for b in 0..bins {
            let theta0 = f64::from(b) * bin_rad;
            let mut set = Vec::new();
            let mut add = |turn: i32, reverse: bool| {
                let dir = if reverse { -1.0 } else { 1.0 };
                let kappa = f64::from(turn) / radius;
                let samples = (1..=n)
                    .map(|i| {
                        let s = length * i as f64 / n as f64;
                        let signed = dir * s;
                        let th = theta0 + kappa * signed;
                        let (dx, dy) = if turn == 0 {
                            (signed * theta0.cos(), signed * theta0.sin())
                        } else {
                            ((th.sin() - theta0.sin()) / kappa, -(th.cos() - theta0.cos()) / kappa)
                        };
                        Sample { dx, dy, heading_rad: wrap(th), s_m: s }
                    })
                    .collect();
                let turn_bins = i32::from(k) * turn * if reverse { -1 } else { 1 };
                let end_bin = (i32::from(b) + turn_bins).rem_euclid(i32::from(bins)) as u16;
                let (speed, factor) = if reverse {
                    (ugv.max_reverse_speed_mps, config.reverse_cost_factor)
                } else {
                    (ugv.max_speed_mps, 1.0)
                };
                let turn_factor = if turn == 0 { 1.0 } else { config.turn_cost_factor };
                set.push(Primitive {
                    end_bin,
                    cost_s: length / speed.max(1e-3) * factor * turn_factor,
                    length_m: length,
                    curvature: kappa,
                    reverse,
                    samples,
                });
            };
            for turn in [0, 1, -1] {
                add(turn, false);
            }
            if config.allow_reverse {
                for turn in [0, 1, -1] {
                    add(turn, true);
                }
            }
            primitives.push(set);
        }
        Self { bins, resolution_m, turning_radius_m: radius, primitives }
    }

    /// Number of heading bins.
    pub fn bins(&self) -> u16 {
        self.bins
    }

    /// Cell edge the primitives were sized for, metres.
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The longest primitive, metres: no sample lies farther than this from its start.
    pub fn max_length_m(&self) -> f64 {
        self.primitives.iter().flatten().map(|p| p.length_m).fold(0.0, f64::max)
    }

    /// The minimum turning radius the arcs use, metres.
    pub fn turning_radius_m(&self) -> f64 {
        self.turning_radius_m
    }

    /// The heading of bin `b`, radians in (−π, π].
    pub fn heading_of(&self, b: u16) -> f64 {
        wrap(f64::from(b) * TAU / f64::from(self.bins))
    }

    /// The bin nearest to heading `rad`.
    pub fn bin_of(&self, rad: f64) -> u16 {
        let b = (rad.rem_euclid(TAU) / (TAU / f64::from(self.bins))).round() as i64;
        (b.rem_euclid(i64::from(self.bins))) as u16
    }

    /// The primitives from bin `b`.
    pub fn primitives(&self, b: u16) -> &[Primitive] {
        &self.primitives[b as usize % self.primitives.len()]
    }

    /// Try primitive `p` of `from`'s bin from `from`: `None` if it leaves the grid or
    /// crosses an occupied cell (except inside `escape`).
    pub fn try_primitive(
        &self,
        view: &GridView<'_>,
        from: LatticePose,
        p: u16,
        goal: &GoalRegion,
        escape: Option<Escape>,
    ) -> Option<Successor> {
        let LatticePose { x, y, bin } = from;
        let prim = &self.primitives(bin)[p as usize];
        let g = view.geometry;
        let inv = 1.0 / g.resolution_m;
        let tol2 = goal.tolerance_m * goal.tolerance_m;
        let (width, height) = (f64::from(g.width), f64::from(g.height));
        for (i, s) in prim.samples.iter().enumerate() {
            let (sx, sy) = (x + s.dx, y + s.dy);
            let fx = (sx - g.origin.x) * inv;
            let fy = (sy - g.origin.y) * inv;
            // In the grid; then truncation is the floor (no libm call).
            if !(fx >= 0.0 && fy >= 0.0 && fx < width && fy < height) {
                return None;
            }
            let idx = fy as usize * g.width as usize + fx as usize;
            if view.cells[idx] == CellState::Occupied as u8 {
                let forgiven = escape.is_some_and(|e| (sx - e.centre.x).hypot(sy - e.centre.y) <= e.radius_m);
                if !forgiven {
                    return None;
                }
            }
            let (gx, gy) = (sx - goal.point.x, sy - goal.point.y);
            if gx * gx + gy * gy <= tol2 && spine_clear(view, sx, sy, s.heading_rad, goal.spine_m) {
                let frac = s.s_m / prim.length_m;
                return Some(Successor {
                    primitive: p,
                    x: sx,
                    y: sy,
                    bin: self.bin_of(s.heading_rad),
                    cost_s: prim.cost_s * frac,
                    samples_used: (i + 1) as u16,
                    reaches_goal: true,
                });
            }
        }
        let last = prim.samples.last()?;
        Some(Successor {
            primitive: p,
            x: x + last.dx,
            y: y + last.dy,
            bin: prim.end_bin,
            cost_s: prim.cost_s,
            samples_used: prim.samples.len() as u16,
            reaches_goal: false,
        })
    }

    /// Every valid successor of the node at `from`, into `out` (cleared first).
    pub fn successors(
        &self,
        view: &GridView<'_>,
        from: LatticePose,
        goal: &GoalRegion,
        escape: Option<Escape>,
        out: &mut Vec<Successor>,
    ) {
        out.clear();
        for p in 0..self.primitives(from.bin).len() as u16 {
            if let Some(s) = self.try_primitive(view, from, p, goal, escape) {
                out.push(s);
            }
        }
    }

    /// Poses about one cell apart along primitive `p` from `from`, using its first
    /// `samples_used` samples, appended to `out` (the start pose is not included).
    pub fn append_poses(&self, from: LatticePose, p: u16, samples_used: u16, out: &mut Vec<Pose2>) {
        let LatticePose { x, y, bin } = from;
        let prim = &self.primitives(bin)[p as usize];
        let used = &prim.samples[..(samples_used as usize).min(prim.samples.len())];
        // Samples are half a cell apart: keep every second one and the last.
        for (i, s) in used.iter().enumerate() {
            if i % 2 == 1 || i + 1 == used.len() {
                out.push(Pose2::new(x + s.dx, y + s.dy, s.heading_rad));
            }
        }
    }
}

/// An angle wrapped into (−π, π].
pub fn wrap(a: f64) -> f64 {
    // `rem_euclid` without its `fmod` call for the angles the planner subtracts (within
    // two turns; the same result: fmod is exact there).
    let r = if a > -TAU && a < 0.0 {
        a + TAU
    } else if (0.0..TAU).contains(&a) {
        a
    } else {
        a.rem_euclid(TAU)
    };
    if r > PI {
        r - TAU
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_are_the_body_centres_with_the_steering_reserve() {
        let ugv = UgvParams::default();
        let at_lock = Lattice::new(&PlannerConfig { steering_reserve_deg: 0.0, ..Default::default() }, &ugv, 0.5);
        // GEM e6: rear axle 4.19 m at 30°, the body centre half a wheelbase ahead 4.36 m.
        assert!((ugv.min_turning_radius_m() - 4.19).abs() < 0.01);
        assert!((at_lock.turning_radius_m() - 4.36).abs() < 0.01, "{}", at_lock.turning_radius_m());
        let reserved = Lattice::new(&PlannerConfig::default(), &ugv, 0.5);
        let want = ugv.centre_turning_radius_m(ugv.max_road_wheel_angle_deg - 3.0);
        assert!((reserved.turning_radius_m() - want).abs() < 1e-12);
        assert!(reserved.turning_radius_m() > at_lock.turning_radius_m());
    }

    #[test]
    fn arcs_turn_whole_bins_at_the_turning_radius() {
        let ugv = UgvParams::default();
        for bins in [16, 72] {
            let cfg = PlannerConfig { heading_bins: bins, ..Default::default() };
            let l = Lattice::new(&cfg, &ugv, 0.5);
            for b in [0u16, 3, (bins - 1) as u16] {
                let prims = l.primitives(b);
                assert_eq!(prims.len(), 3);
                for p in prims {
                    assert!(p.length_m >= 2f64.sqrt() * 0.5 - 1e-9);
                    let end = p.samples.last().unwrap();
                    assert!((wrap(end.heading_rad - l.heading_of(p.end_bin))).abs() < 1e-9);
                    if p.curvature != 0.0 {
                        // The chord of an arc of radius R turning by dθ is 2R sin(dθ/2).
                        let dth = wrap(l.heading_of(p.end_bin) - l.heading_of(b)).abs();
                        let chord = end.dx.hypot(end.dy);
                        assert!((chord - 2.0 * l.turning_radius_m() * (dth / 2.0).sin()).abs() < 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn bins_round_trip() {
        let l = Lattice::new(&PlannerConfig::default(), &UgvParams::default(), 0.5);
        for b in 0..16 {
            assert_eq!(l.bin_of(l.heading_of(b)), b);
        }
        assert_eq!(l.bin_of(-0.01), 0);
        assert_eq!(l.bin_of(PI / 2.0 + 0.1), 4);
    }
}
