//! Per-laser calibration in the YAML format of ROS `velodyne_pointcloud`, and the VLP-32C's
//! built-in table.
//!
//! The file (`velodyne_pointcloud/params/*.yaml`, the format VeloView's XML converts to):
//!
//! ```yaml
//! num_lasers: 32
//! distance_resolution: 0.004      # metres per distance unit
//! lasers:
//! - {laser_id: 0, rot_correction: -0.0244346, vert_correction: -0.4363323,
//!    dist_correction: 0.0, dist_correction_x: 0.0, dist_correction_y: 0.0,
//!    vert_offset_correction: 0.0, horiz_offset_correction: 0.0,
//!    focal_distance: 0.0, focal_slope: 0.0, min_intensity: 0, max_intensity: 255}
//! ```
//!
//! Angles are radians, distances metres. `rot_correction` is subtracted from the firing's
//! azimuth (so it is the negative of the manual's "azimuth offset"), `vert_correction` is
//! the laser's elevation. `min_intensity`, `max_intensity` and `two_pt_correction_available`
//! may be left out.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::packet::CHANNELS;

/// The VLP-32C's 32 lasers as (azimuth offset, elevation), degrees, by laser id: the table
/// "VLP-32C Vertical Angles and Azimuth Offsets" of the VLP-32C user manual (Velodyne
/// 63-9325), the same values as VeloView's `VLP-32c.xml` and velodyne_decoder's built-in
/// VLP-32C calibration (which stores `rot_correction`, the negated offset).
pub const VLP32C_TABLE_DEG: [(f64, f64); CHANNELS] = [
    (1.4, -25.0),
    (-4.2, -1.0),
    (1.4, -1.667),
    (-1.4, -15.639),
    (1.4, -11.31),
    (-1.4, 0.0),
    (4.2, -0.667),
    (-1.4, -8.843),
    (1.4, -7.254),
    (-4.2, 0.333),
    (1.4, -0.333),
    (-1.4, -6.148),
    (4.2, -5.333),
    (-1.4, 1.333),
    (4.2, 0.667),
    (-1.4, -4.0),
    (1.4, -4.667),
    (-4.2, 1.667),
    (1.4, 1.0),
    (-4.2, -3.667),
    (4.2, -3.333),
    (-1.4, 3.333),
    (1.4, 2.333),
    (-1.4, -2.667),
    (1.4, -3.0),
    (-1.4, 7.0),
    (1.4, 4.667),
    (-4.2, -2.333),
    (4.2, -2.0),
    (-1.4, 15.0),
    (1.4, 10.333),
    (-1.4, -1.333),
];

/// The VLP-32C's distance unit, metres (4 mm; the VLP-16's is 2 mm).
pub const VLP32C_DISTANCE_RESOLUTION_M: f64 = 0.004;

/// One laser's corrections, as in the YAML file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserCorrection {
    /// The channel, 0 ..= 31.
    pub laser_id: u32,
    /// Subtracted from the firing's azimuth, radians.
    pub rot_correction: f64,
    /// Elevation of the beam, radians, up positive.
    pub vert_correction: f64,
    /// Added to every distance, metres.
    #[serde(default)]
    pub dist_correction: f64,
    /// Two-point distance correction along x (HDL-64E style), metres.
    #[serde(default)]
    pub dist_correction_x: f64,
    /// Two-point distance correction along y, metres.
    #[serde(default)]
    pub dist_correction_y: f64,
    /// Height of the beam's origin above the sensor's centre, metres.
    #[serde(default)]
    pub vert_offset_correction: f64,
    /// Horizontal offset of the beam's origin, metres.
    #[serde(default)]
    pub horiz_offset_correction: f64,
    /// Intensity focal distance (HDL-64E); read, not applied (the VLP-32C's reflectivity is
    /// calibrated in the sensor).
    #[serde(default)]
    pub focal_distance: f64,
    /// Intensity focal slope; read, not applied.
    #[serde(default)]
    pub focal_slope: f64,
    /// Reflectivity below this is raised to it.
    #[serde(default)]
    pub min_intensity: Option<u8>,
    /// Reflectivity above this is lowered to it.
    #[serde(default)]
    pub max_intensity: Option<u8>,
    /// Whether `dist_correction_x` / `_y` apply; absent: they apply when either is not 0.
    #[serde(default)]
    pub two_pt_correction_available: Option<bool>,
}

