//! A whole supervision tree: building it (registry first), starting the root, and what the
//! operator does to it (status, kill, reset, ordered shutdown).

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ractor::{Actor, ActorRef};
use tokio::sync::broadcast;

use super::actor::{
    HoldError, NestedStarter, PlannedChild, Request, ResetError, ShutdownError, SupervisorActor, SupervisorArgs,
    SupervisorMsg, SupervisorPlan,
};
use super::handle::Counters;
use super::registry::{ChildKind, LookupError, Registry};
use super::restart::RestartType;
use super::safe_state::{OperatorReset, SafeState};
use super::spec::{ChildSpec, SupervisorSpec};
use super::status::{AlarmBoard, ChildState, TreeStatus};
use super::{Hardware, PanelBoard};

/// What the tree as a whole is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TreeMode {
    /// Built, not started.
    Idle,
    /// Running (children may be restarting).
    Running,
    /// The root escalated: the safe state is held until an operator reset.
    SafeState,
    /// Stopping in reverse order.
    Stopping,
    /// Stopped.
    Stopped,
}

impl TreeMode {
    /// The name in `glide status`.
    pub fn as_str(self) -> &'static str {
        match self {
            TreeMode::Idle => "idle",
            TreeMode::Running => "running",
            TreeMode::SafeState => "safe_state",
            TreeMode::Stopping => "stopping",
            TreeMode::Stopped => "stopped",
        }
    }

    fn from_u8(v: u8) -> Self {
        match v {
            1 => TreeMode::Running,
            2 => TreeMode::SafeState,
            3 => TreeMode::Stopping,
            4 => TreeMode::Stopped,
            _ => TreeMode::Idle,
        }
    }
}

/// What happened in the tree, for tests and observers (also logged as tracing events).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TreeEvent {
    /// An incarnation started (its `pre_start` returned).
    Started {
        /// The child.
        path: String,
        /// 1 for the first start.
        incarnation: u64,
    },
    /// A child failed (error, panic, fault injection, failed start).
    Failed {
        /// The child.
        path: String,
        /// Why.
        cause: String,
        /// Restarts before this failure.
        restarts: u64,
    },
    /// A child ended and is not restarted.
    Stopped {
        /// The child.
        path: String,
    },
    /// A supervisor's child exceeded its restart intensity; the supervisor has stopped its
    /// children (at the root, after engaging the safe state).
    Escalated {
        /// The supervisor that gave up.
        supervisor: String,
        /// Why.
        cause: String,
    },
    /// The root engaged the safe state.
    SafeStateEngaged {
        /// The hook's name.
        hook: String,
    },
    /// An operator reset released the safe state; the tree restarts.
    SafeStateReleased,
}

struct ViewInner {
    name: String,
    registry: Registry,
    alarms: AlarmBoard,
    panels: PanelBoard,
    hardware: Hardware,
    mode: AtomicU8,
    events: broadcast::Sender<TreeEvent>,
}

/// A read-mostly view of a tree shared with every child (via its context).
#[derive(Clone)]
pub struct TreeView {
    inner: Arc<ViewInner>,
}

impl std::fmt::Debug for TreeView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TreeView").field("name", &self.inner.name).field("mode", &self.mode()).finish()
    }
}

impl TreeView {
    /// The tree's name (its root path).
    pub fn name(&self) -> &str {
        &self.inner.name
    }

    /// The registry.
    pub fn registry(&self) -> &Registry {
        &self.inner.registry
    }

    /// The alarm board.
    pub fn alarms(&self) -> &AlarmBoard {
        &self.inner.alarms
    }

    /// The panel board.
    pub fn panels(&self) -> &PanelBoard {
        &self.inner.panels
    }

    /// Real or simulated hardware.
    pub fn hardware(&self) -> Hardware {
        self.inner.hardware
    }

    /// The tree's mode.
    pub fn mode(&self) -> TreeMode {
        TreeMode::from_u8(self.inner.mode.load(Ordering::Acquire))
    }

    pub(crate) fn set_mode(&self, mode: TreeMode) {
        self.inner.mode.store(mode as u8, Ordering::Release);
    }

    pub(crate) fn emit(&self, event: TreeEvent) {
        let _ = self.inner.events.send(event);
    }

    /// Receive every event from now on.
    pub fn subscribe(&self) -> broadcast::Receiver<TreeEvent> {
        self.inner.events.subscribe()
    }

