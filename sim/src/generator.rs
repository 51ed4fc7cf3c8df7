//! The procedural world generator of the ablation, with its parameters fixed so
//! that results cannot be tuned through the worlds.
//!
//! A 150 x 150 m area; the start at (75, 107) ± 5 m heading south and the victim at
//! (75, 45) ± 5 m; U-shaped corridors 15–30 m wide and 10–20 m deep with 1–2 m walls, their
//! opening toward the start ± 30°; linear barriers 20–50 m long and 1–2 m thick at ± 45°
//! from east-west; obstacle centres inside x ∈ [35, 115], y ∈ [57, 95], not overlapping
//! each other, no closer than 10 m to the start or the victim. Easy = one U and one barrier,
//! hard = two of each. A draw is rejected and drawn again when obstacles overlap, when the
//! start or the victim is within [`ENDPOINT_CLEARANCE_M`] of an obstacle (the vehicle must
//! not be born touching one, and the victim must be reachable within the 2 m arrival
//! radius), or when no collision-free path joins them for the vehicle (a 4-connected flood
//! fill over obstacles dilated by [`PATH_CHECK_DILATION_M`]).

use std::f64::consts::PI;

use glide_messages::geometry::{Point2, Pose2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::{self, rectangle};
use crate::{TruthGrid, World};

/// World side, metres.
pub const AREA_M: f64 = 150.0;
/// Nominal start.
pub const START: Point2 = Point2::new(75.0, 107.0);
/// Nominal victim.
pub const VICTIM: Point2 = Point2::new(75.0, 45.0);
/// Start and victim jitter, ± metres per axis.
pub const ENDPOINT_JITTER_M: f64 = 5.0;
/// U corridor width (between the walls' outer faces' inner sides), metres.
pub const U_WIDTH_M: (f64, f64) = (15.0, 30.0);
/// U corridor depth, metres.
pub const U_DEPTH_M: (f64, f64) = (10.0, 20.0);
/// Wall and barrier thickness, metres.
pub const THICKNESS_M: (f64, f64) = (1.0, 2.0);
/// The U's opening points at the start within this many degrees.
pub const U_OPENING_SPREAD_DEG: f64 = 30.0;
/// Barrier length, metres.
pub const BARRIER_LENGTH_M: (f64, f64) = (20.0, 50.0);
/// Barrier yaw from east-west, ± degrees.
pub const BARRIER_YAW_SPREAD_DEG: f64 = 45.0;
/// Where obstacle centres may lie: x range.
pub const CENTER_X_M: (f64, f64) = (35.0, 115.0);
/// Where obstacle centres may lie: y range.
pub const CENTER_Y_M: (f64, f64) = (57.0, 95.0);
/// Obstacle centres keep this far from the start and the victim, metres.
pub const CENTER_CLEARANCE_M: f64 = 10.0;
/// Obstacle geometry keeps this far from the start and the victim, metres (half the
/// vehicle's length plus a margin).
pub const ENDPOINT_CLEARANCE_M: f64 = 3.0;
/// Obstacles are grown by this much for the path-existence check: half the GEM e6's width
/// (0.75 m) plus a 0.5 m margin.
pub const PATH_CHECK_DILATION_M: f64 = 1.25;
/// Draws before giving up on one obstacle placement and restarting the world.
const PLACEMENT_TRIES: usize = 200;

/// How many obstacles a generated world has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Difficulty {
    /// One U corridor and one barrier.
    Easy,
    /// Two U corridors and two barriers.
    Hard,
}

impl Difficulty {
    /// Both, in table order.
    pub const ALL: [Difficulty; 2] = [Difficulty::Easy, Difficulty::Hard];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Difficulty::Easy => "easy",
            Difficulty::Hard => "hard",
        }
    }

    fn counts(self) -> (usize, usize) {
        match self {
            Difficulty::Easy => (1, 1),
            Difficulty::Hard => (2, 2),
        }
    }
}

/// One placed obstacle group: the parameters drawn and the rectangles they make.
#[derive(Debug, Clone, PartialEq)]
pub enum Feature {
    /// A U corridor.
    U {
        /// Centre of the U's bounding box.
        center: Point2,
        /// Inner width, metres.
        width_m: f64,
        /// Depth, metres.
        depth_m: f64,
        /// Wall thickness, metres.
        wall_m: f64,
        /// Direction the opening faces, radians ENU.
        opening_rad: f64,
        /// The three walls.
        walls: Vec<Vec<Point2>>,
    },
    /// A straight barrier.
    Barrier {
        /// Centre.
        center: Point2,
        /// Length, metres.
        length_m: f64,
        /// Thickness, metres.
        thickness_m: f64,
        /// Yaw, radians ENU.
        yaw_rad: f64,
        /// Its rectangle.
        ring: Vec<Point2>,
    },
}

