//! The tracking controller: follows the planner's path within the cart's actuator limits.
//!
//! Pure pursuit with a speed-dependent lookahead chooses the road-wheel angle; a speed
//! setpoint is shaped from the cruise speed, the curvature ahead, the distance to the goal
//! and the steering's lag (the GEM e6's steering slews at 10°/s²: after a replan that turns
//! the other way it needs seconds to get there, and the speed is held down so that the
//! vehicle does not drift off the path meanwhile), then corrected by a PID on the measured
//! speed. The drive-by-wire envelope runs the
//! pedal loop on that setpoint (it owns accelerator and brake pedals); this controller only
//! adds an explicit brake request when the vehicle is faster than the shaped speed (downhill,
//! a late slowdown) and a holding brake at standstill. Steering is rate- and
//! acceleration-limited here in road-wheel terms ([`steering::SteeringLimiter`]); the
//! envelope clamps again before the bus.
//!
//! Time is an argument (`now_s`): the same core runs in the lock-step simulator and the
//! actor shell. [`node::TrackingNode`] holds the per-message logic around it (the latest
//! plan and pose, a step per tick), so both executors handle inputs identically.
//! Non-finite inputs never reach an output: the controller brakes instead.

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
pub mod config;
pub mod controller;
pub mod node;
pub mod path;
pub mod speed;
pub mod steering;

pub use config::TrackingConfig;
pub use controller::{Arrival, ControllerState, SpeedLimit, TrackingController};
pub use node::{TrackingMsg, TrackingNode, TrackingOut, TrackingState};
pub use steering::SteeringLimiter;
