//! The whole fleet live: `glide fleet --simulate` on the two-victim world starts the three
//! vehicles as their own processes, the searcher's survey finds both victims with the real
//! detector on its rendered camera, the scout maps ahead of the ground vehicle over the
//! link, and the ground vehicle drives to both; on the line-barrier scene with `--chaos` the
//! same under a killed detector, a cut link and a killed scout process; `glide fleet stop`
//! mid-mission holds every vehicle before it stops them. Each vehicle records the mission,
//! and each recording replays through its cores. One fleet at a time (each is three vehicle
//! processes on this host's cores).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use glide_recorder::read::read_file;
use serde_json::Value;

mod support;
use support::root;

/// Liveness deadline of one fleet run: generous, never a speed assertion (the mission takes
/// about three minutes on a quiet 2-core machine).
const DEADLINE: Duration = Duration::from_secs(900);

/// One fleet at a time.
static ONE_FLEET: Mutex<()> = Mutex::new(());

const LINE_BARRIER: &str = "config/worlds/linear-barrier.toml";
const TWO_VICTIMS: &str = "config/worlds/two-victims.toml";

fn fleet(world: &str, out: &Path, extra: &[&str]) -> Child {
    assert!(root().join("models/squares-640.onnx").is_file(), "run scripts/setup");
    Command::new(env!("CARGO_BIN_EXE_glide"))
        .current_dir(root())
        .args(["fleet", "--simulate", "--world", world, "--timeout-s", "600"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::from(std::fs::File::create(out.with_extension("out")).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(out.with_extension("err")).unwrap()))
        .spawn()
        .unwrap()
}

/// Wait for the launcher; on the deadline, kill it and fail with its output.
fn finish(mut child: Child, out: &Path) -> (ExitStatus, Value) {
    let end = Instant::now() + DEADLINE;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > end {
            let _ = child.kill();
            panic!("the fleet did not finish within {DEADLINE:?}\n{}", output(out));
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("no summary ({e}); exit {status}\n{}", output(out)));
    (status, serde_json::from_str(&summary).unwrap())
}

fn output(out: &Path) -> String {
    let read = |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_default();
    let tail =
        |s: String| s.lines().rev().take(40).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n");
    format!(
        "stdout:\n{}\nstderr:\n{}\nugv.log:\n{}",
        read(out.with_extension("out")),
        tail(read(out.with_extension("err"))),
        tail(read(out.join("ugv.log")))
    )
}

/// Every vehicle held before its process stopped, and each stopped cleanly.
fn assert_held_and_stopped(s: &Value, out: &Path) {
    for v in ["ugv", "uav-search", "uav-scout"] {
        let how = s["held"][v].as_str().unwrap_or_default();
        assert!(how.starts_with("safe_state"), "{v} held as `{how}`\n{}", output(out));
        if v == "ugv" {
            // The cart's PACMOD, in the launcher, brakes on the hold's frames through the tunnel.
            let brake = how.rsplit_once("PACMOD brake ").and_then(|(_, b)| b.parse::<f64>().ok());
            assert!(brake.is_some_and(|b| b > 0.0), "the cart brakes: `{how}`");
        } else {
            assert!(how.ends_with("PX4 Loiter"), "{v}'s PX4 holds: `{how}`");
        }
    }
    let text = std::fs::read_to_string(out.with_extension("out")).unwrap();
    for v in ["ugv", "uav-search", "uav-scout"] {
        let line = text.lines().find(|l| l.trim_start().starts_with(&format!("{v}: restarts")));
        assert!(line.is_some_and(|l| l.ends_with("stopped: exit status 0")), "{v} stopped cleanly: {text}");
    }
}

#[test]
fn the_fleet_finds_both_victims_and_drives_to_each_without_touching_an_obstacle() {
    let _one = ONE_FLEET.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let (status, s) = finish(fleet(TWO_VICTIMS, &out, &[]), &out);
    eprintln!("{}", std::fs::read_to_string(out.with_extension("out")).unwrap_or_default());
    assert!(status.success(), "{s}\n{}", output(&out));
    assert_eq!(s["verdict"], "succeeded", "{s}");
    assert_eq!(s["collisions"], 0, "{s}");
    assert_eq!(s["victims"], 2, "{s}");
    assert_eq!(s["reached_s"].as_array().map(Vec::len), Some(2), "both victims reached: {s}");
    assert!(s["detections"].as_array().is_some_and(|d| d.len() >= 2), "both victims detected: {s}");
    let error = s["max_detection_error_m"].as_f64().unwrap();
    assert!(error < 1.0, "a victim georeferenced {error:.2} m from the truth: {s}");
    assert!(s["victims_sent"].as_u64().unwrap() >= 2, "{s}");
    assert_eq!(s["victims_sent"], s["victims_received"], "every detection reached the ground vehicle once: {s}");
    assert!(s["obstacles_received"].as_u64().unwrap() > 0, "the scout's reports reached the map: {s}");
    assert_eq!(s["obstacles_sent"], s["obstacles_received"], "{s}");
    assert!(s["resources"]["uav-search"]["cpu_s"].as_f64().unwrap() > 0.0, "{s}");
    assert_held_and_stopped(&s, &out);
    assert!(out.join("fleet.png").is_file() && out.join("fleet.svg").is_file());
    assert_recorded(&s);
}

/// Each vehicle recorded the mission: its pose and its supervisor's events, a UAV its camera
/// (the searcher its detections over it), on one UTC timeline with the others; each
/// recording replays through its cores (the ground vehicle's flow, a UAV's geolocation) to
/// the outputs they gave live.
fn assert_recorded(s: &Value) {
    let mut spans = Vec::new();
    for (name, role) in [("ugv", "ugv"), ("uav-search", "uav-search"), ("uav-scout", "uav-scout")] {
        let files = s["recordings"][name]["files"].as_array().unwrap_or_else(|| panic!("{name}'s recordings: {s}"));
        assert_eq!(files.len(), 1, "{name}: one file for a mission this short: {files:?}");
        let path = PathBuf::from(files[0].as_str().unwrap());
        let r = read_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(r.truncated.is_none(), "{name}'s file was finished: {:?}", r.truncated);
        assert_eq!(r.metadata("glide.vehicle").unwrap()["name"], name);
        assert_eq!(r.metadata("glide.clock").unwrap()["clock"], "utc");
        assert!(r.metadata("glide.datum").is_some());
        let mut views = vec!["pose", "fix", "log"];
        if name != "ugv" {
            views.push("camera");
            let sent = r
                .messages_of(&format!("/{role}/log"))
                .any(|m| String::from_utf8_lossy(&m.data).contains("to the fleet"));
            assert!(sent, "{name} recorded its messages to the fleet");
        }
        if name == "uav-search" {
            views.push("detections");
        }
        // Its commands to the vehicle: drive commands, or what the companion sent PX4.
        let command = if name == "ugv" { "speed " } else { "COMMAND_LONG" };
        let commanded =
            r.messages_of(&format!("/{role}/commands")).any(|m| String::from_utf8_lossy(&m.data).contains(command));
        assert!(commanded, "{name} recorded its commands ({command})");
        if name == "uav-scout" {
            let flown = r
                .messages_of("/uav-scout/commands")
                .any(|m| String::from_utf8_lossy(&m.data).contains("SET_POSITION_TARGET_LOCAL_NED"));
            let tasked = r
                .messages_of("/uav-scout/log")
                .any(|m| String::from_utf8_lossy(&m.data).contains("from the fleet: ScoutTask"));
            assert!(flown && tasked, "the scout recorded its tasks from the fleet and its setpoints");
        }
        if name == "uav-search" {
            let uploaded = r
                .messages_of("/uav-search/commands")
                .any(|m| String::from_utf8_lossy(&m.data).contains("MISSION_COUNT"));
            assert!(uploaded, "the searcher recorded its survey's upload");
        }
        if name == "ugv" {
            assert!(r.messages_of("/ugv/pacmod").count() > 0, "the UGV recorded its PACMOD frames");
        }
        for view in views {
            assert!(r.messages_of(&format!("/{role}/{view}")).count() > 0, "{name} recorded /{role}/{view}");
        }
        let times: Vec<u64> = r.messages.iter().map(|m| m.log_time_ns).collect();
        spans.push((*times.iter().min().unwrap(), *times.iter().max().unwrap()));
        // The UGV's cores, a UAV's geolocation core.
        let out = Command::new(env!("CARGO_BIN_EXE_glide")).arg("replay").arg(&path).output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains(": identical"),
            "{name}'s replay: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The three recordings overlap in UTC: the vehicles ran at the same time.
    let (start, end) = (spans.iter().map(|s| s.0).max().unwrap(), spans.iter().map(|s| s.1).min().unwrap());
    assert!(start < end, "the recordings share one timeline: {spans:?}");
}

#[test]
fn with_faults_injected_the_fleet_still_reaches_the_victim_and_loses_nothing() {
    let _one = ONE_FLEET.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let (status, s) = finish(fleet(LINE_BARRIER, &out, &["--chaos"]), &out);
    eprintln!("{}", std::fs::read_to_string(out.with_extension("out")).unwrap_or_default());
    assert!(status.success(), "{s}\n{}", output(&out));
    assert_eq!(s["verdict"], "succeeded", "{s}");
    assert_eq!(s["collisions"], 0, "{s}");
    let faults: Vec<&str> = s["faults"].as_array().unwrap().iter().filter_map(|f| f["what"].as_str()).collect();
    assert_eq!(faults.len(), 3, "every fault was injected: {faults:?}");
    assert!(s["restarts"]["uav-scout"].as_u64().unwrap() >= 1, "the launcher restarted the scout: {s}");
    assert!(s["max_detection_error_m"].as_f64().unwrap() < 1.0, "{s}");
    assert_eq!(s["victims_sent"], s["victims_received"], "no detection lost or duplicated: {s}");
    // A killed scout's last reports may be lost with its process (sent, never committed);
    // none reaches the ground vehicle twice.
    assert!(s["obstacles_received"].as_u64().unwrap() <= s["obstacles_sent"].as_u64().unwrap(), "{s}");
    // While the scout's companion was down, its PX4 left OFFBOARD by its own failsafe; the
    // restarted companion took it back (the scout holds in PX4 Loiter at the stop, below).
    let launcher = std::fs::read_to_string(out.with_extension("err")).unwrap_or_default();
    assert!(launcher.contains("offboard setpoints lost"), "the scout's PX4 took its offboard-loss failsafe");
    assert_held_and_stopped(&s, &out);
}

#[test]
fn fleet_stop_mid_mission_holds_every_vehicle_and_stops_them() {
    let _one = ONE_FLEET.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let child = fleet(LINE_BARRIER, &out, &[]);
    // Wait until the ground vehicle has a plan (it is driving to the victim).
    let socket = out.join("rt/glide.ugv.sock");
    let end = Instant::now() + DEADLINE;
    loop {
        let st = Command::new(env!("CARGO_BIN_EXE_glide"))
            .args(["status", "--json", "--socket"])
            .arg(&socket)
            .output()
            .unwrap();
        let plans =
            serde_json::from_slice::<Value>(&st.stdout).ok().and_then(|s| s["panels"]["mission"]["plans"].as_u64());
        if plans.is_some_and(|p| p > 0) {
            break;
        }
        assert!(Instant::now() < end, "the ground vehicle never planned\n{}", output(&out));
        std::thread::sleep(Duration::from_millis(500));
    }
    let stop = Command::new(env!("CARGO_BIN_EXE_glide")).args(["fleet", "stop", "--out"]).arg(&out).output().unwrap();
    assert!(stop.status.success(), "{}", String::from_utf8_lossy(&stop.stderr));
    let (status, s) = finish(child, &out);
    assert!(!status.success(), "a stopped mission is not a success");
    assert_eq!(s["verdict"], "stopped", "{s}");
    assert_held_and_stopped(&s, &out);
    assert!(!out.join("fleet.pid").exists(), "the launcher removed its pid file");
}
