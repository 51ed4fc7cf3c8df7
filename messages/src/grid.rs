//! The occupancy-grid view that mapping publishes and planning and ordering read.
//!
//! Cells are one byte each, row-major from the south-west corner (row 0 is the
//! southernmost, column 0 the westernmost). The same layout travels over iceoryx2 behind a
//! [`crate::shm::GridHeader`], so an external viewer reads it without a copy.

use crate::geometry::Point2;

/// What is known about one cell. The byte values are part of the shared-memory format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CellState {
    /// Never observed: planners treat it as traversable (optimistic).
    Unknown = 0,
    /// Observed free.
    Free = 1,
    /// Observed occupied: a hard obstacle.
    Occupied = 2,
}

impl CellState {
    /// The state of a raw cell byte; bytes other than the three codes read as occupied,
    /// the safe side.
    pub const fn from_byte(b: u8) -> CellState {
        match b {
            0 => CellState::Unknown,
            1 => CellState::Free,
            _ => CellState::Occupied,
        }
    }
}

/// Where a grid lies in the ENU frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridGeometry {
    /// ENU position of the south-west corner of cell (0, 0), metres.
    pub origin: Point2,
    /// Cell edge, metres.
    pub resolution_m: f64,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl GridGeometry {
    /// Number of cells.
    pub const fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True when the grid has no cell.
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell holding ENU point `p`, if inside.
    pub fn cell_of(&self, p: Point2) -> Option<(u32, u32)> {
        let cx = ((p.x - self.origin.x) / self.resolution_m).floor();
        let cy = ((p.y - self.origin.y) / self.resolution_m).floor();
        if cx >= 0.0 && cy >= 0.0 && cx < f64::from(self.width) && cy < f64::from(self.height) {
            Some((cx as u32, cy as u32))
        } else {
            None
        }
    }

    /// The ENU centre of cell `(x, y)`.
    pub fn center_of(&self, x: u32, y: u32) -> Point2 {
        Point2::new(
            self.origin.x + (f64::from(x) + 0.5) * self.resolution_m,
            self.origin.y + (f64::from(y) + 0.5) * self.resolution_m,
        )
    }

    /// Row-major index of cell `(x, y)`.
    pub const fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }
}

/// A borrowed grid: geometry plus one byte per cell (see [`CellState`]).
#[derive(Debug, Clone, Copy)]
pub struct GridView<'a> {
    /// Where the grid lies.
    pub geometry: GridGeometry,
    /// `geometry.len()` cell bytes, row-major.
    pub cells: &'a [u8],
}

impl<'a> GridView<'a> {
    /// A view, or `None` when the slice does not match the geometry.
    pub fn new(geometry: GridGeometry, cells: &'a [u8]) -> Option<Self> {
        (cells.len() == geometry.len()).then_some(Self { geometry, cells })
    }

    /// The state of cell `(x, y)`; outside the grid reads as unknown.
    pub fn state(&self, x: u32, y: u32) -> CellState {
        if x < self.geometry.width && y < self.geometry.height {
            CellState::from_byte(self.cells[self.geometry.index(x, y)])
        } else {
            CellState::Unknown
        }
    }

    /// The state at ENU point `p`; outside the grid reads as unknown.
    pub fn state_at(&self, p: Point2) -> CellState {
        match self.geometry.cell_of(p) {
            Some((x, y)) => self.state(x, y),
            None => CellState::Unknown,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_of_and_center_agree() {
        let g = GridGeometry { origin: Point2::new(-75.0, -75.0), resolution_m: 0.5, width: 300, height: 300 };
        let (x, y) = g.cell_of(Point2::new(0.1, -0.1)).unwrap();
        assert_eq!((x, y), (150, 149));
        let c = g.center_of(x, y);
        assert!((c.x - 0.25).abs() < 1e-9 && (c.y + 0.25).abs() < 1e-9);
        assert_eq!(g.cell_of(Point2::new(75.0, 0.0)), None);
    }

    #[test]
    fn view_rejects_wrong_length_and_reads_states() {
        let g = GridGeometry { origin: Point2::default(), resolution_m: 1.0, width: 2, height: 2 };
        assert!(GridView::new(g, &[0; 3]).is_none());
        let cells = [0, 1, 2, 7];
        let v = GridView::new(g, &cells).unwrap();
        assert_eq!(v.state(1, 0), CellState::Free);
        assert_eq!(v.state(0, 1), CellState::Occupied);
        assert_eq!(v.state(1, 1), CellState::Occupied);
        assert_eq!(v.state(5, 5), CellState::Unknown);
    }
}
