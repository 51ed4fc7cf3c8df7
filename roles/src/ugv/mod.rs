//! The ground vehicle's data flow.
//!
//! ```text
//! pose source ──pose──▶ mapping, planner, ordering, scout tasking, emergency brake (body centre);
//!                       tracking, recovery (rear axle); clearance on the window ──▶ recovery
//! LiDAR ──window──▶ mapping; its occupied cells as points ──▶ emergency brake
//!       ──point cloud──▶ emergency brake
//! fleet link ──obstacle reports, observed areas──▶ mapping; victim detections ──▶ victim list ──▶ ordering
//! mapping ──grid──▶ planner, ordering, the host's grid service
//! ordering ──order──▶ planner (first victim), scout tasking (first and second)
//! planner ──plan──▶ tracking (rear-axle poses), scout tasking; its status ──▶ recovery;
//!                   an unreachable target ──▶ ordering (given up), the mission's progress
//! fleet link ──observed areas──▶ departure check (counted)
//! tracking ──command──▶ departure check ──▶ recovery ──arbitrated command──▶ area guard ──▶ emergency brake ──▶ drive-by-wire
//!                                 ──blocking area──▶ mapping (held as the vehicle's own evidence)
//!                                 ──replan──▶ planner
//! tracking ──arrival──▶ ordering (the victim is done), the mission's progress
//! ```
//!
//! Before the vehicle first sets off, the departure check holds tracking's commands until
//! the scout's first frames have arrived (see [`Departure`]). Arbitration is explicit: recovery answers every tracking command, and the actuator gets
//! recovery's override while it has one, tracking's command otherwise; either brakes
//! instead when it would carry the footprint out of the fleet's operating area. Last, the
//! emergency brake answers every command with itself or a full brake when the freshest
//! LiDAR points lie inside the stopping envelope (or the LiDAR or the pose has gone
//! silent). No command reaches drive-by-wire without passing recovery and the emergency
//! brake, so either restarting leaves the actuator without commands and its deadman brakes.

mod area_guard;
mod clearance;
mod config;
mod departure;
mod flow;
mod node_state;
mod victims;
mod wiring;

pub use area_guard::{keep_inside, stays_inside, AREA_MARGIN_M};
pub use clearance::{clearance, LOOK_M};
pub use config::UgvConfig;
pub use departure::{Departure, DepartureConfig, DepartureState};
pub use flow::{RestoreError, UgvFlow, UgvFlowState, UgvNode, UgvSinks};
pub use node_state::NodeState;
pub use victims::{VictimList, SAME_VICTIM_M};
pub use wiring::{arbitrate, Delivery, UgvOutput, UgvWiring, WiringState};
