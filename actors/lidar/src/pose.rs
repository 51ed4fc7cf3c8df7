//! Where the vehicle was when each point was fired: a short history of timestamped poses,
//! interpolated, and where the sensor sits on the vehicle.

use std::collections::VecDeque;

use glide_messages::Pose2;

/// How far past its newest (or before its oldest) pose the history extrapolates, and how
/// long a single pose stands for, microseconds.
pub const MAX_EXTRAPOLATION_US: f64 = 500_000.0;

/// Poses kept (at 50 Hz, about a second: a revolution and its latency several times over).
pub const DEFAULT_CAPACITY: usize = 64;

/// The sensor's place on the vehicle, in the vehicle's frame at its pose's point (x
/// forward, y left, z up from the ground plane).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Mount {
    /// Forward of the pose's point, metres.
    pub x_m: f64,
    /// Left of it, metres.
    pub y_m: f64,
    /// Height of the sensor's origin above the ground plane, metres.
    pub z_m: f64,
    /// The sensor's forward axis from the vehicle's, radians, anticlockwise seen from above.
    pub yaw_rad: f64,
}

impl Mount {
    /// The sensor's ENU position (x, y) and forward heading for the vehicle at `pose`.
    pub fn sensor_at(&self, pose: Pose2) -> (f64, f64, f64) {
        let (s, c) = pose.heading_rad.sin_cos();
        (pose.x + c * self.x_m - s * self.y_m, pose.y + s * self.x_m + c * self.y_m, pose.heading_rad + self.yaw_rad)
    }
}

/// The smallest signed angle from `a` to `b`, radians.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (b - a).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// Pose `a` at `ta` and `b` at `tb`, linearly (heading the short way round), at `t`.
fn lerp(ta: f64, a: Pose2, tb: f64, b: Pose2, t: f64) -> Pose2 {
    let u = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
    Pose2::new(
        a.x + u * (b.x - a.x),
        a.y + u * (b.y - a.y),
        a.heading_rad + u * angle_diff(a.heading_rad, b.heading_rad),
    )
}

/// A short history of the vehicle's poses, oldest first, in strictly increasing time.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseHistory {
    samples: VecDeque<(u64, Pose2)>,
    capacity: usize,
}

impl Default for PoseHistory {
    fn default() -> Self {
        Self::new(DEFAULT_CAPACITY)
    }
}

impl PoseHistory {
    /// An empty history keeping the newest `capacity` poses (at least two).
    pub fn new(capacity: usize) -> Self {
        Self { samples: VecDeque::with_capacity(capacity.max(2)), capacity: capacity.max(2) }
    }

    /// Add the pose at `t_us` (vehicle clock). A pose not newer than the newest, or not
    /// finite, is refused (`false`).
    pub fn push(&mut self, t_us: u64, pose: Pose2) -> bool {
        let finite = pose.x.is_finite() && pose.y.is_finite() && pose.heading_rad.is_finite();
        if !finite || self.samples.back().is_some_and(|&(t, _)| t >= t_us) {
            return false;
        }
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back((t_us, pose));
        true
    }

    /// Poses held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when no pose is held.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The newest pose and its time.
    pub fn newest(&self) -> Option<(u64, Pose2)> {
        self.samples.back().copied()
    }

    /// The pose at `t_us`: interpolated between the poses around it, extrapolated from the
    /// two at the nearer end up to [`MAX_EXTRAPOLATION_US`] beyond it (a lone pose stands
    /// for that long); `None` further out or when empty.
    pub fn at(&self, t_us: f64) -> Option<Pose2> {
        let n = self.samples.len();
        let (t0, p0) = *self.samples.front()?;
        let (tn, _) = *self.samples.back()?;
        let (t0, tn) = (t0 as f64, tn as f64);
        if !t_us.is_finite() || t_us < t0 - MAX_EXTRAPOLATION_US || t_us > tn + MAX_EXTRAPOLATION_US {
            return None;
        }
        if n == 1 {
            return Some(p0);
        }
        let seg = if t_us <= t0 {
            0
        } else if t_us >= tn {
            n - 2
        } else {
            // The last sample at or before t.
            self.samples.partition_point(|&(t, _)| (t as f64) <= t_us).saturating_sub(1).min(n - 2)
        };
        let (ta, a) = self.samples[seg];
        let (tb, b) = self.samples[seg + 1];
        Some(lerp(ta as f64, a, tb as f64, b, t_us))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_the_short_way_round_and_extrapolates_a_little() {
        let mut h = PoseHistory::new(4);
        assert!(h.at(0.0).is_none());
        assert!(h.push(1_000, Pose2::new(0.0, 0.0, 3.0)));
        assert_eq!(h.at(1_200.0), Some(Pose2::new(0.0, 0.0, 3.0)), "a lone pose stands");
        assert!(h.push(2_000, Pose2::new(1.0, 2.0, -3.0)));
        assert!(!h.push(2_000, Pose2::new(9.0, 9.0, 0.0)), "not newer");
        let mid = h.at(1_500.0).unwrap();
        assert!((mid.x - 0.5).abs() < 1e-12 && (mid.y - 1.0).abs() < 1e-12);
        assert!((mid.heading_rad - (3.0 + (std::f64::consts::TAU - 6.0) / 2.0)).abs() < 1e-12, "{}", mid.heading_rad);
        let ahead = h.at(3_000.0).unwrap();
        assert!((ahead.x - 2.0).abs() < 1e-12);
        assert!(h.at(2_000.0 + MAX_EXTRAPOLATION_US + 1.0).is_none());
        for t in 3..8u64 {
            h.push(t * 1_000, Pose2::new(t as f64, 0.0, 0.0));
        }
        assert_eq!(h.len(), 4);
        assert!((h.at(5_250.0).unwrap().x - 5.25).abs() < 1e-12);
    }

    #[test]
    fn the_mount_turns_with_the_vehicle() {
        let m = Mount { x_m: 1.0, y_m: 0.5, z_m: 1.8, yaw_rad: 0.1 };
        let (x, y, h) = m.sensor_at(Pose2::new(10.0, 20.0, std::f64::consts::FRAC_PI_2));
        assert!((x - 9.5).abs() < 1e-12 && (y - 21.0).abs() < 1e-12 && (h - 1.6707963).abs() < 1e-6);
    }
}