    /// (running actors, all actors, safe state held), for the heartbeat.
    pub fn health(&self) -> (u16, u16, bool) {
        let status = self.inner.registry.status();
        let running = status.iter().filter(|s| s.state == ChildState::Running).count();
        (
            running.min(u16::MAX as usize) as u16,
            status.len().min(u16::MAX as usize) as u16,
            self.mode() == TreeMode::SafeState,
        )
    }

    /// The whole status: every actor and the alarms.
    pub fn status(&self) -> TreeStatus {
        TreeStatus {
            tree: self.inner.name.clone(),
            mode: self.mode().as_str().to_string(),
            actors: self.inner.registry.status(),
            alarms: self.inner.alarms.snapshot(),
            panels: self.inner.panels.snapshot(),
        }
    }
}

/// Why a tree could not be built or started.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TreeError {
    /// A name is not 1-64 characters of a-z, A-Z, 0-9, '-' or '_'.
    #[error("invalid actor name `{0}`: use 1-64 characters of a-z, A-Z, 0-9, '-' or '_'")]
    InvalidName(String),
    /// Two siblings share a name.
    #[error("duplicate actor path `{0}`")]
    Duplicate(String),
    /// `start` was called twice.
    #[error("the tree has already been started")]
    AlreadyStarted,
    /// The root supervisor could not start.
    #[error("root supervisor failed to start: {0}")]
    RootFailed(String),
}

/// Why `glide kill` was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KillError {
    /// No such actor.
    #[error(transparent)]
    Lookup(#[from] LookupError),
    /// The root supervisor cannot be killed (nothing would restart it).
    #[error("`{0}` is the root supervisor: it cannot be killed")]
    Root(String),
    /// The actor has no running incarnation now.
    #[error("`{0}` is not running")]
    NotRunning(String),
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && s.len() <= 64 && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

fn plan(registry: &Registry, path: &str, spec: SupervisorSpec) -> Result<SupervisorPlan, TreeError> {
    let mut children = Vec::with_capacity(spec.children.len());
    for child in spec.children {
        let ChildSpec {
            name,
            restart,
            intensity,
            backoff,
            shutdown_timeout,
            buffer,
            kind,
            through_safe_state,
            counters,
            starter,
            nested,
        } = child;
        if !valid_name(&name) {
            return Err(TreeError::InvalidName(name));
        }
        let child_path = format!("{path}/{name}");
        if registry.contains(&child_path) {
            return Err(TreeError::Duplicate(child_path));
        }
        let buffer = buffer.unwrap_or(spec.buffer);
        let (starter, default_timeout): (Arc<dyn super::spec::Starter>, Duration) = match (starter, nested) {
            (Some(s), _) => (s, spec.shutdown_timeout),
            (None, Some(nested)) => {
                // The supervisor's entry comes before its children's: status lists depth first.
                let entry = registry.insert::<SupervisorMsg>(child_path.clone(), kind, restart, buffer).0;
                entry.record().counters = counters;
                let sub = plan(registry, &child_path, nested)?;
                // A supervisor stops its children one after the other: give it their time.
                let timeout: Duration =
                    sub.children.iter().map(|c| c.shutdown_timeout).sum::<Duration>() + Duration::from_secs(1);
                let starter: Arc<dyn super::spec::Starter> = Arc::new(NestedStarter { plan: Arc::new(sub) });
                children.push(PlannedChild {
                    path: child_path,
                    restart,
                    intensity: intensity.unwrap_or(spec.intensity),
                    backoff: backoff.unwrap_or(spec.backoff),
                    shutdown_timeout: shutdown_timeout.unwrap_or(timeout),
                    through_safe_state: false,
                    entry,
                    starter,
                });
                continue;
            }
            (None, None) => return Err(TreeError::InvalidName(name)),
        };
        let entry = starter.register(registry, child_path.clone(), kind, restart, buffer);
        entry.record().counters = counters;
        children.push(PlannedChild {
            path: child_path,
            restart,
            intensity: intensity.unwrap_or(spec.intensity),
            backoff: backoff.unwrap_or(spec.backoff),
            shutdown_timeout: shutdown_timeout.unwrap_or(default_timeout),
            through_safe_state,
            entry,
            starter,
        });
    }
    Ok(SupervisorPlan { path: path.to_string(), strategy: spec.strategy, children })
}

/// One vehicle's supervision tree (or one of several in a process: each has its own
/// registry, so trees never collide).
pub struct SupervisionTree {
    view: TreeView,
    plan: Mutex<Option<Arc<SupervisorPlan>>>,
    safe_state: Arc<dyn SafeState>,
    root: Mutex<Option<ActorRef<SupervisorMsg>>>,
}

impl std::fmt::Debug for SupervisionTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SupervisionTree").field("view", &self.view).finish()
    }
}

