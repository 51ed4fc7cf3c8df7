//! Projection against hand-computed cases: a 640 x 480 pinhole with fx = fy = 320 (90°
//! across), 15 m above flat ground at (10, 20).

use glide_geolocation::calibration::{CameraModel, Distortion, Intrinsics};
use glide_geolocation::{
    attitude_from_ned, roll_pitch_deg, BoxKind, CameraPose, Dropped, GeoFrame, GeoReport, GeolocationConfig,
    Geolocator, GnssFix, Mount, PixelBox, Projector,
};
use glide_messages::wire::ObstacleClass;
use nalgebra::{UnitQuaternion, Vector3};

const H: f64 = 15.0;

fn camera(distortion: Distortion) -> CameraModel {
    CameraModel {
        intrinsics: Intrinsics { width: 640, height: 480, fx: 320.0, fy: 320.0, cx: 320.0, cy: 240.0 },
        distortion,
    }
}

/// PX4's attitude: roll, pitch, yaw of FRD in NED, degrees.
fn ned(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    attitude_from_ned(&UnitQuaternion::from_euler_angles(roll.to_radians(), pitch.to_radians(), yaw.to_radians()))
}

fn pose(attitude: UnitQuaternion<f64>, h: f64) -> CameraPose {
    CameraPose { attitude, position_enu_m: Vector3::new(10.0, 20.0, 40.0), height_above_ground_m: h }
}

fn ground(p: &Projector, u: f64, v: f64, pose: &CameraPose) -> (f64, f64) {
    let (g, _) = p.ground(u, v, pose).expect("the ray meets the ground");
    assert!((g.z - (40.0 - pose.height_above_ground_m)).abs() < 1e-9);
    (g.x, g.y)
}

fn close(a: (f64, f64), b: (f64, f64), what: &str) {
    assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9, "{what}: {a:?} != {b:?}");
}

#[test]
fn ned_attitudes_become_flu_to_enu() {
    // Nose east in NED (yaw 90°) is the body's x along ENU east.
    let q = ned(0.0, 0.0, 90.0);
    assert!((q * Vector3::x() - Vector3::x()).norm() < 1e-12);
    assert!((q * Vector3::z() - Vector3::z()).norm() < 1e-12, "body up is ENU up when level");
    // Nose north (yaw 0): body x along ENU north, body y (left) along ENU west.
    let q = ned(0.0, 0.0, 0.0);
    assert!((q * Vector3::x() - Vector3::y()).norm() < 1e-12);
    assert!((q * Vector3::y() + Vector3::x()).norm() < 1e-12);
    let (roll, pitch) = roll_pitch_deg(&ned(5.0, -7.0, 33.0));
    assert!((roll - 5.0).abs() < 1e-9 && (pitch + 7.0).abs() < 1e-9);
}

#[test]
fn nadir_camera_facing_east() {
    let p = Projector::new(camera(Distortion::None), &Mount::default());
    let level = pose(ned(0.0, 0.0, 90.0), H);
    close(ground(&p, 320.0, 240.0, &level), (10.0, 20.0), "centre");
    // Image right is the body's right: south when facing east; x_n = 1 is 15 m away.
    close(ground(&p, 640.0, 240.0, &level), (10.0, 5.0), "right edge");
    // Image up is the nose: east; y_n = -0.5 is 7.5 m.
    close(ground(&p, 320.0, 80.0, &level), (17.5, 20.0), "toward the top");
}

#[test]
fn ten_degrees_nose_up_looks_ahead() {
    // Nose up turns the belly, and the nadir camera with it, toward the front.
    let p = Projector::new(camera(Distortion::None), &Mount::default());
    let up = pose(ned(0.0, 10.0, 90.0), H);
    close(ground(&p, 320.0, 240.0, &up), (10.0 + H * 10f64.to_radians().tan(), 20.0), "centre");
}

#[test]
fn ninety_degrees_of_yaw_turns_the_view() {
    let p = Projector::new(camera(Distortion::None), &Mount::default());
    let north = pose(ned(0.0, 0.0, 0.0), H);
    close(ground(&p, 320.0, 80.0, &north), (10.0, 27.5), "the top of the image is north");
    close(ground(&p, 640.0, 240.0, &north), (25.0, 20.0), "the right is east");
}

