//! The autopilot bridge: MAVLink 2 to PX4.
//!
//! Pure cores (no tokio, no ractor): [`telemetry`] answers "attitude, fleet-ENU position,
//! height above ground at time t" by interpolation; [`clock`] maps PX4 boot time to the
//! companion's monotonic clock (TIMESYNC, min-RTT); [`offboard`] streams the scout's
//! setpoints and runs the mode/arm sequence; [`mission`] builds, uploads and starts the
//! searcher's survey as a PX4 mission; [`battery`] sends the UAV home when its battery runs
//! low; [`hold_decision`] decides what the UAV's safe state sends (hold position, unless PX4
//! is on its way home or down); [`signing`] loads keys; [`codec`] frames and
//! verifies; [`bridge::AutopilotCore`] ties them together, frames in and frames out.
//! [`sim::SimPx4`] is a byte-level simulated PX4 for the lock-step simulator.
//! [`actor`] is the thin shell on a real MAVLink connection.

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod battery;
pub mod bridge;
pub mod clock;
pub mod codec;
pub mod config;
pub mod frames;
pub mod geodesy;
#[cfg(feature = "shell")]
pub mod hold;
pub mod hold_decision;
pub mod link_state;
pub mod mission;
pub mod offboard;
pub mod series;
pub mod signing;
pub mod sim;
mod sim_battery;
mod sim_gnss;
mod sim_mission;
mod sim_return;
#[cfg(feature = "shell")]
pub mod supervision;
pub mod telemetry;
pub mod vehicle_state;

pub use battery::{BatteryConfig, ReturnState};
pub use bridge::AutopilotCore;
pub use config::{AutopilotConfig, OffboardConfig, SigningSection};
pub use link_state::{ClockMode, LinkState, SystemLock};
pub use mission::{Mission, MissionConfig, MissionPhase};
pub use offboard::OffboardPhase;
pub use telemetry::{TelemetryBuffer, TelemetryError, UavPose};
pub use vehicle_state::VehicleState;

/// The MAVLink dialect this bridge speaks, re-exported for peers (simulator, tests).
pub use mavlink::dialects::common as mavlink_common;
