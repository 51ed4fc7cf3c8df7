//! Declaring children: [`ChildSpec`] (one child) and [`SupervisorSpec`] (a supervisor's
//! strategy, defaults and ordered children).

use std::future::Future;
use std::panic::AssertUnwindSafe;
use std::pin::Pin;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;
use std::time::Duration;

use ractor::{Actor, ActorCell, Message};

use super::handle::{Counters, Handle, Slot};
use super::registry::{ChildKind, Entry, LookupError, NamedCounter, OsPid, Registry};
use super::restart::{Backoff, RestartIntensity, RestartType, Strategy};
use super::tree::TreeView;
use super::wrapper::Supervised;
use super::{AlarmBoard, Hardware};

/// Why one incarnation could not be started. A start failure is a failure of the child:
/// it is retried by the child's restart type, intensity and backoff.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StartError {
    /// The factory refused (bad argument, device not found, ...).
    #[error("factory failed: {0}")]
    Factory(String),
    /// The factory panicked.
    #[error("factory panicked: {0}")]
    FactoryPanicked(String),
    /// A peer the factory needs is not in the tree.
    #[error(transparent)]
    Lookup(#[from] LookupError),
    /// `pre_start` returned an error or panicked (ractor reports both as a failed spawn).
    #[error("pre_start failed: {0}")]
    PreStart(String),
}

/// What a factory gets for each incarnation it builds.
#[derive(Debug, Clone)]
pub struct ChildContext {
    pub(crate) path: String,
    pub(crate) incarnation: u64,
    pub(crate) tree: TreeView,
}

impl ChildContext {
    /// This child's path (`ugv/planner`).
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The incarnation about to start (1 the first time).
    pub fn incarnation(&self) -> u64 {
        self.incarnation
    }

    /// Real devices or simulated twins (`glide run --simulate`).
    pub fn hardware(&self) -> Hardware {
        self.tree.hardware()
    }

    /// The tree's registry, to look up peers.
    pub fn registry(&self) -> &Registry {
        self.tree.registry()
    }

    /// A peer's stable handle, by path or unique name.
    pub fn handle<M: Message>(&self, name: &str) -> Result<Handle<M>, LookupError> {
        self.tree.registry().handle(name)
    }

    /// This child's own stable handle (to give to peers in replies).
    pub fn own_handle<M: Message>(&self) -> Result<Handle<M>, LookupError> {
        self.tree.registry().handle(&self.path)
    }

    /// Where a process child records its OS process id for `glide status`.
    pub fn os_pid(&self) -> OsPid {
        OsPid::of(self.tree.registry().entry(&self.path).ok().as_ref())
    }

    /// The tree's alarm board, for `glide status`.
    pub fn alarms(&self) -> &AlarmBoard {
        self.tree.alarms()
    }

    /// The tree's panel board (structured state for `glide status`).
    pub fn panels(&self) -> &super::PanelBoard {
        self.tree.panels()
    }

    /// Read-only view of the tree (health for the heartbeat).
    pub fn tree(&self) -> &TreeView {
        &self.tree
    }
}

pub(crate) type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// Starts incarnations of one child, whatever its message type.
pub(crate) trait Starter: Send + Sync + 'static {
    /// Enter the child in the registry (once, when the tree is built).
    fn register(
        &self,
        registry: &Registry,
        path: String,
        kind: ChildKind,
        restart: RestartType,
        buffer: usize,
    ) -> Entry;
    /// Start one incarnation linked to `supervisor`, attach the slot, return its cell.
    fn start<'a>(
        &'a self,
        ctx: ChildContext,
        entry: &'a Entry,
        supervisor: ActorCell,
    ) -> BoxFuture<'a, Result<ActorCell, StartError>>;
}

type Factory<A> = dyn Fn(&ChildContext) -> Result<(A, <A as Actor>::Arguments), StartError> + Send + Sync;

struct ActorStarter<A: Actor> {
    factory: Box<Factory<A>>,
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic".to_string()
    }
}

impl<A: Actor> Starter for ActorStarter<A> {
    fn register(
        &self,
        registry: &Registry,
        path: String,
        kind: ChildKind,
        restart: RestartType,
        buffer: usize,
    ) -> Entry {
        registry.insert::<A::Msg>(path, kind, restart, buffer).0
    }

