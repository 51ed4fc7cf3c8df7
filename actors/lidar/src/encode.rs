//! A VLP-32C encoder: the packets the sensor would send over a scene of vertical walls and
//! boxes on flat ground, strongest return, with its firing timing and rotation.
//!
//! It inverts [`crate::points`] exactly for calibrations without two-point distance
//! corrections: each beam leaves from the laser's offset origin along its calibrated
//! direction, the nearest surface within range is its return, its distance quantised to
//! the calibration's unit. Pure: no clock, no socket; the simulator and the tests feed it
//! poses and times.

use glide_messages::Point2;

use crate::calibration::Calibration;
use crate::packet::{Block, DataPacket, Measurement, ReturnMode, BLOCKS, CHANNELS, HOUR_US, PACKET_LEN};
use crate::timing;

/// The VLP-32C's range, metres.
pub const MAX_RANGE_M: f64 = 200.0;

/// A vertical wall standing on the ground between two ENU points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// One end, ENU metres.
    pub a: Point2,
    /// The other end.
    pub b: Point2,
    /// Height above the ground, metres.
    pub height_m: f64,
}

/// An axis-aligned box standing on the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    /// South-west corner, ENU metres.
    pub min: Point2,
    /// North-east corner.
    pub max: Point2,
    /// Height above the ground, metres.
    pub height_m: f64,
}

/// What the sensor sees: flat ground at height 0 (unless `ground` is false) and obstacles.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Walls.
    pub walls: Vec<Wall>,
    /// Boxes.
    pub boxes: Vec<BoxObstacle>,
    /// Whether the ground plane returns.
    pub ground: bool,
}

/// The sensor's place in the scene at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorPose {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Height of the sensor's origin above the ground, metres.
    pub z: f64,
    /// The sensor's forward axis, radians anticlockwise from east.
    pub yaw_rad: f64,
}

/// How the simulated sensor runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoder {
    /// The calibration its beams follow.
    pub calibration: Calibration,
    /// The return mode it reports (dual repeats the one return in both blocks of a pair).
    pub return_mode: ReturnMode,
    /// Turns per second (the VLP-32C runs 5 to 20; 10 by default).
    pub rotation_hz: f64,
    /// Reflectivity of walls and boxes.
    pub obstacle_reflectivity: u8,
    /// Reflectivity of the ground.
    pub ground_reflectivity: u8,
}

impl Encoder {
    /// A VLP-32C with its built-in calibration, strongest return, 10 Hz.
    pub fn vlp32c() -> Self {
        Self {
            calibration: Calibration::vlp32c(),
            return_mode: ReturnMode::Strongest,
            rotation_hz: 10.0,
            obstacle_reflectivity: 100,
            ground_reflectivity: 20,
        }
    }

    /// Packets one turn takes (rounded up).
    pub fn packets_per_revolution(&self) -> usize {
        (1e6 / self.rotation_hz / timing::packet_period_us(self.return_mode)).ceil() as usize
    }

    /// `packets` packets, the first firing at `start_us` (sensor clock, microseconds; the
    /// packets carry it modulo the hour) with the sensor at azimuth `start_azimuth_deg`;
    /// `pose_at(t)` gives the sensor's pose `t` microseconds after `start_us`.
    pub fn encode(
        &self,
        scene: &Scene,
        pose_at: impl Fn(f64) -> SensorPose,
        start_us: f64,
        start_azimuth_deg: f64,
        packets: usize,
    ) -> Vec<[u8; PACKET_LEN]> {
        let deg_per_us = 360.0 * self.rotation_hz / 1e6;
        let period = timing::packet_period_us(self.return_mode);
        let dual = self.return_mode == ReturnMode::Dual;
        (0..packets)
            .map(|p| {
                let packet_t = p as f64 * period;
                let empty = Block { azimuth: 0, channels: [Measurement::default(); CHANNELS] };
                let mut blocks = [empty; BLOCKS];
                for b in 0..BLOCKS {
                    if dual && !b.is_multiple_of(2) {
                        blocks[b] = blocks[b - 1];
                        continue;
                    }
                    let seq_t = packet_t + timing::firing_offset_us(b, 0, self.return_mode);
                    let block_az = start_azimuth_deg + deg_per_us * seq_t;
                    blocks[b].azimuth = ((block_az * 100.0).round() as i64).rem_euclid(36_000) as u16;
                    for c in 0..CHANNELS {
                        let dt = timing::firing_offset_us(b, c, self.return_mode)
                            - timing::firing_offset_us(b, 0, self.return_mode);
                        let az = block_az + deg_per_us * dt;
                        let pose = pose_at(seq_t + dt);
                        blocks[b].channels[c] = self.fire(scene, pose, c, az);
                    }
                }
                let stamp = ((start_us + packet_t).round() as i64).rem_euclid(i64::from(HOUR_US)) as u32;
                DataPacket { blocks, timestamp_us: stamp, return_mode: self.return_mode }.to_bytes()
            })
            .collect()
    }

