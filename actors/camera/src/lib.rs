//! Camera frame sources: frames from an image folder or a V4L2 camera, converted once to
//! RGB8 straight into the vehicle's camera service (`<shm.prefix>/<shm.camera.name>`, the
//! iceoryx2 service the detector reads; docs/camera-service.md).
//!
//! The core (no clock, no threads, no runtime):
//! - [`convert`]: YUYV, NV12 (BT.601, limited range) and MJPEG → RGB8, any row pitch,
//!   into the caller's destination.
//! - [`folder`]: an image folder replayed as a camera: the files in name order, their
//!   pacing as a step function of the caller's clock, unreadable files skipped.
//! - [`negotiate`]: the V4L2 format checks (offered, substituted, the frame layout).
//! - [`CameraSourceConfig`]: the vehicle config's `[camera_source]` section.
//!
//! With the default `shell` feature, `actor` is the supervised `camera` actor and `source`
//! the sources it runs, each on a thread of its own; the `v4l2` feature adds the V4L2
//! camera.

#![warn(missing_docs, unreachable_pub)]

mod config;
pub mod convert;
pub mod folder;
mod fourcc;
pub mod negotiate;

pub use config::{CameraSourceConfig, FolderConfig, SourceKind, V4l2Config, V4L2_BUILT};
pub use convert::{ConvertError, Converter, RawFrame};
pub use fourcc::{code_name, Fourcc};

#[cfg(feature = "shell")]
pub mod actor;
#[cfg(feature = "shell")]
pub mod clock;
#[cfg(feature = "shell")]
mod pump;
#[cfg(feature = "shell")]
pub mod source;
