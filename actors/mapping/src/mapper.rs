//! The mapping core the actor shell and the simulator drive: map plus window.

use glide_messages::geometry::Point2;
use glide_messages::grid::GridView;
use glide_messages::local::MapChange;
use glide_messages::wire::{ObservedArea, ObstacleReport};
use glide_params::UgvParams;

use crate::{LidarWindow, MapInputError, MapState, MappingConfig, MissionMap, PlanningWindow, WindowState};

/// The mission map and its planning window. Feed it inputs in any order, then call
/// [`Mapper::refresh`] with the vehicle's position to get the window and a change notice.
///
/// It never reads a clock: time enters as the `now_us` of [`Mapper::add_blocked`] and
/// [`Mapper::advance`] (the vehicle's monotonic microseconds; the actor shell passes
/// `glide_runtime::clock::monotonic_us()` and advances before every input, the lock-step
/// simulator passes simulated time). Only blocking-area holds depend on time.
#[derive(Debug, Clone)]
pub struct Mapper {
    config: MappingConfig,
    map: MissionMap,
    window: PlanningWindow,
}

/// What a [`Mapper`] has learnt: its map's and its window's state ([`Mapper::snapshot`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MapperState {
    /// The mission map's.
    pub map: MapState,
    /// The planning window's.
    pub window: WindowState,
}

impl Mapper {
    /// An empty map. Obstacles in the window are dilated by half of `ugv.width_m` plus
    /// `config.localisation_margin_m`.
    pub fn new(config: MappingConfig, ugv: &UgvParams) -> Self {
        let map = MissionMap::new(&config);
        let window = PlanningWindow::new(&config, config.inflation_radius_m(ugv));
        Self { config, map, window }
    }

    /// Bound the map by the fleet's operating area: the window reads everything outside it
    /// occupied (see [`PlanningWindow`]).
    pub fn set_area(&mut self, area: Option<glide_messages::Area>) {
        self.window.set_area(area);
    }

    /// What the mapper has learnt so far (everything but its config and area).
    pub fn snapshot(&self) -> MapperState {
        MapperState { map: self.map.snapshot(), window: self.window.snapshot() }
    }

    /// Take up `state` in place of what the mapper holds. A state that does not fit this
    /// mapper's config (tiles or window of another size) is refused; the window is checked
    /// first, so a refusal leaves the mapper as it was.
    pub fn restore(&mut self, state: MapperState) -> Result<(), MapInputError> {
        self.window.restore(state.window)?;
        self.map.restore(state.map)
    }

    /// The config it was built with.
    pub fn config(&self) -> &MappingConfig {
        &self.config
    }

    /// Add a scout's obstacle report.
    pub fn add_obstacle_report(&mut self, report: &ObstacleReport) -> Result<(), MapInputError> {
        self.map.add_obstacle_report(report)
    }

    /// Add a scout's observed footprint.
    pub fn add_observed_area(&mut self, area: &ObservedArea) -> Result<(), MapInputError> {
        self.map.add_observed_area(area)
    }

    /// Add the LiDAR local window.
    pub fn add_lidar(&mut self, window: &LidarWindow) -> Result<(), MapInputError> {
        self.map.add_lidar(window)
    }

    /// Add the area that immobilised the vehicle (the recovery watchdog's blocking area, as a
    /// polygon): the cells whose centre lies inside become occupied at once and stay so,
    /// whatever misses arrive, until `now_us + hold_us`; see [`MissionMap::add_blocked`].
    /// The next [`Mapper::refresh`] reports them with `new_obstacles` set.
    pub fn add_blocked(&mut self, footprint: &[Point2], now_us: u64, hold_us: u64) -> Result<(), MapInputError> {
        self.map.add_blocked(footprint, now_us, hold_us)
    }

    /// Move time to `now_us`, releasing the holds that end at or before it; see
    /// [`MissionMap::advance`]. One comparison while no hold is due.
    pub fn advance(&mut self, now_us: u64) {
        self.map.advance(now_us);
    }

    /// Update the planning window for the vehicle at `ego`; `None` when it did not change.
    pub fn refresh(&mut self, ego: Point2) -> Option<MapChange> {
        self.window.refresh(&mut self.map, ego)
    }

    /// The planning window as published.
    pub fn view(&self) -> GridView<'_> {
        self.window.view()
    }

    /// The planning window.
    pub fn window(&self) -> &PlanningWindow {
        &self.window
    }

    /// The mission map.
    pub fn map(&self) -> &MissionMap {
        &self.map
    }

    /// The mission map, for direct edits (tests, the simulator's ground-truth mode).
    pub fn map_mut(&mut self) -> &mut MissionMap {
        &mut self.map
    }
}
