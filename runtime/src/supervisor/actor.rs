//! The supervisor actor: starts its children in order, applies the restart strategy when
//! one ends, escalates when a child exceeds its restart intensity, stops them in reverse.
//!
//! ractor delivers a child's end as a supervision event (`ActorFailed` for an error or a
//! caught panic, `ActorTerminated` for a stop or a kill) to the actor it is linked to; a
//! failed `pre_start` (error or panic) only fails the spawn, so start failures are handled
//! here as failures of the child too. The initial ordered start runs inside `pre_start`,
//! waiting out backoffs inline, so a supervisor has started all its children (or given up)
//! before its parent starts the next sibling, as in OTP.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ractor::{Actor, ActorCell, ActorProcessingErr, ActorRef, RpcReplyPort, SupervisionEvent};

use super::handle::Counters;
use super::registry::{Entry, Registry};
use super::restart::{Backoff, RestartIntensity, RestartLog, RestartType, Strategy};
use super::safe_state::{OperatorReset, SafeState};
use super::spec::{BoxFuture, ChildContext, StartError, Starter};
use super::status::{ChildState, Failure};
use super::tree::{TreeEvent, TreeMode, TreeView};
use super::wrapper::Supervised;

/// One child as the supervisor runs it: the spec with defaults resolved.
pub(crate) struct PlannedChild {
    pub(crate) path: String,
    pub(crate) restart: RestartType,
    pub(crate) intensity: RestartIntensity,
    pub(crate) backoff: Backoff,
    pub(crate) shutdown_timeout: Duration,
    /// Not stopped by the root's safe state (see `ChildSpec::runs_through_safe_state`).
    pub(crate) through_safe_state: bool,
    pub(crate) entry: Entry,
    pub(crate) starter: Arc<dyn Starter>,
}

/// A supervisor with its children resolved and entered in the registry.
pub(crate) struct SupervisorPlan {
    pub(crate) path: String,
    pub(crate) strategy: Strategy,
    pub(crate) children: Vec<PlannedChild>,
}

/// Why a graceful stop of the tree was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShutdownError {
    /// The safe state is held: the vehicle may be moving, an operator must reset first.
    #[error("the safe state is held: reset it (`glide reset`) before stopping")]
    SafeStateHeld,
    /// The tree is not running.
    #[error("the tree is not running")]
    NotRunning,
}

/// Why an operator hold was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum HoldError {
    /// The tree has no safe state to engage.
    #[error("this tree has no safe state")]
    NoSafeState,
    /// The tree is not running.
    #[error("the tree is not running")]
    NotRunning,
}

/// Why an operator reset was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResetError {
    /// Nothing to reset: the safe state is not held.
    #[error("the safe state is not held")]
    NotHeld,
    /// The tree is not running.
    #[error("the tree is not running")]
    NotRunning,
}

pub(crate) enum Request {
    /// A backoff delay elapsed.
    StartPending {
        epoch: u64,
    },
    Shutdown(RpcReplyPort<Result<(), ShutdownError>>),
    Reset(RpcReplyPort<Result<(), ResetError>>),
    /// The operator's hold: engage the safe state now.
    Hold(RpcReplyPort<Result<(), HoldError>>),
    /// Liveness probe (the systemd watchdog): answered from the mailbox, in turn.
    Ping(RpcReplyPort<()>),
}

/// The message type of a supervisor (opaque: use [`super::SupervisionTree`]'s methods).
pub struct SupervisorMsg(pub(crate) Request);

pub(crate) struct SupervisorArgs {
    pub(crate) plan: Arc<SupervisorPlan>,
    pub(crate) tree: TreeView,
    /// The root's safe-state hook; `None` for nested supervisors, which escalate instead.
    pub(crate) safe_state: Option<Arc<dyn SafeState>>,
}

pub(crate) struct SupervisorActor;

/// The restart intensity of a child was exceeded.
#[derive(Debug)]
pub(crate) struct Escalation {
    pub(crate) child: String,
    pub(crate) cause: String,
}

