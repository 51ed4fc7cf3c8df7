//! An `Odometry` as a [`PoseFix`] in the fleet's ENU frame.
//!
//! * **Frame**: the stack's pose frame (`header.frame_id`, `map` or `odom`) is ENU by
//!   REP-103; [`FrameOffset`] says where its origin lies in the fleet frame and how far its
//!   x axis is turned from east (counter-clockwise). A point `p` of the stack is
//!   `offset + R(yaw) · p` in the fleet frame, its height `up_m + z`; the vehicle's yaw is the
//!   quaternion's yaw plus the offset's, wrapped to (−π, π]. The pose is `base_link`'s (the
//!   stack's body frame), taken as the body centre.
//! * **Yaw**: of the normalised quaternion, `atan2(2(wz + xy), 1 − 2(y² + z²))` (the Z of a
//!   Z-Y-X decomposition; exact for a level vehicle and what the planner's 2-D pose needs).
//! * **Sigma**: `position_sigma_m` is the square root of the larger eigenvalue of the
//!   covariance's x/y block — the 1σ error along the worst horizontal direction, which a
//!   rotation of the frame does not change (DRMS, the NMEA source's measure, is the root of
//!   the trace: never smaller than this by more than √2). A block with a negative or
//!   all-zero diagonal (ROS's "not known") gives no sigma, and the gate cannot pass the fix
//!   on it.
//! * **Quality**: [`FixQuality::DeadReckoning`] always: a fused odometry has no RTK state,
//!   and the gate passes it only on its sigma (`gate.max_position_sigma_m`, which the
//!   config requires for this kind).
//! * **Time**: ROS time is UNIX time; the fix's time on the vehicle clock is now minus the
//!   message's age by the host's UNIX clock, so the gate sees the age the stack's stamp
//!   says (a stamp in the future stays in the future: the gate bounds both directions).
//! * **Speed**: the twist's horizontal speed (`linear` is in `child_frame_id`, the body).

use glide_messages::Pose2;

use super::cdr::{decode_odometry, CdrError};
use super::odometry::Odometry;
use crate::config::FrameOffset;
use crate::enu::wrap_pi;
use crate::fix::{HeadingOrigin, PoseFix};
use crate::quality::FixQuality;

/// Why a decoded message gives no fix.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// The orientation quaternion has (almost) no length: its norm.
    #[error("pose.pose.orientation is not a rotation (its norm is {0:e})")]
    DegenerateQuaternion(f64),
}

/// Payloads dropped, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RosCounts {
    /// Payloads received.
    pub payloads: u64,
    /// Fixes handed out.
    pub fixes: u64,
    /// Ended before the message did.
    pub truncated: u64,
    /// Not plain CDR.
    pub bad_encapsulation: u64,
    /// A frame id too long, unterminated or not UTF-8.
    pub bad_string: u64,
    /// `nanosec` out of range.
    pub bad_stamp: u64,
    /// A NaN or infinite value.
    pub not_finite: u64,
    /// An orientation that is not a rotation.
    pub degenerate_quaternion: u64,
}

impl RosCounts {
    /// Payloads dropped, all reasons.
    pub fn rejected(&self) -> u64 {
        self.truncated
            + self.bad_encapsulation
            + self.bad_string
            + self.bad_stamp
            + self.not_finite
            + self.degenerate_quaternion
    }

    fn count_decode(&mut self, e: &CdrError) {
        let slot = match e {
            CdrError::Truncated { .. } => &mut self.truncated,
            CdrError::BadEncapsulation(_) => &mut self.bad_encapsulation,
            CdrError::BadString { .. } => &mut self.bad_string,
            CdrError::BadStamp(_) => &mut self.bad_stamp,
            CdrError::NotFinite(_) => &mut self.not_finite,
        };
        *slot += 1;
    }
}

/// Why a payload was dropped.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PayloadError {
    /// It is not an `Odometry`.
    #[error(transparent)]
    Decode(#[from] CdrError),
    /// It is one, but gives no pose.
    #[error(transparent)]
    Convert(#[from] ConvertError),
}

/// The yaw (ENU, radians) of quaternion `q` = (x, y, z, w), normalised first.
pub fn quaternion_yaw(q: [f64; 4]) -> Result<f64, ConvertError> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(n > 1e-9 && n.is_finite()) {
        return Err(ConvertError::DegenerateQuaternion(n));
    }
    let [x, y, z, w] = q.map(|v| v / n);
    Ok((2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)))
}

