//! Camera calibration: camera_info parsing, undistortion against OpenCV, the `[camera]` config.

use std::path::{Path, PathBuf};

use glide_geolocation::calibration::{CalibrationError, CameraConfig, CameraModel, Distortion, Intrinsics};
use glide_params::{Validate, Validator};
use proptest::prelude::*;

fn fixture_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/front_1280x720.yaml")
}

fn fixture_text() -> String {
    std::fs::read_to_string(fixture_path()).unwrap()
}

fn fixture() -> CameraModel {
    CameraModel::load_camera_info(&fixture_path()).unwrap()
}

/// The fixture with `from` replaced by `to` (which must occur), parsed.
fn edited(from: &str, to: &str) -> Result<CameraModel, CalibrationError> {
    let text = fixture_text();
    assert!(text.contains(from), "the fixture has no {from:?}");
    CameraModel::from_camera_info_yaml(&text.replacen(from, to, 1))
}

#[test]
fn camera_info_loads_with_the_right_numbers() {
    let m = fixture();
    assert_eq!(m.intrinsics, Intrinsics { width: 1280, height: 720, fx: 912.35, fy: 911.8, cx: 641.27, cy: 362.64 });
    assert_eq!(m.distortion, Distortion::PlumbBob { k1: -0.28, k2: 0.07, p1: 0.0003, p2: -0.0002, k3: 0.0 });
}

#[test]
fn camera_info_variants_that_are_accepted() {
    // Block lists (ROS 2's writer), integers among the numbers, no distortion_model (plumb_bob,
    // as the ROS parsers assume), no R or P, an unknown key.
    let text = "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data:\n  - 500\n  - 0\n  \
                - 320\n  - 0\n  - 500.5\n  - 240\n  - 0\n  - 0\n  - 1\ndistortion_coefficients:\n  rows: 1\n  cols: 4\n  \
                data: [0.1, -0.05, 0, 0]\nextra: whatever\n";
    let m = CameraModel::from_camera_info_yaml(text).unwrap();
    assert_eq!(m.intrinsics, Intrinsics { width: 640, height: 480, fx: 500.0, fy: 500.5, cx: 320.0, cy: 240.0 });
    assert_eq!(m.distortion, Distortion::PlumbBob { k1: 0.1, k2: -0.05, p1: 0.0, p2: 0.0, k3: 0.0 });
    // Four coefficients: k3 = 0.
    let m = edited(
        "cols: 5\n  data: [-0.280000, 0.070000, 0.000300, -0.000200, 0.000000]",
        "cols: 4\n  data: [-0.28, 0.07, 0.0003, -0.0002]",
    )
    .unwrap();
    assert_eq!(m.distortion, Distortion::PlumbBob { k1: -0.28, k2: 0.07, p1: 0.0003, p2: -0.0002, k3: 0.0 });
    // No distortion: empty, or all zero under any model name.
    let m =
        edited("cols: 5\n  data: [-0.280000, 0.070000, 0.000300, -0.000200, 0.000000]", "cols: 0\n  data: []").unwrap();
    assert_eq!(m.distortion, Distortion::None);
    let m = edited(
        "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.280000, 0.070000, \
         0.000300, -0.000200, 0.000000]",
        "distortion_model: rational_polynomial\ndistortion_coefficients:\n  rows: 1\n  cols: 8\n  data: [0, 0, 0, 0, 0, \
         0, 0, 0]",
    )
    .unwrap();
    assert_eq!(m.distortion, Distortion::None);
}

