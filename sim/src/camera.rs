//! The scout camera rendered for simulation: an ideal pinhole camera on a nadir mount over a
//! [`World`], drawn as model (a)'s test images (`models/squares-640.onnx`): a dark uniform
//! background, each victim a red square on the ground, each obstacle a green ('car') polygon.
//!
//! This module is the *truth* side of the end-to-end georeferencing test
//! (tests/georeference_rendered.rs) and is written independently of `glide-geolocation` on
//! purpose: it shares no camera code with it, so a sign or axis error there cannot cancel
//! out against the same error here.
//!
//! # Conventions (stated here from first principles)
//!
//! - **Pixels** `(u, v)`: `u` to the right, `v` down, the *centre* of the top-left pixel at
//!   `(0, 0)`; pixel `(i, j)` is coloured by the ray through its centre `(u, v) = (i, j)`.
//! - **Optical frame**: x right in the image, y down, z out of the lens; the ray through
//!   `(u, v)` is `((u - cx) / fx, (v - cy) / fy, 1)`. No lens distortion.
//! - **Body** FLU (x forward, y left, z up). The nadir mount: the lens axis (optical z) is
//!   body down, the top of the image (optical −y) is body forward, image right (optical x) is
//!   body right.
//! - **Attitude**: body FLU → ENU; positions ENU, metres. The ground is the plane
//!   `z = ground_z_m`.
//!
//! Rendering is by inverse mapping: each pixel's ray is rotated into ENU, intersected with
//! the ground, and the pixel takes the colour of what lies at that ground point (a victim
//! square first, then an obstacle, else the background). Rays that do not reach the ground
//! (at or above the horizon, or a camera at or below the ground) see the background.

use glide_messages::geometry::Point2;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::geometry::{self, Aabb};
use crate::world::World;

/// The background's grey (model (a)'s dark uniform background).
pub const BACKGROUND_RGB: [u8; 3] = [24, 24, 24];

/// A victim's colour: model (a)'s red, class 0 `pedestrian`.
pub const VICTIM_RGB: [u8; 3] = [235, 25, 20];

/// An obstacle's colour: model (a)'s green, class 1 `car`.
pub const OBSTACLE_RGB: [u8; 3] = [20, 230, 30];

/// An ideal pinhole camera (no distortion), pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderCamera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along `u`, pixels.
    pub fx: f64,
    /// Focal length along `v`, pixels.
    pub fy: f64,
    /// Principal point `u`, pixels (the top-left pixel's centre is 0).
    pub cx: f64,
    /// Principal point `v`, pixels.
    pub cy: f64,
}

impl RenderCamera {
    /// A `width x height` camera with square pixels, `hfov_deg` of horizontal field of view
    /// and the principal point at the image centre, `((width - 1) / 2, (height - 1) / 2)`.
    pub fn with_hfov(width: u32, height: u32, hfov_deg: f64) -> Self {
        let f = f64::from(width) / 2.0 / (hfov_deg.to_radians() / 2.0).tan();
        Self { width, height, fx: f, fy: f, cx: (f64::from(width) - 1.0) / 2.0, cy: (f64::from(height) - 1.0) / 2.0 }
    }

    /// Bytes of one RGB8 frame, `width * height * 3`.
    pub fn frame_len(&self) -> usize {
        self.width as usize * self.height as usize * 3
    }
}

/// Where the camera truly is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruePose {
    /// The camera's optical centre, ENU, metres.
    pub position_enu_m: [f64; 3],
    /// The body's attitude, FLU → ENU (the camera sits on the nadir mount).
    pub attitude_flu_to_enu: UnitQuaternion<f64>,
    /// The ground plane's height, ENU z, metres.
    pub ground_z_m: f64,
}

impl TruePose {
    /// The camera's height above the ground plane, metres.
    pub fn height_above_ground_m(&self) -> f64 {
        self.position_enu_m[2] - self.ground_z_m
    }

    /// The rotation taking optical-frame vectors into ENU: the attitude after the nadir mount.
    pub fn enu_from_optical(&self) -> Matrix3<f64> {
        self.attitude_flu_to_enu.to_rotation_matrix().into_inner() * flu_from_optical()
    }

    /// The tilt of the body from level: the angle between body up and ENU up, degrees.
    pub fn tilt_deg(&self) -> f64 {
        let up = self.attitude_flu_to_enu * Vector3::z();
        up.z.clamp(-1.0, 1.0).acos().to_degrees()
    }
}

