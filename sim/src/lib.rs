//! The GLIDE simulator (DESIGN.md §2): it replaces only the hardware.
//!
//! - [`world`]: the TOML world-file format and its validation; [`generator`]: the
//!   ablation's procedural worlds with fixed parameters.
//! - Simulated hardware: [`vehicle`] (kinematic bicycle model of the GEM e6 behind the
//!   simulated PACMOD), [`scout`] (the terrain scout's airframe), [`sensors`] (the LiDAR
//!   window, the field model's georegistration error), [`aerial_detector`] (the pixel boxes
//!   of the scout's obstacle detector, which the scout's geolocation core turns into
//!   reports), [`camera`] (the rendered nadir camera).
//! - [`mission`]: the lock-step mission loop that calls the same pure cores the actors wrap;
//!   [`ablation`]: the paper's Table I; [`hardware`]: its Table II on the hardware scenes'
//!   world files; [`svg`]: the picture of a run; [`figures`]: the tables as bar charts and
//!   the settings' trajectories on one world; [`fleet_link`]: the in-memory link between the
//!   simulated vehicles.

#![warn(missing_docs, unreachable_pub)]

pub mod ablation;
pub mod aerial_detector;
pub mod boundaries;
pub mod camera;
pub mod cell_stats;
pub mod config;
pub mod drive;
pub mod figures;
pub mod fleet_link;
pub mod generator;
pub mod geometry;
pub mod hardware;
pub mod mission;
pub mod paper;
mod pool;
pub mod record;
pub mod replay;
pub mod scout;
pub mod scout_stack;
pub mod sensors;
pub mod svg;
pub mod time_use;
pub mod truth;
pub mod vehicle;
pub mod vehicle_file;
pub mod world;

pub use config::{PerceptionMode, Setting, SimConfig};
pub use generator::{generate, Difficulty};
pub use mission::{run_mission, Failure, MissionResult, MissionTrace, RunOptions};
pub use truth::TruthGrid;
pub use vehicle_file::UgvFile;
pub use world::{World, WorldError, WorldFile};