/// Reference values: OpenCV 4.12.0 (opencv-python-headless, the project's `.venv`), the
/// independent implementation, computed once with
/// `cv2.undistortPointsIter(pts, K, D, None, None, (COUNT | EPS, 1000, 1e-15))` for the
/// fixture's K and D. That is `cv2.undistortPoints` run to convergence: its default criterion
/// stops after 5 iterations, which leaves the corners of this lens off by about 1.2e-3
/// (`undistortPoints` gives (-0.89906, -0.50929) for pixel (0, 0)); `projectPoints` of these
/// values reproduces the pixels within 1.2e-13 px.
const OPENCV_UNDISTORTED: [((f64, f64), (f64, f64)); 10] = [
    ((0.0, 0.0), (-0.9002323206360351, -0.5099576515277499)),
    ((1279.0, 0.0), (0.8952344593564541, -0.5096278841009723)),
    ((0.0, 719.0), (-0.8968836644210113, 0.4984539394653323)),
    ((1279.0, 719.0), (0.8918712911852792, 0.49812518028963637)),
    ((640.0, 360.0), (-0.0013920132471249521, -0.002895386673410827)),
    ((640.0, 0.0), (-0.0014239515223183217, -0.41734264262538)),
    ((0.0, 360.0), (-0.838524947420767, -0.0037065398599363765)),
    ((1279.0, 360.0), (0.8333161766522571, -0.0036993718397045983)),
    ((640.0, 719.0), (-0.0014220301803999837, 0.40904208894875216)),
    ((200.25, 600.75), (-0.5327979243944279, 0.2877575155609915)),
];

#[test]
fn undistort_matches_opencv() {
    let m = fixture();
    for ((u, v), (x, y)) in OPENCV_UNDISTORTED {
        let (gx, gy) = m.undistort(u, v).unwrap_or_else(|| panic!("({u}, {v}) did not undistort"));
        assert!((gx - x).abs() < 1e-6 && (gy - y).abs() < 1e-6, "({u}, {v}): ({gx}, {gy}) vs OpenCV ({x}, {y})");
    }
    // The principal point is the optical axis.
    assert_eq!(m.undistort(641.27, 362.64), Some((0.0, 0.0)));
}

proptest! {
    #[test]
    fn distort_undistort_round_trips_over_the_image(u in -0.5f64..1279.5, v in -0.5f64..719.5) {
        let m = fixture();
        let (x, y) = m.undistort(u, v).expect("every pixel of the image undistorts");
        let (ru, rv) = m.distort(x, y);
        prop_assert!((ru - u).abs() < 1e-6 && (rv - v).abs() < 1e-6, "({u}, {v}) -> ({x}, {y}) -> ({ru}, {rv})");
    }

    #[test]
    fn undistort_inverts_distort(x in -0.85f64..0.85, y in -0.48f64..0.48) {
        let m = fixture();
        let (u, v) = m.distort(x, y);
        let (ux, uy) = m.undistort(u, v).expect("the image of a ray undistorts");
        prop_assert!((ux - x).abs() < 1e-9 && (uy - y).abs() < 1e-9);
    }
}

#[test]
fn unsupported_distortion_model_is_named() {
    let err = edited("distortion_model: plumb_bob", "distortion_model: equidistant").unwrap_err();
    assert!(matches!(&err, CalibrationError::UnsupportedDistortion { model } if model == "equidistant"), "{err:?}");
    let message = err.to_string();
    assert!(message.contains("`equidistant`") && message.contains("plumb_bob"), "{message}");
}

#[test]
fn plumb_bob_with_a_wrong_count_is_an_error() {
    let err = edited(
        "cols: 5\n  data: [-0.280000, 0.070000, 0.000300, -0.000200, 0.000000]",
        "cols: 8\n  data: [-0.28, 0.07, 0.0003, -0.0002, 0, 0, 0, 0]",
    )
    .unwrap_err();
    assert!(matches!(err, CalibrationError::DistortionLength { len: 8 }), "{err:?}");
}

#[test]
fn skew_is_an_error() {
    let err = edited("data: [912.350000, 0.000000,", "data: [912.350000, 0.500000,").unwrap_err();
    assert!(matches!(err, CalibrationError::Skew { skew } if skew == 0.5), "{err:?}");
    assert!(err.to_string().contains("skew"), "{err}");
    let err =
        edited("0.000000, 0.000000, 1.000000]\ndistortion_model", "0.000000, 0.000000, 2.000000]\ndistortion_model")
            .unwrap_err();
    assert!(matches!(err, CalibrationError::CameraMatrixLayout { .. }), "{err:?}");
}

