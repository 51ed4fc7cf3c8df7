//! `glide run --simulate` end to end: the real binary, its control socket, `glide kill`,
//! `glide status --json`, and a clean stop on SIGTERM.

use std::path::Path;
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

mod support;
use support::{run_simulated, status};

const GLIDE: &str = env!("CARGO_BIN_EXE_glide");
/// Liveness deadline for the real process: generous, never a speed assertion.
const DEADLINE: Duration = Duration::from_secs(60);

fn glide(args: &[&str]) -> Output {
    Command::new(GLIDE).args(args).output().expect("glide runs")
}

fn heartbeat(status: &serde_json::Value) -> serde_json::Value {
    status["actors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["path"] == "ugv/heartbeat")
        .cloned()
        .expect("heartbeat listed")
}

/// Ask until `pred` holds on the status, or the deadline passes.
fn until(config: &Path, pred: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let end = Instant::now() + DEADLINE;
    loop {
        if let Some(s) = status(config) {
            if pred(&s) {
                return s;
            }
        }
        assert!(Instant::now() < end, "condition not reached within {DEADLINE:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn wait_exit(child: &mut Child) -> std::process::ExitStatus {
    let end = Instant::now() + DEADLINE;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(Instant::now() < end, "glide run did not exit within {DEADLINE:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn kill_restarts_and_sigterm_stops_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let config = dir.path().join("ugv.toml");
    std::fs::write(
        &config,
        format!("[vehicle]\nname = \"ugv\"\n\n[supervisor]\nruntime_dir = \"{}\"\n", run_dir.display()),
    )
    .unwrap();
    let mut guard = run_simulated(&config, None, &[]);

    let s = until(&config, |s| heartbeat(s)["state"] == "running");
    assert_eq!(s["mode"], "running");
    assert_eq!(heartbeat(&s)["incarnation"], 1);
    assert_eq!(heartbeat(&s)["restarts"], 0);

    let out = glide(&["kill", "ugv/heartbeat", "--config", config.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = until(&config, |s| heartbeat(s)["incarnation"] == 2 && heartbeat(s)["state"] == "running");
    let hb = heartbeat(&s);
    assert_eq!(hb["restarts"], 1);
    assert!(hb["last_failure"]["cause"].as_str().unwrap().contains("fault injection"));

    // Unknown actors are refused with exit 1; a bad config is exit 2.
    assert_eq!(glide(&["kill", "nobody", "--config", config.to_str().unwrap()]).status.code(), Some(1));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[vehicle]\nname = \"ugv\"\n[supervisor]\nperiod_s = -1.0\n").unwrap();
    assert_eq!(glide(&["run", "--config", bad.to_str().unwrap()]).status.code(), Some(2));

    let pid = guard.0.as_ref().unwrap().id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let code = wait_exit(guard.0.as_mut().unwrap());
    guard.0 = None;
    assert_eq!(code.code(), Some(0));
    assert!(!run_dir.join("glide.ugv.sock").exists(), "socket removed on exit");
}

#[test]
fn safe_state_holds_the_process_until_an_operator_reset() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let config = dir.path().join("ugv.toml");
    // One restart per hour: the second fault escalates at the root.
    std::fs::write(
        &config,
        format!(
            "[vehicle]\nname = \"ugv\"\n\n[supervisor]\nruntime_dir = \"{}\"\nmax_restarts = 1\nperiod_s = 3600.0\nbackoff_initial_ms = 0\n",
            run_dir.display()
        ),
    )
    .unwrap();
    let log = dir.path().join("glide.log");
    let mut guard = run_simulated(&config, Some(&log), &[]);
    let cfg = config.to_str().unwrap();
    until(&config, |s| heartbeat(s)["state"] == "running");
    assert!(glide(&["kill", "heartbeat", "--config", cfg]).status.success());
    until(&config, |s| heartbeat(s)["incarnation"] == 2 && heartbeat(s)["state"] == "running");
    assert!(glide(&["kill", "heartbeat", "--config", cfg]).status.success());
    // The safe state is engaged first; each child reads `escalated` once all are stopped.
    until(&config, |s| s["mode"] == "safe_state" && heartbeat(s)["state"] == "escalated");

    // SIGTERM while held: the process logs its refusal and stays up.
    let pid = guard.0.as_ref().unwrap().id().to_string();
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let end = Instant::now() + DEADLINE;
    while !std::fs::read_to_string(&log).unwrap_or_default().contains("refusing to exit") {
        assert!(Instant::now() < end, "no refusal logged within {DEADLINE:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(guard.0.as_mut().unwrap().try_wait().unwrap().is_none(), "exited while the safe state was held");
    assert_eq!(status(&config).expect("still answering")["mode"], "safe_state");

    // The operator resets: the tree starts afresh; now SIGTERM stops it cleanly.
    let out = glide(&["reset", "--config", cfg]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = until(&config, |s| s["mode"] == "running" && heartbeat(s)["state"] == "running");
    assert_eq!(heartbeat(&s)["incarnation"], 3);
    assert!(Command::new("kill").args(["-TERM", &pid]).status().unwrap().success());
    let code = wait_exit(guard.0.as_mut().unwrap());
    guard.0 = None;
    assert_eq!(code.code(), Some(0));
}
