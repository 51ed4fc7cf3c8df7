//! End-to-end georeferencing against an independent renderer: frames of a known world drawn
//! by the simulator's nadir camera (glide_sim::camera, which shares no code with
//! glide-geolocation) from known true poses, run through the real detector (model (a),
//! `models/squares-640.onnx`: each bright rectangle is one box) and the real geolocation core,
//! must put the victim and the obstacle back where the world has them.
//!
//! A sign or axis error in the core's camera chain (mount, attitude, ray, ground plane) moves
//! a point by metres at these tilts (1° is about 0.26 m at 15 m); the bounds here are 0.5 m
//! for a reported victim and 0.15 m for one frame's point, and the last test shows that a
//! transposed attitude or a mount off by 2° breaks them.
//!
//! Model (a) reads only image-aligned rectangles, so each pass renders the victim square and
//! the car with their sides along the camera's heading, and a tilted frame's slightly skewed
//! targets are filled out to their pixel bounding boxes (`glide_sim::camera::box_targets`)
//! before detection, where a trained detector would box them itself. Run with
//! `-- --nocapture` for the per-frame error table.

use std::path::PathBuf;

use glide_detection::{victim_classes, DetectionConfig, Detector, FrameRef};
use glide_geolocation::calibration::{CameraModel, Distortion, Intrinsics};
use glide_geolocation::{
    BoxKind, CameraPose, Dropped, GeoFrame, GeoReport, GeolocationConfig, Geolocator, GnssFix, Mount, PixelBox,
    Projector,
};
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::shm::PixelFormat;
use glide_messages::wire::ObstacleClass;
use glide_sim::camera::{self, RenderCamera, TruePose};
use glide_sim::geometry::{self, Aabb};
use glide_sim::World;
use nalgebra::{UnitQuaternion, Vector3};

/// The victim, ENU metres.
const VICTIM: Point2 = Point2::new(62.0, 47.0);
/// The 'car' obstacle's centre, ENU metres, and its size (length along the heading, width).
const CAR: Point2 = Point2::new(59.5, 49.5);
const CAR_SIZE_M: [f64; 2] = [4.0, 2.0];
/// The ground plane's height, ENU z (not zero, so height and altitude cannot be confused).
const GROUND_Z_M: f64 = 3.0;
/// A victim's side on the ground, metres (about 21 px at 15 m).
const VICTIM_SIZE_M: f64 = 1.0;
/// How far a reported victim may lie from the truth, metres.
const TOLERANCE_M: f64 = 0.5;
/// How far one frame's victim point may lie from the truth, metres: about 0.5° of attitude
/// at 15 m (the errors measured are a few centimetres: pixel quantisation and the half-pixel
/// box convention).
const FRAME_TOLERANCE_M: f64 = 0.15;

/// The camera: 640 x 480, 90° horizontal field of view (f = 320 px), principal point at the
/// image centre; the detector's input is 640, so frame pixels are model pixels.
fn render_camera() -> RenderCamera {
    RenderCamera::with_hfov(640, 480, 90.0)
}

fn camera_model(c: &RenderCamera) -> CameraModel {
    let intrinsics = Intrinsics { width: c.width, height: c.height, fx: c.fx, fy: c.fy, cx: c.cx, cy: c.cy };
    CameraModel::new(intrinsics, Distortion::None).expect("valid intrinsics")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The detector with model (a), as actors/detection/tests/common does it.
fn detector() -> Detector {
    let library = std::env::var_os("ORT_DYLIB_PATH")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".tools/onnxruntime/libonnxruntime.so"));
    assert!(library.is_file(), "no ONNX Runtime at {} (run scripts/setup)", library.display());
    let model = root().join("models/squares-640.onnx");
    assert!(model.is_file(), "no model {} (run scripts/setup)", model.display());
    let cfg = DetectionConfig { enabled: true, model, library, ..DetectionConfig::default() };
    Detector::load(&cfg, &victim_classes()).expect("the squares model loads")
}

/// A world with the victim and the car, the car's sides along `heading_rad` (so it is an
/// image-aligned rectangle for a camera facing that way, as model (a) needs).
fn world(heading_rad: f64) -> World {
    let obstacles = vec![geometry::rectangle(CAR, CAR_SIZE_M[0], CAR_SIZE_M[1], heading_rad)];
    World {
        name: "georeference".into(),
        bounds_m: [120.0, 100.0],
        start: Pose2::new(10.0, 10.0, 0.0),
        victims: vec![VICTIM],
        obstacle_boxes: obstacles.iter().map(|o| Aabb::of(o)).collect(),
        area: glide_sim::world::bounds_area([120.0, 100.0]),
        obstacles,
    }
}

