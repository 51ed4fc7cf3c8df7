//! The `[pose_source]` section of a vehicle config.
//!
//! ```toml
//! [pose_source]
//! kind = "nmea-udp"            # "nmea-udp" | "nmea-serial" | "shm" | "ros-odometry" | "simulated" (default)
//! bind = "0.0.0.0:10110"       # nmea-udp
//! heading = "true-heading-then-course"
//! antenna = { forward_m = 0.8, left_m = 0.0, up_m = 1.9 }
//!
//! [pose_source.gate]
//! min_fix = "rtk-fixed"
//! max_age_s = 0.5
//! recover_s = 2.0
//! ```
//!
//! `kind = "ros-odometry"` (a ROS 2 stack's `nav_msgs/msg/Odometry` over rmw_zenoh, see
//! [`crate::ros`]) has its own keys, defaults shown:
//!
//! ```toml
//! [pose_source]
//! kind = "ros-odometry"
//! topic = "odometry/filtered"          # robot_localization's output
//! domain_id = 0                        # ROS_DOMAIN_ID, 0 ..= 232
//! type_hash = "*"                      # any distribution's RIHS01 hash, or "RIHS01_<64 hex>"
//! zenoh_connect = ["tcp/127.0.0.1:7447"]  # the stack's Zenoh router (rmw_zenohd's default)
//! # Where the stack's frame (`map` / `odom`, ENU) lies in the fleet's ENU frame: its origin
//! # at (east_m, north_m, up_m), its x axis yaw_deg counter-clockwise from east.
//! frame_offset = { east_m = 0.0, north_m = 0.0, up_m = 0.0, yaw_deg = 0.0 }
//!
//! [pose_source.gate]
//! min_fix = "rtk-fixed"
//! max_position_sigma_m = 0.1           # required: the stack reports a covariance, not an RTK state
//! ```
//!
//! The fleet datum comes from the fleet file, not from here.

use std::net::SocketAddr;

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

use crate::gate::GateConfig;

/// Where the vehicle's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SourceKind {
    /// NMEA-0183 datagrams on a UDP socket (`bind`); a receiver's Ethernet port, or the
    /// live simulator.
    NmeaUdp,
    /// NMEA-0183 on a serial device (`device`, `baud`).
    NmeaSerial,
    /// [`crate::PoseSample`]s on the iceoryx2 service `<shm.prefix>/<service>`, from an
    /// external localiser.
    Shm,
    /// `nav_msgs/msg/Odometry` of a ROS 2 stack over rmw_zenoh (`topic`, `domain_id`,
    /// `type_hash`, `zenoh_connect`, `frame_offset`): see [`crate::ros`].
    RosOdometry,
    /// The simulator hands the true pose to the wiring; no source runs.
    Simulated,
}

/// Which heading a fix carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeadingSource {
    /// Only a true heading (HDT / THS).
    TrueHeading,
    /// Only RMC's course over ground, while moving above `course_min_speed_mps` (a
    /// single-antenna receiver).
    Course,
    /// A true heading while one is fresh, else the course while moving.
    TrueHeadingThenCourse,
}

/// The antenna's position relative to the body centre, in the body frame (REP-103:
/// x forward, y left, z up), metres. The pose sources report the body centre.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AntennaOffset {
    /// Ahead of the centre.
    pub forward_m: f64,
    /// Left of the centre.
    pub left_m: f64,
    /// Above the centre.
    pub up_m: f64,
}

/// `ros-odometry`: where the ROS stack's frame (`map` / `odom`, ENU by REP-103) lies in
/// the fleet's ENU frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrameOffset {
    /// The stack frame's origin, fleet east, metres.
    pub east_m: f64,
    /// Its origin, fleet north, metres.
    pub north_m: f64,
    /// Its origin, fleet up, metres.
    pub up_m: f64,
    /// Its x axis, degrees counter-clockwise from fleet east.
    pub yaw_deg: f64,
}

/// The pose source and the pose-quality gate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PoseSourceConfig {
    /// Which source.
    pub kind: SourceKind,
    /// `nmea-udp`: the address to bind (10110 is NMEA-0183's registered UDP port).
    pub bind: String,
    /// `nmea-serial`: the tty (`/dev/ttyUSB0`, `/dev/serial/by-id/…`).
    pub device: String,
    /// `nmea-serial`: bits per second.
    pub baud: u32,
    /// `shm`: the service name below the vehicle's `shm.prefix`.
    pub service: String,
    /// The longest NMEA line accepted, bytes (without CR/LF); longer ones are dropped and
    /// counted.
    pub max_line_bytes: usize,
    /// Which heading to use.
    pub heading: HeadingSource,
    /// The course stands in for the heading only above this speed, m/s (standing still,
    /// the course is noise).
    pub course_min_speed_mps: f64,
    /// Where the antenna sits on the vehicle.
    pub antenna: AntennaOffset,
    /// `ros-odometry`: the topic (leading `/` optional).
    pub topic: String,
    /// `ros-odometry`: the ROS domain id.
    pub domain_id: u32,
    /// `ros-odometry`: `*` (any) or the `RIHS01_<64 hex>` type hash of
    /// `nav_msgs/msg/Odometry` in the stack's distribution.
    pub type_hash: String,
    /// `ros-odometry`: the Zenoh endpoints of the stack's router or peers.
    pub zenoh_connect: Vec<String>,
    /// `ros-odometry`: the stack's frame in the fleet frame.
    pub frame_offset: FrameOffset,
    /// The pose-quality gate.
    pub gate: GateConfig,
}

