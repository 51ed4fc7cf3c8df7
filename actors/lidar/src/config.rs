//! The `[lidar]` section of the ground vehicle's config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::calibration::{Calibration, CalibrationError};
use crate::pipeline::PipelineSettings;
use crate::pose::Mount;
use crate::raster::{GroundFilter, WindowSpec};

/// LiDAR settings. The window's resolution is the map's and comes from the caller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarConfig {
    /// The address the data packets arrive at (the sensor sends to port 2368).
    pub bind: String,
    /// A ROS `velodyne_pointcloud` YAML calibration; empty: the built-in VLP-32C table.
    pub calibration: String,
    /// The sensor's origin forward of the vehicle's pose point, metres.
    pub mount_x_m: f64,
    /// Left of it, metres.
    pub mount_y_m: f64,
    /// Above the ground, metres.
    pub mount_z_m: f64,
    /// The sensor's forward axis from the vehicle's, degrees anticlockwise.
    pub mount_yaw_deg: f64,
    /// Lowest obstacle height above the ground plane, metres.
    pub min_height_m: f64,
    /// Highest obstacle height, metres (above: overhangs the cart passes under).
    pub max_height_m: f64,
    /// Returns nearer than this (horizontally) are the cart itself, metres.
    pub min_range_m: f64,
    /// Returns further than this are ignored, metres.
    pub max_range_m: f64,
    /// Obstacle points a window cell needs to be occupied.
    pub min_hits: u32,
    /// Edge of the square window around the vehicle, metres.
    pub window_side_m: f64,
    /// How far around each obstacle point emergency braking assumes the obstacle reaches,
    /// metres (the VLP-32C's ±3 cm range accuracy and compensation error).
    pub point_extent_m: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        Self {
            bind: "0.0.0.0:2368".into(),
            calibration: String::new(),
            mount_x_m: 0.0,
            mount_y_m: 0.0,
            mount_z_m: 1.8,
            mount_yaw_deg: 0.0,
            min_height_m: 0.2,
            max_height_m: 2.0,
            min_range_m: 1.0,
            max_range_m: 30.0,
            min_hits: 2,
            window_side_m: 10.0,
            point_extent_m: 0.05,
        }
    }
}

impl LidarConfig {
    /// The pipeline's settings, the window at `resolution_m`.
    pub fn settings(&self, resolution_m: f64) -> PipelineSettings {
        PipelineSettings {
            mount: Mount {
                x_m: self.mount_x_m,
                y_m: self.mount_y_m,
                z_m: self.mount_z_m,
                yaw_rad: self.mount_yaw_deg.to_radians(),
            },
            filter: GroundFilter {
                min_height_m: self.min_height_m,
                max_height_m: self.max_height_m,
                min_range_m: self.min_range_m,
                max_range_m: self.max_range_m,
            },
            window: WindowSpec { side_m: self.window_side_m, resolution_m, min_hits: self.min_hits },
            point_extent_m: self.point_extent_m,
        }
    }

    /// The calibration it names (relative paths from the working directory).
    pub fn load_calibration(&self) -> Result<Calibration, CalibrationError> {
        if self.calibration.is_empty() {
            Ok(Calibration::vlp32c())
        } else {
            Calibration::load(std::path::Path::new(&self.calibration))
        }
    }

    /// Every problem, as (key, message); empty when valid.
    pub fn problems(&self) -> Vec<(String, String)> {
        let mut v = Validator::new();
        self.validate(&mut v);
        v.into_problems()
    }
}

impl Validate for LidarConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("bind", self.bind.parse::<std::net::SocketAddr>().is_ok(), "expected an address such as 0.0.0.0:2368");
        v.range("mount_x_m", self.mount_x_m, -10.0, 10.0);
        v.range("mount_y_m", self.mount_y_m, -10.0, 10.0);
        v.range("mount_z_m", self.mount_z_m, 0.0, 10.0);
        v.range("mount_yaw_deg", self.mount_yaw_deg, -360.0, 360.0);
        v.range("min_height_m", self.min_height_m, -5.0, 10.0);
        v.range("max_height_m", self.max_height_m, -5.0, 20.0);
        v.check("max_height_m", self.max_height_m >= self.min_height_m, "must not be below min_height_m");
        v.range("min_range_m", self.min_range_m, 0.0, 100.0);
        v.range("max_range_m", self.max_range_m, 0.5, 200.0);
        v.check("max_range_m", self.max_range_m > self.min_range_m, "must be above min_range_m");
        v.check("min_hits", (1..=1000).contains(&self.min_hits), "expected 1 ..= 1000");
        v.range("window_side_m", self.window_side_m, 1.0, 500.0);
        v.range("point_extent_m", self.point_extent_m, 0.0, glide_emergency_brake::evidence::MAX_EXTENT_M);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        assert!(LidarConfig::default().problems().is_empty());
        let c: LidarConfig = toml::from_str("mount_z_m = 1.5\nmin_hits = 3").unwrap();
        assert_eq!((c.mount_z_m, c.min_hits, c.bind.as_str()), (1.5, 3, "0.0.0.0:2368"));
        assert!(toml::from_str::<LidarConfig>("port = 2368").is_err(), "unknown keys are errors");
        let bad = LidarConfig { bind: "nowhere".into(), min_height_m: 3.0, min_hits: 0, ..Default::default() };
        let keys: Vec<String> = bad.problems().into_iter().map(|p| p.0).collect();
        assert_eq!(keys, ["bind", "max_height_m", "min_hits"]);
        assert_eq!(LidarConfig::default().load_calibration().unwrap(), Calibration::vlp32c());
        let s = LidarConfig::default().settings(0.5);
        assert_eq!((s.window.resolution_m, s.window.side_m, s.mount.z_m), (0.5, 10.0, 1.8));
    }
}
