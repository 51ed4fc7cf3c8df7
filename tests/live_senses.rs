//! The ground vehicle's own senses in live simulated missions (`[live] senses = "packets"`):
//! the world sends NMEA-0183 and VLP-32C packets over UDP, and the vehicle's real `pose`
//! and `lidar` adapters decode them. A mission to a victim around a wall, within 5 % of the
//! lock-step mission's distance; a fix that drops
//! to single stops the cart with the `pose/quality` alarm and it drives on once the fix is
//! back; an obstacle appearing in front of the cart is braked for before contact; and the
//! Python example publisher drives the `shm` pose input. The mission's flight recording,
//! rotated every few seconds, replays through the cores file by file, each later file from
//! its nodes' keyframes.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

mod support;
use support::{counter, run_simulated, status, Guard};

/// The live missions run in real time: one at a time on a 2-core machine.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Liveness deadline: generous for a shared 2-core machine, never a speed assertion.
const DEADLINE: Duration = Duration::from_secs(180);

/// One wall across the line from the start to the victim (`config/worlds/one-wall.toml`).
const WORLD: &str = include_str!("../config/worlds/one-wall.toml");

struct Vehicle {
    dir: tempfile::TempDir,
    config: PathBuf,
    log: PathBuf,
    guard: Guard,
    started: Instant,
    /// `[shm] prefix`.
    prefix: String,
}

/// `glide run --simulate` with the packet senses and `live` (more `[live]` keys) and `extra`
/// (more sections).
fn start(live: &str, extra: &str, world: bool) -> Vehicle {
    let dir = tempfile::tempdir().unwrap();
    let world_line = if world {
        let file = dir.path().join("world.toml");
        std::fs::write(&file, WORLD).unwrap();
        format!("world = \"{}\"\n", file.display())
    } else {
        String::new()
    };
    let config = dir.path().join("ugv.toml");
    let prefix = format!(
        "glide/senses-test-{}-{}/ugv",
        std::process::id(),
        dir.path().file_name().unwrap().to_string_lossy().replace('.', "")
    );
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n\n[supervisor]\nruntime_dir = \"{run}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n\
             [pose_source]\nbind = \"127.0.0.1:0\"\n\n[lidar]\nbind = \"127.0.0.1:0\"\nwindow_side_m = 30.0\n\n{extra}\n\
             [live]\nsenses = \"packets\"\n{world_line}{live}\n",
            run = dir.path().join("run").display(),
        ),
    )
    .unwrap();
    let log = dir.path().join("glide.log");
    let guard = run_simulated(&config, Some(&log), &[]);
    Vehicle { dir, config, log, guard, started: Instant::now(), prefix }
}