impl std::fmt::Display for Escalation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "restart intensity of `{}` exceeded (last cause: {})", self.child, self.cause)
    }
}

impl std::error::Error for Escalation {}

struct Holding {
    reset: OperatorReset,
    thread: Option<std::thread::JoinHandle<()>>,
    /// Engaged by the operator (`glide hold`), not by a failure: the process may stop
    /// while it holds.
    by_operator: bool,
}

pub(crate) struct SupState {
    plan: Arc<SupervisorPlan>,
    tree: TreeView,
    safe_state: Option<Arc<dyn SafeState>>,
    cells: Vec<Option<ActorCell>>,
    logs: Vec<RestartLog>,
    pending: BTreeSet<usize>,
    epoch: u64,
    holding: Option<Holding>,
    stopping: bool,
}

fn now() -> Instant {
    // tokio's clock, so tests with a paused clock control the restart window.
    tokio::time::Instant::now().into_std()
}

impl SupState {
    fn child(&self, i: usize) -> &PlannedChild {
        &self.plan.children[i]
    }

    fn index_of(&self, cell: &ActorCell) -> Option<usize> {
        let id = cell.get_id();
        self.cells.iter().position(|c| c.as_ref().is_some_and(|c| c.get_id() == id))
    }

    /// Record a wanted restart of child `i`: the backoff to wait, or the escalation.
    fn admit_restart(&mut self, i: usize, cause: &str) -> Result<Duration, Escalation> {
        let t = now();
        if !self.logs[i].admit(t) {
            return Err(Escalation { child: self.child(i).path.clone(), cause: cause.to_string() });
        }
        let attempt = self.logs[i].recent(t) as u32;
        Ok(self.child(i).backoff.delay(attempt))
    }

    fn arm(&mut self, myself: &ActorRef<SupervisorMsg>, delay: Duration) {
        self.epoch += 1;
        let epoch = self.epoch;
        myself.send_after(delay, move || SupervisorMsg(Request::StartPending { epoch }));
    }