/// The nadir mount, optical → body FLU, written column by column from its description:
/// image right (optical x) is body right (FLU −y), image down (optical y) is body backward
/// (FLU −x, as the image top is body forward), and the lens axis (optical z) is body down
/// (FLU −z).
fn flu_from_optical() -> Matrix3<f64> {
    let image_right = Vector3::new(0.0, -1.0, 0.0);
    let image_down = Vector3::new(-1.0, 0.0, 0.0);
    let lens_axis = Vector3::new(0.0, 0.0, -1.0);
    Matrix3::from_columns(&[image_right, image_down, lens_axis])
}

/// The pixel `(u, v)` at which the ENU point `point` appears, if it lies in front of the
/// lens (it may fall outside the image). The forward model of [`render`]'s inverse mapping.
pub fn project(cam: &RenderCamera, pose: &TruePose, point: [f64; 3]) -> Option<(f64, f64)> {
    let rel = Vector3::from(point) - Vector3::from(pose.position_enu_m);
    let optical = pose.enu_from_optical().transpose() * rel;
    (optical.z > 1e-9).then(|| (cam.cx + cam.fx * optical.x / optical.z, cam.cy + cam.fy * optical.y / optical.z))
}

/// The ground point (east, north) the ray through pixel `(u, v)` meets, if it meets the
/// ground in front of the lens.
pub fn ground_point(cam: &RenderCamera, pose: &TruePose, u: f64, v: f64) -> Option<Point2> {
    let d = pose.enu_from_optical() * Vector3::new((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
    hit_ground(pose, &d)
}

fn hit_ground(pose: &TruePose, d: &Vector3<f64>) -> Option<Point2> {
    let [px, py, pz] = pose.position_enu_m;
    let drop = pose.ground_z_m - pz;
    // The camera above the ground (drop < 0) and the ray pointing down (d.z < 0).
    if drop < 0.0 && d.z < 0.0 {
        let t = drop / d.z;
        t.is_finite().then(|| Point2::new(px + t * d.x, py + t * d.y))
    } else {
        None
    }
}

/// A victim square on the ground.
struct Square {
    centre: Point2,
    cos: f64,
    sin: f64,
    half: f64,
    /// Half the diagonal: the quick rejection.
    reach: f64,
}

impl Square {
    fn contains(&self, p: Point2) -> bool {
        let (dx, dy) = (p.x - self.centre.x, p.y - self.centre.y);
        if dx.abs() > self.reach || dy.abs() > self.reach {
            return false;
        }
        let along = dx * self.cos + dy * self.sin;
        let across = -dx * self.sin + dy * self.cos;
        along.abs() <= self.half && across.abs() <= self.half
    }
}

/// Render `world` as `cam` sees it from `pose` into `rgb` (`width * height * 3` bytes, RGB8,
/// rows top to bottom): background grey 24; each obstacle polygon filled green (model (a)'s
/// 'car'); each victim a red square of side `victim_size_m` on the ground, centred on it,
/// its sides along ENU east and north.
///
/// # Panics
/// If `rgb` is not `width * height * 3` bytes long.
pub fn render(world: &World, cam: &RenderCamera, pose: &TruePose, victim_size_m: f64, rgb: &mut [u8]) {
    render_oriented(world, cam, pose, victim_size_m, 0.0, rgb);
}

/// [`render`] with the victim squares turned by `victim_yaw_rad` (ENU, counter-clockwise from
/// east): with the camera's yaw, a level camera sees them as image-aligned squares, which
/// model (a) needs at any heading.
///
/// # Panics
/// If `rgb` is not `width * height * 3` bytes long.
pub fn render_oriented(
    world: &World,
    cam: &RenderCamera,
    pose: &TruePose,
    victim_size_m: f64,
    victim_yaw_rad: f64,
    rgb: &mut [u8],
) {
    assert_eq!(
        rgb.len(),
        cam.frame_len(),
        "an RGB8 frame of {} x {} is {} bytes",
        cam.width,
        cam.height,
        cam.frame_len()
    );
    let (w, h) = (cam.width as usize, cam.height as usize);
    if w == 0 || h == 0 {
        return;
    }
    let (sin, cos) = victim_yaw_rad.sin_cos();
    let half = victim_size_m.max(0.0) / 2.0;
    let squares: Vec<Square> = world
        .victims
        .iter()
        .map(|&centre| Square { centre, cos, sin, half, reach: half * std::f64::consts::SQRT_2 })
        .collect();
    let boxes: Vec<Aabb> = world.obstacles.iter().map(|o| Aabb::of(o)).collect();
    let colour_at = |g: Point2| -> [u8; 3] {
        if squares.iter().any(|s| s.contains(g)) {
            return VICTIM_RGB;
        }
        let inside = world.obstacles.iter().zip(&boxes).any(|(ring, b)| {
            g.x >= b.min.x && g.x <= b.max.x && g.y >= b.min.y && g.y <= b.max.y && geometry::contains(ring, g)
        });
        if inside {
            OBSTACLE_RGB
        } else {
            BACKGROUND_RGB
        }
    };

    // d(u, v) = x(u) * right + y(v) * down + axis, all in ENU: the column term once per
    // column, the row term once per row.
    let m = pose.enu_from_optical();
    let (right, down, axis) = (m.column(0).into_owned(), m.column(1).into_owned(), m.column(2).into_owned());
    let columns: Vec<Vector3<f64>> = (0..w).map(|u| right * ((u as f64 - cam.cx) / cam.fx)).collect();
    for (v, row) in rgb.chunks_exact_mut(w * 3).enumerate() {
        let row_ray = down * ((v as f64 - cam.cy) / cam.fy) + axis;
        for (px, column_ray) in row.chunks_exact_mut(3).zip(&columns) {
            let d = row_ray + column_ray;
            let colour = hit_ground(pose, &d).map_or(BACKGROUND_RGB, colour_at);
            px.copy_from_slice(&colour);
        }
    }
}

/// Model (a) (`models/squares-640.onnx`) reads only image-aligned rectangles: a target
/// pixel whose left and upper neighbours are background starts a box that runs along its
/// row and down its column, so a target whose left or top edge steps by a pixel (a ground
/// square seen by a tilted camera is a slightly skewed quadrilateral) comes back truncated
/// or split. This post-process stands in for a trained detector's one box per object: every
/// 4-connected region of [`VICTIM_RGB`] or [`OBSTACLE_RGB`] pixels in the rendered frame is
/// filled out to its pixel bounding box (background pixels only). It is image-only, after
/// the inverse-mapped render; the geometry is untouched. Returns how many pixels it changed
/// (none for a level camera over image-aligned squares).
///
/// # Panics
/// If `rgb` is not `width * height * 3` bytes long.
pub fn box_targets(rgb: &mut [u8], width: u32, height: u32) -> usize {
    let (w, h) = (width as usize, height as usize);
    assert_eq!(rgb.len(), w * h * 3, "an RGB8 frame of {width} x {height}");
    let colour = |rgb: &[u8], i: usize| [rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]];
    let mut seen = vec![false; w * h];
    let mut stack = Vec::new();
    let mut regions = Vec::new();
    for start in 0..w * h {
        let c = colour(rgb, start);
        if seen[start] || (c != VICTIM_RGB && c != OBSTACLE_RGB) {
            continue;
        }
        // Flood the region, keeping its bounding box (x0, y0, x1, y1), inclusive.
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        seen[start] = true;
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            let left = (x > 0).then(|| i - 1);
            let right = (x + 1 < w).then(|| i + 1);
            let up = (y > 0).then(|| i - w);
            let down = (y + 1 < h).then(|| i + w);
            for j in [left, right, up, down].into_iter().flatten() {
                if !seen[j] && colour(rgb, j) == c {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        regions.push((c, x0, y0, x1, y1));
    }
    let mut changed = 0;
    for (c, x0, y0, x1, y1) in regions {
        for y in y0..=y1 {
            for px in rgb[3 * (y * w + x0)..3 * (y * w + x1 + 1)].chunks_exact_mut(3) {
                if px == BACKGROUND_RGB {
                    px.copy_from_slice(&c);
                    changed += 1;
                }
            }
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::geometry::Pose2;

    fn cam() -> RenderCamera {
        RenderCamera::with_hfov(640, 480, 90.0)
    }

    fn world(victims: Vec<Point2>, obstacles: Vec<Vec<Point2>>) -> World {
        World {
            name: "camera".into(),
            bounds_m: [100.0, 100.0],
            start: Pose2::new(1.0, 1.0, 0.0),
            victims,
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            area: crate::world::bounds_area([100.0, 100.0]),
            obstacles,
        }
    }

    /// A camera at (50, 50), 15 m above ground at z = 2, with roll, pitch and yaw applied
    /// FLU-wise (yaw about up, then pitch about left, then roll about forward).
    fn pose(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> TruePose {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_deg.to_radians())
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll_deg.to_radians());
        TruePose { position_enu_m: [50.0, 50.0, 17.0], attitude_flu_to_enu: q, ground_z_m: 2.0 }
    }

    fn draw(w: &World, p: &TruePose, size: f64) -> Vec<u8> {
        let c = cam();
        let mut rgb = vec![0; c.frame_len()];
        render(w, &c, p, size, &mut rgb);
        rgb
    }

    fn pixel(rgb: &[u8], u: u32, v: u32) -> [u8; 3] {
        let i = (v as usize * cam().width as usize + u as usize) * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    /// The centroid (u, v) of the pixels of `colour`, and their count.
    fn centroid(rgb: &[u8], colour: [u8; 3]) -> (f64, f64, usize) {
        let w = cam().width as usize;
        let (mut su, mut sv, mut n) = (0.0, 0.0, 0);
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            if px == colour {
                su += (i % w) as f64;
                sv += (i / w) as f64;
                n += 1;
            }
        }
        assert!(n > 0, "no pixel of {colour:?}");
        (su / n as f64, sv / n as f64, n)
    }

    #[test]
    fn a_victim_under_a_level_camera_is_at_the_image_centre() {
        let w = world(vec![Point2::new(50.0, 50.0)], vec![]);
        let rgb = draw(&w, &pose(0.0, 0.0, 0.0), 1.0);
        assert_eq!(pixel(&rgb, 320, 240), VICTIM_RGB);
        assert_eq!(pixel(&rgb, 319, 239), VICTIM_RGB);
        assert_eq!(pixel(&rgb, 0, 0), BACKGROUND_RGB);
        let (u, v, n) = centroid(&rgb, VICTIM_RGB);
        let c = cam();
        assert!((u - c.cx).abs() < 0.01 && (v - c.cy).abs() < 0.01, "centroid ({u}, {v})");
        // 1 m at 15 m with f = 320 px: a square of about 21.3 px on a side.
        let side = c.fx / 15.0;
        assert!((n as f64 - side * side).abs() < 4.0 * side, "{n} px for a side of {side:.1} px");
    }

    #[test]
    fn a_victim_ahead_appears_above_the_centre() {
        // Facing east (body x = ENU east): the image top is east.
        let w = world(vec![Point2::new(55.0, 50.0)], vec![]);
        let p = pose(0.0, 0.0, 0.0);
        let rgb = draw(&w, &p, 1.0);
        let c = cam();
        let (u, v, _) = centroid(&rgb, VICTIM_RGB);
        let want_v = c.cy - 5.0 * c.fy / 15.0;
        assert!((u - c.cx).abs() < 0.5, "u {u}");
        assert!((v - want_v).abs() < 0.5, "v {v}, want {want_v}");
        let (pu, pv) = project(&c, &p, [55.0, 50.0, 2.0]).unwrap();
        assert!((pu - c.cx).abs() < 1e-9 && (pv - want_v).abs() < 1e-9, "projected ({pu}, {pv})");
    }

    #[test]
    fn facing_north_puts_an_east_victim_to_the_right() {
        let w = world(vec![Point2::new(55.0, 50.0)], vec![]);
        let rgb = draw(&w, &pose(0.0, 0.0, 90.0), 1.0);
        let c = cam();
        let (u, v, _) = centroid(&rgb, VICTIM_RGB);
        let want_u = c.cx + 5.0 * c.fx / 15.0;
        assert!((u - want_u).abs() < 0.5, "u {u}, want {want_u}");
        assert!((v - c.cy).abs() < 0.5, "v {v}");
        // And facing west it is below the centre; facing south, to the left.
        let (u, v, _) = centroid(&draw(&w, &pose(0.0, 0.0, 180.0), 1.0), VICTIM_RGB);
        assert!((u - c.cx).abs() < 0.5 && (v - (c.cy + 5.0 * c.fy / 15.0)).abs() < 0.5, "west: ({u}, {v})");
        let (u, v, _) = centroid(&draw(&w, &pose(0.0, 0.0, -90.0), 1.0), VICTIM_RGB);
        assert!((u - (c.cx - 5.0 * c.fx / 15.0)).abs() < 0.5 && (v - c.cy).abs() < 0.5, "south: ({u}, {v})");
    }

    #[test]
    fn roll_and_pitch_move_the_nadir_point_the_right_way() {
        let w = world(vec![Point2::new(50.0, 50.0)], vec![]);
        let c = cam();
        let t = 10f64.to_radians().tan();
        // FLU roll +10° about forward: the left wing up, the right wing down, the belly (and
        // the lens) turned toward the left, so the point straight below appears right of the
        // centre (lens axis (0, 0, -1) becomes (0, sin, -cos): toward +y, the left).
        let (u, v, _) = centroid(&draw(&w, &pose(10.0, 0.0, 0.0), 0.3), VICTIM_RGB);
        assert!((u - (c.cx + c.fx * t)).abs() < 0.5 && (v - c.cy).abs() < 0.5, "rolled: ({u}, {v})");
        // FLU pitch +10° about left: the nose down, the lens toward the tail ((0, 0, -1)
        // becomes (-sin, 0, -cos)), so the point straight below appears above the centre
        // (toward the nose).
        let (u, v, _) = centroid(&draw(&w, &pose(0.0, 10.0, 0.0), 0.3), VICTIM_RGB);
        assert!((u - c.cx).abs() < 0.5 && (v - (c.cy - c.fy * t)).abs() < 0.5, "pitched: ({u}, {v})");
    }

    #[test]
    fn forward_and_inverse_maps_agree_under_tilt() {
        let p = pose(7.0, -6.0, 33.0);
        let c = cam();
        for (u, v) in [(10.0, 20.0), (319.5, 239.5), (600.0, 450.0), (100.0, 400.0)] {
            let g = ground_point(&c, &p, u, v).unwrap();
            let (pu, pv) = project(&c, &p, [g.x, g.y, 2.0]).unwrap();
            assert!((pu - u).abs() < 1e-6 && (pv - v).abs() < 1e-6, "({u}, {v}) -> {g:?} -> ({pu}, {pv})");
        }
        let w = world(vec![Point2::new(52.0, 47.0)], vec![]);
        let (u, v, _) = centroid(&draw(&w, &p, 0.3), VICTIM_RGB);
        let (pu, pv) = project(&c, &p, [52.0, 47.0, 2.0]).unwrap();
        assert!((u - pu).abs() < 0.5 && (v - pv).abs() < 0.5, "rendered ({u}, {v}), projected ({pu}, {pv})");
        assert!((p.tilt_deg() - 7.0f64.hypot(6.0)).abs() < 0.5, "tilt {}", p.tilt_deg());
    }

    #[test]
    fn obstacles_are_green_victims_win_and_no_ground_is_background() {
        let car = geometry::rectangle(Point2::new(46.0, 52.0), 4.0, 2.0, 0.0);
        let w = world(vec![Point2::new(54.0, 50.0)], vec![car]);
        let p = pose(0.0, 0.0, 0.0);
        let c = cam();
        let rgb = draw(&w, &p, 1.0);
        let (u, v) = project(&c, &p, [46.0, 52.0, 2.0]).unwrap();
        assert_eq!(pixel(&rgb, u.round() as u32, v.round() as u32), OBSTACLE_RGB);
        let (u, v, n) = centroid(&rgb, OBSTACLE_RGB);
        let (pu, pv) = project(&c, &p, [46.0, 52.0, 2.0]).unwrap();
        assert!((u - pu).abs() < 0.5 && (v - pv).abs() < 0.5, "car at ({u}, {v}), projected ({pu}, {pv})");
        let px_per_m = c.fx / 15.0;
        assert!((n as f64 / (8.0 * px_per_m * px_per_m) - 1.0).abs() < 0.1, "{n} car pixels");
        // A victim on top of an obstacle is drawn as the victim.
        let w = world(vec![Point2::new(46.0, 52.0)], w.obstacles.clone());
        let rgb = draw(&w, &p, 1.0);
        let (u, v) = project(&c, &p, [46.0, 52.0, 2.0]).unwrap();
        assert_eq!(pixel(&rgb, u.round() as u32, v.round() as u32), VICTIM_RGB);
        // A camera below the ground, or looking at the sky, sees only the background.
        let mut below = p;
        below.ground_z_m = 20.0;
        assert!(draw(&w, &below, 1.0).chunks_exact(3).all(|px| px == BACKGROUND_RGB));
        let up = pose(180.0, 0.0, 0.0);
        assert!(draw(&w, &up, 1.0).chunks_exact(3).all(|px| px == BACKGROUND_RGB));
    }

    #[test]
    fn oriented_victims_stay_image_aligned_at_any_heading() {
        let w = world(vec![Point2::new(53.0, 51.0)], vec![]);
        let c = cam();
        let p = pose(0.0, 0.0, 37.0);
        let mut rgb = vec![0; c.frame_len()];
        render_oriented(&w, &c, &p, 1.0, 37f64.to_radians(), &mut rgb);
        // An image-aligned square: its pixel count fills its bounding box.
        let (mut u0, mut v0, mut u1, mut v1, mut n) = (u32::MAX, u32::MAX, 0, 0, 0);
        for (i, px) in rgb.chunks_exact(3).enumerate() {
            if px == VICTIM_RGB {
                let (u, v) = ((i % 640) as u32, (i / 640) as u32);
                (u0, v0, u1, v1, n) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v), n + 1);
            }
        }
        assert_eq!(n, (u1 - u0 + 1) * (v1 - v0 + 1), "a filled rectangle");
        let (pu, pv) = project(&c, &p, [53.0, 51.0, 2.0]).unwrap();
        assert!((f64::from(u0 + u1) / 2.0 - pu).abs() < 0.6 && (f64::from(v0 + v1) / 2.0 - pv).abs() < 0.6);
    }

    #[test]
    fn renders_a_frame_quickly() {
        let obstacles: Vec<Vec<Point2>> = (0..40)
            .map(|i| {
                geometry::rectangle(
                    Point2::new(30.0 + f64::from(i % 8) * 5.0, 30.0 + f64::from(i / 8) * 8.0),
                    3.0,
                    1.5,
                    0.3,
                )
            })
            .collect();
        let w = world(vec![Point2::new(50.0, 50.0), Point2::new(60.0, 40.0)], obstacles);
        let c = cam();
        let mut rgb = vec![0; c.frame_len()];
        let start = std::time::Instant::now();
        render(&w, &c, &pose(3.0, -2.0, 20.0), 1.0, &mut rgb);
        let took = start.elapsed();
        eprintln!("render 640 x 480, 2 victims, 40 obstacles: {:.2} ms", took.as_secs_f64() * 1e3);
        // Generous even in a debug build; release renders 640 x 480 in milliseconds.
        assert!(took.as_secs_f64() < 2.0, "{took:?}");
        assert!(rgb.chunks_exact(3).any(|px| px == OBSTACLE_RGB));
    }

    #[test]
    fn boxing_targets_fills_a_skewed_square_to_its_bounding_box() {
        let w = world(vec![Point2::new(52.0, 47.0)], vec![geometry::rectangle(Point2::new(46.0, 53.0), 4.0, 2.0, 0.0)]);
        let c = cam();
        // Level over image-aligned squares: nothing to do.
        let mut rgb = draw(&w, &pose(0.0, 0.0, 0.0), 1.0);
        assert_eq!(box_targets(&mut rgb, c.width, c.height), 0);
        // Tilted: the quadrilaterals become rectangles, each its own colour's bounding box.
        let mut rgb = draw(&w, &pose(7.0, -8.0, 0.0), 1.0);
        let before = rgb.clone();
        assert!(box_targets(&mut rgb, c.width, c.height) > 0);
        for colour in [VICTIM_RGB, OBSTACLE_RGB] {
            let bbox = |img: &[u8]| {
                let (mut u0, mut v0, mut u1, mut v1, mut n) = (usize::MAX, usize::MAX, 0, 0, 0);
                for (i, px) in img.chunks_exact(3).enumerate() {
                    if px == colour {
                        let (u, v) = (i % 640, i / 640);
                        (u0, v0, u1, v1, n) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v), n + 1);
                    }
                }
                (u0, v0, u1, v1, n)
            };
            let (u0, v0, u1, v1, n) = bbox(&rgb);
            let (b0, c0, b1, c1, _) = bbox(&before);
            assert_eq!((u0, v0, u1, v1), (b0, c0, b1, c1), "{colour:?} keeps its extent");
            assert_eq!(n, (u1 - u0 + 1) * (v1 - v0 + 1), "{colour:?} fills its box");
        }
    }
}