#[test]
fn a_mount_rotation_is_applied_in_the_body() {
    let ahead = Projector::new(camera(Distortion::None), &Mount { pitch_deg: 30.0, ..Mount::default() });
    let level = pose(ned(0.0, 0.0, 90.0), H);
    close(ground(&ahead, 320.0, 240.0, &level), (10.0 + H * 30f64.to_radians().tan(), 20.0), "30° ahead");
    let side = Projector::new(camera(Distortion::None), &Mount { yaw_deg: 90.0, ..Mount::default() });
    // The top of the image turned to the right wing: south when facing east.
    close(ground(&side, 320.0, 80.0, &level), (10.0, 12.5), "top toward the right wing");
}

#[test]
fn the_height_scales_the_ground_point() {
    let p = Projector::new(camera(Distortion::None), &Mount::default());
    // On a rise the range sensor reads 12 m where the take-off-relative altitude says 15 m.
    let by_range = pose(ned(0.0, 0.0, 90.0), 12.0);
    let by_altitude = pose(ned(0.0, 0.0, 90.0), 15.0);
    close(ground(&p, 320.0, 80.0, &by_range), (16.0, 20.0), "range height");
    close(ground(&p, 320.0, 80.0, &by_altitude), (17.5, 20.0), "altitude height");
    assert!(p.ground(320.0, 240.0, &pose(ned(0.0, 0.0, 90.0), 0.0)).is_none());
    let g = Geolocator::new(GeolocationConfig::default(), p);
    let frame = |from_range, h| GeoFrame {
        capture_us: 0,
        pose: pose(ned(0.0, 0.0, 90.0), h),
        height_from_range: from_range,
        fix: GnssFix::RtkFixed,
        boxes: &[],
    };
    let off = 0.5f64.atan();
    assert!(g.uncertainty_m(&frame(true, 12.0), off) < g.uncertainty_m(&frame(false, 15.0), off));
}

#[test]
fn a_distorted_pixel_is_undistorted_first() {
    let d = Distortion::PlumbBob { k1: -0.2, k2: 0.05, p1: 0.001, p2: -0.001, k3: 0.0 };
    let cam = camera(d);
    let (u, v) = cam.distort(0.5, 0.0);
    assert!((u - 480.0).abs() > 1.0, "the lens moves the pixel");
    let p = Projector::new(cam, &Mount::default());
    let level = pose(ned(0.0, 0.0, 90.0), H);
    let (x, y) = ground(&p, u, v, &level);
    assert!((x - 10.0).abs() < 1e-6 && (y - 12.5).abs() < 1e-6, "({x}, {y})");
}

fn victim(u: f32, v: f32) -> PixelBox {
    PixelBox { kind: BoxKind::Victim, score: 0.8, bbox: [u - 5.0, v - 5.0, u + 5.0, v + 5.0] }
}

fn frame<'a>(attitude: UnitQuaternion<f64>, fix: GnssFix, boxes: &'a [PixelBox], t: u64) -> GeoFrame<'a> {
    GeoFrame { capture_us: t, pose: pose(attitude, H), height_from_range: true, fix, boxes }
}

#[test]
fn the_gates_drop_tilted_frames_bad_fixes_and_boxes_off_centre() {
    let mut g =
        Geolocator::new(GeolocationConfig::default(), Projector::new(camera(Distortion::None), &Mount::default()));
    let mut out = Vec::new();
    let b = [victim(320.0, 240.0)];
    assert!(matches!(
        g.on_frame(&frame(ned(16.0, 0.0, 90.0), GnssFix::RtkFixed, &b, 0), &mut out),
        Err(Dropped::Tilt(..))
    ));
    assert!(matches!(
        g.on_frame(&frame(ned(0.0, -15.5, 90.0), GnssFix::RtkFixed, &b, 0), &mut out),
        Err(Dropped::Tilt(..))
    ));
    assert!(matches!(g.on_frame(&frame(ned(0.0, 0.0, 90.0), GnssFix::Fix2d, &b, 0), &mut out), Err(Dropped::Fix(_))));
    assert!(out.is_empty(), "dropped frames report nothing");
    g.on_frame(&frame(ned(14.0, 0.0, 90.0), GnssFix::RtkFixed, &[victim(5.0, 5.0)], 0), &mut out).unwrap();
    assert_eq!(g.counters().off_centre, 1);
    assert_eq!((g.counters().tilted, g.counters().bad_fix, g.counters().frames), (2, 1, 1));
    assert!(out.iter().all(|r| matches!(r, GeoReport::Observed { .. })), "the admitted frame saw ground");
}

