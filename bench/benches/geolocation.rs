//! Georeferencing: how far a ground point moves with attitude error, against the analytic
//! figure; and the latency from a rendered camera frame to the `VictimDetection` frame on
//! the link, against detection alone.
//!
//! * `attitude_noise`: a level camera 15 m above flat ground, a random heading and a random
//!   pixel in the central region; the pixel projected through the true attitude and through
//!   one with Gaussian roll and pitch errors of σ = 0, 0.5, 1, 2°. Reported per σ: the
//!   error's RMS, p50, p95, and the RMS over the analytic one (DESIGN.md §6: at nadir
//!   h·tan σ ≈ 0.26 m per degree per axis, so √2 · 0.26 · σ for both axes; off nadir a
//!   ray's error grows by 1 / cos²θ, so the ratio is a little above 1).
//! * `latency`: 640 x 480 frames rendered by the simulator's nadir camera (a victim on the
//!   ground) → the detector (`models/squares-640.onnx`, ONNX Runtime, one intra-op thread)
//!   → geolocation (gates, consensus) → the wire frame (`encode_frame`). Stages p50 / p99,
//!   and detection's share of the whole (the baseline: the detector alone).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glide_bench::{print_summary, round3, Samples};
use glide_detection::{victim_classes, DetectionConfig, Detector, FrameRef};
use glide_geolocation::calibration::{CameraModel, Distortion, Intrinsics};
use glide_geolocation::wire::to_wire;
use glide_geolocation::{
    BoxKind, CameraPose, GeoFrame, GeoReport, GeolocationConfig, Geolocator, GnssFix, Mount, PixelBox, Projector,
};
use glide_messages::frame::encode_frame;
use glide_messages::geometry::{Point2, Pose2};
use glide_messages::shm::PixelFormat;
use glide_messages::wire::Meta;
use glide_sim::camera::{render, RenderCamera, TruePose};
use glide_sim::geometry::Aabb;
use glide_sim::World;
use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use serde_json::json;

const HEIGHT_M: f64 = 15.0;
const SIGMAS_DEG: [f64; 4] = [0.0, 0.5, 1.0, 2.0];
const TRIALS: usize = 20_000;
const FRAMES: usize = 300;
const W: u32 = 640;
const H: u32 = 480;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("bench/ has a parent").to_path_buf()
}

fn camera() -> CameraModel {
    // 90° across, the principal point at the image centre (pixel-centre convention).
    let i = Intrinsics { width: W, height: H, fx: 320.0, fy: 320.0, cx: 319.5, cy: 239.5 };
    CameraModel { intrinsics: i, distortion: Distortion::None }
}

fn attitude(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_deg.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll_deg.to_radians())
}

