//! The `[geolocation]` section of a UAV's config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::projection::Mount;

/// GNSS fix quality, worst to best (MAVLink `GPS_FIX_TYPE` order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GnssFix {
    /// No position.
    None,
    /// 2D fix.
    Fix2d,
    /// 3D fix.
    Fix3d,
    /// Differential (SBAS / DGPS).
    Dgps,
    /// RTK float.
    RtkFloat,
    /// RTK fixed.
    RtkFixed,
}

impl GnssFix {
    /// The fix of a MAVLink `GPS_RAW_INT.fix_type` (`GPS_FIX_TYPE`; PPP and static count as
    /// a 3D fix).
    pub fn from_mavlink(fix_type: u8) -> Self {
        match fix_type {
            2 => GnssFix::Fix2d,
            3 | 7 | 8 => GnssFix::Fix3d,
            4 => GnssFix::Dgps,
            5 => GnssFix::RtkFloat,
            6 => GnssFix::RtkFixed,
            _ => GnssFix::None,
        }
    }

    /// The horizontal position error this fix typically has (1σ), metres.
    pub fn sigma_m(self) -> f64 {
        match self {
            GnssFix::None => 50.0,
            GnssFix::Fix2d => 5.0,
            GnssFix::Fix3d => 1.5,
            GnssFix::Dgps => 0.8,
            GnssFix::RtkFloat => 0.3,
            GnssFix::RtkFixed => 0.03,
        }
    }
}

/// How boxes become ground reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeolocationConfig {
    /// How the camera sits on the body.
    pub mount: Mount,
    /// Frames taken with the body rolled or pitched more than this are dropped, degrees
    /// (the paper's 15°).
    pub max_tilt_deg: f64,
    /// Only detections whose box centre lies in the central part of the image are used:
    /// this fraction of the width and of the height (1 = the whole image).
    pub centre_fraction: f64,
    /// Frames taken with a worse GNSS fix are dropped.
    pub min_fix: GnssFix,
    /// Detections within this distance of a candidate victim count as the same one, metres.
    pub association_radius_m: f64,
    /// A victim is reported after this many detections agree (the paper's 3).
    pub hits: u16,
    /// A candidate not seen for this long is forgotten, seconds.
    pub candidate_expire_s: f64,
    /// Attitude error (1σ) the uncertainty assumes, degrees.
    pub attitude_sigma_deg: f64,
    /// Height error (1σ) with the range sensor, metres.
    pub range_height_sigma_m: f64,
    /// Height error (1σ) from the relative altitude (ground not level with take-off), metres.
    pub altitude_height_sigma_m: f64,
    /// Ground points farther than this from the camera's nadir point are dropped, metres.
    pub max_ground_range_m: f64,
    /// A frame newer than the autopilot's latest attitude and position is held this long
    /// for the telemetry of its capture instant (telemetry reaches the companion a few tens
    /// of milliseconds after the instant it describes); after that it is projected with the
    /// telemetry extrapolated, seconds.
    pub telemetry_wait_s: f64,
}

impl Default for GeolocationConfig {
    fn default() -> Self {
        Self {
            mount: Mount::default(),
            max_tilt_deg: 15.0,
            centre_fraction: 0.9,
            min_fix: GnssFix::Fix3d,
            association_radius_m: 1.0,
            hits: 3,
            candidate_expire_s: 30.0,
            attitude_sigma_deg: 1.0,
            range_height_sigma_m: 0.1,
            altitude_height_sigma_m: 1.0,
            max_ground_range_m: 100.0,
            telemetry_wait_s: 0.1,
        }
    }
}

impl Validate for GeolocationConfig {
    fn validate(&self, v: &mut Validator) {
        for (key, angle) in [
            ("mount.roll_deg", self.mount.roll_deg),
            ("mount.pitch_deg", self.mount.pitch_deg),
            ("mount.yaw_deg", self.mount.yaw_deg),
        ] {
            v.range(key, angle, -180.0, 180.0);
        }
        v.range("max_tilt_deg", self.max_tilt_deg, 0.0, 90.0);
        v.range("centre_fraction", self.centre_fraction, 0.01, 1.0);
        v.range("association_radius_m", self.association_radius_m, 0.01, 100.0);
        v.range("hits", f64::from(self.hits), 1.0, 100.0);
        v.range("candidate_expire_s", self.candidate_expire_s, 0.0, 3600.0);
        v.range("attitude_sigma_deg", self.attitude_sigma_deg, 0.0, 45.0);
        v.range("range_height_sigma_m", self.range_height_sigma_m, 0.0, 100.0);
        v.range("altitude_height_sigma_m", self.altitude_height_sigma_m, 0.0, 100.0);
        v.positive("max_ground_range_m", self.max_ground_range_m);
        v.range("telemetry_wait_s", self.telemetry_wait_s, 0.0, 1.0);
    }
}
