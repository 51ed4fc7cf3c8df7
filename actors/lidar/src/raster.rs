//! Ground removal and the ground vehicle's LiDAR window.
//!
//! A point is an obstacle when its height above the vehicle's ground plane lies in
//! `min_height_m ..= max_height_m` and its horizontal range from the sensor in
//! `min_range_m ..= max_range_m`. Below the band it is ground; above, an overhang the cart
//! passes under.
//!
//! The window ([`glide_mapping::LidarWindow`]) is centred on the vehicle exactly as the
//! lock-step simulator's (`glide_sim::sensors::lidar_window`): `round(side / resolution)`
//! cells a side, its south-west corner snapped to the resolution. A cell with at least
//! `min_hits` obstacle points is occupied; a cell a beam crossed on its way to any return
//! in range (a 2-D walk through the grid from the sensor to the return) is free, as is the
//! cell of a ground return; every other cell is unknown (occluded or unseen). Free is 2-D
//! evidence only: a beam passing over a cell above a low obstacle frees it, as in most
//! 2-D LiDAR grids. The simulator fills every cell from its truth instead, with no unknown.

use glide_emergency_brake::ObstaclePoints;
use glide_mapping::LidarWindow;
use glide_messages::grid::{CellState, GridGeometry};
use glide_messages::Point2;

use crate::deskew::EnuPoint;

/// Which points are obstacles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundFilter {
    /// Lowest obstacle height above the vehicle's ground plane, metres.
    pub min_height_m: f64,
    /// Highest, metres.
    pub max_height_m: f64,
    /// Returns nearer than this (horizontally) are the vehicle itself and ignored, metres.
    pub min_range_m: f64,
    /// Returns further than this (horizontally) are ignored, metres.
    pub max_range_m: f64,
}

impl Default for GroundFilter {
    fn default() -> Self {
        Self { min_height_m: 0.2, max_height_m: 2.0, min_range_m: 1.0, max_range_m: 30.0 }
    }
}

/// What a return is, to the filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointClass {
    /// Outside `min_range_m ..= max_range_m`.
    OutOfRange,
    /// Below the height band.
    Ground,
    /// Inside the band.
    Obstacle,
    /// Above the band.
    Overhead,
}

impl GroundFilter {
    /// Classify one point.
    pub fn classify(&self, p: &EnuPoint) -> PointClass {
        let r = (p.x - p.origin_x).hypot(p.y - p.origin_y);
        if !(r >= self.min_range_m && r <= self.max_range_m) {
            PointClass::OutOfRange
        } else if p.z < self.min_height_m {
            PointClass::Ground
        } else if p.z > self.max_height_m {
            PointClass::Overhead
        } else {
            PointClass::Obstacle
        }
    }
}

/// The window's size and how many hits make a cell occupied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSpec {
    /// Edge of the square window, metres.
    pub side_m: f64,
    /// Cell edge, metres.
    pub resolution_m: f64,
    /// Obstacle points a cell needs to be occupied (at least 1).
    pub min_hits: u32,
}

/// The window's geometry for a vehicle at `at`: the lock-step simulator's.
pub fn window_geometry(at: Point2, side_m: f64, resolution_m: f64) -> GridGeometry {
    let r = resolution_m;
    let n = (side_m / r).round().clamp(0.0, 100_000.0) as u32;
    let origin = Point2::new(((at.x - side_m / 2.0) / r).round() * r, ((at.y - side_m / 2.0) / r).round() * r);
    GridGeometry { origin, resolution_m: r, width: n, height: n }
}

