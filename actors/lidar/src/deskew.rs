//! Motion compensation: each point placed in fleet ENU with the vehicle's pose at the
//! instant it was fired.
//!
//! Over one 100 ms revolution a cart at 5 m/s moves half a metre; placing the whole
//! revolution with one pose smears every surface by up to that much. Here each point takes
//! the pose the [`PoseHistory`] interpolates at its firing time, so a static scene comes out
//! static, and the revolution is referred to one time (its end) only for the vehicle's
//! position the window is centred on.

use glide_messages::Pose2;

use crate::points::SensorPoint;
use crate::pose::{Mount, PoseHistory};

/// A return in fleet ENU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnuPoint {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Height above the vehicle's ground plane, metres.
    pub z: f64,
    /// East of the sensor when it fired, metres.
    pub origin_x: f64,
    /// North of the sensor when it fired, metres.
    pub origin_y: f64,
    /// Range along the beam, metres.
    pub range_m: f64,
    /// When it was fired, vehicle clock, microseconds.
    pub time_us: f64,
}

/// Why a revolution could not be placed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DeskewError {
    /// No pose near enough to a point's firing time.
    #[error("no vehicle pose within reach of {0} us")]
    NoPose(f64),
}

/// `p`, fired with the vehicle at `pose`, in ENU.
pub fn place(p: &SensorPoint, pose: Pose2, mount: &Mount) -> EnuPoint {
    let (sx, sy, heading) = mount.sensor_at(pose);
    let (s, c) = heading.sin_cos();
    EnuPoint {
        x: sx + c * p.x - s * p.y,
        y: sy + s * p.x + c * p.y,
        z: mount.z_m + p.z,
        origin_x: sx,
        origin_y: sy,
        range_m: p.range_m,
        time_us: p.time_us,
    }
}

/// Every point with the pose at its own firing time (times on the history's clock).
pub fn deskew(points: &[SensorPoint], history: &PoseHistory, mount: &Mount) -> Result<Vec<EnuPoint>, DeskewError> {
    let mut out = Vec::with_capacity(points.len());
    deskew_into(points, history, mount, &mut out)?;
    Ok(out)
}

/// [`deskew`] into a buffer it clears first.
pub fn deskew_into(
    points: &[SensorPoint],
    history: &PoseHistory,
    mount: &Mount,
    out: &mut Vec<EnuPoint>,
) -> Result<(), DeskewError> {
    out.clear();
    // Points come in firing order; poses change slowly next to the firing rate, so one
    // interpolation per firing sequence's worth of points (55 µs) is exact enough (5 m/s:
    // 0.3 mm) and saves most of the work.
    let mut cached: Option<(f64, Pose2)> = None;
    for p in points {
        let pose = match cached {
            Some((t, pose)) if (p.time_us - t).abs() < 50.0 => pose,
            _ => {
                let pose = history.at(p.time_us).ok_or(DeskewError::NoPose(p.time_us))?;
                cached = Some((p.time_us, pose));
                pose
            }
        };
        out.push(place(p, pose, mount));
    }
    Ok(())
}

/// Every point with one pose (no motion compensation), for comparison and for a vehicle
/// known to stand still.
pub fn place_all(points: &[SensorPoint], pose: Pose2, mount: &Mount) -> Vec<EnuPoint> {
    points.iter().map(|p| place(p, pose, mount)).collect()
}