    fn start<'a>(
        &'a self,
        ctx: ChildContext,
        entry: &'a Entry,
        supervisor: ActorCell,
    ) -> BoxFuture<'a, Result<ActorCell, StartError>> {
        Box::pin(async move {
            let built = std::panic::catch_unwind(AssertUnwindSafe(|| (self.factory)(&ctx)))
                .map_err(|p| StartError::FactoryPanicked(panic_text(p)))??;
            let (actor, args) = built;
            let slot: Arc<Slot<A::Msg>> = entry.typed_slot().ok_or_else(|| {
                StartError::Factory(format!("registry entry of `{}` has another message type", entry.path))
            })?;
            let counters = Arc::new(Counters::default());
            let wrapped = Supervised { inner: actor, counters: counters.clone() };
            // No ractor name: names go to ractor's global registry (see `registry`).
            let (actor_ref, _join) = Actor::spawn_linked(None, wrapped, args, supervisor)
                .await
                .map_err(|e| StartError::PreStart(spawn_cause(e)))?;
            slot.attach(actor_ref.clone(), counters);
            Ok(actor_ref.get_cell())
        })
    }
}

fn spawn_cause(e: ractor::SpawnErr) -> String {
    match e {
        ractor::SpawnErr::StartupFailed(inner) => inner.to_string(),
        other => other.to_string(),
    }
}

/// One child of a supervisor: its name, restart type, policy overrides and how to build
/// each incarnation.
pub struct ChildSpec {
    pub(crate) name: String,
    pub(crate) restart: RestartType,
    pub(crate) intensity: Option<RestartIntensity>,
    pub(crate) backoff: Option<Backoff>,
    pub(crate) shutdown_timeout: Option<Duration>,
    pub(crate) buffer: Option<usize>,
    pub(crate) kind: ChildKind,
    /// Keeps running while the root's safe state holds ([`ChildSpec::runs_through_safe_state`]).
    pub(crate) through_safe_state: bool,
    /// Published in the child's status, in the order added, names unique.
    pub(crate) counters: Vec<NamedCounter>,
    /// `None` for a nested supervisor: its starter is made when the tree is built.
    pub(crate) starter: Option<Arc<dyn Starter>>,
    pub(crate) nested: Option<SupervisorSpec>,
}

impl std::fmt::Debug for ChildSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChildSpec")
            .field("name", &self.name)
            .field("restart", &self.restart)
            .field("intensity", &self.intensity)
            .field("backoff", &self.backoff)
            .field("kind", &self.kind)
            .field("through_safe_state", &self.through_safe_state)
            .field("counters", &self.counters.iter().map(|(name, _)| *name).collect::<Vec<_>>())
            .finish()
    }
}

impl ChildSpec {
    /// A child running actor `A`. `factory` is called for every incarnation (first start
    /// and each restart) and builds a fresh actor value and its `pre_start` arguments;
    /// state that must survive a restart belongs outside the actor (config, shared
    /// stores), not in the factory's captures being mutated.
    pub fn new<A, F>(name: impl Into<String>, restart: RestartType, factory: F) -> Self
    where
        A: Actor,
        F: Fn(&ChildContext) -> Result<(A, A::Arguments), StartError> + Send + Sync + 'static,
    {
        Self {
            name: name.into(),
            restart,
            intensity: None,
            backoff: None,
            shutdown_timeout: None,
            buffer: None,
            kind: ChildKind::Actor,
            through_safe_state: false,
            counters: Vec::new(),
            starter: Some(Arc::new(ActorStarter::<A> { factory: Box::new(factory) })),
            nested: None,
        }
    }

    /// A nested supervisor with its own strategy and children (always permanent). Its
    /// children's paths are `<this path>/<name>/<child>`.
    pub fn supervisor(name: impl Into<String>, spec: SupervisorSpec) -> Self {
        Self {
            name: name.into(),
            restart: RestartType::Permanent,
            intensity: None,
            backoff: None,
            shutdown_timeout: None,
            buffer: None,
            kind: ChildKind::Supervisor,
            through_safe_state: false,
            counters: Vec::new(),
            starter: None,
            nested: Some(spec),
        }
    }

    /// Restarts allowed before escalating (default: the supervisor's).
    pub fn with_intensity(mut self, intensity: RestartIntensity) -> Self {
        self.intensity = Some(intensity);
        self
    }

    /// Delay before restarts (default: the supervisor's). [`Backoff::NONE`] for actors that
    /// must come back at once (drive-by-wire).
    pub fn with_backoff(mut self, backoff: Backoff) -> Self {
        self.backoff = Some(backoff);
        self
    }

