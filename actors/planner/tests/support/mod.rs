//! Grids for the planner tests.

#![allow(dead_code)]

use glide_messages::geometry::Point2;
use glide_messages::grid::{CellState, GridGeometry, GridView};

/// An owned window of `w x h` cells at 0.5 m with its south-west corner at `origin`.
pub(crate) struct Grid {
    /// Where it lies.
    pub(crate) geometry: GridGeometry,
    /// Cell codes.
    pub(crate) cells: Vec<u8>,
}

impl Grid {
    /// All unknown.
    pub(crate) fn new(w: u32, h: u32, origin: Point2) -> Self {
        let geometry = GridGeometry { origin, resolution_m: 0.5, width: w, height: h };
        Self { geometry, cells: vec![CellState::Unknown as u8; geometry.len()] }
    }

    /// The paper's window: 300 x 300 at 0.5 m centred on the ENU origin.
    pub(crate) fn window() -> Self {
        Self::new(300, 300, Point2::new(-75.0, -75.0))
    }

    /// Borrowed view.
    pub(crate) fn view(&self) -> GridView<'_> {
        GridView::new(self.geometry, &self.cells).unwrap()
    }

    /// Set one cell.
    pub(crate) fn set(&mut self, x: u32, y: u32, s: CellState) {
        if x < self.geometry.width && y < self.geometry.height {
            let i = self.geometry.index(x, y);
            self.cells[i] = s as u8;
        }
    }

    /// Mark every cell whose centre lies in the ENU box as occupied.
    pub(crate) fn block(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        for y in 0..self.geometry.height {
            for x in 0..self.geometry.width {
                let c = self.geometry.center_of(x, y);
                if c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1 {
                    self.set(x, y, CellState::Occupied);
                }
            }
        }
    }

    /// A U-shaped trap opening toward −x (west), its back wall at `back_x`, arms of
    /// `arm_len_m` along x and an inner half-width of `half_m` around y = 0, walls 1 m thick.
    pub(crate) fn u_trap(&mut self, back_x: f64, arm_len_m: f64, half_m: f64) {
        self.block(back_x, -half_m - 1.0, back_x + 1.0, half_m + 1.0);
        self.block(back_x - arm_len_m, half_m, back_x, half_m + 1.0);
        self.block(back_x - arm_len_m, -half_m - 1.0, back_x, -half_m);
    }
}