impl LaserCorrection {
    /// A laser with only an azimuth offset and an elevation, degrees (the manual's sign:
    /// the offset is added to the azimuth).
    pub fn from_table_deg(laser_id: u32, azimuth_offset_deg: f64, elevation_deg: f64) -> Self {
        Self {
            laser_id,
            rot_correction: (-azimuth_offset_deg).to_radians(),
            vert_correction: elevation_deg.to_radians(),
            dist_correction: 0.0,
            dist_correction_x: 0.0,
            dist_correction_y: 0.0,
            vert_offset_correction: 0.0,
            horiz_offset_correction: 0.0,
            focal_distance: 0.0,
            focal_slope: 0.0,
            min_intensity: None,
            max_intensity: None,
            two_pt_correction_available: None,
        }
    }

    /// Whether the two-point distance correction applies.
    pub fn two_point(&self) -> bool {
        self.two_pt_correction_available.unwrap_or(self.dist_correction_x != 0.0 || self.dist_correction_y != 0.0)
    }
}

/// The YAML file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// Lasers in the file.
    pub num_lasers: u32,
    /// Metres per distance unit.
    pub distance_resolution: f64,
    /// One entry per laser.
    pub lasers: Vec<LaserCorrection>,
}

/// Why a calibration was refused; every variant names the field it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The file could not be read.
    #[error("calibration {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// Not YAML of the expected shape.
    #[error("calibration is not a velodyne_pointcloud YAML file: {0}")]
    Syntax(String),
    /// A field with an unacceptable value.
    #[error("calibration field `{field}`: {problem}")]
    Invalid {
        /// The field, e.g. `lasers[3].vert_correction`.
        field: String,
        /// What is wrong with it.
        problem: String,
    },
}

fn invalid(field: impl Into<String>, problem: impl Into<String>) -> CalibrationError {
    CalibrationError::Invalid { field: field.into(), problem: problem.into() }
}

/// A laser ready for conversion: its corrections and their sines and cosines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Laser {
    /// The corrections as read.
    pub correction: LaserCorrection,
    /// `cos(rot_correction)`.
    pub cos_rot: f64,
    /// `sin(rot_correction)`.
    pub sin_rot: f64,
    /// `cos(vert_correction)`.
    pub cos_vert: f64,
    /// `sin(vert_correction)`.
    pub sin_vert: f64,
}

/// A checked calibration for the 32 channels of a VLP-32C, indexed by laser id.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Metres per distance unit.
    pub distance_resolution_m: f64,
    /// The lasers, `lasers[c]` for channel `c`.
    pub lasers: [Laser; CHANNELS],
}

impl Calibration {
    /// The built-in VLP-32C calibration ([`VLP32C_TABLE_DEG`], 4 mm units).
    pub fn vlp32c() -> Self {
        let file = CalibrationFile {
            num_lasers: CHANNELS as u32,
            distance_resolution: VLP32C_DISTANCE_RESOLUTION_M,
            lasers: (0..CHANNELS)
                .map(|i| LaserCorrection::from_table_deg(i as u32, VLP32C_TABLE_DEG[i].0, VLP32C_TABLE_DEG[i].1))
                .collect(),
        };
        Self::from_file(&file).unwrap_or_else(|e| unreachable!("the built-in table is valid: {e}"))
    }

    /// Parse and check a YAML calibration.
    pub fn from_yaml_str(yaml: &str) -> Result<Self, CalibrationError> {
        let file: CalibrationFile =
            serde_yaml_ng::from_str(yaml).map_err(|e| CalibrationError::Syntax(e.to_string()))?;
        Self::from_file(&file)
    }

