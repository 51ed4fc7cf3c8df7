//! Firings to points in the sensor frame: x forward, y left, z up, metres.
//!
//! The conversion is ROS `velodyne_pointcloud`'s (`RawData::unpack`), from the VLP-32C
//! manual's spherical-to-Cartesian formulae: with `ω` the elevation, `α` the azimuth less
//! the laser's `rot_correction` (clockwise from forward), `d` the corrected distance,
//! `v` / `h` the vertical and horizontal offsets of the laser,
//!
//! ```text
//! r  = d cos ω − v sin ω
//! x  = r cos α + h sin α        (forward)
//! y  = −(r sin α − h cos α)     (left)
//! z  = d sin ω + v cos ω        (up)
//! ```
//!
//! with the HDL-64E's two-point distance correction where the calibration has one.

use crate::calibration::Calibration;
use crate::packet::{DataPacket, Firing, ReturnKind, ReturnMode, BLOCKS};

/// One return in the sensor frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPoint {
    /// Forward, metres.
    pub x: f64,
    /// Left, metres.
    pub y: f64,
    /// Up, metres.
    pub z: f64,
    /// The corrected range along the beam, metres.
    pub range_m: f64,
    /// Reflectivity, clamped to the laser's intensity limits.
    pub intensity: u8,
    /// The laser (channel), 0 ..= 31.
    pub laser: u8,
    /// Which return it is.
    pub kind: ReturnKind,
    /// When it was fired, microseconds on the clock the packet's time was given in.
    pub time_us: f64,
}

/// The point of one firing, fired `packet_time_us + firing.offset_us`; `None` for a firing
/// without a return (distance 0).
pub fn firing_point(firing: &Firing, calibration: &Calibration, packet_time_us: f64) -> Option<SensorPoint> {
    let raw = firing.measurement.distance;
    if raw == 0 {
        return None;
    }
    let laser = calibration.lasers.get(firing.channel)?;
    let c = &laser.correction;
    let distance = f64::from(raw) * calibration.distance_resolution_m + c.dist_correction;
    let (sin_az, cos_az) = firing.azimuth_deg.to_radians().sin_cos();
    // α = azimuth − rot_correction.
    let cos_a = cos_az * laser.cos_rot + sin_az * laser.sin_rot;
    let sin_a = sin_az * laser.cos_rot - cos_az * laser.sin_rot;
    let (v, h) = (c.vert_offset_correction, c.horiz_offset_correction);
    let (mut dx, mut dy) = (distance, distance);
    if c.two_point() {
        let r = distance * laser.cos_vert - v * laser.sin_vert;
        let xx = (r * sin_a - h * cos_a).abs();
        let yy = (r * cos_a + h * sin_a).abs();
        dx = distance + (c.dist_correction - c.dist_correction_x) * (xx - 2.4) / (25.04 - 2.4) + c.dist_correction_x
            - c.dist_correction;
        dy = distance + (c.dist_correction - c.dist_correction_y) * (yy - 1.93) / (25.04 - 1.93) + c.dist_correction_y
            - c.dist_correction;
    }
    // Velodyne's own frame (x right, y forward), then ROS's (x forward, y left).
    let right = (dx * laser.cos_vert - v * laser.sin_vert) * sin_a - h * cos_a;
    let forward = (dy * laser.cos_vert - v * laser.sin_vert) * cos_a + h * sin_a;
    let up = dy * laser.sin_vert + v * laser.cos_vert;
    let mut intensity = firing.measurement.reflectivity;
    if let Some(lo) = c.min_intensity {
        intensity = intensity.max(lo);
    }
    if let Some(hi) = c.max_intensity {
        intensity = intensity.min(hi);
    }
    Some(SensorPoint {
        x: forward,
        y: -right,
        z: up,
        range_m: distance,
        intensity,
        laser: firing.channel as u8,
        kind: firing.kind,
        time_us: packet_time_us + firing.offset_us,
    })
}

/// Append the returns of blocks `blocks` of `packet`, its first firing at `packet_time_us`.
///
/// In dual-return mode a strongest return equal to its pair's last return (same distance
/// and reflectivity: one surface, reported twice) is kept once, as the last return.
pub fn block_points(
    packet: &DataPacket,
    calibration: &Calibration,
    packet_time_us: f64,
    blocks: std::ops::Range<usize>,
    out: &mut Vec<SensorPoint>,
) {
    let dual = packet.return_mode == ReturnMode::Dual;
    for f in packet.firings_in(blocks) {
        if dual && !f.block.is_multiple_of(2) && packet.blocks[f.block - 1].channels[f.channel] == f.measurement {
            continue;
        }
        if let Some(p) = firing_point(&f, calibration, packet_time_us) {
            out.push(p);
        }
    }
}

/// Append every return of `packet`, its first firing at `packet_time_us`.
pub fn packet_points(packet: &DataPacket, calibration: &Calibration, packet_time_us: f64, out: &mut Vec<SensorPoint>) {
    block_points(packet, calibration, packet_time_us, 0..BLOCKS, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::{Block, Measurement, CHANNELS};

    #[test]
    fn a_return_lands_along_its_beam() {
        let cal = Calibration::vlp32c();
        let mut blocks = [Block { azimuth: 9_000, channels: [Measurement::default(); CHANNELS] }; BLOCKS];
        // Laser 5: elevation 0, azimuth offset −1.4°; 10 m at azimuth 90° (to the right).
        blocks[0].channels[5] = Measurement { distance: 2500, reflectivity: 7 };
        let p = DataPacket { blocks, timestamp_us: 0, return_mode: ReturnMode::Strongest };
        let mut out = Vec::new();
        packet_points(&p, &cal, 100.0, &mut out);
        assert_eq!(out.len(), 1);
        let q = out[0];
        let a = (90.0f64 - 1.4).to_radians();
        assert!((q.x - 10.0 * a.cos()).abs() < 1e-9 && (q.y + 10.0 * a.sin()).abs() < 1e-9 && q.z.abs() < 1e-12);
        assert!((q.time_us - (100.0 + 2.0 * 2.304)).abs() < 1e-9);
        assert_eq!((q.laser, q.intensity, q.range_m), (5, 7, 10.0));
    }
}
