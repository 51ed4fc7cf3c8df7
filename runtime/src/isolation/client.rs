//! The parent's end of one isolated child: the process, its two services, and the calls.
//!
//! Any actor shell can own one: [`super::ProcessChildActor`] does (bytes in, bytes out),
//! and so does an actor crate whose core runs in the child while its mailbox stays in the
//! supervisor (the planner). The shell starts a client in `pre_start`, calls it from its
//! handlers, fails when a call fails or the process exits (the `on_exit` callback, run once
//! by the watcher, is how it learns of an exit between calls), and stops it in `post_stop`.

use std::time::Duration;

use tokio::sync::watch;

use super::config::{service_names, IsolationConfig};
use super::envelope::{EnvelopeHeader, EnvelopeKind};
use super::error::{CallFailure, SpawnError};
use super::process::{ChildCommand, ExitReport, ProcessChild};
use crate::shm::{AsyncSliceSubscriber, ShmNode, SlicePublisher, SliceSubscriber};
use crate::supervisor::OsPid;

/// Everything one incarnation needs to start its process.
#[derive(Debug, Clone)]
pub struct ProcessChildArgs {
    /// The child's name (also its service names' part).
    pub name: String,
    /// The vehicle's service prefix.
    pub prefix: String,
    /// What to execute.
    pub command: ChildCommand,
    /// Channel sizes and deadlines.
    pub config: IsolationConfig,
}

/// A started child process and the channel to it.
pub struct IsolatedClient {
    process: ProcessChild,
    requests: SlicePublisher<EnvelopeHeader>,
    replies: AsyncSliceSubscriber<EnvelopeHeader>,
    seq: u64,
    args: ProcessChildArgs,
    os_pid: Option<OsPid>,
    /// Set by the watcher when the process ends, so a call in flight returns at once.
    exit: watch::Receiver<Option<ExitReport>>,
}

impl std::fmt::Debug for IsolatedClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("IsolatedClient").field("child", &self.args.name).field("pid", &self.pid()).finish()
    }
}

/// Dropping the client (its actor killed without `post_stop`) kills the process too.
impl Drop for IsolatedClient {
    fn drop(&mut self) {
        if let Some(slot) = &self.os_pid {
            slot.clear(self.pid());
        }
    }
}

impl IsolatedClient {
    /// Open the parent's ports, spawn the process and wait for its `Ready` (within
    /// `start_timeout_ms`). `on_exit` runs once when the process ends, however it ends
    /// (also after [`IsolatedClient::stop`]); `os_pid`, when given, shows the process id in
    /// `glide status` while it runs.
    pub async fn start(
        args: ProcessChildArgs,
        os_pid: Option<OsPid>,
        on_exit: impl FnOnce(ExitReport) + Send + 'static,
    ) -> Result<Self, SpawnError> {
        let name = args.name.clone();
        // Opening the node also removes what a killed predecessor left behind.
        let node = ShmNode::open(&format!("glide-parent-{name}"), Duration::from_millis(500))?;
        let (req_name, rep_name) = service_names(&args.prefix, &name);
        let channel = |source| SpawnError::Channel { child: name.clone(), source };
        let requests = SlicePublisher::<EnvelopeHeader>::create(&node, &req_name, &args.config.service(&req_name))
            .map_err(channel)?;
        let replies = SliceSubscriber::<EnvelopeHeader>::create(&node, &rep_name, &args.config.service(&rep_name))
            .map_err(channel)?;
        let replies = replies.into_async().map_err(|e| SpawnError::NotReady {
            child: name.clone(),
            reason: format!("registering with tokio: {e}"),
        })?;
        // Ports first, then the process: its `Ready` must find our subscriber.
        let mut process = ProcessChild::spawn(&args.command, &name, &args.prefix).map_err(|source| {
            SpawnError::Exec { child: name.clone(), program: args.command.program.display().to_string(), source }
        })?;
        let mut exited = process.take_exit().expect("fresh process");
        let ready = tokio::select! {
            r = replies.receive(args.config.start_timeout()) => r.map_err(|e| e.to_string()),
            report = &mut exited => Err(match report {
                Ok(r) => format!("it {r} before reporting ready"),
                Err(_) => "its watcher vanished".to_string(),
            }),
        };
        match ready {
            Ok(r) if r.header().kind() == Some(EnvelopeKind::Ready) => {}
            Ok(r) => {
                return Err(SpawnError::NotReady { child: name, reason: format!("first message was {:?}", r.header()) })
            }
            Err(reason) => return Err(SpawnError::NotReady { child: name, reason }),
        }
        tracing::info!(child = %name, pid = process.pid(), "isolated child started");
        if let Some(slot) = &os_pid {
            slot.set(process.pid());
        }
        let (exit_tx, exit) = watch::channel(None);
        tokio::spawn(async move {
            if let Ok(report) = exited.await {
                let _ = exit_tx.send(Some(report));
                on_exit(report);
            }
        });
        Ok(Self { process, requests, replies, seq: 0, args, os_pid, exit })
    }

