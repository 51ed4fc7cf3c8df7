//! The GLIDE runtime: what every vehicle's process shares.
//!
//! * [`clock`]: the vehicle's monotonic clock that shells stamp their cores' inputs with.
//! * [`config`]: typed, validated configuration with errors that name the file, the key
//!   path and the line (the runtime-free `glide-params` crate, re-exported).
//! * [`isolation`]: actors hosted in child processes of the supervisor, over iceoryx2.
//! * [`link`]: the [`link::Link`] interface for inter-vehicle messages, and the in-process
//!   implementation (tests, several vehicles in one process).
//! * [`ports`]: loopback ports for processes that bind them later, safe from `bind(0)` races.
//! * [`sd_notify`]: systemd readiness and watchdog notifications.
//! * [`shm`]: zero-copy on-host transport over iceoryx2 (camera frames, grids).
//! * [`supervisor`]: the OTP-style supervision tree, stable actor handles, the safe state.
//! * [`control`]: the local control channel of a running process (`glide status`, `kill`).
//! * [`tap`]: what an actor shell shows a flight recorder (each step of its core).
//! * [`telemetry`]: tracing set-up (human or JSON).

#![warn(missing_docs, unreachable_pub)]
#![deny(unsafe_op_in_unsafe_fn)]

pub mod clock;
/// Typed, validated configuration (the `glide-params` crate).
pub use glide_params as config;
pub mod control;
pub mod isolation;
pub mod link;
pub mod ports;
pub mod sd_notify;
pub mod shm;
pub mod supervisor;
pub mod tap;
pub mod telemetry;