impl Feature {
    /// The rectangles of the feature.
    pub fn rings(&self) -> Vec<Vec<Point2>> {
        match self {
            Feature::U { walls, .. } => walls.clone(),
            Feature::Barrier { ring, .. } => vec![ring.clone()],
        }
    }

    /// Centre.
    pub fn center(&self) -> Point2 {
        match self {
            Feature::U { center, .. } | Feature::Barrier { center, .. } => *center,
        }
    }
}

/// A generated world and how it was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// The world.
    pub world: World,
    /// The features, U corridors first.
    pub features: Vec<Feature>,
    /// Whole worlds drawn again before this one was accepted.
    pub redraws: u32,
}

/// The U's walls in its own frame, opening toward +u: back wall across at u = −depth/2,
/// side walls along u at v = ±(width + wall)/2.
fn u_walls(center: Point2, width: f64, depth: f64, wall: f64, opening: f64) -> Vec<Vec<Point2>> {
    let (s, c) = opening.sin_cos();
    let at = |u: f64, v: f64| Point2::new(center.x + u * c - v * s, center.y + u * s + v * c);
    let outer = width + 2.0 * wall;
    vec![
        rectangle(at(-depth / 2.0 + wall / 2.0, 0.0), outer, wall, opening + PI / 2.0),
        rectangle(at(0.0, (width + wall) / 2.0), depth, wall, opening),
        rectangle(at(0.0, -(width + wall) / 2.0), depth, wall, opening),
    ]
}

fn draw(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    rng.gen_range(lo..=hi)
}

