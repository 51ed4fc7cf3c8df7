//! Simulated sensing: the ground vehicle's LiDAR window and the scout camera's footprint.

use glide_mapping::LidarWindow;
use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::wire::{Meta, ObservedArea, ObstacleClass, ObstacleReport, MAX_POLYGON_VERTICES};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::FieldPerception;
use crate::geometry::{self, Aabb};
use crate::{TruthGrid, World};

/// The true occupancy in a square window of `side_m` around `at`, snapped to the truth
/// grid's cells so each window cell is one map cell. Everything in the window is observed
/// (occupied or free): the paper's simulated LiDAR has no occlusion.
pub fn lidar_window(truth: &TruthGrid, at: Point2, side_m: f64, out: &mut LidarWindow) {
    let r = truth.resolution_m;
    let n = (side_m / r).round() as u32;
    let origin = Point2::new(((at.x - side_m / 2.0) / r).round() * r, ((at.y - side_m / 2.0) / r).round() * r);
    let geometry = GridGeometry { origin, resolution_m: r, width: n, height: n };
    if out.geometry.len() != geometry.len() {
        *out = LidarWindow::new(geometry);
    }
    out.geometry = geometry;
    for y in 0..n {
        for x in 0..n {
            let occupied = truth.occupied_at(geometry.center_of(x, y));
            out.set(x, y, if occupied { CellState::Occupied } else { CellState::Free });
        }
    }
}

/// A scout camera frame turned into wire messages: obstacles clipped to the footprint, and
/// the footprint itself.
#[derive(Debug, Clone, PartialEq)]
pub struct AerialFrame {
    /// One report per obstacle seen in the footprint.
    pub obstacles: Vec<ObstacleReport>,
    /// The footprint as observed.
    pub area: ObservedArea,
}

/// The georegistration error state of the field model: a slowly wandering GPS error plus a
/// fresh attitude error per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoregistrationError {
    gps: [f64; 2],
}

impl GeoregistrationError {
    /// Start with a GPS error drawn from its stationary distribution.
    pub fn new(model: &FieldPerception, rng: &mut ChaCha8Rng) -> Self {
        Self { gps: [gauss(rng) * model.gps_sigma_m, gauss(rng) * model.gps_sigma_m] }
    }

    /// The error of a frame `dt_s` after the previous one: the GPS error as a first-order
    /// Gauss–Markov process (σ `gps_sigma_m`, correlation time `gps_correlation_s`), plus
    /// white attitude error of σ `attitude_sigma_deg x metres_per_degree`.
    pub fn next(&mut self, model: &FieldPerception, dt_s: f64, rng: &mut ChaCha8Rng) -> [f64; 2] {
        let phi = (-dt_s / model.gps_correlation_s).exp();
        let q = model.gps_sigma_m * (1.0 - phi * phi).sqrt();
        for g in &mut self.gps {
            *g = phi * *g + q * gauss(rng);
        }
        let a = model.attitude_sigma_m();
        [self.gps[0] + a * gauss(rng), self.gps[1] + a * gauss(rng)]
    }
}

/// A standard normal draw (Box–Muller; deterministic for a seeded generator).
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// What the scout camera reports from above `ground`: every obstacle that overlaps the
/// `side_m` footprint, clipped to it, shifted by `offset` (the frame's georegistration
/// error; zero when ideal); each obstacle dropped with `miss_probability`.
pub fn aerial_frame(
    world: &World,
    ground: Point2,
    side_m: f64,
    offset: [f64; 2],
    miss_probability: f64,
    meta: &mut dyn FnMut() -> Meta,
    rng: &mut ChaCha8Rng,
) -> AerialFrame {
    let fp = Aabb::square(ground, side_m);
    let shift = |p: Point2| Point2::new(p.x + offset[0], p.y + offset[1]);
    let mut obstacles = Vec::new();
    for (ring, b) in world.obstacles.iter().zip(&world.obstacle_boxes) {
        if !b.overlaps(&fp) {
            continue;
        }
        let mut clipped = geometry::clip_to_box(ring, &fp);
        if clipped.len() < 3 || geometry::signed_area2(&clipped).abs() < 1e-6 {
            continue;
        }
        if miss_probability > 0.0 && rng.gen::<f64>() < miss_probability {
            continue;
        }
        geometry::simplify_to(&mut clipped, MAX_POLYGON_VERTICES);
        obstacles.push(ObstacleReport {
            meta: meta(),
            footprint: clipped.into_iter().map(shift).collect(),
            class: ObstacleClass::Other,
            confidence: 1.0,
        });
    }
    let area = ObservedArea { meta: meta(), footprint: fp.corners().into_iter().map(shift).collect() };
    AerialFrame { obstacles, area }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::geometry::Pose2;
    use rand::SeedableRng;

    fn world() -> World {
        let obstacles = vec![geometry::rectangle(Point2::new(50.0, 50.0), 40.0, 2.0, 0.0)];
        World {
            name: "t".into(),
            bounds_m: [100.0, 100.0],
            start: Pose2::new(50.0, 90.0, 0.0),
            victims: vec![Point2::new(50.0, 10.0)],
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            area: crate::world::bounds_area([100.0, 100.0]),
            obstacles,
        }
    }

    #[test]
    fn lidar_sees_the_wall_only_inside_its_window() {
        let w = world();
        let truth = TruthGrid::new(&w, 0.5);
        let mut win =
            LidarWindow::new(GridGeometry { origin: Point2::default(), resolution_m: 0.5, width: 1, height: 1 });
        lidar_window(&truth, Point2::new(50.0, 53.0), 10.0, &mut win);
        assert_eq!((win.geometry.width, win.geometry.height), (20, 20));
        let occupied = win.cells.iter().filter(|&&c| c == CellState::Occupied as u8).count();
        assert!((20 * 4..=20 * 6).contains(&occupied), "a 2 m wall across the window: {occupied}");
        lidar_window(&truth, Point2::new(50.0, 80.0), 10.0, &mut win);
        assert!(win.cells.iter().all(|&c| c == CellState::Free as u8));
    }

    #[test]
    fn footprint_clips_obstacles_and_noise_shifts_them() {
        let w = world();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut seq = 0;
        let mut meta = || {
            seq += 1;
            Meta { seq, ..Meta::default() }
        };
        let f = aerial_frame(&w, Point2::new(30.0, 60.0), 50.0, [0.0, 0.0], 0.0, &mut meta, &mut rng);
        assert_eq!(f.obstacles.len(), 1);
        let area: f64 = geometry::signed_area2(&f.obstacles[0].footprint) / 2.0;
        assert!((area - 2.0 * 25.0).abs() < 1e-9, "the wall from x=30 to x=55 is in view: {area}");
        assert!(f.obstacles[0].footprint.iter().all(|p| p.x <= 55.0 + 1e-9));
        let f = aerial_frame(&w, Point2::new(30.0, 60.0), 50.0, [1.0, 0.0], 0.0, &mut meta, &mut rng);
        assert!(f.obstacles[0].footprint.iter().all(|p| p.x <= 56.0 + 1e-9 && p.x >= 31.0 - 1e-9));
        let far = aerial_frame(&w, Point2::new(30.0, 10.0), 50.0, [0.0, 0.0], 0.0, &mut meta, &mut rng);
        assert!(far.obstacles.is_empty());
        let missed = (0..200)
            .filter(|_| {
                aerial_frame(&w, Point2::new(30.0, 60.0), 50.0, [0.0; 2], 0.3, &mut meta, &mut rng).obstacles.is_empty()
            })
            .count();
        assert!((30..90).contains(&missed), "about 30% missed: {missed}");
    }
}