/// Body FLU → ENU from yaw (about up, from east), then pitch (about left: positive is nose
/// down) and roll (about forward: positive is the right wing down), degrees.
fn attitude(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll_deg.to_radians())
}

/// One frame's true pose: the camera `height_m` above the ground at `at`.
fn true_pose(at: Point2, height_m: f64, q: UnitQuaternion<f64>) -> TruePose {
    TruePose { position_enu_m: [at.x, at.y, GROUND_Z_M + height_m], attitude_flu_to_enu: q, ground_z_m: GROUND_Z_M }
}

/// What the geolocation core is told: the same pose, as its type.
fn camera_pose(p: &TruePose) -> CameraPose {
    CameraPose {
        attitude: p.attitude_flu_to_enu,
        position_enu_m: Vector3::from(p.position_enu_m),
        height_above_ground_m: p.height_above_ground_m(),
    }
}

/// Model (a)'s classes as geolocation kinds: red `pedestrian` is a victim, green `car` an
/// obstacle, blue `building` is not drawn here.
fn kind(class: u16) -> Option<BoxKind> {
    match class {
        0 => Some(BoxKind::Victim),
        1 => Some(BoxKind::Obstacle(ObstacleClass::Vehicle)),
        _ => None,
    }
}

/// Render one frame and detect in it: the boxes for geolocation. The targets are filled out
/// to their image bounding boxes ([`camera::box_targets`]) first: model (a) reads only
/// image-aligned rectangles, and a tilted camera sees a ground square as a slightly skewed
/// quadrilateral (a trained detector would box it; model (a) would truncate it). Returns the
/// boxes and how many pixels the boxing changed.
fn frame_boxes(
    det: &mut Detector,
    w: &World,
    cam: &RenderCamera,
    pose: &TruePose,
    heading_rad: f64,
    rgb: &mut [u8],
) -> (Vec<PixelBox>, usize) {
    camera::render_oriented(w, cam, pose, VICTIM_SIZE_M, heading_rad, rgb);
    let boxed = camera::box_targets(rgb, cam.width, cam.height);
    let frame =
        FrameRef { width: cam.width, height: cam.height, stride: cam.width * 3, format: PixelFormat::Rgb8, bytes: rgb };
    let boxes = det
        .detect(&frame)
        .expect("detection runs")
        .iter()
        .filter_map(|d| kind(d.class).map(|kind| PixelBox { kind, score: d.score, bbox: d.bbox }))
        .collect();
    (boxes, boxed)
}

/// The one box of `kind` in `boxes`.
fn only(boxes: &[PixelBox], kind: BoxKind, what: &str) -> PixelBox {
    let found: Vec<&PixelBox> = boxes.iter().filter(|b| b.kind == kind).collect();
    assert_eq!(found.len(), 1, "{what}: want one {kind:?} box, got {boxes:?}");
    *found[0]
}

/// Asserts that `p` projects inside the central `fraction` of the image (well clear of the
/// centre gate's 0.9), so every frame below exercises the projection and not the gate.
fn assert_well_inside(cam: &RenderCamera, pose: &TruePose, p: Point2, fraction: f64, what: &str) {
    let (u, v) = camera::project(cam, pose, [p.x, p.y, GROUND_Z_M]).expect("in front of the lens");
    let (w, h) = (f64::from(cam.width), f64::from(cam.height));
    assert!(
        (u - w / 2.0).abs() <= fraction * w / 2.0 && (v - h / 2.0).abs() <= fraction * h / 2.0,
        "{what}: ({u:.1}, {v:.1}) is not in the central {fraction} of the image"
    );
}

/// One pass: a heading and three frames, each (roll, pitch, offset of the camera east and
/// north from the point midway between the victim and the car, height above ground).
struct Pass {
    yaw_deg: f64,
    frames: [(f64, f64, [f64; 2], f64); 3],
}

