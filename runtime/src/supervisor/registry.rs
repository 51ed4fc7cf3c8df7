//! The per-tree registry: child path → stable [`Handle`] and status record.
//!
//! Deliberately not ractor's process-global registry: a restarted actor would hit
//! `ActorAlreadyRegistered` until the old name is released, and two trees in one process
//! (the simulator runs three vehicles) would collide. Every child of a tree is entered when
//! the tree is built, before anything starts, so a factory may look up any peer's handle,
//! including one that starts after it.

use std::any::Any;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, RwLock};
use std::time::Instant;

use ractor::Message;

use super::handle::{Handle, Slot, SlotControl, SlotCounts};
use super::restart::RestartType;
use super::status::{ActorStatus, ChildState, Failure};

/// Why a registry lookup failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LookupError {
    /// No child has this path or name.
    #[error("no actor `{0}` in this tree")]
    NotFound(String),
    /// Several children have this name: use the full path.
    #[error("`{0}` names several actors: use the full path ({1})")]
    Ambiguous(String, String),
    /// The child's messages are of another type.
    #[error("actor `{path}` takes `{actual}`, not `{requested}`")]
    WrongType {
        /// The child.
        path: String,
        /// Its message type.
        actual: &'static str,
        /// The type asked for.
        requested: &'static str,
    },
}

/// What kind of thing a child is (shown in `glide status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChildKind {
    /// An actor in this process.
    Actor,
    /// A nested supervisor.
    Supervisor,
    /// An actor that owns and watches an isolated child process.
    Process,
}

impl ChildKind {
    /// `actor`, `supervisor` or `process`.
    pub fn as_str(self) -> &'static str {
        match self {
            ChildKind::Actor => "actor",
            ChildKind::Supervisor => "supervisor",
            ChildKind::Process => "process",
        }
    }
}

/// A counter an actor publishes in its status: its name and the caller's atomic.
pub(crate) type NamedCounter = (&'static str, Arc<AtomicU64>);

/// The supervisor-maintained facts about one child.
#[derive(Debug)]
pub(crate) struct ChildRecord {
    pub(crate) restart: RestartType,
    pub(crate) kind: ChildKind,
    pub(crate) state: ChildState,
    pub(crate) incarnation: u64,
    pub(crate) restarts: u64,
    pub(crate) last_failure: Option<Failure>,
    pub(crate) running_since: Option<Instant>,
    /// Set by `glide kill` so the coming termination counts as a failure.
    pub(crate) fault_injected: bool,
    /// The OS process of a process child, while it runs.
    pub(crate) os_pid: Option<u32>,
    /// The counters the child publishes, read on each status query.
    pub(crate) counters: Vec<NamedCounter>,
}

/// Where a process child's shell records the id of the OS process it owns, for
/// `glide status` (from [`super::ChildContext::os_pid`]).
#[derive(Clone)]
pub struct OsPid(Option<Arc<Mutex<ChildRecord>>>);

impl std::fmt::Debug for OsPid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("OsPid")
    }
}

impl OsPid {
    pub(crate) fn of(entry: Option<&Entry>) -> Self {
        Self(entry.map(|e| e.record.clone()))
    }

    /// Record `pid` as the child's process.
    pub fn set(&self, pid: u32) {
        if let Some(r) = &self.0 {
            r.lock().unwrap_or_else(|p| p.into_inner()).os_pid = Some(pid);
        }
    }

    /// Forget `pid` once it is gone (unless a newer process was recorded meanwhile).
    pub fn clear(&self, pid: u32) {
        if let Some(r) = &self.0 {
            let mut r = r.lock().unwrap_or_else(|p| p.into_inner());
            if r.os_pid == Some(pid) {
                r.os_pid = None;
            }
        }
    }
}

#[derive(Clone)]
pub(crate) struct Entry {
    pub(crate) path: String,
    typed: Arc<dyn Any + Send + Sync>,
    type_name: &'static str,
    pub(crate) control: Arc<dyn SlotControl>,
    pub(crate) record: Arc<Mutex<ChildRecord>>,
}

impl Entry {
    pub(crate) fn typed_slot<M: Message>(&self) -> Option<Arc<Slot<M>>> {
        self.typed.clone().downcast::<Slot<M>>().ok()
    }

    pub(crate) fn record(&self) -> MutexGuard<'_, ChildRecord> {
        self.record.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn status(&self) -> ActorStatus {
        let SlotCounts { lost, refused, depth } = self.control.counts();
        let r = self.record();
        ActorStatus {
            path: self.path.clone(),
            kind: r.kind.as_str().to_string(),
            restart: r.restart.as_str().to_string(),
            state: r.state,
            incarnation: r.incarnation,
            restarts: r.restarts,
            lost_messages: lost,
            refused_messages: refused,
            mailbox_depth: depth,
            counters: r.counters.iter().map(|(name, c)| (name.to_string(), c.load(Ordering::Relaxed))).collect(),
            last_failure: r.last_failure.clone(),
            os_pid: r.os_pid,
            uptime_s: match (r.state, r.running_since) {
                (ChildState::Running, Some(t)) => t.elapsed().as_secs_f64(),
                _ => 0.0,
            },
        }
    }
}

