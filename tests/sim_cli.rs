//! `glide sim` and `glide ablation` as a user runs them.

use std::path::Path;
use std::process::Command;

fn glide() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glide"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn glide_sim_prints_a_successful_mission_and_writes_its_picture() {
    let dir = tempfile::tempdir().unwrap();
    let (svg, png) = (dir.path().join("sim.svg"), dir.path().join("sim.png"));
    let out = glide().args(["sim", "--svg"]).arg(&svg).arg("--png").arg(&png).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("GLIDE") && stdout.contains("SUCCESS"), "{stdout}");
    for field in ["duration", "distance", "replans", "scout distance"] {
        assert!(stdout.contains(field), "summary lacks {field}: {stdout}");
    }
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(picture.starts_with("<svg") && picture.contains("<polyline"), "trajectories drawn");
    let raster = std::fs::read(&png).unwrap();
    assert!(raster.starts_with(b"\x89PNG\r\n\x1a\n") && raster.len() > 10_000, "the PNG twin is written");
}

#[test]
fn glide_sim_json_and_can_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("dbw.log");
    let out = glide()
        .args([
            "sim",
            "--json",
            "--setting",
            "gt",
            "--seed",
            "4",
            "--world",
            "config/worlds/linear-barrier.toml",
            "--svg",
        ])
        .arg(dir.path().join("p.svg"))
        .args(["--png", "none"])
        .arg("--can-log")
        .arg(&log)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().last().unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    assert_eq!(v["success"], true, "{v}");
    assert!(v["failure"].is_null());
    assert!(v["duration_s"].as_f64().unwrap() > 0.0 && v["distance_m"].as_f64().unwrap() > 0.0);
    assert!(v["replans"].is_u64());
    assert_eq!(v["setting"], "gt");
    let log = std::fs::read_to_string(&log).unwrap();
    assert!(log.lines().count() > 100 && log.lines().all(|l| l.starts_with('(') && l.contains(" simcan0 ")));
}

#[test]
fn glide_sim_rejects_a_bad_world_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nbounds_m = [10.0, 10.0]\n[[victims]]\nx = 1.0\ny = 1.0\n").unwrap();
    let out = glide().args(["sim", "--world"]).arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bad.toml") && stderr.contains("start"), "{stderr}");
}

#[test]
fn glide_ablation_writes_its_table_csv_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = glide()
        .args(["ablation", "--trials", "1", "--jobs", "2", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("GT Map") && stdout.contains("Local") && stdout.contains("GLIDE"), "{stdout}");
    let csv = std::fs::read_to_string(dir.path().join("ablation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 16, "a header and 2 x 2 x 4 trials");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(Path::new(dir.path()).join("ablation.json")).unwrap()).unwrap();
    assert_eq!(json["cells"].as_array().unwrap().len(), 16);
}
