//! `nav_msgs/msg/Odometry` from a ROS 2 localisation stack on rmw_zenoh (`kind =
//! "ros-odometry"`), with no ROS installation: the pure part.
//!
//! * [`key`]: the Zenoh key expression rmw_zenoh publishes a topic on,
//!   `<domain_id>/<topic>/nav_msgs::msg::dds_::Odometry_/<type hash>`.
//! * [`cdr`]: the message's CDR (XCDR1, either byte order, 4-byte encapsulation header)
//!   decoder and encoder, with a typed [`cdr::CdrError`] per way a payload can be bad.
//! * [`odometry`]: the decoded message.
//! * [`convert`]: the stack's frame (`map` / `odom`, ENU by REP-103) to the fleet's ENU by a
//!   configured offset and yaw, the covariance's x/y block to `position_sigma_m`, the stamp
//!   (UNIX time) to the vehicle clock; [`convert::RosOdometryCore`] does all of it per
//!   payload and counts what it drops ([`convert::RosCounts`]).
//!
//! Receiving is the link crate's (`glide_link::shell::RawSession` / `ZenohLink::subscribe_raw`):
//! each sample's payload bytes go to the core. rmw_zenoh's attachment (sequence number,
//! source timestamp and GID) is not needed to read a message and is ignored.

pub mod cdr;
pub mod convert;
pub mod key;
pub mod odometry;

pub use cdr::{decode_odometry, encode_odometry, ByteOrder, CdrError};
pub use convert::{RosCounts, RosOdometryCore};
pub use key::{odometry_key_expr, KeyExprError, ODOMETRY_TYPE_NAME};
pub use odometry::{Odometry, Stamp};
