//! Why an input could not be added to the map.

use thiserror::Error;

/// A rejected map input (obstacle report, observed area or LiDAR window). Outside input is
/// validated before it touches the map; nothing here panics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapInputError {
    /// A polygon needs at least three vertices.
    #[error("polygon has {0} vertices, at least 3 are needed")]
    TooFewVertices(usize),
    /// A polygon has more vertices than the wire format allows.
    #[error("polygon has {got} vertices, at most {max} are allowed")]
    TooManyVertices {
        /// Vertices received.
        got: usize,
        /// The limit.
        max: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("input holds a non-finite coordinate")]
    NonFinite,
    /// A coordinate lies farther from the fleet datum than any mission goes.
    #[error("coordinate {0:.0} m is beyond the {max:.0} m the map covers", max = crate::raster::MAX_COORD_M)]
    OutOfBounds(f64),
    /// The polygon's bounding box is larger than `max_polygon_extent_m`.
    #[error("polygon spans {extent_m:.1} m, more than the {max_m:.1} m allowed")]
    TooLarge {
        /// Largest side of its bounding box, metres.
        extent_m: f64,
        /// The configured limit, metres.
        max_m: f64,
    },
    /// A LiDAR window whose cell buffer does not match its geometry, or whose geometry is
    /// unusable (non-positive resolution, too many cells).
    #[error("LiDAR window is malformed: {0}")]
    BadWindow(&'static str),
    /// A keyframe of the map that does not fit it (a tile or window of the wrong size).
    #[error("map keyframe is malformed: {0}")]
    BadSnapshot(&'static str),
}
