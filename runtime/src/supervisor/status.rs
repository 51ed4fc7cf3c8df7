//! What `glide status` shows: one [`ActorStatus`] per actor of the tree, and the alarms
//! actors raise on the tree's [`AlarmBoard`].

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::SystemTime;

use serde::{Deserialize, Serialize};

/// Where an actor is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChildState {
    /// Not started yet (waiting for the children before it).
    Pending,
    /// Its `pre_start` is running.
    Starting,
    /// Handling messages.
    Running,
    /// Failed; waiting for its restart (backoff) or being restarted.
    Restarting,
    /// Ended and not restarted (temporary, transient that stopped normally, tree stopped).
    Stopped,
    /// Its supervisor gave up (intensity exceeded).
    Escalated,
}

impl ChildState {
    /// The name shown by `glide status`.
    pub fn as_str(self) -> &'static str {
        match self {
            ChildState::Pending => "pending",
            ChildState::Starting => "starting",
            ChildState::Running => "running",
            ChildState::Restarting => "restarting",
            ChildState::Stopped => "stopped",
            ChildState::Escalated => "escalated",
        }
    }
}

/// The last failure of an actor.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Failure {
    /// Why (panic message, returned error, "fault injection", "start failed: ...").
    pub cause: String,
    /// When, microseconds since the Unix epoch.
    pub at_unix_us: u64,
}

impl Failure {
    /// A failure happening now.
    pub fn now(cause: impl Into<String>) -> Self {
        Self { cause: cause.into(), at_unix_us: unix_us(SystemTime::now()) }
    }
}

/// Microseconds since the Unix epoch (0 before it).
pub fn unix_us(t: SystemTime) -> u64 {
    t.duration_since(SystemTime::UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0)
}

/// One actor's line in `glide status`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorStatus {
    /// Path in the tree, e.g. `ugv/heartbeat` (the root supervisor is `ugv`).
    pub path: String,
    /// `actor`, `supervisor` or `process`.
    pub kind: String,
    /// Restart type (`permanent`, ...).
    pub restart: String,
    /// Where it is in its life.
    pub state: ChildState,
    /// Incarnation number: 1 for the first start, +1 per restart.
    pub incarnation: u64,
    /// Restarts so far.
    pub restarts: u64,
    /// Messages that were in a dead incarnation's mailbox (a lower bound; see `Handle`).
    pub lost_messages: u64,
    /// Messages refused to senders while it could not take them (buffer full or stopped).
    pub refused_messages: u64,
    /// Messages sent through its handle and not handled yet: in the restart buffer or the
    /// running incarnation's mailbox. The message its handler is busy with is not counted,
    /// nor are messages lost with a dead incarnation (those are in `lost_messages`). A
    /// lower bound for actors that also take messages sent around the handle (see `Handle`).
    #[serde(default)]
    pub mailbox_depth: u64,
    /// The counters the actor publishes ([`super::ChildSpec::with_counter`]), by name, read
    /// when the status was taken.
    #[serde(default)]
    pub counters: BTreeMap<String, u64>,
    /// The last failure.
    pub last_failure: Option<Failure>,
    /// The OS process id of a `process` child while its process runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub os_pid: Option<u32>,
    /// Seconds the current incarnation has been running (0 when not running).
    pub uptime_s: f64,
}

/// How bad an alarm is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// Worth knowing.
    Info,
    /// Degraded: the mission goes on.
    Warning,
    /// The mission cannot go on like this.
    Critical,
}

/// A condition an actor reports to the operator until it clears it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Alarm {
    /// Unique key, by convention `<actor>/<condition>` (e.g. `planner/no-path`).
    pub key: String,
    /// How bad.
    pub severity: Severity,
    /// One line for the operator.
    pub message: String,
    /// When it was raised (or last updated), microseconds since the Unix epoch.
    pub since_unix_us: u64,
}

