//! The `[pose_source]` section of a vehicle config.
//!
//! ```toml
//! [pose_source]
//! kind = "nmea-udp"            # "nmea-udp" | "nmea-serial" | "shm" | "simulated" (default)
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
}
