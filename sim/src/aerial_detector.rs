//! The scout's obstacle detector as the simulator models it: the pixel boxes a detector of
//! non-traversable terrain would give for the true scene, seen from the camera's *true*
//! pose. Geolocation (`glide_geolocation::Geolocator`, the vehicle's own core) turns them
//! into ground reports, exactly as on the vehicle.
//!
//! A detector's boxes are axis-aligned in the image. One box around a long wall at 45°
//! would claim the whole square the wall spans diagonally, so the model reports a wall as
//! the boxes of its pieces, as a detector trained on walls and rubble does for the parts it
//! sees: the obstacle, projected into the image and clipped to it, is boxed; a box the
//! piece fills less than `fill` of is halved across its longer side and each half boxed
//! again, down to boxes `min_side_px` across. An axis-aligned rectangle is one box; a thin
//! diagonal wall is a staircase of small boxes whose union contains the wall (the
//! projection of a pixel box is exactly the ground that appears in it, so nothing the
//! camera sees is left out) and claims at most about one box's half-diagonal beside it.
//!
//! Projection uses [`crate::camera::project`], the renderer's forward model, written
//! independently of `glide-geolocation`.

use glide_messages::geometry::Point2;

use crate::camera::{project, RenderCamera, TruePose};
use crate::geometry::{clip_to_box, signed_area2, Aabb};
use crate::World;

/// How boxes are cut (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxModel {
    /// A box is kept when its piece covers at least this fraction of it.
    pub fill: f64,
    /// Boxes this many pixels across (their longer side) are kept whatever they cover.
    pub min_side_px: f64,
}

/// One obstacle box: `[x1, y1, x2, y2]` in the detector's pixel convention (pixel edges at
/// whole numbers, the image spanning `0..width`), and the obstacle it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleBox {
    /// Edges, pixels.
    pub bbox: [f64; 4],
    /// Index into [`World::obstacles`].
    pub obstacle: usize,
}

/// Pieces smaller than this many square pixels are not boxed (slivers of clipping).
const MIN_PIECE_PX2: f64 = 0.25;

/// The boxes of every obstacle `cam` sees from `pose`, appended to `out`. `reach_m` bounds
/// the ground considered around the point under the camera (a tilted wide lens sees toward
/// the horizon; geolocation drops what lies farther).
pub fn obstacle_boxes(
    world: &World,
    cam: &RenderCamera,
    pose: &TruePose,
    model: BoxModel,
    reach_m: f64,
    out: &mut Vec<ObstacleBox>,
) {
    let [px, py, _] = pose.position_enu_m;
    let ground = Aabb::square(Point2::new(px, py), 2.0 * reach_m);
    let image = Aabb { min: Point2::new(0.0, 0.0), max: Point2::new(f64::from(cam.width), f64::from(cam.height)) };
    for (i, (ring, b)) in world.obstacles.iter().zip(&world.obstacle_boxes).enumerate() {
        if !b.overlaps(&ground) {
            continue;
        }
        let near = clip_to_box(ring, &ground);
        if near.len() < 3 {
            continue;
        }
        // Into the image, in the detector's edge convention (the renderer's pixel centres
        // are at whole numbers).
        let mut pixels = Vec::with_capacity(near.len());
        for p in &near {
            match project(cam, pose, [p.x, p.y, pose.ground_z_m]) {
                Some((u, v)) => pixels.push(Point2::new(u + 0.5, v + 0.5)),
                None => break,
            }
        }
        if pixels.len() != near.len() {
            continue;
        }
        let seen = clip_to_box(&pixels, &image);
        split(&seen, model, i, out);
    }
}

