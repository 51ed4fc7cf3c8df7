//! What the end-to-end tests that drive a `glide run` process share. Each test binary uses
//! some of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Liveness deadline for the real processes: generous, never a speed assertion.
pub(crate) const DEADLINE: Duration = Duration::from_secs(90);

/// A free loopback port for a process to bind later (see `glide_runtime::ports`).
pub(crate) fn free_port() -> u16 {
    glide_runtime::ports::free_loopback_port().expect("a free loopback port")
}

/// The repository's root.
pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Kill the child if the test fails before it is stopped.
pub(crate) struct Guard(pub(crate) Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `glide status --json` of the vehicle of `config`, or `None` while it does not answer.
pub(crate) fn status(config: &Path) -> Option<serde_json::Value> {
    let out = Command::new(env!("CARGO_BIN_EXE_glide"))
        .args(["status", "--json", "--config", config.to_str().unwrap()])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    serde_json::from_slice(&out.stdout).ok()
}

/// Start `glide run --simulate --config CONFIG` with `env` added to its environment, its
/// log (stderr) going to `log` when given.
pub(crate) fn run_simulated(config: &Path, log: Option<&Path>, env: &[(&str, &Path)]) -> Guard {
    run_glide(&["run", "--simulate"], config, log, env)
}

/// Start `glide run --config CONFIG` on the real interfaces it names.
pub(crate) fn run_live(config: &Path, log: Option<&Path>) -> Guard {
    run_glide(&["run"], config, log, &[])
}

fn run_glide(args: &[&str], config: &Path, log: Option<&Path>, env: &[(&str, &Path)]) -> Guard {
    let stderr = match log {
        Some(path) => Stdio::from(std::fs::File::create(path).unwrap()),
        None => Stdio::null(),
    };
    // The vehicle's state (the link's outbox, the flight recordings) under the test's own
    // folder, not the user's.
    let state = config.parent().unwrap_or(Path::new(".")).join("state");
    let child = Command::new(env!("CARGO_BIN_EXE_glide"))
        .args(args)
        .args(["--config", config.to_str().unwrap()])
        .env("XDG_STATE_HOME", state)
        .env_remove("STATE_DIRECTORY")
        .envs(env.iter().copied())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap();
    Guard(Some(child))
}

/// `glide status --json` of `config`'s vehicle once `pred` holds, within [`DEADLINE`].
pub(crate) fn until(config: &Path, what: &str, pred: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let end = Instant::now() + DEADLINE;
    loop {
        if let Some(s) = status(config) {
            if pred(&s) {
                return s;
            }
        }
        assert!(Instant::now() < end, "{what}: not within {DEADLINE:?}: {:?}", status(config));
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The actor at `path` in a status document.
pub(crate) fn actor<'a>(s: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    s["actors"].as_array().unwrap().iter().find(|a| a["path"] == path).unwrap_or_else(|| panic!("{path} in {s}"))
}

/// Counter `name` of the actor at `path` (0 while the actor has not counted it).
pub(crate) fn counter(s: &serde_json::Value, path: &str, name: &str) -> u64 {
    actor(s, path)["counters"][name].as_u64().unwrap_or(0)
}

/// SIGTERM the vehicle and wait for it to exit cleanly, within [`DEADLINE`].
pub(crate) fn stop(mut guard: Guard) {
    let mut child = guard.0.take().unwrap();
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let end = Instant::now() + DEADLINE;
    loop {
        if let Some(code) = child.try_wait().unwrap() {
            assert!(code.success(), "glide run exited with {code}");
            return;
        }
        assert!(Instant::now() < end, "glide run did not stop");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The distance the live world's judge logged when the vehicle's centre reached the victim.
pub(crate) fn driven_m(log: &str) -> f64 {
    let line = log.lines().find(|l| l.contains("reached a victim")).unwrap_or_else(|| panic!("no arrival:\n{log}"));
    // The human log format may colour field names: drop the ANSI escapes first.
    let mut plain = String::new();
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' {
            chars.by_ref().find(|c| c.is_ascii_alphabetic());
        } else {
            plain.push(c);
        }
    }
    let value = plain.split("driven_m=").nth(1).and_then(|v| v.split_whitespace().next());
    value.and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("no driven_m in {plain}"))
}
