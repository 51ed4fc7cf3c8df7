//! Recovery from immobilisation.
//!
//! The vehicle is immobilised when motion has been commanded for `progress_window_s` and it
//! moved less than `min_progress_m` over that window. Then, as a pure state machine
//! ([`watchdog::RecoveryWatchdog`], time is an argument):
//!
//! 1. exactly one `RecoveryRequest` goes to the fleet (re-armed only once the vehicle has
//!    driven `rearm_progress_m` under tracking since it asked),
//! 2. the vehicle stops and the cells just ahead of its footprint (behind, when it was
//!    reversing) are reported as blocking, for the mapper to mark occupied,
//! 3. it backs off a short distance in reverse where the vehicle model allows reverse,
//! 4. it asks for a replan, and watching resumes.
//!
//! No path: when the planner has reported `NoPath` for `no_path_s` while the vehicle stood
//! (nearly) still — a wall closer than the turning radius, where the tracking controller
//! commands no motion and the immobilisation test cannot fire — the same local recovery runs
//! without a blocking area: one `RecoveryRequest` (reason `NoPath`) per episode, stop, back
//! off `no_path_back_off_m` straight in reverse, replan; at most `max_no_path_attempts`
//! times before the `NoPath` is left to stand.
//!
//! [`node::RecoveryNode`] holds the per-message logic around the watchdog (the latest pose,
//! a step per tracking command, the request taken out for the link), so the actor shell and
//! the lock-step simulator handle inputs identically.

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod blocking;
pub mod config;
pub mod node;
pub mod watchdog;

pub use blocking::BlockingArea;
pub use config::RecoveryConfig;
pub use node::{RecoveryMsg, RecoveryNode, RecoveryOut, RecoveryState};
pub use watchdog::{RecoveryPhase, RecoveryStep, RecoveryWatchdog, WatchdogState};
