//! Supervision: the OTP-style tree that keeps a vehicle's actors alive.
//!
//! Built on ractor 0.16, which gives links and supervision events but no restart
//! strategies. `ractor-supervisor` 0.2 was evaluated and not used: it names children in
//! ractor's process-global registry (two trees in one process collide, restarts race the
//! old name's release, papered over with a 10 ms sleep), has no stable handles, no lost-
//! message accounting, stops siblings with `kill` instead of an ordered stop with a
//! timeout, and keeps its restart budget per supervisor rather than per child.
//!
//! # Semantics (Erlang/OTP)
//!
//! * Strategies ([`Strategy`]): `one_for_one`, `one_for_all`, `rest_for_one`.
//! * Restart types ([`RestartType`]): `permanent`, `transient` (only after a failure),
//!   `temporary` (never).
//! * Restart intensity ([`RestartIntensity`], OTP default 1 in 5 s) and [`Backoff`] are set
//!   **per child** (defaults from the [`SupervisorSpec`]); the drive-by-wire actor restarts
//!   with [`Backoff::NONE`].
//! * A failure is a returned error, a panic in any handler (ractor catches it), a failed or
//!   panicking `pre_start` (ractor only fails the spawn; we count it as a failure of the
//!   child and retry by policy), or a fault injection (`glide kill`).
//! * Children start in order (a supervisor's initial start completes before its parent
//!   starts the next sibling) and stop in reverse order, each within its shutdown timeout,
//!   after which it is killed.
//! * A child exceeding its intensity makes its supervisor stop all its children and fail:
//!   the parent handles that like any failure. At the root this engages the vehicle's
//!   [`SafeState`] (first, then the children are stopped: the brake frames must not wait
//!   for shutdown timeouts), which holds until an operator reset
//!   ([`SupervisionTree::reset`]); the tree refuses to shut down meanwhile. A child of the
//!   root that stands in for the physical world under `--simulate` is declared with
//!   [`ChildSpec::runs_through_safe_state`]: it is not stopped, so the simulated vehicle
//!   goes on moving and is braked or held by the safe state as the real one would be. Actuator actors
//!   should stop commanding when [`TreeView::mode`] is [`TreeMode::SafeState`], for the
//!   moment between the hook engaging and their own stop.
//! * Unlike OTP, which counts the restarts of all children of a supervisor together, the
//!   budget is per child, so a flapping camera cannot use up the drive-by-wire's.
//! * Every start, failure, restart and escalation is a tracing event with the actor path
//!   (`actor`), `cause` and `restarts`/`incarnation`; the same facts arrive as
//!   [`TreeEvent`]s to subscribers.
//!
//! # Declaring a child (actor crates)
//!
//! An actor crate exposes a function that makes its [`ChildSpec`]. The factory runs for
//! every incarnation and builds a fresh actor value plus its `pre_start` arguments:
//!
//! ```ignore
//! use glide_runtime::supervisor::{ChildSpec, RestartType, Backoff, StartError};
//!
//! pub fn child(cfg: PlannerConfig) -> ChildSpec {
//!     ChildSpec::new("planner", RestartType::Permanent, move |ctx| {
//!         // Peers by name: stable across their restarts, valid before they start.
//!         let tracking = ctx.handle::<TrackingMsg>("tracking")?;
//!         let alarms = ctx.alarms().clone();
//!         Ok((PlannerActor, PlannerArgs { cfg: cfg.clone(), tracking, alarms }))
//!     })
//! }
//!
//! // Drive-by-wire: restart at once, a few times per second at most.
//! ChildSpec::new("drive-by-wire", RestartType::Permanent, factory)
//!     .with_backoff(Backoff::NONE)
//!     .with_intensity(RestartIntensity { max_restarts: 3, period: Duration::from_secs(1) });
//! ```
//!
//! Hardware adapters read [`ChildContext::hardware`] (or implement [`Adapter`]) to build the
//! real driver or its simulated twin (`glide run --simulate`).
//!
//! # Reaching peers
//!
//! [`Registry::handle`] (also [`ChildContext::handle`]) returns a [`Handle<M>`] by full path
//! (`ugv/planner`) or unique name (`planner`). [`Handle::send`] returns `Err` with the
//! message when it cannot be accepted; during a restart messages are buffered (bounded) and
//! flushed in order into the new incarnation. [`Handle::call`] is the ask/reply form with a
//! timeout. See [`handle`](self::Handle) for the exact delivery contract and how lost
//! messages are counted.
//!
//! # Status lines and alarms
//!
//! `glide status` shows, per actor, path, state, incarnation, restarts, lost and refused
//! messages, its mailbox depth (sent through its handle and not handled yet), the counters
//! it publishes, the last failure and uptime ([`ActorStatus`]), plus the alarms on the
//! tree's [`AlarmBoard`]: `ctx.alarms().raise("planner/no-path", Severity::Warning, "...")`,
//! and `clear("planner/no-path")` when it is over.
//!
//! A counter is an `Arc<AtomicU64>` the actor increments, attached to its spec with
//! [`ChildSpec::with_counter`]; it is read on every status query and, being the caller's,
//! keeps counting across restarts:
//!
//! ```ignore
//! let recomputations = Arc::new(AtomicU64::new(0));
//! ChildSpec::new("ordering", RestartType::Permanent, factory)
//!     .with_counter("recomputations", recomputations.clone());
//! ```
//!
//! # Process isolation
//!
//! A child process is supervised through an actor that owns it (see
//! [`crate::isolation`]): its `pre_start` spawns the process, it fails (returns `Err` from
//! a handler) when the process exits unexpectedly, and its `post_stop` terminates the
//! process. Declare it with [`ChildSpec::new`] and mark it [`ChildSpec::as_process`];
//! restart strategy, intensity, handles and status then apply unchanged, and the shell
//! records the process id for `glide status` through [`ChildContext::os_pid`]. A vehicle
//! config asks for it per child: `[supervisor.children.<name>] isolation = "process"`.
//!
//! # Limits
//!
//! A supervisor awaits each child's `pre_start` inside its own handler, as OTP's
//! `start_link` does: a child must not `call` its own supervisor from `pre_start`.

mod actor;
mod config;
mod handle;
mod hardware;
mod panels;
mod peer;
mod readiness;
mod registry;
mod restart;
mod safe_state;
mod spec;
mod status;
mod tree;
mod wrapper;

pub use actor::{HoldError, ResetError, ShutdownError, SupervisorMsg};
pub use config::{ChildPolicy, Isolation, SupervisorConfig};
pub use handle::{CallError, Handle, SendError};
pub use hardware::{Adapter, Hardware};
pub use panels::PanelBoard;
pub use peer::Peer;
pub use readiness::Readiness;
pub use registry::{ChildKind, LookupError, OsPid, Registry};
pub use restart::{Backoff, RestartIntensity, RestartLog, RestartType, Strategy};
pub use safe_state::{OperatorReset, SafeState, SafeStateSet};
pub use spec::{ChildContext, ChildSpec, StartError, SupervisorSpec};
pub use status::{unix_us, ActorStatus, Alarm, AlarmBoard, ChildState, Failure, Severity, TreeStatus};
pub use tree::{KillError, SupervisionTree, TreeError, TreeEvent, TreeMode, TreeView};
