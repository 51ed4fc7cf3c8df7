//! Emergency braking: the last check between the ground vehicle's arbitrated command and
//! drive-by-wire.
//!
//! Every command is checked against the freshest LiDAR evidence (obstacle points, not the
//! map: [`evidence::ObstaclePoints`]) and the vehicle's pose and speed. When any point lies
//! inside the stopping envelope ([`envelope::StoppingEnvelope`]) — the cart's footprint
//! swept along the arc its command steers ([`sweep`], in closed form) for the reaction
//! distance `v × reaction_s`, the braking distance `v² / (2 × decel_mps2)` and a margin —
//! the command becomes a full brake with the road wheels held where they were, overriding
//! tracking and recovery alike, and an [`reason::BrakeReason`] says why (distance, speed).
//! Evidence or a pose older than `max_evidence_age_s` brakes the same way: a silent LiDAR
//! sees nothing. Braking lets go only once the envelope of the command to resume has stayed
//! clear for `clear_hold_s`.
//!
//! [`node::EmergencyBrakeNode`] is the step function; the actor shell (feature `shell`)
//! gives it the vehicle's clock, sends its commands on and raises the
//! `safety/emergency-brake` alarm.

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod config;
pub mod envelope;
pub mod evidence;
pub mod node;
pub mod reason;
pub mod sweep;

pub use config::EmergencyBrakeConfig;
pub use envelope::StoppingEnvelope;
pub use evidence::{EvidenceError, ObstaclePoints};
pub use node::{
    BrakeCounters, EmergencyBrakeMsg, EmergencyBrakeNode, EmergencyBrakeOut, EmergencyBrakeState, InputError,
};
pub use reason::{BrakeReason, Release};
pub use sweep::{Direction, Footprint};
