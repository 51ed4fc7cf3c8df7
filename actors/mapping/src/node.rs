//! The mapping actor's per-message logic as a pure step function: [`MappingNode::handle`]
//! takes one input with the time it is handled at and emits the planning window when it
//! changed. The ractor shell ([`crate::actor`]) and the lock-step simulator both drive it,
//! so they run the same logic.
//!
//! No clock, runtime, channel or global is read here: time enters as `now_us`, the
//! vehicle's monotonic microseconds.

use std::sync::Arc;

use glide_messages::geometry::{Point2, Pose2};
/// The planning window the node emits (defined with the other in-vehicle messages).
pub use glide_messages::local::GridUpdate;
use glide_messages::wire::{ObservedArea, ObstacleReport};
use glide_params::UgvParams;

use crate::{LidarWindow, MapInputError, Mapper, MapperState, MappingConfig};

/// What the mapping node (and the actor around it) accepts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum MappingMsg {
    /// A scout's obstacle report.
    Obstacle(ObstacleReport),
    /// A scout's observed footprint.
    Observed(ObservedArea),
    /// The LiDAR local window.
    Lidar(LidarWindow),
    /// The area that immobilised the vehicle (the recovery watchdog's blocking area): held
    /// occupied from now for `hold_us` ([`Mapper::add_blocked`]).
    Blocked {
        /// The area's polygon in ENU (the blocking area's corners).
        footprint: Vec<Point2>,
        /// How long the area is held occupied, microseconds.
        hold_us: u64,
    },
    /// The vehicle's pose: re-centres the window and publishes what changed.
    Pose(Pose2),
}

/// The mapping node: a [`Mapper`] driven one message at a time.
///
/// Before it applies any message it moves the mapper's time to that message's `now_us`
/// ([`Mapper::advance`]), and a [`MappingMsg::Blocked`] is held from that time. The same
/// `(now_us, msg)` sequence always gives the same emissions.
#[derive(Debug, Clone)]
pub struct MappingNode {
    mapper: Mapper,
}

impl MappingNode {
    /// An empty map. Obstacles in the window are dilated by half of `ugv.width_m` plus
    /// `config.localisation_margin_m`.
    pub fn new(config: MappingConfig, ugv: &UgvParams) -> Self {
        Self { mapper: Mapper::new(config, ugv) }
    }

    /// This node bounded by the fleet's operating area ([`Mapper::set_area`]).
    pub fn with_area(mut self, area: Option<glide_messages::Area>) -> Self {
        self.mapper.set_area(area);
        self
    }

    /// Handle one input at `now_us`: advance the mapper's time, then apply the input. On
    /// [`MappingMsg::Pose`] the window is re-centred on the vehicle and, when it changed,
    /// emitted once through `emit`; no other input emits. A rejected input is returned as
    /// the `Err` and leaves the map as it was (the time advance still applies).
    pub fn handle(
        &mut self,
        now_us: u64,
        msg: MappingMsg,
        emit: &mut dyn FnMut(GridUpdate),
    ) -> Result<(), MapInputError> {
        self.mapper.advance(now_us);
        match msg {
            MappingMsg::Obstacle(r) => self.mapper.add_obstacle_report(&r),
            MappingMsg::Observed(a) => self.mapper.add_observed_area(&a),
            MappingMsg::Lidar(w) => self.mapper.add_lidar(&w),
            MappingMsg::Blocked { footprint, hold_us } => self.mapper.add_blocked(&footprint, now_us, hold_us),
            MappingMsg::Pose(p) => {
                if let Some(change) = self.mapper.refresh(p.position()) {
                    let view = self.mapper.view();
                    let encloses_area = self.mapper.window().encloses_area();
                    emit(GridUpdate { geometry: view.geometry, cells: Arc::from(view.cells), change, encloses_area });
                }
                Ok(())
            }
        }
    }

    /// What the node has learnt so far: its mapper's state (its config and area are the
    /// setup's). A node restored from it ([`MappingNode::restore`]) emits what this one
    /// does for the same inputs.
    pub fn snapshot(&self) -> MapperState {
        self.mapper.snapshot()
    }

    /// Take up `state` in place of what the node has learnt ([`Mapper::restore`]).
    pub fn restore(&mut self, state: MapperState) -> Result<(), MapInputError> {
        self.mapper.restore(state)
    }

    /// The mapper (map and window).
    pub fn mapper(&self) -> &Mapper {
        &self.mapper
    }

    /// The mapper, for direct edits (a simulator seeding the whole map in its ground-truth
    /// setting).
    pub fn mapper_mut(&mut self) -> &mut Mapper {
        &mut self.mapper
    }
}