/// How long operator requests wait for the root supervisor.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(120);

impl SupervisionTree {
    /// Build the tree `name` (the root's path, e.g. the vehicle name) from `spec`: every
    /// child is entered in the registry now, so handles can be looked up before `start`.
    /// `safe_state` is what the root does when its intensity is exceeded.
    pub fn new(
        name: &str,
        spec: SupervisorSpec,
        safe_state: Arc<dyn SafeState>,
        hardware: Hardware,
    ) -> Result<Self, TreeError> {
        if !valid_name(name) {
            return Err(TreeError::InvalidName(name.to_string()));
        }
        let registry = Registry::new();
        let buffer = spec.buffer;
        registry.insert::<SupervisorMsg>(name.to_string(), ChildKind::Supervisor, RestartType::Permanent, buffer);
        let plan = plan(&registry, name, spec)?;
        let view = TreeView {
            inner: Arc::new(ViewInner {
                name: name.to_string(),
                registry,
                alarms: AlarmBoard::new(),
                panels: PanelBoard::new(),
                hardware,
                mode: AtomicU8::new(TreeMode::Idle as u8),
                events: broadcast::channel(4096).0,
            }),
        };
        Ok(Self { view, plan: Mutex::new(Some(Arc::new(plan))), safe_state, root: Mutex::new(None) })
    }

    /// The shared view (registry, alarms, mode, events).
    pub fn view(&self) -> &TreeView {
        &self.view
    }

    /// The tree's registry: stable handles by path or name.
    pub fn registry(&self) -> &Registry {
        self.view.registry()
    }

    /// The tree's alarm board.
    pub fn alarms(&self) -> &AlarmBoard {
        self.view.alarms()
    }

    /// The tree's panel board.
    pub fn panels(&self) -> &PanelBoard {
        self.view.panels()
    }

    /// Receive every event from now on (subscribe before `start` to see the first starts).
    pub fn subscribe(&self) -> broadcast::Receiver<TreeEvent> {
        self.view.subscribe()
    }

    /// The tree's mode.
    pub fn mode(&self) -> TreeMode {
        self.view.mode()
    }

    /// The status of every actor, and the alarms.
    pub fn status(&self) -> TreeStatus {
        self.view.status()
    }

