//! The rendered camera under `glide run --simulate`: a uav-search vehicle hovering over an
//! open field (`[live] airborne_m`) with `[live] camera = true` gets its frames from
//! `camera-sim`, which draws the world from the simulated airframe's true pose; the detector
//! (model (a)) and geolocation, with the pose from the bridge's MAVLink telemetry, must put
//! the field's victim back where the world has it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glide_messages::geometry::Point2;

mod support;
use support::{run_simulated, status};

/// Liveness deadline for the real process: generous, never a speed assertion.
const DEADLINE: Duration = Duration::from_secs(90);
/// The victim in the open field, ENU metres.
const VICTIM: Point2 = Point2::new(53.0, 47.5);

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn config(dir: &Path) -> PathBuf {
    let port = std::net::UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let prefix = format!("glide/rendered-{}/uav-search", std::process::id());
    let lib = root().join(".tools/onnxruntime/libonnxruntime.so");
    let model = root().join("models/squares-640.onnx");
    assert!(lib.is_file() && model.is_file(), "run scripts/setup");
    let path = dir.join("uav-search.toml");
    std::fs::write(
        &path,
        format!(
            "[vehicle]\nname = \"uav-search\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n\
             [autopilot]\nconnection = \"udpin:127.0.0.1:{port}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n\
             [detection]\nenabled = true\nmodel = \"{}\"\nlibrary = \"{}\"\nwarmup_runs = 1\n\n\
             [camera]\nwidth = 640\nheight = 480\nfx = 320.0\nfy = 320.0\ncx = 319.5\ncy = 239.5\n\n\
             [live]\nstart = [50.0, 50.0, 0.0]\nvictims = [[{}, {}]]\nairborne_m = 15.0\ncamera = true\n",
            dir.display(),
            model.display(),
            lib.display(),
            VICTIM.x,
            VICTIM.y
        ),
    )
    .unwrap();
    path
}

fn counter(s: &serde_json::Value, path: &str, name: &str) -> u64 {
    s["actors"]
        .as_array()
        .and_then(|a| a.iter().find(|a| a["path"] == path))
        .and_then(|a| a["counters"][name].as_u64())
        .unwrap_or(0)
}

#[test]
fn the_rendered_cameras_victim_is_georeferenced_where_the_world_has_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let _glide = run_simulated(&cfg, Some(&dir.path().join("glide.log")), &[]);
    let end = Instant::now() + DEADLINE;
    let s = loop {
        if let Some(s) = status(&cfg) {
            if s["panels"]["geolocation"]["last_victim"].is_object() {
                break s;
            }
        }
        assert!(Instant::now() < end, "no victim reported within {DEADLINE:?}: {:?}", status(&cfg));
        std::thread::sleep(Duration::from_millis(100));
    };
    let v = &s["panels"]["geolocation"]["last_victim"];
    let got = Point2::new(v["east_m"].as_f64().unwrap(), v["north_m"].as_f64().unwrap());
    let error = got.distance(VICTIM);
    eprintln!("victim at {got:?}: {error:.3} m from the world's");
    assert!(error < 0.5, "{error:.3} m off: {v}");
    assert!(counter(&s, "uav-search/camera-sim", "frames") >= 3, "{s}");
    assert!(counter(&s, "uav-search/detection", "processed") >= 3, "{s}");
}
