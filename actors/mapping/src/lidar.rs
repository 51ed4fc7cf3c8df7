//! The LiDAR local window: the vehicle's own obstacle and free-space hits around it.

use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry, GridView};

use crate::MapInputError;

/// Largest accepted LiDAR window, cells (a 500 x 500 m window at 0.5 m).
const MAX_CELLS: usize = 1_000_000;

/// A small axis-aligned ENU grid of LiDAR evidence around the vehicle, in the
/// [`glide_messages::grid`] cell codes: [`CellState::Occupied`] where a return landed,
/// [`CellState::Free`] where beams passed through, [`CellState::Unknown`] where nothing
/// was seen (occluded or out of range). The simulator's *Local* setting is a 10 x 10 m
/// window (20 x 20 cells at 0.5 m); a real driver rasterises its point cloud into one.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LidarWindow {
    /// Where the window lies.
    pub geometry: GridGeometry,
    /// `geometry.len()` cell codes, row-major from the south-west corner.
    pub cells: Vec<u8>,
}

impl LidarWindow {
    /// A window of unknown cells.
    pub fn new(geometry: GridGeometry) -> Self {
        Self { geometry, cells: vec![CellState::Unknown as u8; geometry.len()] }
    }

    /// The window as a borrowed grid view.
    pub fn view(&self) -> Option<GridView<'_>> {
        GridView::new(self.geometry, &self.cells)
    }

    /// The code of cell `(x, y)`.
    pub fn state(&self, x: u32, y: u32) -> CellState {
        CellState::from_byte(self.cells[self.geometry.index(x, y)])
    }

    /// Set cell `(x, y)`; cells outside are ignored.
    pub fn set(&mut self, x: u32, y: u32, s: CellState) {
        if x < self.geometry.width && y < self.geometry.height {
            let i = self.geometry.index(x, y);
            self.cells[i] = s as u8;
        }
    }

    /// Check the window before it touches the map.
    pub fn validate(&self) -> Result<(), MapInputError> {
        let g = self.geometry;
        if !(g.resolution_m.is_finite() && g.resolution_m > 0.0 && g.resolution_m <= 100.0) {
            return Err(MapInputError::BadWindow("resolution must be in (0, 100] m"));
        }
        let far = Point2::new(
            g.origin.x + f64::from(g.width) * g.resolution_m,
            g.origin.y + f64::from(g.height) * g.resolution_m,
        );
        crate::raster::check_bounds([g.origin, far])?;
        if g.len() > MAX_CELLS {
            return Err(MapInputError::BadWindow("too many cells"));
        }
        if self.cells.len() != g.len() {
            return Err(MapInputError::BadWindow("cell buffer does not match the geometry"));
        }
        Ok(())
    }
}