impl Default for PoseSourceConfig {
    fn default() -> Self {
        Self {
            kind: SourceKind::Simulated,
            bind: "127.0.0.1:10110".into(),
            device: String::new(),
            baud: 115_200,
            service: "pose/samples".into(),
            max_line_bytes: 256,
            heading: HeadingSource::TrueHeadingThenCourse,
            course_min_speed_mps: 1.0,
            antenna: AntennaOffset::default(),
            topic: "odometry/filtered".into(),
            domain_id: 0,
            type_hash: "*".into(),
            zenoh_connect: vec!["tcp/127.0.0.1:7447".into()],
            frame_offset: FrameOffset::default(),
            gate: GateConfig::default(),
        }
    }
}

impl Validate for PoseSourceConfig {
    fn validate(&self, v: &mut Validator) {
        match self.kind {
            SourceKind::NmeaUdp => v.check(
                "bind",
                self.bind.parse::<SocketAddr>().is_ok(),
                format!("`{}` is not an address and port (\"0.0.0.0:10110\")", self.bind),
            ),
            SourceKind::NmeaSerial => {
                v.check("device", !self.device.is_empty(), "kind = \"nmea-serial\" needs the tty path");
                v.check(
                    "baud",
                    (300..=4_000_000).contains(&self.baud),
                    format!("{} is out of range: expected 300 ..= 4000000", self.baud),
                );
            }
            SourceKind::Shm => v.check(
                "service",
                valid_service_name(&self.service),
                "must be non-empty `/`-separated words of letters, digits, `_`, `-`, `.`",
            ),
            SourceKind::RosOdometry => self.validate_ros(v),
            SourceKind::Simulated => {}
        }
        v.check(
            "max_line_bytes",
            (82..=4096).contains(&self.max_line_bytes),
            format!("{} is out of range: expected 82 ..= 4096", self.max_line_bytes),
        );
        v.range("course_min_speed_mps", self.course_min_speed_mps, 0.0, 20.0);
        v.range("antenna.forward_m", self.antenna.forward_m, -10.0, 10.0);
        v.range("antenna.left_m", self.antenna.left_m, -10.0, 10.0);
        v.range("antenna.up_m", self.antenna.up_m, -10.0, 10.0);
        v.section("gate", &self.gate);
    }
}

impl PoseSourceConfig {
    fn validate_ros(&self, v: &mut Validator) {
        v.check(
            "topic",
            crate::ros::key::valid_topic(&self.topic),
            format!("`{}` is not a ROS 2 topic name: `/`-separated words of letters, digits and `_`", self.topic),
        );
        v.check("domain_id", self.domain_id <= 232, format!("{} is out of range: expected 0 ..= 232", self.domain_id));
        v.check(
            "type_hash",
            crate::ros::key::valid_type_hash(&self.type_hash),
            format!("`{}` is neither \"*\" nor RIHS01_ followed by 64 lowercase hex digits", self.type_hash),
        );
        v.check(
            "zenoh_connect",
            !self.zenoh_connect.is_empty() && self.zenoh_connect.iter().all(|e| valid_tcp_endpoint(e)),
            "must list the stack's Zenoh endpoints as \"tcp/<host>:<port>\" (rmw_zenohd's is tcp/127.0.0.1:7447)",
        );
        let f = &self.frame_offset;
        v.range("frame_offset.east_m", f.east_m, -1e6, 1e6);
        v.range("frame_offset.north_m", f.north_m, -1e6, 1e6);
        v.range("frame_offset.up_m", f.up_m, -1e4, 1e4);
        v.range("frame_offset.yaw_deg", f.yaw_deg, -360.0, 360.0);
        v.check(
            "gate.max_position_sigma_m",
            self.gate.max_position_sigma_m.is_some() || self.gate.min_fix <= crate::FixQuality::DeadReckoning,
            "kind = \"ros-odometry\" reports a covariance, not an RTK state (its fixes count as dead reckoning): \
             set the position sigma that allows motion (e.g. 0.1)",
        );
    }
}

/// `tcp/<host>:<port>` (the link is built with TCP only).
fn valid_tcp_endpoint(e: &str) -> bool {
    e.strip_prefix("tcp/")
        .and_then(|a| a.rsplit_once(':'))
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok_and(|p| p > 0))
}