#[test]
fn wrong_matrix_size_is_an_error() {
    // rows x cols disagrees with the data.
    let err = edited("rows: 1\n  cols: 5", "rows: 1\n  cols: 6").unwrap_err();
    assert!(
        matches!(&err, CalibrationError::MatrixSize { key, rows: 1, cols: 6, len: 5 } if key == "distortion_coefficients"),
        "{err:?}"
    );
    assert!(err.to_string().contains("distortion_coefficients"), "{err}");
    // A camera matrix that is not 3 x 3.
    let err = edited(
        "rows: 3\n  cols: 3\n  data: [912.350000, 0.000000, 641.270000, 0.000000, 911.800000, 362.640000, 0.000000, \
         0.000000, 1.000000]",
        "rows: 2\n  cols: 3\n  data: [912.35, 0, 641.27, 0, 911.8, 362.64]",
    )
    .unwrap_err();
    assert!(
        matches!(&err, CalibrationError::MatrixShape { key, rows: 2, cols: 3, .. } if key == "camera_matrix"),
        "{err:?}"
    );
    // A projection matrix that is not 3 x 4.
    let err = edited("rows: 3\n  cols: 4", "rows: 4\n  cols: 3").unwrap_err();
    assert!(matches!(&err, CalibrationError::MatrixShape { key, .. } if key == "projection_matrix"), "{err:?}");
}

#[test]
fn missing_key_is_named() {
    let err = edited("image_height: 720\n", "").unwrap_err();
    assert!(matches!(&err, CalibrationError::MissingKey { key } if key == "image_height"), "{err:?}");
    assert!(err.to_string().contains("image_height"), "{err}");
    let err = edited(
        "  data: [912.350000, 0.000000, 641.270000, 0.000000, 911.800000, 362.640000, 0.000000, 0.000000, 1.000000]\n",
        "",
    )
    .unwrap_err();
    assert!(matches!(&err, CalibrationError::MissingKey { key } if key == "camera_matrix.data"), "{err:?}");
}

#[test]
fn other_bad_contents_are_errors() {
    let bad = |from: &str, to: &str| edited(from, to).unwrap_err();
    assert!(matches!(bad("image_width: 1280", "image_width: 0"), CalibrationError::WrongType { .. }));
    assert!(matches!(bad("image_width: 1280", "image_width: wide"), CalibrationError::WrongType { .. }));
    assert!(matches!(
        bad("912.350000, 0.000000, 641.270000", "-912.35, 0, 641.27"),
        CalibrationError::OutOfRange { name: "fx", .. }
    ));
    assert!(matches!(
        bad("641.270000, 0.000000, 911.800000", "1641.27, 0, 911.8"),
        CalibrationError::OutOfRange { name: "cx", .. }
    ));
    assert!(matches!(bad("-0.280000, 0.070000", ".nan, 0.07"), CalibrationError::NotFinite { .. }));
    assert!(matches!(bad("-0.280000, 0.070000", "-0.28, zero"), CalibrationError::WrongType { .. }));
    assert!(matches!(CameraModel::from_camera_info_yaml("image_width: [1"), Err(CalibrationError::Yaml(_))));
    assert!(matches!(CameraModel::from_camera_info_yaml(""), Err(CalibrationError::NotAMapping { .. })));
    assert!(matches!(CameraModel::from_camera_info_yaml("- 1\n- 2\n"), Err(CalibrationError::NotAMapping { .. })));
    assert!(matches!(
        CameraModel::from_camera_info_yaml("%YAML:1.0\n---\nimage_width: 1280\n"),
        Err(CalibrationError::OpenCvFileStorage)
    ));
}

#[test]
fn missing_file_names_the_path() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/no-such-camera.yaml");
    let err = CameraModel::load_camera_info(&path).unwrap_err();
    assert!(matches!(err, CalibrationError::Read { .. }), "{err:?}");
    assert!(err.to_string().contains("no-such-camera.yaml"), "{err}");
}