#[derive(Default)]
struct Inner {
    order: Vec<Entry>,
    by_path: HashMap<String, usize>,
}

/// The children of one supervision tree by path. Cheap to clone (shared).
#[derive(Clone, Default)]
pub struct Registry {
    inner: Arc<RwLock<Inner>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry").field("paths", &self.paths()).finish()
    }
}

impl Registry {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Enter a child; returns its entry and its typed slot. Paths are unique (checked when
    /// the tree is built).
    pub(crate) fn insert<M: Message>(
        &self,
        path: String,
        kind: ChildKind,
        restart: RestartType,
        buffer: usize,
    ) -> (Entry, Arc<Slot<M>>) {
        let slot = Slot::<M>::new(path.clone(), buffer, restart != RestartType::Temporary);
        let entry = Entry {
            path: path.clone(),
            typed: slot.clone(),
            type_name: std::any::type_name::<M>(),
            control: slot.clone(),
            record: Arc::new(Mutex::new(ChildRecord {
                restart,
                kind,
                state: ChildState::Pending,
                incarnation: 0,
                restarts: 0,
                last_failure: None,
                running_since: None,
                fault_injected: false,
                os_pid: None,
                counters: Vec::new(),
            })),
        };
        let mut inner = self.inner.write().unwrap_or_else(|p| p.into_inner());
        let i = inner.order.len();
        inner.order.push(entry.clone());
        inner.by_path.insert(path, i);
        (entry, slot)
    }

    pub(crate) fn contains(&self, path: &str) -> bool {
        self.inner.read().unwrap_or_else(|p| p.into_inner()).by_path.contains_key(path)
    }

    /// The entry with this full path, or the only one whose last path segment is `name`.
    pub(crate) fn entry(&self, name: &str) -> Result<Entry, LookupError> {
        let inner = self.inner.read().unwrap_or_else(|p| p.into_inner());
        if let Some(&i) = inner.by_path.get(name) {
            return Ok(inner.order[i].clone());
        }
        let matches: Vec<&Entry> = inner.order.iter().filter(|e| e.path.rsplit('/').next() == Some(name)).collect();
        match matches.as_slice() {
            [] => Err(LookupError::NotFound(name.to_string())),
            [one] => Ok((*one).clone()),
            many => Err(LookupError::Ambiguous(
                name.to_string(),
                many.iter().map(|e| e.path.as_str()).collect::<Vec<_>>().join(", "),
            )),
        }
    }

    /// The stable handle of the child at `name`: its full path (`ugv/planner`) or, when
    /// unique in the tree, its last segment (`planner`).
    pub fn handle<M: Message>(&self, name: &str) -> Result<Handle<M>, LookupError> {
        let entry = self.entry(name)?;
        match entry.typed.clone().downcast::<Slot<M>>() {
            Ok(slot) => Ok(Handle::new(slot)),
            Err(_) => Err(LookupError::WrongType {
                path: entry.path,
                actual: entry.type_name,
                requested: std::any::type_name::<M>(),
            }),
        }
    }

    /// Refuse messages to every child from now on (tree stopped, or safe state held).
    pub(crate) fn close_all(&self) {
        self.close_all_but(&[]);
    }

    /// Refuse messages to every child but those at the paths `keep` from now on (the safe
    /// state holds: `keep` are the children that run through it).
    pub(crate) fn close_all_but(&self, keep: &[&str]) {
        let entries: Vec<Entry> = self.inner.read().unwrap_or_else(|p| p.into_inner()).order.clone();
        for e in entries.iter().filter(|e| !keep.contains(&e.path.as_str())) {
            e.control.close();
        }
    }

    /// Every child's path, in start order (depth first).
    pub fn paths(&self) -> Vec<String> {
        self.inner.read().unwrap_or_else(|p| p.into_inner()).order.iter().map(|e| e.path.clone()).collect()
    }

    /// Every child's status line, in start order.
    pub fn status(&self) -> Vec<ActorStatus> {
        let entries: Vec<Entry> = self.inner.read().unwrap_or_else(|p| p.into_inner()).order.clone();
        entries.iter().map(Entry::status).collect()
    }

    /// One child's status line.
    pub fn status_of(&self, name: &str) -> Result<ActorStatus, LookupError> {
        Ok(self.entry(name)?.status())
    }
}