fn valid_service_name(s: &str) -> bool {
    !s.is_empty()
        && s.split('/')
            .all(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::FixQuality;

    fn problems(c: &PoseSourceConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        v.section("pose_source", c);
        v.into_problems()
    }

    #[test]
    fn defaults_validate_and_parse_from_an_empty_section() {
        assert!(problems(&PoseSourceConfig::default()).is_empty());
        let c: PoseSourceConfig = toml::from_str("").unwrap();
        assert_eq!(c, PoseSourceConfig::default());
    }

    #[test]
    fn a_full_section_parses() {
        let c: PoseSourceConfig = toml::from_str(
            "kind = \"nmea-serial\"\ndevice = \"/dev/ttyUSB0\"\nbaud = 460800\nheading = \"course\"\n\
             antenna = { forward_m = 0.8, up_m = 1.9 }\n[gate]\nmin_fix = \"rtk-float\"\nmax_position_sigma_m = 0.1\n",
        )
        .unwrap();
        assert_eq!(c.kind, SourceKind::NmeaSerial);
        assert_eq!(c.antenna, AntennaOffset { forward_m: 0.8, left_m: 0.0, up_m: 1.9 });
        assert_eq!(c.gate.min_fix, FixQuality::RtkFloat);
        assert_eq!(c.gate.max_position_sigma_m, Some(0.1));
        assert_eq!(c.gate.max_age_s, 0.5);
        assert!(problems(&c).is_empty());
    }

    #[test]
    fn unknown_keys_are_errors_and_bad_values_name_their_key() {
        assert!(toml::from_str::<PoseSourceConfig>("bogus = 1").unwrap_err().to_string().contains("bogus"));
        assert!(toml::from_str::<PoseSourceConfig>("kind = \"gps\"").is_err());
        assert!(toml::from_str::<PoseSourceConfig>("[gate]\nmax_age = 1.0").is_err());
        let c = PoseSourceConfig {
            kind: SourceKind::NmeaSerial,
            max_line_bytes: 10,
            gate: GateConfig { min_fix: FixQuality::Invalid, max_age_s: 0.0, ..GateConfig::default() },
            ..PoseSourceConfig::default()
        };
        let keys: Vec<String> = problems(&c).into_iter().map(|p| p.0).collect();
        assert_eq!(
            keys,
            [
                "pose_source.device",
                "pose_source.max_line_bytes",
                "pose_source.gate.min_fix",
                "pose_source.gate.max_age_s"
            ]
        );
        let udp =
            PoseSourceConfig { kind: SourceKind::NmeaUdp, bind: "localhost".into(), ..PoseSourceConfig::default() };
        assert_eq!(problems(&udp)[0].0, "pose_source.bind");
        let shm = PoseSourceConfig { kind: SourceKind::Shm, service: "pose//x".into(), ..PoseSourceConfig::default() };
        assert_eq!(problems(&shm)[0].0, "pose_source.service");
    }

    #[test]
    fn the_ros_odometry_keys_parse_and_are_validated() {
        let c: PoseSourceConfig = toml::from_str(
            "kind = \"ros-odometry\"\ndomain_id = 7\nframe_offset = { east_m = 10.0, yaw_deg = 90.0 }\n\
             [gate]\nmax_position_sigma_m = 0.2\n",
        )
        .unwrap();
        assert_eq!(c.kind, SourceKind::RosOdometry);
        assert_eq!((c.topic.as_str(), c.domain_id, c.type_hash.as_str()), ("odometry/filtered", 7, "*"));
        assert_eq!(c.zenoh_connect, ["tcp/127.0.0.1:7447"]);
        assert_eq!(c.frame_offset, FrameOffset { east_m: 10.0, north_m: 0.0, up_m: 0.0, yaw_deg: 90.0 });
        assert!(problems(&c).is_empty(), "{:?}", problems(&c));
        assert!(toml::from_str::<PoseSourceConfig>("frame_offset = { east = 1.0 }").is_err());
        // Without a sigma the gate would hold for ever: an error that says so.
        let bare = PoseSourceConfig { kind: SourceKind::RosOdometry, ..PoseSourceConfig::default() };
        assert_eq!(problems(&bare)[0].0, "pose_source.gate.max_position_sigma_m");
        let bad = PoseSourceConfig {
            kind: SourceKind::RosOdometry,
            topic: "odometry//filtered".into(),
            domain_id: 300,
            type_hash: "RIHS01_abc".into(),
            zenoh_connect: vec!["udp/127.0.0.1:7447".into()],
            frame_offset: FrameOffset { yaw_deg: 400.0, ..FrameOffset::default() },
            gate: GateConfig { max_position_sigma_m: Some(0.1), ..GateConfig::default() },
            ..PoseSourceConfig::default()
        };
        let keys: Vec<String> = problems(&bad).into_iter().map(|p| p.0).collect();
        assert_eq!(
            keys,
            [
                "pose_source.topic",
                "pose_source.domain_id",
                "pose_source.type_hash",
                "pose_source.zenoh_connect",
                "pose_source.frame_offset.yaw_deg"
            ]
        );
    }
}