#[test]
fn errors_inside_a_file_name_the_path() {
    let dir = std::env::temp_dir().join(format!("glide-calibration-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("skewed.yaml");
    std::fs::write(&path, fixture_text().replacen("data: [912.350000, 0.000000,", "data: [912.35, 1.0,", 1)).unwrap();
    let err = CameraModel::load_camera_info(&path).unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    let message = err.to_string();
    assert!(message.contains("skewed.yaml") && message.contains("skew of 1"), "{message}");
    assert!(
        matches!(&err, CalibrationError::InFile { source, .. } if matches!(**source, CalibrationError::Skew { .. }))
    );
}

fn problems(c: &CameraConfig) -> Vec<(String, String)> {
    let mut v = Validator::new();
    c.validate(&mut v);
    v.into_problems()
}

#[test]
fn camera_config_defaults_validate() {
    let c = CameraConfig::default();
    assert!(problems(&c).is_empty(), "{:?}", problems(&c));
    let m = c.model().unwrap();
    assert_eq!(m.intrinsics, Intrinsics { width: 1920, height: 1080, fx: 960.0, fy: 960.0, cx: 959.5, cy: 539.5 });
    assert_eq!(m.distortion, Distortion::None);
    // A 90° horizontal field of view: the left and right edges of the image are 45° off axis.
    let (x, _) = m.undistort(1919.5, 539.5).unwrap();
    assert!((x - 1.0).abs() < 1e-12);
}

#[test]
fn camera_config_inline_keys_parse() {
    let c: CameraConfig =
        toml::from_str("width = 1280\nheight = 720\nfx = 900.0\nfy = 901.0\ncx = 640.0\ncy = 360.0\ndistortion = [-0.2, 0.05, 0.0, 0.0]\n")
            .unwrap();
    assert!(problems(&c).is_empty());
    let m = c.model().unwrap();
    assert_eq!(m.intrinsics, Intrinsics { width: 1280, height: 720, fx: 900.0, fy: 901.0, cx: 640.0, cy: 360.0 });
    assert_eq!(m.distortion, Distortion::PlumbBob { k1: -0.2, k2: 0.05, p1: 0.0, p2: 0.0, k3: 0.0 });
    assert!(toml::from_str::<CameraConfig>("focal = 3.0\n").is_err(), "unknown keys are rejected");
}

#[test]
fn camera_config_camera_info_wins() {
    let c: CameraConfig =
        toml::from_str("camera_info = \"front_1280x720.yaml\"\nfx = 123.0\nwidth = 640\ncx = 320.0\n").unwrap();
    let c = c.resolved(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data"));
    assert_eq!(c.camera_info, fixture_path());
    assert_eq!(c.model().unwrap(), fixture());
    // An absolute path stays; an empty one stays empty.
    assert_eq!(c.clone().resolved(Path::new("/elsewhere")).camera_info, fixture_path());
    assert!(CameraConfig::default().resolved(Path::new("/etc/glide")).camera_info.as_os_str().is_empty());
    // A camera_info that cannot be read is an error naming it, never a fall-back to inline keys.
    let c = CameraConfig { camera_info: PathBuf::from("/nonexistent/cam.yaml"), ..Default::default() };
    let err = c.model().unwrap_err();
    assert!(err.to_string().contains("/nonexistent/cam.yaml"), "{err}");
}

#[test]
fn camera_config_bad_distortion_length_is_a_problem_at_distortion() {
    let c = CameraConfig { distortion: vec![-0.2, 0.05, 0.0], ..Default::default() };
    let p = problems(&c);
    assert_eq!(p.len(), 1, "{p:?}");
    assert_eq!(p[0].0, "distortion");
    assert!(p[0].1.contains("4 or 5"), "{}", p[0].1);
    assert!(matches!(c.model(), Err(CalibrationError::DistortionLength { len: 3 })));
    let c = CameraConfig { distortion: vec![f64::NAN, 0.0, 0.0, 0.0], ..Default::default() };
    assert_eq!(problems(&c).iter().map(|p| p.0.as_str()).collect::<Vec<_>>(), ["distortion"]);
}

#[test]
fn camera_config_ranges() {
    let c = CameraConfig { width: 0, fx: -1.0, cy: 2000.0, ..Default::default() };
    let keys: Vec<_> = problems(&c).into_iter().map(|p| p.0).collect();
    // cx = 959.5 is out of 0 ..= 0 too once the width is 0.
    assert_eq!(keys, ["width", "fx", "cx", "cy"]);
}
