//! The lock-step scout can fly the live scout's camera: the `[camera]` of its vehicle file in
//! place of the paper's square footprint.

use std::path::{Path, PathBuf};

use glide_params::ConfigErrorKind;
use glide_sim::{run_mission, RunOptions, Setting, SimConfig, TruthGrid, World};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn with_scout(file: &Path) -> Result<SimConfig, glide_params::ConfigError> {
    let mut cfg = SimConfig { scout_vehicle: file.display().to_string(), ..SimConfig::default() };
    cfg.load_scout_camera().map(|()| cfg)
}

#[test]
fn the_shipped_scouts_camera_is_taken_and_a_distorted_one_refused() {
    let cfg = with_scout(&repo("config/uav-scout.toml")).unwrap();
    let cam = cfg.scout_camera.expect("the scout file's camera");
    assert_eq!((cam.width, cam.height, cam.fx, cam.fy), (1920, 1080, 960.0, 960.0));
    assert!(SimConfig::default().scout_camera.is_none(), "no scout file: the paper's square");

    let dir = std::env::temp_dir().join(format!("glide-scout-camera-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let distorted = dir.join("scout.toml");
    std::fs::write(&distorted, "[camera]\ndistortion = [0.1, 0.0, 0.0, 0.0]\n").unwrap();
    let e = with_scout(&distorted).unwrap_err();
    assert_eq!((e.key_path.as_str(), e.kind), ("camera", ConfigErrorKind::OutOfRange), "{e}");
    assert!(e.message.contains("distortion"), "{e}");
    std::fs::write(&distorted, "[camera]\nfx = -1.0\n").unwrap();
    assert_eq!(with_scout(&distorted).unwrap_err().key_path, "camera.fx");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn with_the_live_scouts_narrower_camera_glide_learns_the_u_later_and_drives_further() {
    let world = World::load(&repo("config/worlds/u-corridor.toml")).unwrap();
    let truth = TruthGrid::new(&world, 0.5);
    let square = SimConfig { setting: Setting::Glide, start_jitter_m: 0.0, ..SimConfig::default() };
    let live = SimConfig {
        setting: Setting::Glide,
        start_jitter_m: 0.0,
        ..with_scout(&repo("config/uav-scout.toml")).unwrap()
    };
    let (a, _) = run_mission(&world, &truth, &square, RunOptions::default());
    let (b, _) = run_mission(&world, &truth, &live, RunOptions::default());
    assert!(a.success && b.success, "{a:?} {b:?}");
    assert!(
        b.distance_m > a.distance_m * 1.1,
        "paper's square {:.1} m, live camera {:.1} m",
        a.distance_m,
        b.distance_m
    );
}
