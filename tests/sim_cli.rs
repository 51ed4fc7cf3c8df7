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
    // The table as a chart: 16 cells, our success bar and interval in each, the paper's two
    // bars in the 12 cells it has.
    let chart = figure(dir.path(), "ablation");
    assert_eq!(chart.matches(r#"class="bar paper""#).count(), 24, "{chart}");
    assert_eq!(chart.matches(r#"class="ci""#).count(), 16);
    assert!(chart.matches(r#"class="bar ours""#).count() >= 16);
    // The first hard world's trajectories: GT, Local and GLIDE.
    let tracks = figure(dir.path(), "trajectories-hard-1");
    assert_eq!(tracks.matches("<polyline").count(), 3, "{tracks}");
}

/// `dir/stem.svg`, checked to parse as SVG, and `dir/stem.png`, checked to decode to the
/// SVG's size at the 1.5 scale it is drawn at.
fn figure(dir: &Path, stem: &str) -> String {
    let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
    let tree = resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default())
        .unwrap_or_else(|e| panic!("{stem}.svg does not parse: {e}"));
    let png = image::load_from_memory(&std::fs::read(dir.join(format!("{stem}.png"))).unwrap())
        .unwrap_or_else(|e| panic!("{stem}.png does not decode: {e}"));
    let size = tree.size();
    assert_eq!(
        (png.width(), png.height()),
        ((size.width() * 1.5).round() as u32, (size.height() * 1.5).round() as u32),
        "{stem}"
    );
    svg
}

#[test]
fn glide_ablation_runs_table_ii_on_the_hardware_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let out = glide()
        .args(["ablation", "--scenes", "hardware", "--trials", "1", "--jobs", "2", "--quiet", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.contains("Table II") && stdout.contains("U corridor") && stdout.contains("line barrier"),
        "{stdout}"
    );
    assert!(stdout.contains("[ 102.4]"), "the paper's figures beside ours: {stdout}");
    let csv = std::fs::read_to_string(dir.path().join("ablation-hardware.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6, "a header and 2 scenes x 3 settings");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("ablation-hardware.json")).unwrap()).unwrap();
    let cells = json["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 6);
    assert!(cells.iter().all(|c| c["paper"]["distance_m"].is_f64() && c["success_ci95_pct"].is_array()));
    let chart = figure(dir.path(), "ablation-hardware");
    assert_eq!(chart.matches(r#"class="bar paper""#).count(), 12);
    assert_eq!(chart.matches(r#"class="ci""#).count(), 6);
    for scene in ["u-corridor", "linear-barrier"] {
        let tracks = figure(dir.path(), &format!("trajectories-{scene}"));
        assert_eq!(tracks.matches("<polyline").count(), 3, "{scene}");
    }
}

#[test]
fn glide_ablation_names_a_figure_world_it_cannot_read() {
    let out = glide().args(["ablation", "--figure-world", "no/such/world.toml", "--quiet"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no/such/world.toml"), "{stderr}");
}
