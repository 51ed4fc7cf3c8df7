//! The vehicle processes of a fleet run, kept as systemd keeps a vehicle's service: each is
//! `glide run` with its config and settings, its log appended to the run directory; one
//! that ends without being asked to is started again after a second, and counted.

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::process::{Child, Command};
use tokio::sync::watch;

use crate::fleet::plan::VehiclePlan;

/// How long after an unrequested exit a vehicle process is started again (systemd's
/// `RestartSec=1`).
const RESTART_AFTER: Duration = Duration::from_secs(1);
/// How long an orderly stop (SIGTERM) may take before the process is killed.
const STOP_TIMEOUT: Duration = Duration::from_secs(20);

/// What the keeper knows of one vehicle process.
#[derive(Debug, Clone, Default)]
pub(crate) struct ProcessState {
    /// The running process's id.
    pub(crate) pid: Option<u32>,
    /// Times it was started again after an exit nobody asked for.
    pub(crate) restarts: u32,
    /// How each of those exits ended (`exit status 1`, `signal 9`).
    pub(crate) exits: Vec<String>,
    /// How the final, requested stop ended.
    pub(crate) stopped: Option<String>,
}

/// One kept vehicle process.
#[derive(Clone)]
pub(crate) struct Kept {
    /// The vehicle's name.
    pub(crate) name: String,
    state: Arc<Mutex<ProcessState>>,
}

impl Kept {
    /// A snapshot of its state.
    pub(crate) fn state(&self) -> ProcessState {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Send `signal` to the running process (fault injection: SIGKILL). False when none runs.
    pub(crate) fn signal(&self, signal: i32) -> bool {
        match self.state().pid {
            // SAFETY: kill(2) with a pid this keeper started and has not yet reaped.
            Some(pid) => unsafe { libc::kill(pid as libc::pid_t, signal) == 0 },
            None => false,
        }
    }
}

/// The `glide run` command line of `plan` (this executable).
pub(crate) fn command_line(plan: &VehiclePlan) -> Vec<String> {
    let mut args: Vec<String> = crate::log_args();
    args.push("run".into());
    args.extend(["--config".into(), plan.config.display().to_string()]);
    for s in &plan.settings {
        args.extend(["--set".into(), s.clone()]);
    }
    args
}

/// Start `plan`'s process and keep it until `stop` turns true; then stop it with SIGTERM
/// (SIGKILL after [`STOP_TIMEOUT`]). The returned task ends once it has stopped.
pub(crate) fn keep(
    plan: &VehiclePlan,
    run_dir: &Path,
    stop: watch::Receiver<bool>,
) -> std::io::Result<(Kept, tokio::task::JoinHandle<()>)> {
    let exe = std::env::current_exe()?;
    let log = plan.log(run_dir);
    let kept = Kept { name: plan.name.clone(), state: Arc::default() };
    let args = command_line(plan);
    let k = kept.clone();
    let task = tokio::spawn(async move { run(k, exe, args, log, stop).await });
    Ok((kept, task))
}

async fn run(kept: Kept, exe: PathBuf, args: Vec<String>, log: PathBuf, mut stop: watch::Receiver<bool>) {
    loop {
        let mut child = match spawn(&exe, &args, &log) {
            Ok(c) => c,
            Err(e) => {
                tracing::error!(vehicle = %kept.name, error = %e, "cannot start the vehicle process");
                tokio::select! {
                    _ = tokio::time::sleep(RESTART_AFTER) => continue,
                    _ = stop.wait_for(|s| *s) => return,
                }
            }
        };
        kept.state.lock().unwrap_or_else(|p| p.into_inner()).pid = child.id();
        tracing::info!(vehicle = %kept.name, pid = child.id(), "vehicle process started");
        let ended = tokio::select! {
            status = child.wait() => Some(describe(status)),
            _ = stop.wait_for(|s| *s) => None,
        };
        let Some(how) = ended else {
            let how = terminate(&kept, &mut child).await;
            tracing::info!(vehicle = %kept.name, exit = %how, "vehicle process stopped");
            let mut st = kept.state.lock().unwrap_or_else(|p| p.into_inner());
            st.pid = None;
            st.stopped = Some(how);
            return;
        };
        tracing::warn!(vehicle = %kept.name, exit = %how, "vehicle process ended; starting it again");
        {
            let mut st = kept.state.lock().unwrap_or_else(|p| p.into_inner());
            st.pid = None;
            st.restarts += 1;
            st.exits.push(how);
        }
        tokio::select! {
            _ = tokio::time::sleep(RESTART_AFTER) => {}
            _ = stop.wait_for(|s| *s) => return,
        }
    }
}

fn spawn(exe: &Path, args: &[String], log: &Path) -> std::io::Result<Child> {
    let out = OpenOptions::new().create(true).append(true).open(log)?;
    Command::new(exe).args(args).stdin(Stdio::null()).stdout(out.try_clone()?).stderr(out).kill_on_drop(true).spawn()
}

/// SIGTERM, then SIGKILL if it does not end in time.
async fn terminate(kept: &Kept, child: &mut Child) -> String {
    kept.signal(libc::SIGTERM);
    match tokio::time::timeout(STOP_TIMEOUT, child.wait()).await {
        Ok(status) => describe(status),
        Err(_) => {
            tracing::error!(vehicle = %kept.name, "vehicle process did not stop within {STOP_TIMEOUT:?}; killing it");
            let _ = child.kill().await;
            format!("killed after {STOP_TIMEOUT:?}")
        }
    }
}

fn describe(status: std::io::Result<std::process::ExitStatus>) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status {
        Ok(s) => match (s.code(), s.signal()) {
            (Some(c), _) => format!("exit status {c}"),
            (None, Some(sig)) => format!("signal {sig}"),
            _ => "unknown".into(),
        },
        Err(e) => format!("wait failed: {e}"),
    }
}