fn passes() -> Vec<Pass> {
    let frames = |a: f64| {
        [
            (0.0, 0.0, [-2.0 * a, 1.0], 15.0),
            (8.0 * a, -5.0, [1.0, -2.0 * a], 14.5),
            (-6.0, 8.0 * a, [2.5 * a, 2.0], 16.0),
        ]
    };
    [(0.0, 1.0), (90.0, -1.0), (180.0, 1.0), (-90.0, -1.0), (30.0, 1.0), (135.0, -1.0), (-60.0, 1.0), (-150.0, -1.0)]
        .into_iter()
        .map(|(yaw_deg, a)| Pass { yaw_deg, frames: frames(a) })
        .collect()
}

#[test]
fn rendered_victims_and_obstacles_come_back_where_they_are() {
    let mut det = detector();
    let cam = render_camera();
    let mut rgb = vec![0u8; cam.frame_len()];
    let mut capture_us = 1_000_000;
    let (mut worst_frame, mut worst_victim) = (0.0f64, 0.0f64);
    // The detector's box centre minus the true victim's projection, pixels (mean).
    let (mut du, mut dv, mut n) = (0.0, 0.0, 0.0);
    // Mean frame error.
    let mut sum_err = 0.0;
    eprintln!("yaw   roll  pitch  h     | frame error m | box centre - truth px | boxed px");
    for pass in passes() {
        let heading = pass.yaw_deg.to_radians();
        let w = world(heading);
        let mut geo =
            Geolocator::new(GeolocationConfig::default(), Projector::new(camera_model(&cam), &Mount::default()));
        let mut reports = Vec::new();
        for (k, &(roll, pitch, offset, height)) in pass.frames.iter().enumerate() {
            let what = format!("yaw {} frame {k} (roll {roll}, pitch {pitch})", pass.yaw_deg);
            let pose = true_pose(
                Point2::new((VICTIM.x + CAR.x) / 2.0 + offset[0], (VICTIM.y + CAR.y) / 2.0 + offset[1]),
                height,
                attitude(roll, pitch, pass.yaw_deg),
            );
            assert!(pose.tilt_deg() <= 10.5, "{what}: tilt {}", pose.tilt_deg());
            assert_well_inside(&cam, &pose, VICTIM, 0.75, &what);
            for corner in &w.obstacles[0] {
                assert_well_inside(&cam, &pose, *corner, 0.85, &format!("{what}: car corner"));
            }
            let (boxes, boxed) = frame_boxes(&mut det, &w, &cam, &pose, heading, &mut rgb);
            if roll == 0.0 && pitch == 0.0 {
                assert_eq!(boxed, 0, "{what}: a level camera sees image-aligned rectangles as they are");
            }
            let victim_box = only(&boxes, BoxKind::Victim, &what);
            only(&boxes, BoxKind::Obstacle(ObstacleClass::Vehicle), &what);

            // This frame's own ground point, through the core's projector: the detector's box
            // is in pixel-edge coordinates, the projector's put the top-left pixel's centre
            // at 0 (as the core converts them).
            let [x1, y1, x2, y2] = victim_box.bbox.map(f64::from);
            let (cu, cv) = ((x1 + x2) / 2.0 - 0.5, (y1 + y2) / 2.0 - 0.5);
            let cpose = camera_pose(&pose);
            let (g, _) = geo.projector().ground(cu, cv, &cpose).expect("the victim's ray meets the ground");
            assert!((g.z - GROUND_Z_M).abs() < 1e-9, "{what}: ground z {} for a plane at {GROUND_Z_M}", g.z);
            let err = Point2::new(g.x, g.y).distance(VICTIM);
            sum_err += err;
            let (tu, tv) = camera::project(&cam, &pose, [VICTIM.x, VICTIM.y, GROUND_Z_M]).unwrap();
            (du, dv, n) = (du + cu - tu, dv + cv - tv, n + 1.0);
            eprintln!(
                "{:>5} {roll:>5} {pitch:>5} {height:>5} | {err:>13.3} | ({:+.2}, {:+.2})        | {boxed}",
                pass.yaw_deg,
                cu - tu,
                cv - tv
            );
            assert!(
                err <= FRAME_TOLERANCE_M,
                "{what}: this frame's victim point is {err:.3} m off ({g:?} for {VICTIM:?})"
            );
            worst_frame = worst_frame.max(err);

            let frame =
                GeoFrame { capture_us, pose: cpose, height_from_range: true, fix: GnssFix::RtkFixed, boxes: &boxes };
            capture_us += 100_000;
            let before = reports.len();
            geo.on_frame(&frame, &mut reports).unwrap_or_else(|why| panic!("{what}: dropped: {why:?}"));
            let new = &reports[before..];
            let victims: Vec<&GeoReport> = new.iter().filter(|r| matches!(r, GeoReport::Victim { .. })).collect();
            if k < 2 {
                assert!(victims.is_empty(), "{what}: a victim before the third hit: {victims:?}");
            } else {
                assert_eq!(victims.len(), 1, "{what}: the third hit reports the victim: {new:?}");
                let GeoReport::Victim { position, hits, .. } = victims[0] else { unreachable!() };
                assert_eq!(*hits, 3);
                let e = position.distance(VICTIM);
                assert!(e <= TOLERANCE_M, "yaw {}: the victim is reported {e:.3} m off at {position:?}", pass.yaw_deg);
                worst_victim = worst_victim.max(e);
            }
            // The car: one footprint a frame, around the car's centre, of about its area.
            let footprints: Vec<&Vec<Point2>> = new
                .iter()
                .filter_map(|r| match r {
                    GeoReport::Obstacle { footprint, .. } => Some(footprint),
                    _ => None,
                })
                .collect();
            assert_eq!(footprints.len(), 1, "{what}: one obstacle footprint: {new:?}");
            let fp = footprints[0];
            assert!(geometry::contains(fp, CAR), "{what}: the footprint {fp:?} misses the car's centre {CAR:?}");
            let area = geometry::signed_area2(fp) / 2.0;
            let car_area = CAR_SIZE_M[0] * CAR_SIZE_M[1];
            assert!(area > 0.0, "{what}: the footprint is counter-clockwise");
            let car_px: Vec<(f64, f64)> =
                w.obstacles[0].iter().map(|c| camera::project(&cam, &pose, [c.x, c.y, GROUND_Z_M]).unwrap()).collect();
            assert!(
                (area / car_area - 1.0).abs() < 0.25,
                "{what}: footprint area {area:.2} m² for a {car_area} m² car; boxes {boxes:?}, car at {car_px:?}"
            );
            for corner in &w.obstacles[0] {
                let near = fp.iter().map(|p| p.distance(*corner)).fold(f64::INFINITY, f64::min);
                assert!(
                    near <= TOLERANCE_M,
                    "{what}: car corner {corner:?} is {near:.2} m from the footprint's corners"
                );
            }
            // And the frame's observed ground holds both.
            let observed = new.iter().find_map(|r| match r {
                GeoReport::Observed { footprint, .. } => Some(footprint),
                _ => None,
            });
            let observed = observed.unwrap_or_else(|| panic!("{what}: no observed ground"));
            assert!(geometry::contains(observed, VICTIM) && geometry::contains(observed, CAR), "{what}: {observed:?}");
        }
        assert_eq!(geo.counters().frames, 3);
    }
    eprintln!(
        "worst frame error {worst_frame:.3} m, worst reported victim {worst_victim:.3} m; mean frame error {:.3} m; \
         mean detector box centre - true projection ({:+.3}, {:+.3}) px over {n} frames",
        sum_err / n,
        du / n,
        dv / n
    );
}

