//! The generic parent side: an actor that owns a child process and forwards byte requests
//! to it (for hosted actors whose peers speak bytes; an actor crate with its own message
//! type owns an [`IsolatedClient`] in its shell instead, as the planner does).
//!
//! `pre_start` spawns the process and waits for its `Ready`; the process's exit (SIGKILL,
//! segfault, any exit) or a request left unanswered past its timeout fails the actor, so the
//! supervisor restarts it by its policy (a fresh process); `post_stop` kills the process.

use ractor::{Actor, ActorProcessingErr, ActorRef, RpcReplyPort};

use super::client::{IsolatedClient, ProcessChildArgs};
use super::config::IsolationConfig;
use super::error::CallFailure;
use super::process::{ChildCommand, ExitReport};
use crate::shm::ShmReceiveError;
use crate::supervisor::{ChildSpec, OsPid, RestartType};

/// Messages of a process-isolated child's handle.
pub enum IsolatedMsg {
    /// Forward `request` to the hosted actor; the reply (or why there is none) goes to `reply`.
    Call {
        /// The request bytes (the hosted actor's own encoding).
        request: Vec<u8>,
        /// Where the answer goes.
        reply: RpcReplyPort<Result<Vec<u8>, CallFailure>>,
    },
    /// The process ended (sent by the watcher; fails this incarnation).
    Exited(ExitReport),
}

/// The actor owning one child process.
#[derive(Debug, Clone, Copy, Default)]
pub struct ProcessChildActor;

/// The running incarnation: its client.
pub type ProcessChildState = IsolatedClient;

/// A failure of an isolated child as the supervisor logs it: which child, which process, what.
pub fn failure(client: &IsolatedClient, what: &str) -> ActorProcessingErr {
    format!("isolated child `{}` (pid {}) {what}", client.name(), client.pid()).into()
}

/// Whether a failed call means the child is gone or hung (the shell must fail too), and
/// how to say so; `None` for an error the hosted actor reported (the process carries on).
pub fn fatal(result: &CallFailure) -> Option<String> {
    match result {
        CallFailure::Receive(ShmReceiveError::Timeout { .. }) => Some("did not answer in time".to_string()),
        CallFailure::Exited(how) => Some(how.clone()),
        CallFailure::Actor(_) => None,
        other => Some(other.to_string()),
    }
}

impl Actor for ProcessChildActor {
    type Msg = IsolatedMsg;
    type State = ProcessChildState;
    type Arguments = (ProcessChildArgs, Option<OsPid>);

    async fn pre_start(
        &self,
        myself: ActorRef<IsolatedMsg>,
        (args, os_pid): Self::Arguments,
    ) -> Result<ProcessChildState, ActorProcessingErr> {
        // Fails the incarnation; ignored when it is already stopping.
        let on_exit = move |report| {
            let _ = myself.cast(IsolatedMsg::Exited(report));
        };
        Ok(IsolatedClient::start(args, os_pid, on_exit).await?)
    }

    async fn handle(
        &self,
        _myself: ActorRef<IsolatedMsg>,
        msg: IsolatedMsg,
        state: &mut ProcessChildState,
    ) -> Result<(), ActorProcessingErr> {
        match msg {
            IsolatedMsg::Call { request, reply } => {
                let result = state.call(&request).await;
                let failed = result.as_ref().err().and_then(fatal);
                let _ = reply.send(result);
                match failed {
                    Some(how) => Err(failure(state, &how)),
                    None => Ok(()),
                }
            }
            IsolatedMsg::Exited(report) => Err(failure(state, &report.to_string())),
        }
    }

    async fn post_stop(
        &self,
        _myself: ActorRef<IsolatedMsg>,
        state: &mut ProcessChildState,
    ) -> Result<(), ActorProcessingErr> {
        state.stop().await;
        Ok(())
    }
}

/// The [`ChildSpec`] of a process-isolated child `name`: restart type, intensity and backoff
/// apply as for any child; `glide status` shows it as `process`, with its pid. Peers reach it
/// with `Handle<IsolatedMsg>::call(|reply| IsolatedMsg::Call { request, reply }, timeout)`.
pub fn process_child(
    name: &str,
    restart: RestartType,
    prefix: &str,
    command: ChildCommand,
    config: IsolationConfig,
) -> ChildSpec {
    let args = ProcessChildArgs { name: name.to_owned(), prefix: prefix.to_owned(), command, config };
    ChildSpec::new(name, restart, move |ctx| Ok((ProcessChildActor, (args.clone(), Some(ctx.os_pid()))))).as_process()
}