/// The 1σ position error along the worst horizontal direction: √ of the larger eigenvalue
/// of the row-major 6×6 `covariance`'s x/y block; `None` when the block says "not known"
/// (a negative or all-zero diagonal).
pub fn horizontal_sigma_m(covariance: &[f64; 36]) -> Option<f64> {
    let (a, b, d) = (covariance[0], 0.5 * (covariance[1] + covariance[6]), covariance[7]);
    if a < 0.0 || d < 0.0 || (a == 0.0 && d == 0.0) {
        return None;
    }
    let mean = 0.5 * (a + d);
    let largest = mean + (0.25 * (a - d) * (a - d) + b * b).sqrt();
    Some(largest.sqrt()).filter(|s| s.is_finite())
}

/// A stack pose (x, y, z, yaw) in the fleet frame.
pub fn to_fleet(offset: &FrameOffset, p: [f64; 3], yaw_rad: f64) -> ([f64; 3], f64) {
    let turn = offset.yaw_deg.to_radians();
    let (s, c) = turn.sin_cos();
    let e = offset.east_m + c * p[0] - s * p[1];
    let n = offset.north_m + s * p[0] + c * p[1];
    ([e, n, offset.up_m + p[2]], wrap_pi(yaw_rad + turn))
}

/// The time on the vehicle clock (µs) of a stamp `stamp_unix_us`, read at `unix_now_us`
/// (the host's UNIX clock) and `mono_now_us` (the vehicle clock) together.
pub fn vehicle_time_us(stamp_unix_us: i64, unix_now_us: i64, mono_now_us: u64) -> u64 {
    let t = i128::from(mono_now_us) + i128::from(stamp_unix_us) - i128::from(unix_now_us);
    t.clamp(0, i128::from(u64::MAX)) as u64
}

/// The fix of one decoded message, received when the host's UNIX clock read `unix_now_us`
/// and the vehicle clock `mono_now_us`.
pub fn odometry_to_fix(
    m: &Odometry,
    offset: &FrameOffset,
    unix_now_us: i64,
    mono_now_us: u64,
) -> Result<PoseFix, ConvertError> {
    let yaw = quaternion_yaw(m.orientation)?;
    let (p, heading) = to_fleet(offset, m.position, yaw);
    let time_us = vehicle_time_us(m.stamp.unix_us(), unix_now_us, mono_now_us);
    Ok(PoseFix {
        pose: Pose2::new(p[0], p[1], heading),
        z_m: p[2],
        speed_mps: Some(m.linear[0].hypot(m.linear[1])),
        quality: FixQuality::DeadReckoning,
        position_sigma_m: horizontal_sigma_m(&m.pose_covariance),
        time_us,
        heading_time_us: Some(time_us),
        heading_origin: HeadingOrigin::TrueHeading,
    })
}

/// The ros-odometry source's core: payloads and the clocks' readings in, fixes out, with
/// counters of what was dropped and why.
#[derive(Debug, Clone)]
pub struct RosOdometryCore {
    offset: FrameOffset,
    counts: RosCounts,
}

impl RosOdometryCore {
    /// A core placing the stack's frame at `offset`.
    pub fn new(offset: FrameOffset) -> Self {
        Self { offset, counts: RosCounts::default() }
    }

    /// One payload (the Zenoh sample's bytes) received at `unix_now_us` / `mono_now_us`.
    pub fn on_payload(&mut self, payload: &[u8], unix_now_us: i64, mono_now_us: u64) -> Result<PoseFix, PayloadError> {
        self.counts.payloads += 1;
        let decoded = decode_odometry(payload).inspect_err(|e| self.counts.count_decode(e))?;
        let fix = odometry_to_fix(&decoded, &self.offset, unix_now_us, mono_now_us)
            .inspect_err(|_| self.counts.degenerate_quaternion += 1)?;
        self.counts.fixes += 1;
        Ok(fix)
    }

    /// What the core has seen.
    pub fn counts(&self) -> RosCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::cdr::{encode_odometry, ByteOrder};
    use crate::ros::odometry::Stamp;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn yaw_quaternion(yaw: f64) -> [f64; 4] {
        [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()]
    }