    /// How long a graceful stop may take before the child is killed.
    pub fn with_shutdown_timeout(mut self, timeout: Duration) -> Self {
        self.shutdown_timeout = Some(timeout);
        self
    }

    /// Messages its handle buffers while it restarts (default: the supervisor's).
    pub fn with_buffer(mut self, messages: usize) -> Self {
        self.buffer = Some(messages);
        self
    }

    /// Mark the child as an isolated process (an actor that owns and watches a child
    /// process; shown as `process` in `glide status`).
    pub fn as_process(mut self) -> Self {
        self.kind = ChildKind::Process;
        self
    }

    /// Keep the child running while the root's safe state holds (after an escalation or an
    /// operator hold), for what stands in for the physical world under `--simulate`: the
    /// simulated vehicle and its twins of PACMOD or PX4 go on moving when the software
    /// stops, as the real vehicle would, so the safe state brakes or holds a vehicle that is
    /// still simulated. Such a child is stopped at shutdown like any other, its handle keeps
    /// accepting messages, and a reset leaves it running; if it ends while the safe state
    /// holds, it comes back with the reset. Only the root's own children outlast the safe
    /// state: a nested supervisor stops all of its children when it stops.
    pub fn runs_through_safe_state(mut self) -> Self {
        self.through_safe_state = true;
        self
    }

    /// Whether the child keeps running while the safe state holds.
    pub fn is_through_safe_state(&self) -> bool {
        self.through_safe_state
    }

    /// Publish `counter` in the child's status (`glide status`) as `name`: its value is
    /// read on each status query. The atomic is the caller's, so it keeps counting across
    /// the child's restarts; the actor (or anything it shares the atomic with) increments
    /// it, and it is meant to only grow. Adding a second counter under the same name
    /// replaces the first.
    pub fn with_counter(mut self, name: &'static str, counter: Arc<AtomicU64>) -> Self {
        match self.counters.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = counter,
            None => self.counters.push((name, counter)),
        }
        self
    }

    /// The child's name (one path segment).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its restart type.
    pub fn restart(&self) -> RestartType {
        self.restart
    }
}

/// A supervisor: strategy, defaults for its children, and the children in start order.
#[derive(Debug)]
pub struct SupervisorSpec {
    /// Which children restart together.
    pub strategy: Strategy,
    /// Default restart intensity of each child (each child has its own count).
    pub intensity: RestartIntensity,
    /// Default backoff of each child.
    pub backoff: Backoff,
    /// Default graceful-stop timeout of each child.
    pub shutdown_timeout: Duration,
    /// Default restart-buffer size of each child's handle.
    pub buffer: usize,
    pub(crate) children: Vec<ChildSpec>,
}

impl SupervisorSpec {
    /// No children; OTP's default intensity (1 in 5 s), the default backoff, 5 s shutdown
    /// timeout, 1024-message restart buffers.
    pub fn new(strategy: Strategy) -> Self {
        Self {
            strategy,
            intensity: RestartIntensity::default(),
            backoff: Backoff::default(),
            shutdown_timeout: Duration::from_secs(5),
            buffer: 1024,
            children: Vec::new(),
        }
    }

    /// Set the default intensity.
    pub fn with_intensity(mut self, intensity: RestartIntensity) -> Self {
        self.intensity = intensity;
        self
    }

    /// Set the default backoff.
    pub fn with_backoff(mut self, backoff: Backoff) -> Self {
        self.backoff = backoff;
        self
    }

    /// Set the default shutdown timeout.
    pub fn with_shutdown_timeout(mut self, timeout: Duration) -> Self {
        self.shutdown_timeout = timeout;
        self
    }

    /// Set the default restart-buffer size.
    pub fn with_buffer(mut self, messages: usize) -> Self {
        self.buffer = messages;
        self
    }

    /// Append a child: children start in the order they are added and stop in reverse.
    pub fn child(mut self, child: ChildSpec) -> Self {
        self.children.push(child);
        self
    }

    /// Append a child in place.
    pub fn push(&mut self, child: ChildSpec) {
        self.children.push(child);
    }

    /// The children's names, in start order.
    pub fn child_names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use ractor::{Actor, ActorProcessingErr, ActorRef};

    /// An actor that does nothing, for specs that are never started.
    pub(crate) struct Nop;

    impl Actor for Nop {
        type Msg = ();
        type State = ();
        type Arguments = ();

        async fn pre_start(&self, _myself: ActorRef<()>, _args: ()) -> Result<(), ActorProcessingErr> {
            Ok(())
        }
    }
}
