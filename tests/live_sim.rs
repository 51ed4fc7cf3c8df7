//! A live simulated mission end to end: `glide run --simulate` on a world with one wall
//! between the start and the victim. The whole supervised UGV tree (drive-by-wire on the
//! simulated PACMOD, mapping from the simulated LiDAR, planner, ordering, tracking, ...)
//! must drive around the wall to the victim in real time, report it in `glide status`,
//! never touch the wall, and stop cleanly on SIGTERM: with the planner in its own process
//! SIGKILLed mid-mission, and (opt-in, see below) with the paper's 10 m window, where only
//! the recovery gets it out. The same mission with every process whole, against the
//! lock-step one, is in tests/live_senses.rs. The vehicle's flight recording of the mission
//! then replays through the cores to the live cores' outputs, the planner's restart
//! included.

use std::process::Command;
use std::sync::Mutex;
use std::time::{Duration, Instant};

mod support;
use support::{run_simulated, status};

/// The live missions run in real time: one at a time, so that two simulated vehicles and
/// their control loops do not share the two cores of a CI machine.
static ONE_MISSION_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Liveness deadline for the real-time mission (about 25 s of driving on an idle machine):
/// generous for a shared 2-core machine, never a speed assertion.
const DEADLINE: Duration = Duration::from_secs(180);

/// One wall across the line from the start to the victim (`config/worlds/one-wall.toml`).
const WORLD: &str = include_str!("../config/worlds/one-wall.toml");

fn victim_reached(s: &serde_json::Value) -> bool {
    s["alarms"].as_array().is_some_and(|a| a.iter().any(|a| a["key"] == "mission/victim-reached"))
}

fn actor<'a>(s: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    let actors = s["actors"].as_array().unwrap();
    actors.iter().find(|a| a["path"] == format!("ugv/{name}")).unwrap_or_else(|| panic!("{name} listed"))
}

fn read(log: &std::path::Path) -> String {
    std::fs::read_to_string(log).unwrap_or_default()
}