fn gauss(rng: &mut impl Rng) -> f64 {
    // Box–Muller.
    let (u, v): (f64, f64) = (rng.gen_range(f64::EPSILON..1.0), rng.gen());
    (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
}

fn attitude_noise() -> serde_json::Value {
    let p = Projector::new(camera(), &Mount::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let per_degree = HEIGHT_M * 1f64.to_radians().tan();
    let rows: Vec<_> = SIGMAS_DEG
        .iter()
        .map(|&sigma| {
            let mut errors: Vec<f64> = (0..TRIALS)
                .map(|_| {
                    let yaw = rng.gen_range(-180.0..180.0);
                    let (u, v) = (rng.gen_range(64.0..576.0), rng.gen_range(48.0..432.0));
                    let pose = |q| CameraPose {
                        attitude: q,
                        position_enu_m: Vector3::new(0.0, 0.0, HEIGHT_M),
                        height_above_ground_m: HEIGHT_M,
                    };
                    let truth = p.ground(u, v, &pose(attitude(0.0, 0.0, yaw))).expect("level rays meet the ground").0;
                    let noisy = attitude(gauss(&mut rng) * sigma, gauss(&mut rng) * sigma, yaw);
                    let seen = p.ground(u, v, &pose(noisy)).expect("small tilts meet the ground").0;
                    ((seen.x - truth.x).powi(2) + (seen.y - truth.y).powi(2)).sqrt()
                })
                .collect();
            errors.sort_by(f64::total_cmp);
            let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
            let analytic = std::f64::consts::SQRT_2 * per_degree * sigma;
            json!({
                "sigma_deg": sigma,
                "rms_m": round3(rms),
                "p50_m": round3(errors[errors.len() / 2]),
                "p95_m": round3(errors[errors.len() * 95 / 100]),
                "analytic_rms_at_nadir_m": round3(analytic),
                "rms_over_analytic": if sigma > 0.0 { json!(round3(rms / analytic)) } else { json!(null) },
            })
        })
        .collect();
    json!({ "height_m": HEIGHT_M, "per_degree_per_axis_at_nadir_m": round3(per_degree), "trials": TRIALS, "rows": rows })
}

fn latency() -> serde_json::Value {
    let model = root().join("models/squares-640.onnx");
    assert!(model.is_file(), "no {} (run scripts/setup)", model.display());
    let cfg = DetectionConfig { enabled: true, model, intra_threads: 1, ..DetectionConfig::default() };
    let mut det = Detector::load(&cfg, &victim_classes()).expect("the detector loads (run scripts/setup)");
    let victim = Point2::new(50.0, 40.0);
    let world = World {
        name: "latency".into(),
        bounds_m: [100.0, 100.0],
        start: Pose2::new(0.0, 0.0, 0.0),
        victims: vec![victim],
        obstacles: Vec::new(),
        obstacle_boxes: Vec::<Aabb>::new(),
        area: glide_sim::world::bounds_area([100.0, 100.0]),
    };
    let cam = RenderCamera { width: W, height: H, fx: 320.0, fy: 320.0, cx: 319.5, cy: 239.5 };
    let mut geo = Geolocator::new(GeolocationConfig::default(), Projector::new(camera(), &Mount::default()));
    let mut rgb = vec![0u8; cam.frame_len()];
    let (mut render_s, mut detect_s, mut geo_s, mut wire_s, mut total_s) =
        (Samples::default(), Samples::default(), Samples::default(), Samples::default(), Samples::default());
    let mut victims = 0;
    let mut reports = Vec::new();
    for i in 0..FRAMES {
        // Hovering over the victim, drifting a little: each frame a new pose.
        let at = Point2::new(victim.x - 2.0 + (i % 9) as f64 * 0.5, victim.y + 1.0 - (i % 5) as f64 * 0.5);
        let q = attitude(0.0, 0.0, (i * 7 % 360) as f64);
        let pose = TruePose { position_enu_m: [at.x, at.y, HEIGHT_M], attitude_flu_to_enu: q, ground_z_m: 0.0 };
        render_s.time(|| render(&world, &cam, &pose, 0.6, &mut rgb));
        let t0 = Instant::now();
        let frame = FrameRef { width: W, height: H, stride: W * 3, format: PixelFormat::Rgb8, bytes: &rgb };
        let boxes: Vec<PixelBox> = detect_s.time(|| {
            det.detect(&frame)
                .expect("detection")
                .iter()
                .filter(|d| d.class == 0)
                .map(|d| PixelBox { kind: BoxKind::Victim, score: d.score, bbox: d.bbox })
                .collect()
        });
        reports.clear();
        geo_s.time(|| {
            let g = GeoFrame {
                capture_us: i as u64 * 33_333,
                pose: CameraPose {
                    attitude: q,
                    position_enu_m: Vector3::new(at.x, at.y, HEIGHT_M),
                    height_above_ground_m: HEIGHT_M,
                },
                height_from_range: true,
                fix: GnssFix::RtkFixed,
                boxes: &boxes,
            };
            let _ = geo.on_frame(&g, &mut reports);
        });
        wire_s.time(|| {
            for r in reports.iter().filter(|r| matches!(r, GeoReport::Victim { .. })) {
                let meta = Meta { seq: i as u64, ..Meta::default() };
                encode_frame(&to_wire(r, meta)).expect("a victim frames");
                victims += 1;
            }
        });
        total_s.push(t0.elapsed());
    }
    let share = detect_s.quantile_us(0.5) / total_s.quantile_us(0.5);
    json!({
        "frames": FRAMES,
        "frame": [W, H],
        "victims_reported": victims,
        "render": render_s.summary(),
        "detect": detect_s.summary(),
        "geolocate": geo_s.summary(),
        "encode": wire_s.summary(),
        "camera_to_wire_excl_render": total_s.summary(),
        "detection_share_p50": round3(share),
    })
}

fn main() {
    let noise = attitude_noise();
    let latency = latency();
    print_summary("geolocation", json!({ "attitude_noise": noise, "latency": latency }));
}
