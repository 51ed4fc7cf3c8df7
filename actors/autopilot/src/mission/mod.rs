//! The goal searcher's survey as a PX4 mission: flown by PX4 in AUTO.MISSION, so it goes on
//! without the companion computer.
//!
//! Sources: a QGroundControl `.plan` file ([`plan`]) or, without one, a lawn-mower generated
//! over the geofence ([`survey`], on [`geometry`]); [`build`] turns either into a checked
//! [`Mission`] (positions inside the geofence, altitudes within the configured band). The
//! bridge uploads it with the MAVLink mission protocol ([`upload`]) and starts and follows
//! it ([`controller`]); a restarted companion that finds PX4 flying a mission reads it back
//! ([`readback`]) to tell whether it is its own; [`config`] is `[autopilot.mission]`.

pub mod build;
pub mod config;
pub mod controller;
pub mod geometry;
pub mod item;
pub mod plan;
pub mod readback;
pub mod survey;
pub mod upload;

pub use build::{load, MissionError};
pub use config::MissionConfig;
pub use controller::{MissionController, MissionPhase, MissionStatus};
pub use item::{Mission, MissionItem};
pub use plan::{Plan, PlanError};