/// Run the mission with a LiDAR window of `lidar_window_m`; return its log. With
/// `isolate_planner`, the planner runs in its own process, which is SIGKILLed once it has
/// planned: the supervisor must restart it, and the new process must plan the rest.
fn mission(lidar_window_m: f64, isolate_planner: bool) -> String {
    let _one_at_a_time = ONE_MISSION_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("world.toml");
    std::fs::write(&world, WORLD).unwrap();
    let config = dir.path().join("ugv.toml");
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n\n[recorder]\ndir = \"{}\"\n\n[supervisor]\nruntime_dir = \"{}\"\n\n[supervisor.children.planner]\nisolation = \"{}\"\n\n[shm]\nprefix = \"glide/live-test-{}/ugv\"\n\n[lidar]\nwindow_side_m = {lidar_window_m:?}\n\n[live]\nworld = \"{}\"\n",
            dir.path().join("recordings").display(),
            dir.path().join("run").display(),
            if isolate_planner { "process" } else { "in_process" },
            std::process::id(),
            world.display()
        ),
    )
    .unwrap();
    let log = dir.path().join("glide.log");
    let mut guard = run_simulated(&config, Some(&log), &[]);
    let pid = guard.0.as_ref().unwrap().id().to_string();

    let end = Instant::now() + DEADLINE;
    let alive = |guard: &mut support::Guard| {
        assert!(guard.0.as_mut().unwrap().try_wait().unwrap().is_none(), "glide run exited early:\n{}", read(&log));
        assert!(Instant::now() < end, "mission not done within {DEADLINE:?}:\n{}", read(&log));
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut killed = None;
    if isolate_planner {
        // The first process has planned: SIGKILL it.
        let first = loop {
            if read(&log).matches("new plan").count() >= 1 {
                if let Some(pid) = status(&config).and_then(|s| actor(&s, "planner")["os_pid"].as_u64()) {
                    break pid;
                }
            }
            alive(&mut guard);
        };
        assert!(Command::new("kill").args(["-KILL", &first.to_string()]).status().unwrap().success());
        // Restarted in a new process, which plans again.
        loop {
            if let Some(s) = status(&config) {
                let p = actor(&s, "planner");
                let replaced = p["os_pid"].as_u64().is_some_and(|pid| pid != first);
                if p["restarts"] == 1 && replaced && read(&log).matches("new plan").count() >= 2 {
                    assert_eq!(p["kind"], "process");
                    let cause = p["last_failure"]["cause"].as_str().unwrap_or_default().to_string();
                    assert!(cause.contains("killed by SIGKILL"), "planner failure cause: {cause}");
                    break;
                }
            }
            alive(&mut guard);
        }
        killed = Some(first);
    }
    let s = loop {
        if let Some(s) = status(&config) {
            if victim_reached(&s) {
                break s;
            }
        }
        assert!(
            guard.0.as_mut().unwrap().try_wait().unwrap().is_none(),
            "glide run exited early:\n{}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        assert!(Instant::now() < end, "victim not reached within {DEADLINE:?}");
        std::thread::sleep(Duration::from_millis(250));
    };
    assert_eq!(s["mode"], "running");
    let actors = s["actors"].as_array().unwrap();
    for name in [
        "heartbeat",
        "drive-by-wire",
        "world",
        "mapping",
        "planner",
        "ordering",
        "scout-tasking",
        "tracking",
        "recovery",
        "emergency-brake",
        "inbox",
    ] {
        let a = actors.iter().find(|a| a["path"] == format!("ugv/{name}")).unwrap_or_else(|| panic!("{name} listed"));
        assert_eq!(a["state"], "running", "{name}");
        let restarts = if name == "planner" && killed.is_some() { 1 } else { 0 };
        assert_eq!(a["restarts"], restarts, "{name} restarted: {}", a["last_failure"]);
    }

    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let end = Instant::now() + Duration::from_secs(60);
    let code = loop {
        if let Some(c) = guard.0.as_mut().unwrap().try_wait().unwrap() {
            break c;
        }
        assert!(Instant::now() < end, "glide run did not exit after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    guard.0 = None;
    assert_eq!(code.code(), Some(0));
    let log = std::fs::read_to_string(&log).unwrap();
    assert!(log.contains("victim reached"), "no arrival logged");
    assert!(!log.contains("touches an obstacle"), "the vehicle touched the wall:\n{log}");
    let recording = replays_identically(&dir.path().join("recordings"), if killed.is_some() { 1 } else { 0 });
    records_the_actuators(&recording);
    log
}

/// The recording shows each drive command and every PACMOD frame, both ways, decoded.
fn records_the_actuators(path: &std::path::Path) {
    let r = glide_recorder::read::read_file(path).unwrap();
    let lines = |topic: &str| -> Vec<String> {
        r.messages_of(topic)
            .map(|m| {
                serde_json::from_slice::<serde_json::Value>(&m.data).unwrap()["message"].as_str().unwrap().to_owned()
            })
            .collect()
    };
    let commands = lines("/ugv/commands");
    assert!(commands.iter().any(|c| c.starts_with("speed ")), "drive commands recorded: {:?}", commands.first());
    let frames = lines("/ugv/pacmod");
    for (way, what) in [("tx", "SteeringCmd"), ("tx", "PedalCmd"), ("rx", "VehicleSpeedRpt")] {
        assert!(
            frames.iter().any(|f| f.starts_with(way) && f.contains(what)),
            "{way} {what} recorded on /ugv/pacmod: {:?}",
            &frames[..frames.len().min(5)]
        );
    }
}

/// The mission's flight recording (one file, returned) replays through the cores to the
/// outputs the live cores gave, bit for bit, with `restarts` cores started afresh on the way.
fn replays_identically(recordings: &std::path::Path, restarts: u32) -> std::path::PathBuf {
    let files: Vec<_> = std::fs::read_dir(recordings).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), 1, "one recording: {files:?}");
    let out = Command::new(env!("CARGO_BIN_EXE_glide")).arg("replay").arg(&files[0]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "replay of the live recording:\n{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("identical"), "{stdout}");
    let expected = match restarts {
        0 => "matched)".to_owned(),
        1 => "1 core restart)".to_owned(),
        n => format!("{n} core restarts)"),
    };
    assert!(stdout.contains(&expected), "{restarts} restarts replayed: {stdout}");
    files[0].clone()
}

#[test]
fn a_process_isolated_planner_is_sigkilled_restarted_and_plans_the_rest() {
    let log = mission(30.0, true);
    assert!(log.contains("isolated child ready"), "the child process logs to the supervisor's log:\n{log}");
}

/// Not in the default run: with the paper's 10 m window the real-time mission is the Local
/// baseline's situation, and like Local in the lock-step ablation it touches the wall in some
/// runs (4 of 5 passed when last tried on this 2-core machine). The no-path recovery itself
/// is tested deterministically (actors/recovery/tests/no_path.rs and the lock-step mission).
/// Run with `cargo test -p glide --test live_sim -- --ignored`.
#[test]
#[ignore = "real-time myopic mission: touches the wall in some runs, like the Local baseline"]
fn with_the_papers_10_m_lidar_the_no_path_recovery_gets_it_out() {
    // The wall shows up 5 m ahead, too late to turn: the planner finds no path, recovery
    // backs off straight (capped by the map clearance), and the replan goes around.
    let log = mission(10.0, false);
    assert!(log.contains("recovery done"), "the vehicle got there without the recovery:\n{log}");
}
