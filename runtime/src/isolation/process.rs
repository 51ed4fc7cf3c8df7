//! Spawning and watching one child process.

use std::ffi::OsString;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::time::Duration;

use tokio::sync::oneshot;

use super::config::{CHILD_NAME_ENV, CHILD_PREFIX_ENV};

/// What to execute for a child (the `glide` binary builds `glide __isolated-child --child
/// NAME --config FILE` for its own actors).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChildCommand {
    /// The executable.
    pub program: PathBuf,
    /// Its arguments.
    pub args: Vec<OsString>,
    /// Extra environment (the child's name and prefix are always added).
    pub env: Vec<(OsString, OsString)>,
}

/// How a child process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExitReport {
    /// The exit code, when it exited.
    pub code: Option<i32>,
    /// The signal that ended it (9 for SIGKILL, 11 for a segfault), when it was killed.
    pub signal: Option<i32>,
}

impl From<ExitStatus> for ExitReport {
    fn from(s: ExitStatus) -> Self {
        Self { code: s.code(), signal: s.signal() }
    }
}

impl std::fmt::Display for ExitReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.code, self.signal) {
            (_, Some(9)) => write!(f, "killed by SIGKILL"),
            (_, Some(11)) => write!(f, "crashed with SIGSEGV"),
            (_, Some(6)) => write!(f, "aborted (SIGABRT)"),
            (_, Some(sig)) => write!(f, "killed by signal {sig}"),
            (Some(code), None) => write!(f, "exited with code {code}"),
            (None, None) => write!(f, "ended"),
        }
    }
}

/// A running child process, reaped by a watcher task. Dropping it kills the process.
#[derive(Debug)]
pub struct ProcessChild {
    pid: u32,
    kill: Option<oneshot::Sender<()>>,
    exited: Option<oneshot::Receiver<ExitReport>>,
}

impl ProcessChild {
    /// Start `command` as child `name` of this process, with the service `prefix` in its
    /// environment. Must run inside tokio.
    pub fn spawn(command: &ChildCommand, name: &str, prefix: &str) -> std::io::Result<Self> {
        let mut child = tokio::process::Command::new(&command.program)
            .args(&command.args)
            .envs(command.env.iter().map(|(k, v)| (k, v)))
            .env(CHILD_NAME_ENV, name)
            .env(CHILD_PREFIX_ENV, prefix)
            .stdin(Stdio::null())
            .kill_on_drop(true)
            .spawn()?;
        let pid = child.id().unwrap_or(0);
        let (kill_tx, kill_rx) = oneshot::channel::<()>();
        let (exit_tx, exit_rx) = oneshot::channel();
        tokio::spawn(async move {
            let status = tokio::select! {
                status = child.wait() => status,
                _ = kill_rx => {
                    let _ = child.start_kill();
                    child.wait().await
                }
            };
            let report = match status {
                Ok(s) => ExitReport::from(s),
                Err(_) => ExitReport { code: None, signal: None },
            };
            let _ = exit_tx.send(report);
        });
        Ok(Self { pid, kill: Some(kill_tx), exited: Some(exit_rx) })
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.pid
    }

    /// The receiver of the exit report, taken once (by whoever watches for the exit).
    pub fn take_exit(&mut self) -> Option<oneshot::Receiver<ExitReport>> {
        self.exited.take()
    }

    /// SIGKILL the process (if still running) and wait up to `timeout` for it to be reaped.
    pub async fn kill(&mut self, timeout: Duration) -> Option<ExitReport> {
        if let Some(kill) = self.kill.take() {
            let _ = kill.send(());
        }
        match self.exited.take() {
            Some(rx) => tokio::time::timeout(timeout, rx).await.ok().and_then(Result::ok),
            None => None,
        }
    }
}

impl Drop for ProcessChild {
    fn drop(&mut self) {
        if let Some(kill) = self.kill.take() {
            let _ = kill.send(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_reports_name_the_cause() {
        assert_eq!(ExitReport { code: None, signal: Some(9) }.to_string(), "killed by SIGKILL");
        assert_eq!(ExitReport { code: None, signal: Some(11) }.to_string(), "crashed with SIGSEGV");
        assert_eq!(ExitReport { code: Some(3), signal: None }.to_string(), "exited with code 3");
    }

    #[tokio::test]
    async fn a_child_is_watched_and_killed() {
        let sleeper = ChildCommand { program: "sleep".into(), args: vec!["30".into()], env: Vec::new() };
        let mut child = ProcessChild::spawn(&sleeper, "sleeper", "glide/test").unwrap();
        assert!(child.pid() > 0);
        let report = child.kill(Duration::from_secs(30)).await.expect("reaped");
        assert_eq!(report.signal, Some(9));

        let quitter = ChildCommand { program: "sh".into(), args: vec!["-c".into(), "exit 4".into()], env: Vec::new() };
        let mut child = ProcessChild::spawn(&quitter, "quitter", "glide/test").unwrap();
        let exit = child.take_exit().unwrap();
        let report = tokio::time::timeout(Duration::from_secs(30), exit).await.unwrap().unwrap();
        assert_eq!(report.code, Some(4));
    }
}
