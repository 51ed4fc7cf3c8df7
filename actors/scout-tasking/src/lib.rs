//! Terrain-scout tasking: where the scouting UAV should look next.
//!
//! The target is the point `lead_offset_m` (15 m) ahead of the ground vehicle along its
//! current plan, measured by arc length from the vehicle's projection onto the plan; past
//! the plan's end the target continues on the straight line toward the next victim (and
//! stops there). [`tasker::ScoutTasker`] emits it as a `ScoutTask` at a configured rate;
//! time is an argument, so the lock-step simulator and the actor shell drive the same core.
//! [`node::ScoutTaskingNode`] holds the per-message logic around it (the latest plan, pose
//! and order, a check per tick), so both executors handle inputs identically.

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod config;
pub mod node;
pub mod path;
pub mod tasker;

pub use config::{AdaptiveLeadConfig, ScoutTaskingConfig};
pub use node::{ScoutTaskingMsg, ScoutTaskingNode, ScoutTaskingState};
pub use path::{lead_point, LeadPoint};
pub use tasker::{extension_target, ScoutInputs, ScoutTasker, TaskerState};
