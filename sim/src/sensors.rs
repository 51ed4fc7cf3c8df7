//! Simulated sensing: the ground vehicle's LiDAR window, and the field model's errors of
//! the scout's position and attitude estimates.

use glide_mapping::LidarWindow;
use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use nalgebra::UnitQuaternion;

use crate::config::FieldPerception;
use crate::TruthGrid;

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

/// The georegistration error state of the field model: a slowly wandering GPS error; the
/// attitude error is fresh every frame ([`attitude_error`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GeoregistrationError {
    gps: [f64; 2],
}

impl GeoregistrationError {
    /// Start with a GPS error drawn from its stationary distribution.
    pub fn new(model: &FieldPerception, rng: &mut ChaCha8Rng) -> Self {
        Self { gps: [gauss(rng) * model.gps_sigma_m, gauss(rng) * model.gps_sigma_m] }
    }

    /// The horizontal GPS error `[east, north]` of a frame `dt_s` after the previous one: a
    /// first-order Gauss–Markov process (σ `gps_sigma_m`, correlation time
    /// `gps_correlation_s`), metres.
    pub fn next(&mut self, model: &FieldPerception, dt_s: f64, rng: &mut ChaCha8Rng) -> [f64; 2] {
        let phi = (-dt_s / model.gps_correlation_s).exp();
        let q = model.gps_sigma_m * (1.0 - phi * phi).sqrt();
        for g in &mut self.gps {
            *g = phi * *g + q * gauss(rng);
        }
        self.gps
    }
}

/// One frame's error of the estimated attitude: roll and pitch errors, each of σ
/// `attitude_sigma_deg`, as a rotation about the body's forward and left axes (applied on
/// the body side of a body → ENU attitude).
pub fn attitude_error(model: &FieldPerception, rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let s = model.attitude_sigma_deg.to_radians();
    UnitQuaternion::from_euler_angles(s * gauss(rng), s * gauss(rng), 0.0)
}

/// A standard normal draw (Box–Muller; deterministic for a seeded generator).
pub fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::EPSILON..1.0);
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{self, Aabb};
    use crate::World;
    use glide_messages::geometry::Pose2;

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
}
