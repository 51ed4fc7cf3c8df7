//! Georeferencing: boxes in pixels become victims, obstacles and observed ground in the
//! fleet's ENU frame (DESIGN.md §6).
//!
//! - [`calibration`]: the camera's intrinsics and lens distortion, from config or a ROS
//!   `camera_info` YAML file; pixel → normalised ray.
//! - [`projection`]: the ray rotated through the camera mount and the attitude at the
//!   frame's capture time, intersected with flat ground at the height above ground.
//! - [`Geolocator`]: the core: the paper's gates (tilt, image centre, GNSS fix), 3-hit
//!   consensus for victims ([`consensus`]), obstacle footprints and the observed ground;
//!   [`wire`] turns its reports into the link's messages; [`record`] is its form in a
//!   flight recording.
//!
//! `actor` (feature `shell`) is the supervised actor between the detector and the link.

#![warn(missing_docs, unreachable_pub)]

pub mod calibration;
mod config;
pub mod consensus;
mod geolocator;
pub mod projection;
pub mod record;
pub mod wire;

#[cfg(feature = "shell")]
pub mod actor;

pub use config::{GeolocationConfig, GnssFix};
pub use geolocator::{BoxKind, Dropped, GeoCounters, GeoFrame, GeoReport, Geolocator, PixelBox};
pub use projection::{attitude_from_ned, roll_pitch_deg, CameraPose, Mount, Projector};