    /// Start the pending children in order. `inline`: wait out backoffs here (initial
    /// start); otherwise arm a timer and return.
    async fn start_pending(&mut self, myself: &ActorRef<SupervisorMsg>, inline: bool) -> Result<(), Escalation> {
        while let Some(&i) = self.pending.iter().next() {
            let c = &self.plan.children[i];
            let incarnation = {
                let mut r = c.entry.record();
                r.state = ChildState::Starting;
                r.incarnation + 1
            };
            // A stale incarnation may be attached (killed together with a nested supervisor).
            c.entry.control.detach();
            let ctx = ChildContext { path: c.path.clone(), incarnation, tree: self.tree.clone() };
            match c.starter.start(ctx, &c.entry, myself.get_cell()).await {
                Ok(cell) => {
                    self.cells[i] = Some(cell);
                    self.pending.remove(&i);
                    let restarts = {
                        let mut r = c.entry.record();
                        r.state = ChildState::Running;
                        r.incarnation = incarnation;
                        r.running_since = Some(Instant::now());
                        r.fault_injected = false;
                        r.restarts
                    };
                    tracing::info!(actor = %c.path, incarnation, restarts, "actor started");
                    self.tree.emit(TreeEvent::Started { path: c.path.clone(), incarnation });
                }
                Err(e) => {
                    let cause = format!("start failed: {e}");
                    let restarts = {
                        let mut r = c.entry.record();
                        r.last_failure = Some(Failure::now(&cause));
                        r.restarts
                    };
                    tracing::warn!(actor = %c.path, cause = %cause, restarts, "actor failed to start");
                    self.tree.emit(TreeEvent::Failed { path: c.path.clone(), cause: cause.clone(), restarts });
                    if !c.restart.restarts(true) {
                        self.pending.remove(&i);
                        c.entry.control.close();
                        c.entry.record().state = ChildState::Stopped;
                        continue;
                    }
                    let delay = self.admit_restart(i, &cause)?;
                    let c = &self.plan.children[i];
                    {
                        let mut r = c.entry.record();
                        r.restarts += 1;
                        r.state = ChildState::Restarting;
                    }
                    tracing::info!(actor = %c.path, restarts = restarts + 1, backoff_ms = delay.as_millis() as u64, "restarting actor");
                    if delay.is_zero() {
                        continue;
                    }
                    if inline {
                        tokio::time::sleep(delay).await;
                        continue;
                    }
                    self.arm(myself, delay);
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// Stop child `i` gracefully within its shutdown timeout, else kill it.
    async fn stop_child(&mut self, i: usize, cell: ActorCell, reason: &str) {
        let c = &self.plan.children[i];
        let timeout = c.shutdown_timeout;
        if cell.stop_and_wait(Some(reason.to_string()), Some(timeout)).await.is_err() {
            tracing::warn!(actor = %c.path, timeout_ms = timeout.as_millis() as u64, "actor did not stop in time: killed");
            let _ = cell.kill_and_wait(Some(Duration::from_secs(1))).await;
        }
        let lost = c.entry.control.detach();
        let mut r = c.entry.record();
        r.running_since = None;
        r.state = ChildState::Stopped;
        drop(r);
        tracing::info!(actor = %c.path, reason, lost, "actor stopped");
    }

    /// Stop every running child, last started first.
    async fn stop_all(&mut self, reason: &str) {
        for i in (0..self.cells.len()).rev() {
            if let Some(cell) = self.cells[i].take() {
                self.stop_child(i, cell, reason).await;
            }
        }
        self.pending.clear();
    }

    /// Child `i` keeps running while this supervisor's safe state holds: only the root has
    /// one, so a nested supervisor's children all stop with it.
    fn runs_through_safe_state(&self, i: usize) -> bool {
        self.safe_state.is_some() && self.child(i).through_safe_state
    }

    /// The safe state holds: stop every running child but those that run through it, last
    /// started first, and refuse messages to the stopped ones (the registry's handles of
    /// nested children included).
    async fn stop_for_safe_state(&mut self, reason: &str) {
        for i in (0..self.cells.len()).rev() {
            if self.runs_through_safe_state(i) {
                if self.cells[i].is_some() {
                    tracing::info!(actor = %self.child(i).path, reason, "actor runs through the safe state");
                }
                continue;
            }
            if let Some(cell) = self.cells[i].take() {
                self.stop_child(i, cell, reason).await;
            }
        }
        self.pending.clear();
        for i in 0..self.plan.children.len() {
            if !(self.runs_through_safe_state(i) && self.cells[i].is_some()) {
                self.child(i).entry.record().state = ChildState::Escalated;
            }
        }
        // A stop detaches a handle (to buffer for a restart): closed again, so nothing sent
        // while the safe state holds reaches the tree restarted after the reset.
        self.close_for_safe_state();
    }

    /// The paths of the running children that run through the safe state.
    fn through_safe_state_paths(&self) -> Vec<String> {
        (0..self.plan.children.len())
            .filter(|&i| self.runs_through_safe_state(i) && self.cells[i].is_some())
            .map(|i| self.child(i).path.clone())
            .collect()
    }

    /// Refuse messages to every child but the running ones that run through the safe state.
    fn close_for_safe_state(&self) {
        let keep = self.through_safe_state_paths();
        let keep: Vec<&str> = keep.iter().map(String::as_str).collect();
        self.tree.registry().close_all_but(&keep);
    }

    /// Child `i` ended (`failed` or not) with `cause`.
    async fn on_exit(
        &mut self,
        myself: &ActorRef<SupervisorMsg>,
        i: usize,
        failed: bool,
        cause: String,
    ) -> Result<(), Escalation> {
        self.cells[i] = None;
        let c = &self.plan.children[i];
        let lost = c.entry.control.detach();
        let (restarts, incarnation) = {
            let mut r = c.entry.record();
            r.fault_injected = false;
            r.running_since = None;
            if failed {
                r.last_failure = Some(Failure::now(&cause));
            }
            (r.restarts, r.incarnation)
        };
        if failed {
            tracing::warn!(actor = %c.path, cause = %cause, lost, restarts, incarnation, "actor failed");
            self.tree.emit(TreeEvent::Failed { path: c.path.clone(), cause: cause.clone(), restarts });
        } else {
            tracing::info!(actor = %c.path, cause = %cause, lost, "actor ended");
        }
        if self.stopping || self.holding.is_some() || !c.restart.restarts(failed) {
            c.entry.control.close();
            c.entry.record().state = ChildState::Stopped;
            self.tree.emit(TreeEvent::Stopped { path: c.path.clone() });
            return Ok(());
        }
        let delay = self.admit_restart(i, &cause)?;
        let set = self.plan.strategy.restart_set(i, self.plan.children.len());
        // Only children that are alive or about to start go with it.
        let members: Vec<usize> =
            set.clone().filter(|&j| j == i || self.cells[j].is_some() || self.pending.contains(&j)).collect();
        for &j in members.iter().rev() {
            if j != i {
                if let Some(cell) = self.cells[j].take() {
                    self.stop_child(j, cell, "restart: a sibling failed").await;
                }
            }
        }
        for &j in &members {
            let c = &self.plan.children[j];
            if j != i && c.restart == RestartType::Temporary {
                c.entry.control.close();
                self.pending.remove(&j);
                continue;
            }
            let restarts = {
                let mut r = c.entry.record();
                r.restarts += 1;
                r.state = ChildState::Restarting;
                r.restarts
            };
            tracing::info!(actor = %c.path, restarts, backoff_ms = delay.as_millis() as u64, cause = %cause, "restarting actor");
            self.pending.insert(j);
        }
        if delay.is_zero() {
            self.start_pending(myself, false).await
        } else {
            self.arm(myself, delay);
            Ok(())
        }
    }

    /// The intensity was exceeded: stop everything; at the root, engage the safe state.
    async fn escalate(&mut self, esc: &Escalation) -> Result<(), ActorProcessingErr> {
        tracing::error!(supervisor = %self.plan.path, actor = %esc.child, cause = %esc.cause, "restart intensity exceeded: escalating");
        let hook = self.safe_state.clone();
        if let Some(hook) = hook.clone() {
            // The safe state first, the stops after: stopping every actor within its
            // shutdown timeout can take seconds, and PACMOD reverts to manual (no brake)
            // after ~100 ms without commands. Actuator actors still alive meanwhile see
            // `TreeMode::SafeState` and stand down; the registry refuses new messages, so
            // nothing queued now reaches the tree restarted after the reset. What stands in
            // for the physical world (simulated) runs on.
            self.close_for_safe_state();
            self.engage(hook, esc);
            self.stop_for_safe_state("escalation").await;
        } else {
            self.stop_all("escalation").await;
            for c in &self.plan.children {
                c.entry.record().state = ChildState::Escalated;
            }
        }
        self.tree.emit(TreeEvent::Escalated { supervisor: self.plan.path.clone(), cause: esc.to_string() });
        match hook {
            None => Err(Box::new(Escalation { child: esc.child.clone(), cause: esc.cause.clone() })),
            Some(_) => Ok(()),
        }
    }

    fn engage(&mut self, hook: Arc<dyn SafeState>, esc: &Escalation) {
        let reset = OperatorReset::new();
        let r2 = reset.clone();
        let name = hook.name().to_string();
        tracing::error!(tree = %self.plan.path, hook = %name, cause = %esc, "engaging the safe state; held until an operator reset");
        let thread = std::thread::Builder::new()
            .name("glide-safe-state".into())
            .spawn(move || {
                if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| hook.hold(&r2))) {
                    let _ = p;
                    tracing::error!("the safe-state hook panicked; the tree stays in safe state until reset");
                    r2.wait();
                }
            })
            .map_err(|e| tracing::error!(error = %e, "cannot spawn the safe-state thread"))
            .ok();
        self.holding = Some(Holding { reset, thread, by_operator: false });
        self.tree.set_mode(TreeMode::SafeState);
        self.tree.emit(TreeEvent::SafeStateEngaged { hook: name });
    }

    /// The operator's hold: the safe state engaged first, then every child stopped (but
    /// those that run through it), as an escalation does; held until a reset, but the
    /// process may stop while it holds (the operator chose to stop the vehicle, and its own
    /// failsafe takes over at exit).
    async fn hold(&mut self) -> Result<(), HoldError> {
        if self.holding.is_some() {
            return Ok(());
        }
        let hook = self.safe_state.clone().ok_or(HoldError::NoSafeState)?;
        tracing::warn!(tree = %self.plan.path, "operator hold");
        self.close_for_safe_state();
        self.engage(hook, &Escalation { child: "operator".into(), cause: "operator hold (`glide hold`)".into() });
        if let Some(h) = &mut self.holding {
            h.by_operator = true;
        }
        self.stop_for_safe_state("operator hold").await;
        Ok(())
    }

    async fn reset(&mut self, myself: &ActorRef<SupervisorMsg>) -> Result<(), ResetError> {
        let Some(mut holding) = self.holding.take() else { return Err(ResetError::NotHeld) };
        holding.reset.raise();
        // The hook (e.g. the brake loop) must be finished before drive commands flow again.
        if let Some(t) = holding.thread.take() {
            let _ = tokio::task::spawn_blocking(move || t.join()).await;
        }
        tracing::warn!(tree = %self.plan.path, "operator reset: safe state released, restarting the tree");
        self.tree.set_mode(TreeMode::Running);
        self.tree.emit(TreeEvent::SafeStateReleased);
        for log in &mut self.logs {
            log.clear();
        }
        // What ran through the safe state goes on running; everything else starts afresh.
        let stopped: Vec<usize> = (0..self.plan.children.len()).filter(|&i| self.cells[i].is_none()).collect();
        for &i in &stopped {
            let c = self.child(i);
            c.entry.control.detach();
            c.entry.record().state = ChildState::Pending;
        }
        // Escalation closed every handle, the root's own included.
        if let Some(slot) =
            self.tree.registry().entry(self.tree.name()).ok().and_then(|e| e.typed_slot::<SupervisorMsg>())
        {
            slot.attach(myself.clone(), Arc::new(Counters::default()));
        }
        self.pending = stopped.into_iter().collect();
        match self.start_pending(myself, false).await {
            Ok(()) => Ok(()),
            Err(esc) => {
                // A tree that fails right after the reset goes straight back to the safe state.
                let _ = self.escalate(&esc).await;
                Ok(())
            }
        }
    }
}

impl Actor for SupervisorActor {
    type Msg = SupervisorMsg;
    type State = SupState;
    type Arguments = SupervisorArgs;

    async fn pre_start(
        &self,
        myself: ActorRef<SupervisorMsg>,
        args: SupervisorArgs,
    ) -> Result<SupState, ActorProcessingErr> {
        let n = args.plan.children.len();
        let mut st = SupState {
            logs: args.plan.children.iter().map(|c| RestartLog::new(c.intensity)).collect(),
            cells: vec![None; n],
            pending: (0..n).collect(),
            plan: args.plan,
            tree: args.tree,
            safe_state: args.safe_state,
            epoch: 0,
            holding: None,
            stopping: false,
        };
        for c in &st.plan.children {
            c.entry.control.detach();
            c.entry.record().state = ChildState::Pending;
        }
        tracing::info!(supervisor = %st.plan.path, strategy = st.plan.strategy.as_str(), children = n, "supervisor starting");
        if let Err(esc) = st.start_pending(&myself, true).await {
            st.escalate(&esc).await?;
        }
        Ok(st)
    }

    async fn handle(
        &self,
        myself: ActorRef<SupervisorMsg>,
        msg: SupervisorMsg,
        st: &mut SupState,
    ) -> Result<(), ActorProcessingErr> {
        match msg.0 {
            Request::StartPending { epoch } => {
                if epoch == st.epoch && st.holding.is_none() && !st.stopping {
                    if let Err(esc) = st.start_pending(&myself, false).await {
                        st.escalate(&esc).await?;
                    }
                }
            }
            Request::Shutdown(reply) => {
                if st.holding.as_ref().is_some_and(|h| !h.by_operator) {
                    let _ = reply.send(Err(ShutdownError::SafeStateHeld));
                    return Ok(());
                }
                st.stopping = true;
                st.tree.set_mode(TreeMode::Stopping);
                tracing::info!(supervisor = %st.plan.path, "stopping children in reverse order");
                st.stop_all("shutdown").await;
                for c in &st.plan.children {
                    c.entry.control.close();
                }
                let _ = reply.send(Ok(()));
                myself.stop(Some("shutdown".into()));
            }
            Request::Reset(reply) => {
                let r = st.reset(&myself).await;
                let _ = reply.send(r);
            }
            Request::Hold(reply) => {
                let r = st.hold().await;
                let _ = reply.send(r);
            }
            Request::Ping(reply) => {
                let _ = reply.send(());
            }
        }
        Ok(())
    }

    async fn handle_supervisor_evt(
        &self,
        myself: ActorRef<SupervisorMsg>,
        evt: SupervisionEvent,
        st: &mut SupState,
    ) -> Result<(), ActorProcessingErr> {
        let (i, failed, cause) = match evt {
            SupervisionEvent::ActorFailed(cell, err) => match st.index_of(&cell) {
                Some(i) => (i, true, err.to_string()),
                None => return Ok(()),
            },
            SupervisionEvent::ActorTerminated(cell, _, reason) => match st.index_of(&cell) {
                Some(i) => {
                    let injected = st.child(i).entry.record().fault_injected;
                    let killed = reason.as_deref() == Some("killed");
                    let cause = if injected {
                        "fault injection (glide kill)".to_string()
                    } else {
                        reason.unwrap_or_else(|| "stopped".to_string())
                    };
                    (i, injected || killed, cause)
                }
                None => return Ok(()),
            },
            _ => return Ok(()),
        };
        if let Err(esc) = st.on_exit(&myself, i, failed, cause).await {
            st.escalate(&esc).await?;
        }
        Ok(())
    }

    async fn post_stop(&self, _myself: ActorRef<SupervisorMsg>, st: &mut SupState) -> Result<(), ActorProcessingErr> {
        // A nested supervisor stopped by its parent: children go first, last started first.
        st.stop_all("supervisor stopping").await;
        Ok(())
    }
}

/// Starts a nested supervisor as a child.
pub(crate) struct NestedStarter {
    pub(crate) plan: Arc<SupervisorPlan>,
}

impl Starter for NestedStarter {
    fn register(
        &self,
        registry: &Registry,
        path: String,
        kind: super::ChildKind,
        restart: RestartType,
        buffer: usize,
    ) -> Entry {
        registry.insert::<SupervisorMsg>(path, kind, restart, buffer).0
    }

    fn start<'a>(
        &'a self,
        ctx: ChildContext,
        entry: &'a Entry,
        supervisor: ActorCell,
    ) -> BoxFuture<'a, Result<ActorCell, StartError>> {
        Box::pin(async move {
            let counters = Arc::new(Counters::default());
            let args = SupervisorArgs { plan: self.plan.clone(), tree: ctx.tree.clone(), safe_state: None };
            let wrapped = Supervised { inner: SupervisorActor, counters: counters.clone() };
            let (actor_ref, _join) = Actor::spawn_linked(None, wrapped, args, supervisor)
                .await
                .map_err(|e| StartError::PreStart(e.to_string()))?;
            if let Some(slot) = entry.typed_slot::<SupervisorMsg>() {
                slot.attach(actor_ref.clone(), counters);
            }
            Ok(actor_ref.get_cell())
        })
    }
}