#[test]
fn three_frames_on_one_victim_report_it_once() {
    let mut g =
        Geolocator::new(GeolocationConfig::default(), Projector::new(camera(Distortion::None), &Mount::default()));
    let mut victims = Vec::new();
    for (i, u) in [320.0, 322.0, 318.0, 320.0].into_iter().enumerate() {
        let mut out = Vec::new();
        let b = [victim(u, 240.0)];
        g.on_frame(&frame(ned(0.0, 0.0, 90.0), GnssFix::RtkFixed, &b, i as u64 * 100_000), &mut out).unwrap();
        victims.extend(out.into_iter().filter(|r| matches!(r, GeoReport::Victim { .. })).map(|r| (i, r)));
    }
    assert_eq!(victims.len(), 1, "{victims:?}");
    let (i, GeoReport::Victim { position, hits, uncertainty_m, .. }) = &victims[0] else { unreachable!() };
    assert_eq!((*i, *hits), (2, 3), "the third hit reports");
    assert!(position.distance(glide_messages::geometry::Point2::new(10.0, 20.0)) < 0.1, "{position:?}");
    assert!(*uncertainty_m > 0.0 && *uncertainty_m < 1.0, "{uncertainty_m}");
}

#[test]
fn obstacles_and_the_view_are_counter_clockwise_polygons() {
    let mut g =
        Geolocator::new(GeolocationConfig::default(), Projector::new(camera(Distortion::None), &Mount::default()));
    let mut out = Vec::new();
    let car =
        PixelBox { kind: BoxKind::Obstacle(ObstacleClass::Vehicle), score: 0.7, bbox: [320.0, 240.0, 352.0, 256.0] };
    g.on_frame(&frame(ned(0.0, 0.0, 90.0), GnssFix::RtkFixed, &[car], 0), &mut out).unwrap();
    let GeoReport::Obstacle { footprint, class, .. } = &out[0] else { panic!("{out:?}") };
    assert_eq!(*class, ObstacleClass::Vehicle);
    // 32 x 16 px at 15 m / 320 px = 1.5 m by 0.75 m. Facing east, image right is south and
    // image down is west; the box's edges at u = 320, v = 256 are pixel centres 319.5, 255.5.
    let area = shoelace(footprint);
    assert!((area - 1.5 * 0.75).abs() < 1e-9, "{area}");
    let xs: Vec<f64> = footprint.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = footprint.iter().map(|p| p.y).collect();
    let west = 10.0 - (255.5 - 240.0) * H / 320.0;
    let north = 20.0 - (319.5 - 320.0) * H / 320.0;
    assert!((xs.iter().cloned().fold(f64::MAX, f64::min) - west).abs() < 1e-9);
    assert!((ys.iter().cloned().fold(f64::MIN, f64::max) - north).abs() < 1e-9);
    let GeoReport::Observed { footprint, .. } = &out[1] else { panic!("{out:?}") };
    assert!(shoelace(footprint) > 0.0);
}

fn shoelace(p: &[glide_messages::geometry::Point2]) -> f64 {
    (0..p.len()).map(|i| p[i].x * p[(i + 1) % p.len()].y - p[(i + 1) % p.len()].x * p[i].y).sum::<f64>() / 2.0
}

#[test]
fn one_degree_of_attitude_error_at_fifteen_metres_is_a_quarter_metre() {
    let p = Projector::new(camera(Distortion::None), &Mount::default());
    let a = ground(&p, 320.0, 240.0, &pose(ned(0.0, 0.0, 90.0), H));
    let b = ground(&p, 320.0, 240.0, &pose(ned(1.0, 0.0, 90.0), H));
    let shift = ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    assert!((shift - 0.2618).abs() < 1e-3, "DESIGN.md §6: about 0.26 m per degree; got {shift}");
    assert_eq!(GnssFix::from_mavlink(6), GnssFix::RtkFixed);
    assert_eq!(GnssFix::from_mavlink(1), GnssFix::None);
}