impl Vehicle {
    fn log(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The status once `pred` holds, within [`DEADLINE`]; the process must stay up.
    fn until(&mut self, what: &str, pred: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
        let end = Instant::now() + DEADLINE;
        loop {
            if let Some(s) = status(&self.config) {
                if pred(&s) {
                    return s;
                }
            }
            let exited = self.guard.0.as_mut().unwrap().try_wait().unwrap();
            assert!(exited.is_none(), "glide run exited early ({exited:?}):\n{}", self.log());
            assert!(Instant::now() < end, "{what}: not within {DEADLINE:?}:\n{}", self.log());
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// SIGTERM, and a clean exit: the log, and the vehicle's folder (its recordings are in
    /// `state/glide/recordings`).
    fn stop(mut self) -> (String, tempfile::TempDir) {
        let log = self.log();
        support::stop(Guard(self.guard.0.take()));
        (log, self.dir)
    }
}

/// Every file of a rotated recording replays through the cores identically: the first from
/// the setup, the later ones (the setup is latched into each) from each node's first keyframe
/// in the file.
fn every_file_replays(recordings: &std::path::Path) {
    let mut files: Vec<_> = std::fs::read_dir(recordings).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert!(files.len() >= 3, "rotated every 6 s: {files:?}");
    let mut from_keyframes = 0;
    for (i, file) in files.iter().enumerate() {
        let r = glide_recorder::read::read_file(file).unwrap();
        assert!(r.messages_of("/ugv/core/setup").count() > 0, "{} holds the setup", file.display());
        let keyframes = r.messages_of("/ugv/core/node_keyframe").count();
        let out = Command::new(env!("CARGO_BIN_EXE_glide")).arg("replay").arg(file).output().unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        eprintln!("{}: {keyframes} node keyframes; {stdout}", file.display());
        assert!(out.status.success() && stdout.contains(": identical"), "{}:\n{stdout}{stderr}", file.display());
        if i > 0 && keyframes > 0 {
            assert!(stdout.contains("from the keyframe at"), "{stdout}");
            assert!(stderr.contains("before their first keyframe"), "{stderr}");
            assert!(!stdout.contains("(0 keyframes matched"), "later keyframes are compared: {stdout}");
            from_keyframes += 1;
        }
    }
    assert!(from_keyframes >= 2, "later files replayed from their keyframes: {from_keyframes} of {}", files.len());
    // A slice of the first file, mid-way, replays on its own from its cores' keyframes.
    let slice = recordings.with_file_name("slice.mcap");
    let glide = || Command::new(env!("CARGO_BIN_EXE_glide"));
    let out = glide().arg("replay").arg(&files[0]).args(["--extract", "2..5", "--out"]).arg(&slice).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains("each core from its first keyframe or start"), "{stdout}");
    let out = glide().arg("replay").arg(&slice).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("slice 2..5 s: {stdout}");
    assert!(
        out.status.success() && stdout.contains("from the keyframe at") && stdout.contains(": identical"),
        "{stdout}"
    );
}

fn alarm<'a>(s: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    s["alarms"].as_array().and_then(|a| a.iter().find(|a| a["key"] == key))
}

fn alarm_text(s: &serde_json::Value, key: &str) -> String {
    alarm(s, key).and_then(|a| a["message"].as_str()).unwrap_or_default().to_owned()
}

fn world(s: &serde_json::Value) -> &serde_json::Value {
    &s["panels"]["world"]
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// CPU seconds used so far by the threads of `pid` whose name starts with `prefix`.
fn thread_cpu_s(pid: u32, prefix: &str) -> f64 {
    let tick = 100.0; // USER_HZ on Linux
    let mut total = 0.0;
    for task in std::fs::read_dir(format!("/proc/{pid}/task")).into_iter().flatten().flatten() {
        let Ok(stat) = std::fs::read_to_string(task.path().join("stat")) else { continue };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else { continue };
        if !stat[open + 1..close].starts_with(prefix) {
            continue;
        }
        let fields: Vec<&str> = stat[close + 2..].split_whitespace().collect();
        let ticks: f64 = fields[11].parse::<f64>().unwrap_or(0.0) + fields[12].parse::<f64>().unwrap_or(0.0);
        total += ticks / tick;
    }
    total
}

fn process_cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let close = stat.rfind(')').unwrap_or(0);
    let fields: Vec<&str> = stat.get(close + 2..).unwrap_or("").split_whitespace().collect();
    (fields.get(11).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0)
        + fields.get(12).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0))
        / 100.0
}

fn assert_senses_ran(s: &serde_json::Value) {
    for name in ["pose", "lidar", "world", "mapping", "emergency-brake"] {
        let a = support::actor(s, &format!("ugv/{name}"));
        assert_eq!(a["state"], "running", "{name}");
        assert_eq!(a["restarts"], 0, "{name} restarted: {}", a["last_failure"]);
    }
    assert!(counter(s, "ugv/pose", "fixes") > 10, "{}", support::actor(s, "ugv/pose"));
    assert!(counter(s, "ugv/lidar", "revolutions") > 10, "{}", support::actor(s, "ugv/lidar"));
    assert_eq!(counter(s, "ugv/lidar", "bad"), 0);
    assert_eq!(counter(s, "ugv/pose", "rejected"), 0);
}