    /// One revolution and a packet more (so the wrap that closes it is sent) from a sensor
    /// standing at `pose`, starting at azimuth 0.
    pub fn encode_revolution(&self, scene: &Scene, pose: SensorPose, start_us: f64) -> Vec<[u8; PACKET_LEN]> {
        self.encode(scene, |_| pose, start_us, 0.0, self.packets_per_revolution() + 1)
    }

    /// Laser `channel` fired at azimuth `azimuth_deg` from `pose`.
    pub fn fire(&self, scene: &Scene, pose: SensorPose, channel: usize, azimuth_deg: f64) -> Measurement {
        let laser = &self.calibration.lasers[channel];
        let c = &laser.correction;
        let alpha = azimuth_deg.to_radians() - c.rot_correction;
        let (sin_a, cos_a) = alpha.sin_cos();
        let (cv, sv) = (laser.cos_vert, laser.sin_vert);
        let (v, h) = (c.vert_offset_correction, c.horiz_offset_correction);
        // The decoder's point is origin + d · direction (sensor frame, x forward, y left).
        let dir = (cv * cos_a, -cv * sin_a, sv);
        let origin = (-v * sv * cos_a + h * sin_a, -(-v * sv * sin_a - h * cos_a), v * cv);
        let (sy, cy) = pose.yaw_rad.sin_cos();
        let rot = |p: (f64, f64, f64)| (cy * p.0 - sy * p.1, sy * p.0 + cy * p.1, p.2);
        let (o, d) = (rot(origin), rot(dir));
        let o = (pose.x + o.0, pose.y + o.1, pose.z + o.2);
        match cast(scene, o, d) {
            Some((t, ground)) => {
                let raw = ((t - c.dist_correction) / self.calibration.distance_resolution_m).round();
                if !(1.0..=f64::from(u16::MAX)).contains(&raw) {
                    return Measurement::default();
                }
                let reflectivity = if ground { self.ground_reflectivity } else { self.obstacle_reflectivity };
                Measurement { distance: raw as u16, reflectivity }
            }
            None => Measurement::default(),
        }
    }
}

/// Where the ray `o + t d` (unit `d`) meets a vertical face from `a` to `b`, `0 ..= height`.
fn hit_face(o: (f64, f64, f64), d: (f64, f64, f64), a: Point2, b: Point2, height: f64) -> Option<f64> {
    let (ex, ey) = (b.x - a.x, b.y - a.y);
    let denom = d.0 * ey - d.1 * ex;
    if denom.abs() < 1e-12 {
        return None;
    }
    let (wx, wy) = (a.x - o.0, a.y - o.1);
    let t = (wx * ey - wy * ex) / denom;
    let s = (wx * d.1 - wy * d.0) / denom;
    let z = o.2 + t * d.2;
    (t > 1e-6 && (0.0..=1.0).contains(&s) && (0.0..=height).contains(&z)).then_some(t)
}

/// The nearest return along `o + t d`: its distance and whether it is the ground.
fn cast(scene: &Scene, o: (f64, f64, f64), d: (f64, f64, f64)) -> Option<(f64, bool)> {
    let mut best: Option<(f64, bool)> = None;
    let mut consider = |t: Option<f64>, ground: bool| {
        if let Some(t) = t.filter(|&t| t <= MAX_RANGE_M) {
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, ground));
            }
        }
    };
    if scene.ground && d.2 < 0.0 {
        consider(Some(-o.2 / d.2), true);
    }
    for w in &scene.walls {
        consider(hit_face(o, d, w.a, w.b, w.height_m), false);
    }
    for bx in &scene.boxes {
        let (lo, hi) = (bx.min, bx.max);
        let corners = [lo, Point2::new(hi.x, lo.y), hi, Point2::new(lo.x, hi.y)];
        for i in 0..4 {
            consider(hit_face(o, d, corners[i], corners[(i + 1) % 4], bx.height_m), false);
        }
        if d.2 != 0.0 {
            let t = (bx.height_m - o.2) / d.2;
            let (x, y) = (o.0 + t * d.0, o.1 + t * d.1);
            let inside = t > 1e-6 && x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y;
            consider(inside.then_some(t), false);
        }
    }
    best
}
