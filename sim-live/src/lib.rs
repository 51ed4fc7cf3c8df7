//! The live simulated world of `glide run --simulate`: the supervised UGV tree drives a
//! simulated GEM e6 in real time.
//!
//! The `world` child steps, on the wall clock, what the hardware would otherwise be: the
//! kinematic bicycle model (`glide_sim::vehicle`) under whatever the shared simulated
//! PACMOD applies, the LiDAR window (`glide_sim::sensors::lidar_window`) into mapping, and
//! the body-centre pose into every actor that follows the vehicle and the heartbeat. The
//! victims of the world (or of `[live] victims`) go to ordering as detections would, unless
//! `[live] announce_victims = false` (the fleet's own search reports them). Its panel `world`
//! shows the cart's true pose and the world's own judge (victims reached, contacts). It
//! plays the operator's part once: it asks drive-by-wire to engage when PACMOD stands by
//! (`engage = true`, the default), as a safety driver would at the start of a mission.
//!
//! For the UAVs, the `px4-sim` child is the autopilot crate's simulated PX4 on a UDP
//! socket, flying the simulator's multirotor model toward the offboard setpoint, and the
//! `camera-sim` child renders the world from the airframe's true pose into the vehicle's
//! camera service.
//!
//! For a ground vehicle in another process (the fleet launcher's), the `pacmod-sim` child
//! serves the same simulated PACMOD at the far end of a CAN-over-UDP tunnel.
//!
//! Only hardware is simulated: the actors are the ones `glide run` runs on the vehicle.

#![warn(missing_docs, unreachable_pub)]

pub mod camera;
mod config;
pub mod pacmod;
pub mod px4;
pub mod senses;
pub mod world;

pub use camera::{airframe_tap, camera_child, AirframeTap, RenderedCamera};
pub use config::{FixDrop, LiveConfig, PopUp, Senses};
pub use pacmod::pacmod_child;
pub use px4::px4_child;
pub use senses::SenseTargets;
pub use world::{child, engage_in_process, Engage, PacketSenses, VehicleOut, WorldSetup};