#[test]
fn with_packet_senses_the_ugv_drives_around_a_wall_to_the_victim() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    // Files rotated every 6 s, node keyframes every second.
    let mut v = start("", "[recorder]\nmax_file_age_s = 6.0\nkeyframe_every_s = 1.0\n", true);
    let pid = v.guard.0.as_ref().unwrap().id();
    let s = v.until("victim reached", |s| alarm(s, "mission/victim-reached").is_some());
    let elapsed = v.started.elapsed().as_secs_f64();
    assert_senses_ran(&s);
    let w = world(&s);
    assert_eq!(w["senses"], "packets");
    assert_eq!(w["collisions"], 0, "the cart touched the wall: {w}");
    assert!(alarm(&s, "pose/quality").is_none(), "{:?}", s["alarms"]);
    assert_clouds_published(&v);
    // CPU of the packet path: the world's encoder thread, the LiDAR receiver and the NMEA
    // source (their own threads), against the whole process, over the mission.
    let encode = f(&w["senses_cpu_s"]);
    let rx = thread_cpu_s(pid, "lidar-rx");
    let nmea = thread_cpu_s(pid, "pose-nmea-udp");
    let all = process_cpu_s(pid);
    let packets = w["packets_sent"].as_u64().unwrap_or(0);
    eprintln!(
        "packet path over {elapsed:.1} s: {packets} VLP-32C packets; CPU s: encoder {encode:.2}, lidar-rx {rx:.2}, \
         nmea {nmea:.2}, whole process {all:.2} ({:.1} % / {:.1} % / {:.1} % of one core)",
        100.0 * encode / elapsed,
        100.0 * rx / elapsed,
        100.0 * all / elapsed
    );
    let world = glide_sim::World::load(&v.dir.path().join("world.toml")).unwrap();
    let (log, dir) = v.stop();
    every_file_replays(&dir.path().join("state/glide/recordings"));
    assert!(!log.contains("touches an obstacle"), "the vehicle touched the wall:\n{log}");
    assert!(!log.contains("recovery done"), "no recovery should be needed:\n{log}");
    // The lock-step mission of the same flow on the same world, start and LiDAR window (the
    // simulator's Local setting: LiDAR only, from the truth grid) drives the same way: both
    // succeed, and the distances agree within 5 %.
    let cfg = glide_sim::SimConfig {
        setting: glide_sim::Setting::Local,
        start_jitter_m: 0.0,
        lidar_window_m: 30.0,
        ..glide_sim::SimConfig::default()
    };
    let truth = glide_sim::TruthGrid::new(&world, 0.5);
    let (lock_step, _) = glide_sim::run_mission(&world, &truth, &cfg, glide_sim::RunOptions::default());
    assert!(lock_step.success, "{lock_step:?}");
    let live = support::driven_m(&log);
    let gap = (live - lock_step.distance_m).abs() / lock_step.distance_m;
    eprintln!("driven: live {live:.2} m, lock-step {:.2} m", lock_step.distance_m);
    assert!(gap <= 0.05, "live {live:.1} m, lock-step {:.1} m: {:.1} % apart", lock_step.distance_m, gap * 100.0);
}

#[test]
fn a_fix_that_drops_to_single_stops_the_cart_until_it_recovers() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let live = "field_m = 100.0\nstart = [20.0, 50.0, 0.0]\nvictims = [[50.0, 50.0]]\n\
                fix_drop = { after_m = 4.0, for_s = 5.0, quality = \"single\" }\n";
    let mut v = start(live, "", false);
    let s = v.until("the fix drops to single", |s| alarm_text(s, "pose/quality").contains("dropped to single"));
    assert!(alarm_text(&s, "pose/quality").contains("braking and holding"), "{}", alarm_text(&s, "pose/quality"));
    assert_eq!(alarm(&s, "pose/quality").unwrap()["severity"], "critical");
    // Held: the cart comes to rest while the alarm stands.
    let s = v.until("the cart stops while held", |s| {
        alarm(s, "pose/quality").is_some() && f(&world(s)["speed_mps"]).abs() < 0.05
    });
    let held_at = f(&world(&s)["driven_m"]);
    assert!(held_at >= 4.0, "held at {held_at} m");
    assert_eq!(s["panels"]["pose"]["motion"], "hold");
    // The fix is back: after the gate's recovery the alarm clears and the cart drives on.
    let s =
        v.until("motion resumes", |s| alarm(s, "pose/quality").is_none() && f(&world(s)["driven_m"]) > held_at + 1.0);
    assert_eq!(s["panels"]["pose"]["motion"], "allowed");
    let s = v.until("victim reached", |s| alarm(s, "mission/victim-reached").is_some());
    assert_senses_ran(&s);
    assert_eq!(world(&s)["collisions"], 0);
    assert!(counter(&s, "ugv/pose", "held") >= 1);
    let _ = v.stop();
}

#[test]
fn an_obstacle_appearing_in_front_of_the_cart_is_braked_for_before_contact() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let live = "field_m = 100.0\nstart = [20.0, 50.0, 0.0]\nvictims = [[60.0, 50.0]]\n\
                pop_up = { after_m = 6.0, ahead_m = 2.0, length_m = 1.0, width_m = 8.0 }\n";
    let mut v = start(live, "", false);
    let s = v.until("the cart brakes for it and stands", |s| {
        world(s)["pop_up"] == true
            && counter(s, "ugv/emergency-brake", "engagements") >= 1
            && f(&world(s)["speed_mps"]).abs() < 0.05
    });
    assert_eq!(world(&s)["collisions"], 0, "contact: {}", world(&s));
    assert!(v.log().contains("an obstacle appears in front of the cart"), "the obstacle appeared:\n{}", v.log());
    assert_senses_ran(&s);
    let (log, _) = v.stop();
    assert!(!log.contains("touches an obstacle"), "contact:\n{log}");
}