    /// Read, parse and check a YAML calibration file.
    pub fn load(path: &Path) -> Result<Self, CalibrationError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CalibrationError::Read { path: path.display().to_string(), message: e.to_string() })?;
        Self::from_yaml_str(&text)
    }

    /// Check a parsed file and prepare its lasers.
    pub fn from_file(file: &CalibrationFile) -> Result<Self, CalibrationError> {
        if file.num_lasers as usize != CHANNELS {
            return Err(invalid("num_lasers", format!("{} lasers, the VLP-32C has {CHANNELS}", file.num_lasers)));
        }
        if file.lasers.len() != file.num_lasers as usize {
            return Err(invalid(
                "lasers",
                format!("{} entries, num_lasers says {}", file.lasers.len(), file.num_lasers),
            ));
        }
        let r = file.distance_resolution;
        if !(r.is_finite() && r > 0.0 && r <= 0.1) {
            return Err(invalid("distance_resolution", format!("{r} m, expected (0, 0.1] m")));
        }
        let mut lasers: [Option<Laser>; CHANNELS] = [None; CHANNELS];
        for (i, l) in file.lasers.iter().enumerate() {
            let field = |name: &str| format!("lasers[{i}].{name}");
            let id = l.laser_id as usize;
            if id >= CHANNELS {
                return Err(invalid(field("laser_id"), format!("{id}, expected 0 ..= {}", CHANNELS - 1)));
            }
            if lasers[id].is_some() {
                return Err(invalid(field("laser_id"), format!("laser {id} appears twice")));
            }
            let angles = [("rot_correction", l.rot_correction, 0.5), ("vert_correction", l.vert_correction, 1.5)];
            for (name, v, max) in angles {
                if !(v.is_finite() && v.abs() <= max) {
                    return Err(invalid(field(name), format!("{v} rad, expected within ±{max} rad")));
                }
            }
            let lengths = [
                ("dist_correction", l.dist_correction),
                ("dist_correction_x", l.dist_correction_x),
                ("dist_correction_y", l.dist_correction_y),
                ("vert_offset_correction", l.vert_offset_correction),
                ("horiz_offset_correction", l.horiz_offset_correction),
                ("focal_distance", l.focal_distance),
                ("focal_slope", l.focal_slope),
            ];
            for (name, v) in lengths {
                if !(v.is_finite() && v.abs() <= 100.0) {
                    return Err(invalid(field(name), format!("{v}, expected a finite value within ±100")));
                }
            }
            if let (Some(lo), Some(hi)) = (l.min_intensity, l.max_intensity) {
                if lo > hi {
                    return Err(invalid(field("min_intensity"), format!("{lo} is above max_intensity {hi}")));
                }
            }
            lasers[id] = Some(Laser {
                correction: *l,
                cos_rot: l.rot_correction.cos(),
                sin_rot: l.rot_correction.sin(),
                cos_vert: l.vert_correction.cos(),
                sin_vert: l.vert_correction.sin(),
            });
        }
        let mut out = [Laser {
            correction: LaserCorrection::from_table_deg(0, 0.0, 0.0),
            cos_rot: 1.0,
            sin_rot: 0.0,
            cos_vert: 1.0,
            sin_vert: 0.0,
        }; CHANNELS];
        for (id, l) in lasers.into_iter().enumerate() {
            // Every id appears once: 32 entries, none repeated, none out of range.
            out[id] = l.ok_or_else(|| invalid("lasers", format!("laser {id} is missing")))?;
        }
        Ok(Self { distance_resolution_m: r, lasers: out })
    }

    /// The calibration as its YAML file.
    pub fn to_file(&self) -> CalibrationFile {
        CalibrationFile {
            num_lasers: CHANNELS as u32,
            distance_resolution: self.distance_resolution_m,
            lasers: self.lasers.iter().map(|l| l.correction).collect(),
        }
    }

    /// The calibration as YAML text.
    pub fn to_yaml(&self) -> String {
        serde_yaml_ng::to_string(&self.to_file()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_is_the_built_in_table() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/lidar/vlp32c.yaml");
        let shipped = Calibration::load(&path).unwrap();
        let builtin = Calibration::vlp32c();
        assert_eq!(shipped.distance_resolution_m, builtin.distance_resolution_m);
        for (a, b) in shipped.lasers.iter().zip(&builtin.lasers) {
            assert!((a.correction.rot_correction - b.correction.rot_correction).abs() < 1e-9);
            assert!((a.correction.vert_correction - b.correction.vert_correction).abs() < 1e-9);
        }
        assert!((builtin.lasers[0].correction.vert_correction.to_degrees() + 25.0).abs() < 1e-9);
        assert_eq!(Calibration::from_yaml_str(&builtin.to_yaml()).unwrap(), builtin);
    }

    #[test]
    fn validation_names_the_field() {
        let mut file = Calibration::vlp32c().to_file();
        file.lasers[3].vert_correction = f64::NAN;
        let e = Calibration::from_file(&file).unwrap_err();
        assert!(matches!(&e, CalibrationError::Invalid { field, .. } if field == "lasers[3].vert_correction"), "{e}");
        let mut file = Calibration::vlp32c().to_file();
        file.lasers[5].laser_id = 4;
        let e = Calibration::from_file(&file).unwrap_err().to_string();
        assert!(e.contains("lasers[5].laser_id") && e.contains("twice"), "{e}");
        let mut file = Calibration::vlp32c().to_file();
        file.num_lasers = 16;
        assert!(Calibration::from_file(&file).unwrap_err().to_string().contains("`num_lasers`"));
        let mut file = Calibration::vlp32c().to_file();
        file.distance_resolution = 0.0;
        assert!(Calibration::from_file(&file).unwrap_err().to_string().contains("`distance_resolution`"));
        let e = Calibration::from_yaml_str("num_lasers: 32\ndistance_resolution: 0.004\nlasers: []\nextra: 1\n");
        assert!(matches!(e, Err(CalibrationError::Syntax(_))), "unknown keys are refused: {e:?}");
    }
}
