//! Pose sources for the ground vehicle, and the pose-quality gate on autonomous motion.
//!
//! A source turns what a localiser says into [`PoseFix`] values in the fleet's ENU frame:
//!
//! * NMEA-0183 from a GNSS/INS receiver ([`nmea`]): GGA (position, fix quality), RMC
//!   (speed, course), GST (position error), HDT and THS (true heading of a dual-antenna
//!   unit), checked and counted by [`nmea::parse_line`]; [`fuse::PoseSourceCore`] combines
//!   the sentences of one epoch, converts them about the fleet datum ([`enu`]) and moves
//!   the antenna's position to the body centre.
//! * An iceoryx2 pose service ([`sample::PoseSample`], a fixed `repr(C)` layout) that any
//!   external localiser on the host publishes into — a LiDAR-inertial odometry, an EKF, a
//!   vendor INS driver, in any language.
//! * `nav_msgs/msg/Odometry` of a ROS 2 localisation stack over rmw_zenoh ([`ros`]): the
//!   CDR decoder, the rmw_zenoh key expression and the conversion of the stack's frame to
//!   the fleet's; the Zenoh subscriber is the link crate's, the shell's thread
//!   ([`shell::ros`]) takes its payloads.
//!
//! [`gate::PoseGate`] decides from the latest fix and the time whether the vehicle may drive
//! ([`gate::Motion`]), with a typed, operator-readable reason when it may not.
//! [`emit`] writes NMEA from a true pose (for the simulator and for tests).
//!
//! Everything above is a sans-IO core: inputs and monotonic time in, outputs out, no clock
//! read. The `shell` feature adds the I/O ([`shell`]): NMEA over UDP and over a serial
//! device, and the iceoryx2 subscriber, each a thread handing fixes to a callback.

#![warn(missing_docs, unreachable_pub)]

pub mod config;
pub mod emit;
pub mod enu;
pub mod fix;
pub mod fuse;
pub mod gate;
pub mod lines;
pub mod nmea;
pub mod quality;
pub mod ros;
pub mod sample;
#[cfg(feature = "shell")]
pub mod shell;

pub use config::{AntennaOffset, FrameOffset, HeadingSource, PoseSourceConfig, SourceKind};
pub use enu::FleetEnu;
pub use fix::{HeadingOrigin, PoseFix};
pub use fuse::{PoseSourceCore, SourceCounters};
pub use gate::{GateConfig, HoldReason, Motion, PoseGate};
pub use lines::LineSplitter;
pub use quality::FixQuality;
pub use sample::{PoseSample, SampleError};
