//! The Velodyne VLP-32C driver of the ground vehicle's LiDAR.
//!
//! Sans-IO cores, each one idea:
//!
//! - [`packet`]: the 1206-byte data packets, checked, with each firing's interpolated
//!   azimuth; [`timing`]: when each laser fires.
//! - [`calibration`]: per-laser corrections in ROS `velodyne_pointcloud`'s YAML format, and
//!   the VLP-32C's built-in table.
//! - [`points`]: firings to points in the sensor frame; [`pose`] and [`deskew`]: each point
//!   in fleet ENU with the vehicle's pose at its firing time; [`clock`]: the sensor's
//!   timestamps on the vehicle's clock.
//! - [`revolution`]: packets to revolutions; [`raster`]: ground removal, the 10 m LiDAR
//!   window and the obstacle points emergency braking reads.
//! - [`pipeline`]: all of it as one step function, packets and poses in, frames out.
//! - [`encode`]: the inverse, the packets a VLP-32C would send over a scene, for the
//!   simulator and the tests.
//!
//! [`shell`] (feature `shell`, default) receives the packets over UDP.
//!
//! The decoder is written here rather than taken from a crate: the one Rust crate that
//! decodes the VLP-32C (`velodyne-lidar`) is little used, pulls in a large dependency tree
//! and reads neither the ROS calibration format nor gives the per-firing times that motion
//! compensation needs; the packet format is small and fixed, and the tests check this
//! decoder against an independent encoder written from the manual
//! (`scripts/make-lidar-fixture`).

#![warn(missing_docs, unreachable_pub)]

pub mod calibration;
pub mod clock;
pub mod config;
pub mod deskew;
pub mod encode;
pub mod packet;
pub mod pipeline;
pub mod points;
pub mod pose;
pub mod raster;
pub mod revolution;
#[cfg(feature = "shell")]
pub mod shell;
pub mod timing;

pub use calibration::{Calibration, CalibrationError};
pub use config::LidarConfig;
pub use deskew::EnuPoint;
pub use packet::{DataPacket, PacketError, PacketErrorKind, ReturnMode};
pub use pipeline::{LidarFrame, LidarPipeline, PipelineCounters, PipelineSettings};
pub use points::SensorPoint;
pub use pose::{Mount, PoseHistory};
#[cfg(feature = "shell")]
pub use shell::{LidarCounters, LidarReceiver, PoseSink, ReceiverFailure};