/// Box `piece`, or halve it and box the halves.
fn split(piece: &[Point2], model: BoxModel, obstacle: usize, out: &mut Vec<ObstacleBox>) {
    if piece.len() < 3 {
        return;
    }
    let area = signed_area2(piece).abs() / 2.0;
    if area < MIN_PIECE_PX2 {
        return;
    }
    let b = Aabb::of(piece);
    let (w, h) = (b.max.x - b.min.x, b.max.y - b.min.y);
    if area >= model.fill * w * h || w.max(h) <= model.min_side_px {
        out.push(ObstacleBox { bbox: [b.min.x, b.min.y, b.max.x, b.max.y], obstacle });
        return;
    }
    let halves = if w >= h {
        let mid = (b.min.x + b.max.x) / 2.0;
        [Aabb { max: Point2::new(mid, b.max.y), ..b }, Aabb { min: Point2::new(mid, b.min.y), ..b }]
    } else {
        let mid = (b.min.y + b.max.y) / 2.0;
        [Aabb { max: Point2::new(b.max.x, mid), ..b }, Aabb { min: Point2::new(b.min.x, mid), ..b }]
    };
    for half in halves {
        split(&clip_to_box(piece, &half), model, obstacle, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ground_point;
    use crate::geometry::{self, rectangle};
    use glide_messages::geometry::Pose2;
    use nalgebra::UnitQuaternion;

    fn world(obstacles: Vec<Vec<Point2>>) -> World {
        World {
            name: "t".into(),
            bounds_m: [200.0, 200.0],
            start: Pose2::new(10.0, 10.0, 0.0),
            victims: vec![Point2::new(190.0, 190.0)],
            obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
            area: crate::world::bounds_area([200.0, 200.0]),
            obstacles,
        }
    }

    /// 1000 px over a 50 m footprint at 15 m: 20 px per metre.
    fn camera() -> RenderCamera {
        RenderCamera::with_hfov(1000, 1000, 2.0 * (25.0f64 / 15.0).atan().to_degrees())
    }

    fn level(at: Point2) -> TruePose {
        TruePose {
            position_enu_m: [at.x, at.y, 15.0],
            attitude_flu_to_enu: UnitQuaternion::identity(),
            ground_z_m: 0.0,
        }
    }

    const MODEL: BoxModel = BoxModel { fill: 0.75, min_side_px: 20.0 };

    /// The ground quadrilateral of a box, through the renderer's inverse model.
    fn ground_of(cam: &RenderCamera, pose: &TruePose, b: &ObstacleBox) -> Vec<Point2> {
        let [x1, y1, x2, y2] = b.bbox.map(|e| e - 0.5);
        let mut q: Vec<Point2> = [(x1, y2), (x2, y2), (x2, y1), (x1, y1)]
            .into_iter()
            .map(|(u, v)| ground_point(cam, pose, u, v).expect("the box looks down"))
            .collect();
        if signed_area2(&q) < 0.0 {
            q.reverse();
        }
        q
    }

    #[test]
    fn an_axis_aligned_rectangle_is_one_exact_box() {
        let w = world(vec![rectangle(Point2::new(100.0, 100.0), 10.0, 2.0, 0.0)]);
        let (cam, pose) = (camera(), level(Point2::new(100.0, 100.0)));
        let mut out = Vec::new();
        obstacle_boxes(&w, &cam, &pose, MODEL, 100.0, &mut out);
        assert_eq!(out.len(), 1);
        let g = ground_of(&cam, &pose, &out[0]);
        let area = signed_area2(&g) / 2.0;
        assert!((area - 20.0).abs() < 1e-6, "{area}");
        assert!(g.iter().all(|p| (p.x - 100.0).abs() <= 5.0 + 1e-6 && (p.y - 100.0).abs() <= 1.0 + 1e-6));
    }

    #[test]
    fn a_diagonal_wall_becomes_small_boxes_that_cover_it_and_little_more() {
        let wall = rectangle(Point2::new(100.0, 100.0), 30.0, 1.0, 45f64.to_radians());
        let w = world(vec![wall.clone()]);
        let (cam, pose) = (camera(), level(Point2::new(100.0, 100.0)));
        let mut out = Vec::new();
        obstacle_boxes(&w, &cam, &pose, MODEL, 100.0, &mut out);
        let grounds: Vec<Vec<Point2>> = out.iter().map(|b| ground_of(&cam, &pose, b)).collect();
        // Every point of the wall (a lattice just inside its edges) lies in some box's ground.
        for i in 0..=60 {
            for j in 0..=4 {
                let (a, c) = (0.98 * (f64::from(i) / 60.0 - 0.5), 0.9 * (f64::from(j) / 4.0 - 0.5));
                let (s, co) = 45f64.to_radians().sin_cos();
                let p = Point2::new(100.0 + 30.0 * a * co - c * s, 100.0 + 30.0 * a * s + c * co);
                assert!(grounds.iter().any(|g| geometry::contains(g, p)), "{p:?} uncovered");
            }
        }
        // The boxes' ground: at most three times the wall's 30 m², all within 1.5 m of it.
        let claimed: f64 = grounds.iter().map(|g| signed_area2(g) / 2.0).sum();
        assert!(claimed < 3.0 * 30.0 && claimed > 30.0, "{claimed} m² claimed in {} boxes", out.len());
        for g in &grounds {
            for p in g {
                assert!(geometry::region_distance(&wall, *p) < 1.5, "{p:?} is far from the wall");
            }
        }
    }

    #[test]
    fn what_lies_outside_the_image_is_clipped_and_a_tilt_moves_the_boxes() {
        let w = world(vec![rectangle(Point2::new(130.0, 100.0), 20.0, 2.0, 0.0)]);
        let cam = camera();
        let mut out = Vec::new();
        obstacle_boxes(&w, &cam, &level(Point2::new(100.0, 100.0)), MODEL, 100.0, &mut out);
        assert_eq!(out.len(), 1);
        // East is the top of the image (the nadir mount's image top is the nose, which faces
        // east at yaw 0): the wall runs off the top edge.
        assert!(out[0].bbox[1].abs() < 1e-9, "clipped at the image's top edge: {:?}", out[0].bbox);
        // Nose up 10° (about the body's left axis) turns the lens toward the east: more of the
        // wall is in view.
        let tilted = TruePose {
            attitude_flu_to_enu: UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), -10f64.to_radians()),
            ..level(Point2::new(100.0, 100.0))
        };
        let mut moved = Vec::new();
        obstacle_boxes(&w, &cam, &tilted, MODEL, 100.0, &mut moved);
        assert_eq!(moved.len(), 1);
        assert!(moved[0].bbox[3] > out[0].bbox[3] + 50.0, "{:?} against {:?}", moved[0].bbox, out[0].bbox);
        let far = world(vec![rectangle(Point2::new(190.0, 100.0), 4.0, 2.0, 0.0)]);
        let mut none = Vec::new();
        obstacle_boxes(&far, &cam, &level(Point2::new(100.0, 100.0)), MODEL, 100.0, &mut none);
        assert!(none.is_empty(), "out of view: {none:?}");
    }
}
