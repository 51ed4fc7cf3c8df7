//! What the LiDAR saw: obstacle points in the fleet's ENU frame, each standing for an
//! obstacle that may reach `extent_m` around it.
//!
//! A point cloud from a real LiDAR (ground removed, motion-compensated into ENU) feeds the
//! core as it is, its extent the sensor's range accuracy; a rasterised window feeds it as
//! the centres of its occupied cells, its extent half a cell
//! ([`ObstaclePoints::occupied_cells`]).

use glide_messages::grid::{CellState, GridView};
use glide_messages::Point2;

/// The largest extent a cloud may claim per point, metres (a coarser raster is not
/// evidence a vehicle can brake on).
pub const MAX_EXTENT_M: f64 = 2.0;

/// The largest number of points one cloud may carry (a VLP-32C revolution has about 60 000).
pub const MAX_POINTS: usize = 500_000;

/// One LiDAR observation of the obstacles around the vehicle.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ObstaclePoints {
    /// When the observation was made, microseconds of the vehicle's monotonic clock; `None`:
    /// the instant it reaches the core (a source that keeps no time, such as the simulated
    /// window).
    pub captured_us: Option<u64>,
    /// Obstacle points, fleet ENU, metres. Non-finite points (a beam without a return) are
    /// skipped.
    pub points: Vec<Point2>,
    /// How far around each point the obstacle it stands for may reach, metres.
    pub extent_m: f64,
}

/// Why a cloud was refused (the core keeps the evidence it had, which ages).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EvidenceError {
    /// The extent is not finite, negative or above [`MAX_EXTENT_M`].
    #[error("point extent {0} m is out of range: expected 0 ..= {MAX_EXTENT_M} m")]
    BadExtent(f64),
    /// More points than [`MAX_POINTS`].
    #[error("{0} points, more than the {MAX_POINTS} a cloud may carry")]
    TooManyPoints(usize),
    /// Captured after the instant it arrived.
    #[error("captured at {captured_us} us, after it arrived at {now_us} us")]
    FromTheFuture {
        /// The cloud's capture time, microseconds.
        captured_us: u64,
        /// When it arrived, microseconds.
        now_us: u64,
    },
}

impl ObstaclePoints {
    /// The centres of `view`'s occupied cells, each reaching half a cell around it (the cell
    /// is the LiDAR's claim: an obstacle somewhere in it), captured when it arrives.
    pub fn occupied_cells(view: &GridView<'_>) -> Self {
        let g = view.geometry;
        let mut points = Vec::new();
        for y in 0..g.height {
            for x in 0..g.width {
                if view.state(x, y) == CellState::Occupied {
                    points.push(g.center_of(x, y));
                }
            }
        }
        Self { captured_us: None, points, extent_m: g.resolution_m / 2.0 }
    }

    /// Check the cloud as it arrives at `now_us`.
    pub fn validate(&self, now_us: u64) -> Result<(), EvidenceError> {
        if !(self.extent_m.is_finite() && (0.0..=MAX_EXTENT_M).contains(&self.extent_m)) {
            return Err(EvidenceError::BadExtent(self.extent_m));
        }
        if self.points.len() > MAX_POINTS {
            return Err(EvidenceError::TooManyPoints(self.points.len()));
        }
        match self.captured_us {
            Some(captured_us) if captured_us > now_us => Err(EvidenceError::FromTheFuture { captured_us, now_us }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use glide_messages::grid::GridGeometry;

    use super::*;

    #[test]
    fn occupied_cells_become_their_centres() {
        let g = GridGeometry { origin: Point2::new(10.0, 20.0), resolution_m: 0.5, width: 4, height: 3 };
        let mut cells = vec![CellState::Free as u8; g.len()];
        cells[g.index(1, 2)] = CellState::Occupied as u8;
        cells[g.index(3, 0)] = CellState::Occupied as u8;
        cells[g.index(0, 0)] = CellState::Unknown as u8;
        let cloud = ObstaclePoints::occupied_cells(&GridView { geometry: g, cells: &cells });
        assert_eq!(cloud.points, vec![Point2::new(11.75, 20.25), Point2::new(10.75, 21.25)]);
        assert_eq!((cloud.extent_m, cloud.captured_us), (0.25, None));
        assert_eq!(cloud.validate(0), Ok(()));
    }

    #[test]
    fn a_cloud_that_cannot_be_evidence_is_refused() {
        let bad = |extent_m| ObstaclePoints { extent_m, ..Default::default() }.validate(5);
        assert_eq!(bad(f64::NAN).map_err(|e| matches!(e, EvidenceError::BadExtent(_))), Err(true));
        assert_eq!(bad(-0.1), Err(EvidenceError::BadExtent(-0.1)));
        assert_eq!(bad(3.0), Err(EvidenceError::BadExtent(3.0)));
        let late = ObstaclePoints { captured_us: Some(9), ..Default::default() };
        assert_eq!(late.validate(5), Err(EvidenceError::FromTheFuture { captured_us: 9, now_us: 5 }));
        let e = late.validate(5).unwrap_err().to_string();
        assert!(e.contains("after it arrived"), "{e}");
    }
}
