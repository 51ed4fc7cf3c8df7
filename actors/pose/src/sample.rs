//! The iceoryx2 pose service's payload: one [`PoseSample`] per sample.
//!
//! Service `<shm.prefix>/pose/samples` (publish-subscribe, payload `PoseSample`, no user
//! header) with an event service of the same name that a publisher notifies after each
//! send, like the camera and grid services. The layout is `repr(C)`, 88 bytes, alignment 8,
//! little-endian on every host GLIDE runs on:
//!
//! | offset | field | type | meaning |
//! | --- | --- | --- | --- |
//! | 0 | `time_us` | u64 | when the pose held, µs of CLOCK_MONOTONIC |
//! | 8 | `x_m` | f64 | fleet ENU east of the body centre, m |
//! | 16 | `y_m` | f64 | north, m |
//! | 24 | `z_m` | f64 | up, m |
//! | 32 | `heading_rad` | f64 | ENU yaw: 0 = east, π/2 = north, counter-clockwise |
//! | 40 | `roll_rad` | f64 | roll (REP-103, about x forward); NaN = unknown |
//! | 48 | `pitch_rad` | f64 | pitch (about y left); NaN = unknown |
//! | 56 | `speed_mps` | f64 | speed over ground, m/s; NaN = unknown |
//! | 64 | `position_sigma_m` | f64 | horizontal 1σ (DRMS), m; NaN = unknown |
//! | 72 | `heading_sigma_rad` | f64 | heading 1σ, rad; NaN = unknown |
//! | 80 | `quality` | u8 | GGA fix-quality code (0 invalid … 4 RTK fixed, 5 float, 6 dead reckoning) |
//! | 81 | `reserved` | [u8; 7] | zero |
//!
//! A localiser without a GNSS quality (a LiDAR-inertial odometry) reports 6 (dead
//! reckoning) and its sigma, and the vehicle's gate is configured with
//! `max_position_sigma_m`.

use glide_messages::Pose2;

use crate::fix::{HeadingOrigin, PoseFix};
use crate::quality::FixQuality;

/// One pose from an external localiser.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct PoseSample {
    /// When the pose held, µs of the host's CLOCK_MONOTONIC.
    pub time_us: u64,
    /// Fleet ENU east of the body centre, metres.
    pub x_m: f64,
    /// Fleet ENU north, metres.
    pub y_m: f64,
    /// Fleet ENU up, metres.
    pub z_m: f64,
    /// ENU yaw, radians (0 = east, π/2 = north).
    pub heading_rad: f64,
    /// Roll, radians; NaN when unknown.
    pub roll_rad: f64,
    /// Pitch, radians; NaN when unknown.
    pub pitch_rad: f64,
    /// Speed over ground, m/s; NaN when unknown.
    pub speed_mps: f64,
    /// Horizontal position error (1σ, DRMS), metres; NaN when unknown.
    pub position_sigma_m: f64,
    /// Heading error (1σ), radians; NaN when unknown.
    pub heading_sigma_rad: f64,
    /// GGA fix-quality code.
    pub quality: u8,
    /// Zero.
    pub reserved: [u8; 7],
}

impl PoseSample {
    /// The iceoryx2 type name of the payload; a foreign publisher registers the same.
    pub const TYPE_NAME: &'static str = "glide::PoseSample";

    /// The service name below the vehicle's `shm.prefix`, by default.
    pub const SERVICE: &'static str = "pose/samples";

    /// A sample of `fix` (unknowns as NaN).
    pub fn from_fix(fix: &PoseFix) -> Self {
        Self {
            time_us: fix.time_us,
            x_m: fix.pose.x,
            y_m: fix.pose.y,
            z_m: fix.z_m,
            heading_rad: fix.pose.heading_rad,
            roll_rad: f64::NAN,
            pitch_rad: f64::NAN,
            speed_mps: fix.speed_mps.unwrap_or(f64::NAN),
            position_sigma_m: fix.position_sigma_m.unwrap_or(f64::NAN),
            heading_sigma_rad: f64::NAN,
            quality: fix.quality.gga_code(),
            reserved: [0; 7],
        }
    }

    /// The fix this sample says; its heading counts as measured at `time_us`.
    pub fn to_fix(&self) -> Result<PoseFix, SampleError> {
        let quality = FixQuality::from_gga(self.quality).ok_or(SampleError::UnknownQuality(self.quality))?;
        let pose = Pose2::new(self.x_m, self.y_m, self.heading_rad);
        if !(pose.is_finite() && self.z_m.is_finite()) {
            return Err(SampleError::NotFinite);
        }
        let known = |v: f64| Some(v).filter(|v| v.is_finite());
        Ok(PoseFix {
            pose,
            z_m: self.z_m,
            speed_mps: known(self.speed_mps),
            quality,
            position_sigma_m: known(self.position_sigma_m).filter(|s| *s >= 0.0),
            time_us: self.time_us,
            heading_time_us: Some(self.time_us),
            heading_origin: HeadingOrigin::TrueHeading,
        })
    }
}

/// Why a sample was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SampleError {
    /// `quality` is not a GGA code.
    #[error("unknown fix-quality code {0}")]
    UnknownQuality(u8),
    /// Position or heading is not finite.
    #[error("position or heading is not a finite number")]
    NotFinite,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    #[test]
    fn the_layout_is_the_documented_one() {
        assert_eq!((size_of::<PoseSample>(), align_of::<PoseSample>()), (88, 8));
        assert_eq!(offset_of!(PoseSample, heading_rad), 32);
        assert_eq!(offset_of!(PoseSample, position_sigma_m), 64);
        assert_eq!(offset_of!(PoseSample, quality), 80);
    }

    #[test]
    fn fixes_round_trip_and_bad_samples_are_refused() {
        let f = PoseFix {
            pose: Pose2::new(1.0, -2.0, 0.5),
            z_m: 0.25,
            speed_mps: None,
            quality: FixQuality::RtkFloat,
            position_sigma_m: Some(0.2),
            time_us: 42,
            heading_time_us: Some(42),
            heading_origin: HeadingOrigin::TrueHeading,
        };
        assert_eq!(PoseSample::from_fix(&f).to_fix(), Ok(f));
        let mut s = PoseSample::from_fix(&f);
        s.quality = 9;
        assert_eq!(s.to_fix(), Err(SampleError::UnknownQuality(9)));
        s.quality = 4;
        s.x_m = f64::INFINITY;
        assert_eq!(s.to_fix(), Err(SampleError::NotFinite));
    }
}