/// The tree's alarms: any actor may raise, update and clear its own. Cheap to clone
/// (shared); get it from [`super::ChildContext::alarms`] or [`super::SupervisionTree::alarms`].
#[derive(Debug, Clone, Default)]
pub struct AlarmBoard {
    inner: Arc<Mutex<BTreeMap<String, Alarm>>>,
}

impl AlarmBoard {
    /// An empty board.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, BTreeMap<String, Alarm>> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Raise (or update) the alarm `key`. Logged when it is new or its severity changed (an
    /// info condition at INFO, anything worse at WARN); an update of the message alone (a
    /// status line refreshed every second) is silent.
    pub fn raise(&self, key: impl Into<String>, severity: Severity, message: impl Into<String>) {
        let key = key.into();
        let alarm =
            Alarm { key: key.clone(), severity, message: message.into(), since_unix_us: unix_us(SystemTime::now()) };
        let previous = self.lock().insert(key, alarm.clone());
        if previous.is_none_or(|p| p.severity != alarm.severity) {
            if alarm.severity == Severity::Info {
                tracing::info!(alarm = %alarm.key, message = %alarm.message, "condition raised");
            } else {
                tracing::warn!(alarm = %alarm.key, severity = ?alarm.severity, message = %alarm.message, "alarm raised");
            }
        }
    }

    /// Clear the alarm `key`; `true` if it was raised.
    pub fn clear(&self, key: &str) -> bool {
        let was = self.lock().remove(key).is_some();
        if was {
            tracing::info!(alarm = %key, "alarm cleared");
        }
        was
    }

    /// Every raised alarm, ordered by key.
    pub fn snapshot(&self) -> Vec<Alarm> {
        self.lock().values().cloned().collect()
    }
}

/// The whole of `glide status`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeStatus {
    /// The tree's name (the root supervisor's path).
    pub tree: String,
    /// `running`, `safe_state` (held until an operator reset) or `stopping`.
    pub mode: String,
    /// Every actor and supervisor, in start order (depth first).
    pub actors: Vec<ActorStatus>,
    /// Raised alarms.
    pub alarms: Vec<Alarm>,
    /// The structured state actors publish ([`super::PanelBoard`]), by key.
    #[serde(default)]
    pub panels: BTreeMap<String, serde_json::Value>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alarms_raise_update_clear() {
        let board = AlarmBoard::new();
        board.raise("planner/no-path", Severity::Warning, "no path to victim 3");
        board.raise("planner/no-path", Severity::Critical, "no path to any victim");
        board.raise("camera/stale", Severity::Info, "no frame for 1 s");
        let keys: Vec<_> = board.snapshot().into_iter().map(|a| (a.key, a.severity)).collect();
        assert_eq!(
            keys,
            vec![("camera/stale".to_string(), Severity::Info), ("planner/no-path".to_string(), Severity::Critical)]
        );
        assert!(board.clear("camera/stale"));
        assert!(!board.clear("camera/stale"));
        assert_eq!(board.snapshot().len(), 1);
    }

    /// A status from a process that predates the load fields still reads: depth 0, no
    /// counters.
    #[test]
    fn actor_status_without_load_fields_reads_with_defaults() {
        let line = r#"{"path":"ugv/planner","kind":"actor","restart":"permanent","state":"running",
            "incarnation":1,"restarts":0,"lost_messages":0,"refused_messages":0,"last_failure":null,
            "uptime_s":3.5}"#;
        let st: ActorStatus = serde_json::from_str(line).unwrap();
        assert_eq!((st.mailbox_depth, st.counters.len()), (0, 0));
        let mut with = st.clone();
        with.mailbox_depth = 4;
        with.counters.insert("recomputations".into(), 3);
        let json = serde_json::to_string(&with).unwrap();
        assert!(json.contains(r#""mailbox_depth":4,"counters":{"recomputations":3}"#), "{json}");
        assert_eq!(serde_json::from_str::<ActorStatus>(&json).unwrap(), with);
    }
}
