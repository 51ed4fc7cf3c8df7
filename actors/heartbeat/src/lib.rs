//! The heartbeat actor: every tree starts with it, so peers know the vehicle is alive.
//!
//! [`core`] makes the messages (pure, no runtime); [`shell`] publishes them over the `Link`
//! at [`HeartbeatConfig::rate_hz`]; [`AnnounceSafeState`] keeps publishing them, flagged,
//! while the vehicle holds its safe state.

#![warn(missing_docs, unreachable_pub)]

mod config;
pub mod core;
#[cfg(feature = "shell")]
mod safe_state;
#[cfg(feature = "shell")]
pub mod shell;
mod state;

pub use config::HeartbeatConfig;
#[cfg(feature = "shell")]
pub use safe_state::AnnounceSafeState;
#[cfg(feature = "shell")]
pub use shell::{child, HeartbeatActor, HeartbeatArgs, HeartbeatMsg, HeartbeatShared};
pub use state::{StateBoard, StateSnapshot};