    /// The child's process id.
    pub fn pid(&self) -> u32 {
        self.process.pid()
    }

    /// The child's name.
    pub fn name(&self) -> &str {
        &self.args.name
    }

    /// How the process ended, once it has.
    pub fn exited(&self) -> Option<ExitReport> {
        *self.exit.borrow()
    }

    /// Send `request` and wait (within `call_timeout_ms`) for its reply. A timeout or the
    /// process's exit is for the shell to treat as its own failure.
    pub async fn call(&mut self, request: &[u8]) -> Result<Vec<u8>, CallFailure> {
        self.call_within(request, self.args.config.call_timeout()).await
    }

    /// [`IsolatedClient::call`] with its own deadline, for a request known to take longer
    /// (loading a model) or to wait for data (the next camera frame).
    pub async fn call_within(&mut self, request: &[u8], timeout: Duration) -> Result<Vec<u8>, CallFailure> {
        if let Some(report) = self.exited() {
            return Err(CallFailure::Exited(report.to_string()));
        }
        self.seq += 1;
        let seq = self.seq;
        self.requests.publish_copy(EnvelopeHeader::new(EnvelopeKind::Request, seq, request.len()), request)?;
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            let reply = tokio::select! {
                r = self.replies.receive(left) => r?,
                report = self.exit.wait_for(Option::is_some) => {
                    let report = report.ok().and_then(|r| *r);
                    return Err(CallFailure::Exited(report.map_or("ended".into(), |r| r.to_string())));
                }
            };
            let h = *reply.header();
            // Replies to earlier, timed-out requests of this incarnation are stale.
            if h.seq != seq {
                continue;
            }
            return match h.kind() {
                Some(EnvelopeKind::Reply) => Ok(reply.payload().to_vec()),
                Some(EnvelopeKind::Failed) => Err(CallFailure::Actor(String::from_utf8_lossy(reply.payload()).into())),
                _ => continue,
            };
        }
    }

    /// SIGKILL the process and wait (within `stop_timeout_ms`) until it is reaped. The
    /// child keeps no state worth a graceful stop: what it hosts restarts from scratch.
    pub async fn stop(&mut self) {
        let timeout = Duration::from_millis(self.args.config.stop_timeout_ms);
        let _ = self.process.kill(timeout).await;
        let pid = self.pid();
        let reaped = match tokio::time::timeout(timeout, self.exit.wait_for(Option::is_some)).await {
            Ok(Ok(report)) => Some(report.map_or(String::from("ended"), |r| r.to_string())),
            _ => None,
        };
        match reaped {
            Some(report) => tracing::info!(child = %self.args.name, pid, %report, "isolated child stopped"),
            None => tracing::warn!(child = %self.args.name, pid, "isolated child not reaped in time"),
        }
    }
}
