//! The rendered camera under `glide run --simulate`: a uav-search vehicle hovering over an
//! open field (`[live] airborne_m`) with `[live] camera = true` gets its frames from
//! `camera-sim`, which draws the world from the simulated airframe's true pose; the detector
//! (model (a)) and geolocation, with the pose from the bridge's MAVLink telemetry, must put
//! the field's victim back where the world has it. The vehicle's recording, rotated every
//! few seconds, then replays file by file through its geolocation core to the reports it
//! gave live (a later file from its first keyframe), and a changed setting shows where they
//! part.

use std::path::{Path, PathBuf};
use std::process::Command;

use glide_messages::geometry::Point2;
use glide_recorder::read::read_file;

mod support;
use support::{counter, root, run_simulated, stop, until};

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
             [live]\nstart = [50.0, 50.0, 0.0]\nvictims = [[{}, {}]]\nairborne_m = 15.0\ncamera = true\n\n\
             [recorder]\ndir = \"{}\"\nmax_file_age_s = 3.0\nkeyframe_every_s = 1.0\n",
            dir.display(),
            model.display(),
            lib.display(),
            VICTIM.x,
            VICTIM.y,
            dir.join("recordings").display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn the_rendered_cameras_victim_is_georeferenced_where_the_world_has_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let glide = run_simulated(&cfg, Some(&dir.path().join("glide.log")), &[]);
    let s = until(&cfg, "a victim reported", |s| s["panels"]["geolocation"]["last_victim"].is_object());
    let v = &s["panels"]["geolocation"]["last_victim"];
    let got = Point2::new(v["east_m"].as_f64().unwrap(), v["north_m"].as_f64().unwrap());
    let error = got.distance(VICTIM);
    eprintln!("victim at {got:?}: {error:.3} m from the world's");
    assert!(error < 0.5, "{error:.3} m off: {v}");
    assert!(counter(&s, "uav-search/camera-sim", "frames") >= 3, "{s}");
    assert!(counter(&s, "uav-search/detection", "processed") >= 3, "{s}");
    until(&cfg, "two recordings rotated", |s| s["panels"]["recorder"]["files_finished"].as_u64() >= Some(2));
    stop(glide);
    replays_to_the_same_reports(&dir.path().join("recordings"));
}

fn replay(file: &Path, args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glide")).arg("replay").arg(file).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code(), text)
}

/// Each rotated file that holds a start or a keyframe of the geolocation core replays to the
/// reports it gave live (the first from the setup, a later one from its first keyframe);
/// with more hits needed, the file where the victim was confirmed reports that step as the
/// first divergence, and the others stay identical.
fn replays_to_the_same_reports(recordings: &Path) {
    let mut files: Vec<_> = std::fs::read_dir(recordings).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 3, "rotated: {files:?}");
    let replayable = |f: &PathBuf| {
        let r = read_file(f).unwrap();
        ["/uav-search/core/geolocation/setup", "/uav-search/core/geolocation/keyframe"]
            .iter()
            .any(|t| r.messages_of(t).next().is_some())
    };
    let files: Vec<_> = files.into_iter().filter(replayable).collect();
    assert!(files.len() >= 2, "files with a start or a keyframe: {files:?}");
    let mut confirmed = 0;
    for (i, file) in files.iter().enumerate() {
        let (code, text) = replay(file, &[]);
        eprintln!("{}: {}", file.display(), text.trim());
        assert!(code == Some(0) && text.contains("inputs of 1 core"), "{}: {text}", file.display());
        assert!(text.contains(": identical"), "{}: {text}", file.display());
        assert_eq!(i > 0, text.contains("from the keyframe at"), "{}: {text}", file.display());
        let (code, text) = replay(file, &["--set", "geolocation.hits=50"]);
        if code == Some(1) {
            assert!(text.contains("core      geolocation"), "{text}");
            let expected = text.lines().find(|l| l.starts_with("  expected")).unwrap_or_default();
            let got = text.lines().find(|l| l.starts_with("  got")).unwrap_or_default();
            assert!(expected.contains("Victim at") && !got.contains("Victim at"), "{text}");
            confirmed += 1;
        } else {
            assert_eq!(code, Some(0), "{}: {text}", file.display());
        }
    }
    assert_eq!(confirmed, 1, "the victim was confirmed in one file");
    let (code, text) = replay(&files[0], &["--set", "geolocation.no_such_key=1"]);
    assert!(code == Some(2) && text.contains("no setting"), "{text}");
}