/// An independent consumer (`scripts/examples/read_cloud.py`, iceoryx2's Python bindings)
/// reads two of the running vehicle's point clouds: consecutive, a revolution long, stamped
/// on the host's monotonic clock, holding the wall's returns.
fn assert_clouds_published(v: &Vehicle) {
    let out = Command::new(python())
        .arg(support::root().join("scripts/examples/read_cloud.py"))
        .args(["--service", &format!("{}/lidar/points", v.prefix), "--count", "2", "--timeout-s", "30"])
        .output()
        .expect("running read_cloud.py");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "read_cloud.py: {}\n{}", String::from_utf8_lossy(&out.stderr), text);
    let clouds: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(clouds.len(), 2, "{text}");
    assert!(clouds[1]["seq"].as_u64() > clouds[0]["seq"].as_u64(), "{text}");
    for c in &clouds {
        let ns = |k: &str| c[k].as_u64().unwrap() as f64;
        let span_ms = (ns("end_time_ns") - ns("start_time_ns")) / 1e6;
        assert!((50.0..=150.0).contains(&span_ms), "a revolution of {span_ms} ms: {c}");
        let age_s = (ns("received_ns") - ns("end_time_ns")) / 1e9;
        assert!((0.0..2.0).contains(&age_s), "received {age_s} s after its last firing: {c}");
        assert!(c["points"].as_u64().unwrap() > 1000, "{c}");
        // The wall (1.5 m high) rises above the ground band.
        assert!(c["above_0_3_m"].as_u64().unwrap() > 50, "{c}");
    }
}

/// The project's Python: `GLIDE_PYTHON`, else `.venv/bin/python`, able to import iceoryx2.
fn python() -> PathBuf {
    let python = std::env::var_os("GLIDE_PYTHON")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| support::root().join(".venv/bin/python"));
    let probe = Command::new(&python).args(["-c", "import iceoryx2"]).output();
    match probe {
        Ok(out) if out.status.success() => python,
        _ => panic!("{} cannot import iceoryx2: run scripts/setup (or set GLIDE_PYTHON)", python.display()),
    }
}

#[test]
fn the_python_pose_publisher_drives_the_shm_pose_input() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let python = python();
    // No NMEA: the pose comes from the pose service only (`engage = false`: the cart stays).
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("ugv.toml");
    let prefix = format!("glide/senses-shm-{}/ugv", std::process::id());
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n[shm]\nprefix = \"{prefix}\"\n\n\
             [pose_source]\nkind = \"shm\"\n\n[lidar]\nbind = \"127.0.0.1:0\"\n\n[live]\nsenses = \"packets\"\nengage = false\n",
            dir.path().join("run").display()
        ),
    )
    .unwrap();
    let log = dir.path().join("glide.log");
    let guard = run_simulated(&config, Some(&log), &[]);
    let mut v = Vehicle { dir, config, log, guard, started: Instant::now(), prefix: prefix.clone() };
    let s = v.until("the pose child waits for a pose", |s| alarm_text(s, "pose/quality").contains("no pose fix"));
    assert_eq!(s["panels"]["pose"]["source"], "shm");
    let mut publisher = Command::new(&python)
        .arg(support::root().join("scripts/examples/publish_pose.py"))
        .args(["--service", &format!("{prefix}/pose/samples"), "--x", "5", "--y", "10", "--heading-deg", "30"])
        .args(["--speed", "0", "--quality", "4", "--rate", "20", "--count", "2000"])
        .stdout(Stdio::null())
        .spawn()
        .expect("starting the example publisher");
    let s = v.until("the published pose allows motion", |s| {
        alarm(s, "pose/quality").is_none() && s["panels"]["pose"]["motion"] == "allowed"
    });
    let pose = &s["panels"]["pose"];
    assert!((f(&pose["x"]) - 5.0).abs() < 1e-6 && (f(&pose["y"]) - 10.0).abs() < 1e-6, "{pose}");
    assert!((f(&pose["heading_rad"]) - 30f64.to_radians()).abs() < 1e-6, "{pose}");
    assert!(counter(&s, "ugv/pose", "fixes") >= 20);
    // The publisher stops: the pose goes stale and the gate holds again.
    let _ = publisher.kill();
    let _ = publisher.wait();
    let s = v.until("a stale pose holds", |s| alarm_text(s, "pose/quality").contains("old"));
    assert_eq!(s["panels"]["pose"]["motion"], "hold");
    let _ = v.stop();
}