#[test]
fn rolled_and_pitched_frames_are_dropped_by_the_tilt_gate() {
    let mut det = detector();
    let cam = render_camera();
    let mut rgb = vec![0u8; cam.frame_len()];
    let w = world(0.0);
    let mut geo = Geolocator::new(GeolocationConfig::default(), Projector::new(camera_model(&cam), &Mount::default()));
    let mut reports = Vec::new();
    // Facing east and rolled 20° (right wing down, the lens toward the left, north): the
    // camera sits south of the victim so the victim stays in view; then pitched 20° (nose
    // down, the lens toward the tail, west), the camera east of it.
    // Each with the aerospace (FRD) roll and pitch it is: the right wing down is positive
    // roll, the nose down negative pitch.
    let cases = [
        (20.0, 0.0, [0.0, -5.0], (20.0, 0.0)),
        (-20.0, 0.0, [0.0, 5.0], (-20.0, 0.0)),
        (0.0, 20.0, [5.0, 0.0], (0.0, -20.0)),
    ];
    for (i, (roll, pitch, offset, (frd_roll, frd_pitch))) in cases.into_iter().enumerate() {
        let what = format!("roll {roll}, pitch {pitch}");
        let pose = true_pose(Point2::new(VICTIM.x + offset[0], VICTIM.y + offset[1]), 15.0, attitude(roll, pitch, 0.0));
        assert_well_inside(&cam, &pose, VICTIM, 0.75, &what);
        let (boxes, _) = frame_boxes(&mut det, &w, &cam, &pose, 0.0, &mut rgb);
        only(&boxes, BoxKind::Victim, &what);
        let frame = GeoFrame {
            capture_us: 1_000_000 + i as u64 * 100_000,
            pose: camera_pose(&pose),
            height_from_range: true,
            fix: GnssFix::RtkFixed,
            boxes: &boxes,
        };
        match geo.on_frame(&frame, &mut reports) {
            Err(Dropped::Tilt(r, p)) => assert!(
                (r - frd_roll).abs() < 1e-6 && (p - frd_pitch).abs() < 1e-6,
                "{what}: the gate read roll {r}, pitch {p}; want {frd_roll}, {frd_pitch}"
            ),
            other => panic!("{what}: want the tilt gate, got {other:?}"),
        }
    }
    assert!(reports.is_empty(), "dropped frames report nothing: {reports:?}");
    assert_eq!(geo.counters().tilted, 3);
    assert_eq!(geo.counters().frames, 0);
    assert!(geo.consensus().candidates().is_empty(), "no hit reached consensus");
}