    #[test]
    fn the_offset_and_its_yaw_place_the_stack_frame() {
        // The stack's x axis points north; its origin is 100 m east, 50 m north, 2 m up.
        let off = FrameOffset { east_m: 100.0, north_m: 50.0, up_m: 2.0, yaw_deg: 90.0 };
        let m = Odometry {
            stamp: Stamp { sec: 1_000, nanosec: 500_000_000 },
            position: [10.0, 1.0, 0.5],
            orientation: yaw_quaternion(0.25),
            linear: [3.0, 4.0, 9.0],
            ..Odometry::default()
        };
        let f = odometry_to_fix(&m, &off, 1_001_000_000, 5_000_000).unwrap();
        // 10 m along the stack's x = 10 m north; 1 m along its y = 1 m west.
        assert!((f.pose.x - 99.0).abs() < 1e-9 && (f.pose.y - 60.0).abs() < 1e-9, "{f:?}");
        assert!((f.z_m - 2.5).abs() < 1e-12);
        assert!((f.pose.heading_rad - (0.25 + FRAC_PI_2)).abs() < 1e-12);
        assert_eq!(f.speed_mps, Some(5.0));
        // Stamped 0.5 s before the host's UNIX clock read: 0.5 s before the vehicle clock.
        assert_eq!((f.time_us, f.heading_time_us), (4_500_000, Some(4_500_000)));
        assert_eq!(f.quality, FixQuality::DeadReckoning);
        // A heading past π wraps.
        let off = FrameOffset { yaw_deg: 180.0, ..FrameOffset::default() };
        let (_, yaw) = to_fleet(&off, [0.0; 3], 0.5);
        assert!((yaw - (0.5 - PI)).abs() < 1e-12);
    }

    #[test]
    fn the_sigma_is_the_larger_eigenvalues_root() {
        let mut c = [0.0; 36];
        assert_eq!(horizontal_sigma_m(&c), None);
        c[0] = 0.04;
        c[7] = 0.01;
        assert!((horizontal_sigma_m(&c).unwrap() - 0.2).abs() < 1e-12);
        // A correlated block: [[0.05, 0.03], [0.03, 0.05]] has eigenvalues 0.08 and 0.02.
        c[0] = 0.05;
        c[7] = 0.05;
        c[1] = 0.03;
        c[6] = 0.03;
        assert!((horizontal_sigma_m(&c).unwrap() - 0.08f64.sqrt()).abs() < 1e-12);
        c[7] = -1.0;
        assert_eq!(horizontal_sigma_m(&c), None);
    }

    #[test]
    fn yaw_comes_from_any_scaled_quaternion_and_a_zero_one_is_refused() {
        for yaw in [-3.0, -1.0, 0.0, 0.7, 3.1] {
            let q = yaw_quaternion(yaw).map(|v| v * 3.0);
            assert!((quaternion_yaw(q).unwrap() - yaw).abs() < 1e-12, "{yaw}");
        }
        assert!(quaternion_yaw([0.0; 4]).is_err());
    }

    #[test]
    fn stamps_in_the_future_stay_there_and_clamp_at_zero() {
        assert_eq!(vehicle_time_us(2_000_000, 1_000_000, 10_000_000), 11_000_000);
        assert_eq!(vehicle_time_us(0, 1_700_000_000_000_000, 10_000_000), 0);
    }

    #[test]
    fn the_core_counts_each_drop_by_reason() {
        let mut core = RosOdometryCore::new(FrameOffset::default());
        let good = Odometry { orientation: yaw_quaternion(0.0), ..Odometry::default() };
        assert!(core.on_payload(&encode_odometry(&good, ByteOrder::Little), 0, 0).is_ok());
        assert!(core.on_payload(&[0, 1, 0], 0, 0).is_err());
        assert!(core.on_payload(&[0, 9, 0, 0, 1, 2, 3, 4], 0, 0).is_err());
        let zero = Odometry::default();
        let e = core.on_payload(&encode_odometry(&zero, ByteOrder::Big), 0, 0).unwrap_err();
        assert_eq!(e.to_string(), "pose.pose.orientation is not a rotation (its norm is 0e0)");
        let c = core.counts();
        assert_eq!((c.payloads, c.fixes, c.truncated, c.bad_encapsulation, c.degenerate_quaternion), (4, 1, 1, 1, 1));
        assert_eq!(c.rejected(), 3);
    }
}