    fn root(&self) -> Option<ActorRef<SupervisorMsg>> {
        self.root.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    /// Start the root supervisor; returns once every child has started in order (waiting
    /// out backoffs), or the root escalated and the safe state is engaged (see [`Self::mode`]).
    pub async fn start(&self) -> Result<(), TreeError> {
        let plan = self.plan.lock().unwrap_or_else(|p| p.into_inner()).take().ok_or(TreeError::AlreadyStarted)?;
        self.view.set_mode(TreeMode::Running);
        let args = SupervisorArgs { plan, tree: self.view.clone(), safe_state: Some(self.safe_state.clone()) };
        let (root, join) =
            Actor::spawn(None, SupervisorActor, args).await.map_err(|e| TreeError::RootFailed(e.to_string()))?;
        if let Ok(entry) = self.registry().entry(self.view.name()) {
            if let Some(slot) = entry.typed_slot::<SupervisorMsg>() {
                slot.attach(root.clone(), Arc::new(Counters::default()));
            }
            let mut r = entry.record();
            r.state = ChildState::Running;
            r.incarnation = 1;
            r.running_since = Some(std::time::Instant::now());
        }
        *self.root.lock().unwrap_or_else(|p| p.into_inner()) = Some(root);
        // The root is not supervised by anyone: if it dies unexpectedly (a bug), hold the
        // vehicle's safe state rather than leave it moving without supervision.
        let view = self.view.clone();
        let hook = self.safe_state.clone();
        tokio::spawn(async move {
            let _ = join.await;
            let mode = view.mode();
            if let Ok(entry) = view.registry().entry(view.name()) {
                entry.record().state = ChildState::Stopped;
            }
            if mode == TreeMode::Stopping || mode == TreeMode::Stopped {
                view.set_mode(TreeMode::Stopped);
                return;
            }
            if mode != TreeMode::SafeState {
                tracing::error!(tree = %view.name(), "root supervisor died: engaging the safe state");
                view.set_mode(TreeMode::SafeState);
                view.emit(TreeEvent::SafeStateEngaged { hook: hook.name().to_string() });
                // Nobody can reset a dead root: hold until the process is stopped.
                let reset = OperatorReset::new();
                let _ = std::thread::Builder::new().name("glide-safe-state".into()).spawn(move || hook.hold(&reset));
            }
        });
        Ok(())
    }

    /// Fault injection (`glide kill`): the actor at `path` (or unique name) is killed and
    /// its supervisor treats that as a failure, exactly as a panic.
    pub fn kill(&self, path: &str) -> Result<(), KillError> {
        let entry = self.registry().entry(path)?;
        if entry.path == self.view.name() {
            return Err(KillError::Root(entry.path));
        }
        let cell = entry.control.cell().ok_or_else(|| KillError::NotRunning(entry.path.clone()))?;
        entry.record().fault_injected = true;
        tracing::warn!(actor = %entry.path, "fault injection: killing actor");
        cell.kill();
        Ok(())
    }

    /// Liveness probe: true when the root supervisor took a ping from its mailbox and
    /// answered within `timeout` (false when it is busy past it, dead, or not started).
    /// A supervisor busy restarting a child answers once that is done.
    pub async fn ping(&self, timeout: Duration) -> bool {
        let Some(root) = self.root() else { return false };
        let (tx, rx) = ractor::concurrency::oneshot();
        if root.cast(SupervisorMsg(Request::Ping(tx.into()))).is_err() {
            return false;
        }
        matches!(tokio::time::timeout(timeout, rx).await, Ok(Ok(())))
    }

    /// Operator reset of a held safe state: the hook returns, the tree starts afresh (the
    /// children that ran through the safe state go on running).
    pub async fn reset(&self) -> Result<(), ResetError> {
        let root = self.root().ok_or(ResetError::NotRunning)?;
        let (tx, rx) = ractor::concurrency::oneshot();
        root.cast(SupervisorMsg(Request::Reset(tx.into()))).map_err(|_| ResetError::NotRunning)?;
        match tokio::time::timeout(REQUEST_TIMEOUT, rx).await {
            Ok(Ok(r)) => r,
            _ => Err(ResetError::NotRunning),
        }
    }

    /// The operator's hold (`glide hold`): engage the safe state now (the UGV brakes and
    /// holds, a UAV holds position) and stop every actor but those that run through it
    /// ([`ChildSpec::runs_through_safe_state`]), until `glide reset`. Unlike a
    /// hold after a failure, it does not keep the process from stopping.
    pub async fn hold(&self) -> Result<(), HoldError> {
        let root = self.root().ok_or(HoldError::NotRunning)?;
        let (tx, rx) = ractor::concurrency::oneshot();
        root.cast(SupervisorMsg(Request::Hold(tx.into()))).map_err(|_| HoldError::NotRunning)?;
        match tokio::time::timeout(REQUEST_TIMEOUT, rx).await {
            Ok(Ok(r)) => r,
            _ => Err(HoldError::NotRunning),
        }
    }

    /// Stop every actor in reverse start order (each within its shutdown timeout), then the
    /// root. Refused while the safe state is held after a failure (not after an operator
    /// hold).
    pub async fn shutdown(&self) -> Result<(), ShutdownError> {
        let root = self.root().ok_or(ShutdownError::NotRunning)?;
        let (tx, rx) = ractor::concurrency::oneshot();
        root.cast(SupervisorMsg(Request::Shutdown(tx.into()))).map_err(|_| ShutdownError::NotRunning)?;
        let r = match tokio::time::timeout(REQUEST_TIMEOUT, rx).await {
            Ok(Ok(r)) => r,
            _ => Err(ShutdownError::NotRunning),
        };
        if r.is_ok() {
            let _ = root.get_cell().stop_and_wait(None, Some(Duration::from_secs(5))).await;
            self.registry().close_all();
            self.view.set_mode(TreeMode::Stopped);
        }
        r
    }
}
