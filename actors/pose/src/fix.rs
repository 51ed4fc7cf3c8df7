//! What a pose source produces: the vehicle's pose with its quality.

use glide_messages::Pose2;

use crate::quality::FixQuality;

/// Where a fix's heading came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HeadingOrigin {
    /// A true heading (HDT / THS of a dual-antenna unit, or an external localiser's yaw).
    TrueHeading,
    /// RMC's course over ground, while moving fast enough for it to mean the heading.
    Course,
    /// No heading measured yet: `heading_rad` is 0 and the lever arm is not applied.
    None,
}

/// One pose of the vehicle's body centre in the fleet's ENU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseFix {
    /// Position (east, north, metres) and heading (0 = east, counter-clockwise).
    pub pose: Pose2,
    /// Height of the body centre in the fleet frame (up), metres.
    pub z_m: f64,
    /// Speed over ground, m/s, when the source reports it.
    pub speed_mps: Option<f64>,
    /// Fix quality.
    pub quality: FixQuality,
    /// Horizontal position error (1σ, distance root mean square), metres, when known.
    pub position_sigma_m: Option<f64>,
    /// When the position was received (or, for the shared-memory service, stamped), µs of
    /// the host's monotonic clock.
    pub time_us: u64,
    /// When the heading in `pose` was measured, µs of the same clock; `None` before any.
    pub heading_time_us: Option<u64>,
    /// Where the heading came from.
    pub heading_origin: HeadingOrigin,
}