#[test]
fn a_level_frame_renders_quickly_and_detects_both_targets() {
    let mut det = detector();
    let cam = render_camera();
    let mut rgb = vec![0u8; cam.frame_len()];
    let w = world(0.0);
    let pose = true_pose(Point2::new(60.0, 48.0), 15.0, attitude(0.0, 0.0, 0.0));
    let start = std::time::Instant::now();
    camera::render(&w, &cam, &pose, VICTIM_SIZE_M, &mut rgb);
    let took = start.elapsed();
    eprintln!("render 640 x 480: {:.2} ms (this build's profile)", took.as_secs_f64() * 1e3);
    let frame = FrameRef {
        width: cam.width,
        height: cam.height,
        stride: cam.width * 3,
        format: PixelFormat::Rgb8,
        bytes: &rgb,
    };
    let found = det.detect(&frame).unwrap().to_vec();
    let mut classes: Vec<u16> = found.iter().map(|d| d.class).collect();
    classes.sort_unstable();
    assert_eq!(classes, [0, 1], "one victim and one car: {found:?}");
}

#[test]
fn the_comparison_catches_sign_and_mount_errors() {
    // The same detections read with a wrong camera chain land far from the truth: the
    // bounds above are tight enough to catch a transposed attitude, a turned mount and a
    // 2° mount tilt.
    let mut det = detector();
    let cam = render_camera();
    let mut rgb = vec![0u8; cam.frame_len()];
    let yaw = 30.0;
    let w = world(f64::to_radians(yaw));
    let pose = true_pose(Point2::new(61.0, 48.5), 15.0, attitude(8.0, -5.0, yaw));
    let (boxes, _) = frame_boxes(&mut det, &w, &cam, &pose, f64::to_radians(yaw), &mut rgb);
    let [x1, y1, x2, y2] = only(&boxes, BoxKind::Victim, "teeth").bbox.map(f64::from);
    let (cu, cv) = ((x1 + x2) / 2.0, (y1 + y2) / 2.0);
    let error = |mount: Mount, transpose: bool| {
        let mut p = camera_pose(&pose);
        if transpose {
            p.attitude = p.attitude.inverse();
        }
        let (g, _) = Projector::new(camera_model(&cam), &mount).ground(cu, cv, &p).expect("meets the ground");
        Point2::new(g.x, g.y).distance(VICTIM)
    };
    let right = error(Mount::default(), false);
    assert!(right <= FRAME_TOLERANCE_M, "the right chain: {right:.3} m");
    for (what, mount, transpose) in [
        ("transposed attitude", Mount::default(), true),
        ("mount turned 180°", Mount { yaw_deg: 180.0, ..Mount::default() }, false),
        ("mount pitched 2°", Mount { pitch_deg: 2.0, ..Mount::default() }, false),
        ("mount rolled 2°", Mount { roll_deg: 2.0, ..Mount::default() }, false),
    ] {
        let e = error(mount, transpose);
        eprintln!("{what}: {e:.3} m (right chain {right:.3} m)");
        assert!(e > 3.0 * FRAME_TOLERANCE_M, "{what}: only {e:.3} m off, the comparison would not see it");
    }
}
