//! The rendered camera under `glide run --simulate`: a uav-search vehicle hovering over an
//! open field (`[live] airborne_m`) with `[live] camera = true` gets its frames from
//! `camera-sim`, which draws the world from the simulated airframe's true pose; the detector
//! (model (a)) and geolocation, with the pose from the bridge's MAVLink telemetry, must put
//! the field's victim back where the world has it.

use std::path::{Path, PathBuf};

use glide_messages::geometry::Point2;

mod support;
use support::{counter, root, run_simulated, until};

/// The victim in the open field, ENU metres.
const VICTIM: Point2 = Point2::new(53.0, 47.5);

fn config(dir: &Path) -> PathBuf {
    let port = support::free_port();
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

#[test]
fn the_rendered_cameras_victim_is_georeferenced_where_the_world_has_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let _glide = run_simulated(&cfg, Some(&dir.path().join("glide.log")), &[]);
    let s = until(&cfg, "a victim reported", |s| s["panels"]["geolocation"]["last_victim"].is_object());
    let v = &s["panels"]["geolocation"]["last_victim"];
    let got = Point2::new(v["east_m"].as_f64().unwrap(), v["north_m"].as_f64().unwrap());
    let error = got.distance(VICTIM);
    eprintln!("victim at {got:?}: {error:.3} m from the world's");
    assert!(error < 0.5, "{error:.3} m off: {v}");
    assert!(counter(&s, "uav-search/camera-sim", "frames") >= 3, "{s}");
    assert!(counter(&s, "uav-search/detection", "processed") >= 3, "{s}");
}
