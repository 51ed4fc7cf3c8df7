//! What the end-to-end tests that drive a `glide run` process share.

use std::path::Path;
use std::process::{Child, Command, Stdio};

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
    let stderr = match log {
        Some(path) => Stdio::from(std::fs::File::create(path).unwrap()),
        None => Stdio::null(),
    };
    let child = Command::new(env!("CARGO_BIN_EXE_glide"))
        .args(["run", "--simulate", "--config", config.to_str().unwrap()])
        .envs(env.iter().copied())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap();
    Guard(Some(child))
}