/// Clip the segment `a → b` (grid coordinates) to `[0, w] × [0, h]`; the parameter range
/// kept, if any (Liang–Barsky).
fn clip(a: (f64, f64), b: (f64, f64), w: f64, h: f64) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0), (dx, w - a.0), (-dy, a.1), (dy, h - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Mark free every cell the segment from `a` to `b` (grid coordinates) crosses, the cell
/// of `b` itself only when `include_end` (Amanatides–Woo).
fn walk_free(free: &mut [bool], w: u32, h: u32, a: (f64, f64), b: (f64, f64), include_end: bool) {
    let Some((t0, t1)) = clip(a, b, f64::from(w), f64::from(h)) else { return };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let s = (a.0 + t0 * dx, a.1 + t0 * dy);
    let e = (a.0 + t1 * dx, a.1 + t1 * dy);
    let cell = |v: f64, n: u32| (v.floor() as i64).clamp(0, i64::from(n) - 1);
    let (mut cx, mut cy) = (cell(s.0, w), cell(s.1, h));
    // The end cell: the return's own cell when it lies inside, else where the clip left.
    let end_inside = t1 >= 1.0;
    let (ex, ey) = (cell(e.0, w), cell(e.1, h));
    let step_x: i64 = if dx > 0.0 { 1 } else { -1 };
    let step_y: i64 = if dy > 0.0 { 1 } else { -1 };
    let next = |c: i64, step: i64| if step > 0 { (c + 1) as f64 } else { c as f64 };
    let mut tmax_x = if dx != 0.0 { (next(cx, step_x) - a.0) / dx } else { f64::INFINITY };
    let mut tmax_y = if dy != 0.0 { (next(cy, step_y) - a.1) / dy } else { f64::INFINITY };
    let tdx = if dx != 0.0 { 1.0 / dx.abs() } else { f64::INFINITY };
    let tdy = if dy != 0.0 { 1.0 / dy.abs() } else { f64::INFINITY };
    let max_steps = (ex - cx).abs() + (ey - cy).abs() + 2;
    for _ in 0..=max_steps {
        let at_end = cx == ex && cy == ey;
        if !at_end || include_end || !end_inside {
            free[cy as usize * w as usize + cx as usize] = true;
        }
        if at_end {
            break;
        }
        if tmax_x < tmax_y {
            tmax_x += tdx;
            cx += step_x;
        } else {
            tmax_y += tdy;
            cy += step_y;
        }
        if cx < 0 || cy < 0 || cx >= i64::from(w) || cy >= i64::from(h) {
            break;
        }
    }
}

/// Reusable buffers for [`rasterise`].
#[derive(Debug, Clone, Default)]
pub struct Rasteriser {
    hits: Vec<u32>,
    free: Vec<bool>,
}

impl Rasteriser {
    /// A rasteriser with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The window around `centre` from `points`, and the obstacle points among them
    /// (all in range, inside the window or not), captured at `captured_us`, each
    /// reaching `extent_m`.
    pub fn rasterise(
        &mut self,
        points: &[EnuPoint],
        filter: &GroundFilter,
        spec: &WindowSpec,
        centre: Point2,
        captured_us: u64,
        extent_m: f64,
    ) -> (LidarWindow, ObstaclePoints) {
        let g = window_geometry(centre, spec.side_m, spec.resolution_m);
        let (w, h) = (g.width, g.height);
        self.hits.clear();
        self.hits.resize(g.len(), 0);
        self.free.clear();
        self.free.resize(g.len(), false);
        let mut obstacles = Vec::new();
        let to_grid = |x: f64, y: f64| ((x - g.origin.x) / g.resolution_m, (y - g.origin.y) / g.resolution_m);
        for p in points {
            let class = filter.classify(p);
            if class == PointClass::OutOfRange {
                continue;
            }
            let a = to_grid(p.origin_x, p.origin_y);
            let b = to_grid(p.x, p.y);
            walk_free(&mut self.free, w, h, a, b, class == PointClass::Ground);
            if class == PointClass::Obstacle {
                obstacles.push(Point2::new(p.x, p.y));
                if let Some((cx, cy)) = g.cell_of(Point2::new(p.x, p.y)) {
                    self.hits[g.index(cx, cy)] += 1;
                }
            }
        }
        let mut window = LidarWindow::new(g);
        let min_hits = spec.min_hits.max(1);
        for (i, cell) in window.cells.iter_mut().enumerate() {
            *cell = if self.hits[i] >= min_hits {
                CellState::Occupied as u8
            } else if self.free[i] {
                CellState::Free as u8
            } else {
                CellState::Unknown as u8
            };
        }
        (window, ObstaclePoints { captured_us: Some(captured_us), points: obstacles, extent_m })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f64, y: f64, z: f64) -> EnuPoint {
        EnuPoint { x, y, z, origin_x: 0.0, origin_y: 0.0, range_m: x.hypot(y), time_us: 0.0 }
    }

    #[test]
    fn the_geometry_is_the_simulators() {
        let g = window_geometry(Point2::new(12.3, -4.1), 10.0, 0.5);
        assert_eq!((g.width, g.height), (20, 20));
        assert!((g.origin.x - 7.5).abs() < 1e-12 && (g.origin.y + 9.0).abs() < 1e-12);
    }

    #[test]
    fn a_hit_is_occupied_the_way_there_free_and_behind_unknown() {
        let spec = WindowSpec { side_m: 10.0, resolution_m: 0.5, min_hits: 2 };
        let filter = GroundFilter::default();
        let pts = [point(3.2, 0.1, 1.0), point(3.3, 0.2, 1.2), point(-2.2, 0.1, 0.5), point(0.1, -3.1, 0.05)];
        let (w, obs) = Rasteriser::new().rasterise(&pts, &filter, &spec, Point2::new(0.0, 0.0), 7, 0.05);
        let v = w.view().unwrap();
        assert_eq!(v.state_at(Point2::new(3.25, 0.25)), CellState::Occupied);
        assert_eq!(v.state_at(Point2::new(2.0, 0.1)), CellState::Free);
        assert_eq!(v.state_at(Point2::new(4.5, 0.1)), CellState::Unknown, "behind the hit");
        assert_eq!(v.state_at(Point2::new(-2.25, 0.1)), CellState::Unknown, "one hit is not enough");
        assert_eq!(v.state_at(Point2::new(-1.5, 0.1)), CellState::Free);
        assert_eq!(v.state_at(Point2::new(0.1, -3.1)), CellState::Free, "a ground return frees its cell");
        assert_eq!(obs.points.len(), 3);
        assert_eq!((obs.captured_us, obs.extent_m), (Some(7), 0.05));
    }
}
