//! The ground vehicle's persistent traversability map (DESIGN.md §1).
//!
//! The pure core, called directly by the lock-step simulator and the benchmarks:
//!
//! - [`MissionMap`]: the mission map in the fleet ENU frame, stored as 64 x 64-cell tiles in a
//!   hash map keyed by tile coordinates, so it grows as the vehicle travels and nothing that
//!   scrolls out of the planning window is lost. Each cell holds a clamped log-odds value and
//!   an evidence-source flag ([`evidence`]): LiDAR evidence of an obstacle is never cleared by
//!   aerial "free".
//! - [`PlanningWindow`]: the planning window (300 x 300 cells at 0.5 m by default, any size by
//!   config), centred on the ego vehicle, as a [`glide_messages::grid::GridView`]-compatible
//!   byte buffer in which every occupied cell is dilated by the vehicle's half-width plus the
//!   localisation margin, so the planner may check the centre line of its motions only.
//! - [`Mapper`]: both together.
//! - [`node::MappingNode`]: the mapper driven one message at a time with the time it is
//!   handled at (advance, apply, publish the window on a pose when it changed): the step
//!   function the actor shell and the lock-step simulator both call.
//!
//! [`actor`] is the thin ractor shell around the node (the only module that imports ractor
//! or reads a clock); [`grid_service`] copies each window into the host's iceoryx2 grid
//! service for other processes.
//!
//! Inputs are [`glide_messages::wire::ObstacleReport`] polygons, [`glide_messages::wire::ObservedArea`]
//! footprints, the LiDAR local window ([`LidarWindow`]) and the recovery watchdog's blocking
//! areas ([`Mapper::add_blocked`]: held occupied for a given time, which the core takes as
//! input and never reads from a clock).

#![warn(missing_docs, unreachable_pub)]

#[cfg(feature = "shell")]
pub mod actor;
mod config;
mod error;
pub mod evidence;
#[cfg(feature = "shell")]
pub mod grid_service;
mod lidar;
mod map;
mod mapper;
pub mod node;
pub mod raster;
mod tile;
mod window;

pub use config::MappingConfig;
pub use error::MapInputError;
pub use lidar::LidarWindow;
pub use map::{CellRect, MapState, MissionMap};
pub use mapper::{Mapper, MapperState};
pub use tile::{CellIndex, TILE_CELLS};
pub use window::{PlanningWindow, WindowState};