/// Generate the world of `difficulty` for `seed`: the same pair gives the same world, bit
/// for bit.
pub fn generate(difficulty: Difficulty, seed: u64) -> Generated {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (difficulty as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut redraws = 0;
    loop {
        if let Some((world, features)) = try_world(difficulty, &mut rng, seed) {
            return Generated { world, features, redraws };
        }
        redraws += 1;
    }
}

fn try_world(difficulty: Difficulty, rng: &mut ChaCha8Rng, seed: u64) -> Option<(World, Vec<Feature>)> {
    let j = ENDPOINT_JITTER_M;
    let start = Point2::new(START.x + rng.gen_range(-j..=j), START.y + rng.gen_range(-j..=j));
    let victim = Point2::new(VICTIM.x + rng.gen_range(-j..=j), VICTIM.y + rng.gen_range(-j..=j));
    let (n_u, n_bar) = difficulty.counts();
    let mut features: Vec<Feature> = Vec::new();
    for k in 0..n_u + n_bar {
        let mut placed = None;
        for _ in 0..PLACEMENT_TRIES {
            let center = Point2::new(draw(rng, CENTER_X_M), draw(rng, CENTER_Y_M));
            if center.distance(start) < CENTER_CLEARANCE_M || center.distance(victim) < CENTER_CLEARANCE_M {
                continue;
            }
            let f = if k < n_u {
                let (width_m, depth_m, wall_m) = (draw(rng, U_WIDTH_M), draw(rng, U_DEPTH_M), draw(rng, THICKNESS_M));
                let toward_start = (start.y - center.y).atan2(start.x - center.x);
                let opening_rad =
                    toward_start + rng.gen_range(-U_OPENING_SPREAD_DEG..=U_OPENING_SPREAD_DEG).to_radians();
                let walls = u_walls(center, width_m, depth_m, wall_m, opening_rad);
                Feature::U { center, width_m, depth_m, wall_m, opening_rad, walls }
            } else {
                let (length_m, thickness_m) = (draw(rng, BARRIER_LENGTH_M), draw(rng, THICKNESS_M));
                let yaw_rad = rng.gen_range(-BARRIER_YAW_SPREAD_DEG..=BARRIER_YAW_SPREAD_DEG).to_radians();
                let ring = rectangle(center, length_m, thickness_m, yaw_rad);
                Feature::Barrier { center, length_m, thickness_m, yaw_rad, ring }
            };
            let rings = f.rings();
            let clear_of_ends = rings.iter().all(|r| {
                geometry::region_distance(r, start) >= ENDPOINT_CLEARANCE_M
                    && geometry::region_distance(r, victim) >= ENDPOINT_CLEARANCE_M
            });
            let overlaps = features
                .iter()
                .any(|g| g.rings().iter().any(|a| rings.iter().any(|b| geometry::polygons_intersect(a, b))));
            if clear_of_ends && !overlaps {
                placed = Some(f);
                break;
            }
        }
        features.push(placed?);
    }
    let obstacles: Vec<Vec<Point2>> = features.iter().flat_map(Feature::rings).collect();
    let world = World {
        name: format!("{}-{seed}", difficulty.name()),
        bounds_m: [AREA_M, AREA_M],
        start: Pose2::new(start.x, start.y, -PI / 2.0),
        victims: vec![victim],
        obstacle_boxes: obstacles.iter().map(|o| geometry::Aabb::of(o)).collect(),
        obstacles,
        area: crate::world::bounds_area([AREA_M, AREA_M]),
    };
    let grid = TruthGrid::dilated(&world, 0.5, PATH_CHECK_DILATION_M);
    grid.connected(start, victim).then_some((world, features))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn within(v: f64, (lo, hi): (f64, f64)) -> bool {
        v >= lo - 1e-9 && v <= hi + 1e-9
    }

    #[test]
    fn parameters_are_honoured() {
        for difficulty in Difficulty::ALL {
            for seed in 0..40 {
                let g = generate(difficulty, seed);
                let w = &g.world;
                let (start, victim) = (w.start.position(), w.victims[0]);
                assert!((start.x - START.x).abs() <= 5.0 && (start.y - START.y).abs() <= 5.0);
                assert!((victim.x - VICTIM.x).abs() <= 5.0 && (victim.y - VICTIM.y).abs() <= 5.0);
                assert!((w.start.heading_rad + PI / 2.0).abs() < 1e-12, "heading south");
                let (n_u, n_bar) = difficulty.counts();
                let us = g.features.iter().filter(|f| matches!(f, Feature::U { .. })).count();
                assert_eq!((us, g.features.len() - us), (n_u, n_bar));
                for f in &g.features {
                    let c = f.center();
                    assert!(within(c.x, CENTER_X_M) && within(c.y, CENTER_Y_M), "{c:?}");
                    assert!(c.distance(start) >= 10.0 && c.distance(victim) >= 10.0);
                    match f {
                        Feature::U { width_m, depth_m, wall_m, opening_rad, center, .. } => {
                            assert!(
                                within(*width_m, U_WIDTH_M)
                                    && within(*depth_m, U_DEPTH_M)
                                    && within(*wall_m, THICKNESS_M)
                            );
                            let to_start = (start.y - center.y).atan2(start.x - center.x);
                            let off = (opening_rad - to_start + PI).rem_euclid(2.0 * PI) - PI;
                            assert!(off.abs() <= 30f64.to_radians() + 1e-9, "opening {off}");
                        }
                        Feature::Barrier { length_m, thickness_m, yaw_rad, .. } => {
                            assert!(within(*length_m, BARRIER_LENGTH_M) && within(*thickness_m, THICKNESS_M));
                            assert!(yaw_rad.abs() <= 45f64.to_radians() + 1e-9);
                        }
                    }
                }
                for a in &w.obstacles {
                    assert!(geometry::region_distance(a, start) >= ENDPOINT_CLEARANCE_M);
                    assert!(geometry::region_distance(a, victim) >= ENDPOINT_CLEARANCE_M);
                }
                let grid = TruthGrid::dilated(w, 0.5, PATH_CHECK_DILATION_M);
                assert!(grid.connected(start, victim), "a collision-free path exists");
            }
        }
    }

    #[test]
    fn features_do_not_overlap() {
        for seed in 0..20 {
            let g = generate(Difficulty::Hard, seed);
            for (i, a) in g.features.iter().enumerate() {
                for b in &g.features[i + 1..] {
                    for ra in a.rings() {
                        for rb in b.rings() {
                            assert!(!geometry::polygons_intersect(&ra, &rb), "seed {seed}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_world_and_others_differ() {
        assert_eq!(generate(Difficulty::Hard, 7), generate(Difficulty::Hard, 7));
        assert_ne!(generate(Difficulty::Hard, 7).world.obstacles, generate(Difficulty::Hard, 8).world.obstacles);
    }

    #[test]
    fn generated_worlds_survive_the_file_format() {
        let w = generate(Difficulty::Easy, 3).world;
        let text = toml::to_string(&w.to_file()).unwrap();
        let back = World::parse(std::path::Path::new("gen.toml"), &text).unwrap();
        assert_eq!(back.obstacles.len(), w.obstacles.len());
    }
}
