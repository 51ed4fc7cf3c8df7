//! `DriveByWireConfig`: the `[drive_by_wire]` section of a UGV's config.

use std::net::{AddrParseError, SocketAddr};

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// Drive-by-wire settings. Vehicle limits (speed, steering rate and acceleration, steering
/// ratio) are not here: they come from [`glide_params::UgvParams`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriveByWireConfig {
    /// SocketCAN interface PACMOD is on.
    pub interface: String,
    /// Command loop rate; PACMOD expects about 30 Hz.
    pub command_rate_hz: f64,
    /// Least gap between two frames we send, microseconds.
    pub min_frame_gap_us: u64,
    /// No `ControlCommand` for this long → active braking, milliseconds.
    pub deadman_ms: u64,
    /// Brake pedal ratio of the deadman, of faults and of the safe state.
    pub deadman_brake: f64,
    /// A report older than this is stale (alarm + braking), milliseconds.
    pub stale_report_ms: u64,
    /// How long an engage request may wait for PACMOD to become ready, milliseconds.
    pub engage_timeout_ms: u64,
    /// Below this speed the vehicle is at a standstill (gear changes), m/s.
    pub standstill_mps: f64,
    /// Brake held while changing gear.
    pub shift_brake: f64,
    /// Largest accelerator pedal ratio the speed loop may command.
    pub max_accel_pedal: f64,
    /// Speed loop: accelerator ratio per m/s of speed error.
    pub speed_kp: f64,
    /// Speed loop: accelerator ratio per m·s⁻¹·s of integrated error.
    pub speed_ki: f64,
    /// Speed loop: brake ratio per m/s of overspeed.
    pub brake_kp: f64,
    /// Overspeed below this is coasted, not braked, m/s.
    pub brake_deadband_mps: f64,
    /// Write every frame sent and received to this candump -L log (none: no log).
    pub candump_log: Option<String>,
    /// PACMOD's CAN bus through a cannelloni tunnel (UDP) instead of the SocketCAN
    /// `interface`: the local address to bind and the tunnel's far end.
    pub can_over_udp: Option<CanOverUdp>,
}

/// The two ends of a cannelloni tunnel (`[drive_by_wire.can_over_udp]`), each an IP address
/// and port such as `0.0.0.0:20000` or `[::1]:20000`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CanOverUdp {
    /// The local address to bind.
    pub bind: String,
    /// The tunnel's far end (a `cannelloni` gateway, or the simulated PACMOD).
    pub peer: String,
}

impl CanOverUdp {
    /// [`CanOverUdp::bind`], parsed.
    pub fn bind_addr(&self) -> Result<SocketAddr, AddrParseError> {
        self.bind.parse()
    }

    /// [`CanOverUdp::peer`], parsed.
    pub fn peer_addr(&self) -> Result<SocketAddr, AddrParseError> {
        self.peer.parse()
    }
}

impl Default for DriveByWireConfig {
    fn default() -> Self {
        Self {
            interface: "can0".to_owned(),
            command_rate_hz: 30.0,
            min_frame_gap_us: 500,
            deadman_ms: 200,
            deadman_brake: 0.7,
            stale_report_ms: 1000,
            engage_timeout_ms: 1000,
            standstill_mps: 0.05,
            shift_brake: 0.5,
            max_accel_pedal: 0.6,
            speed_kp: 0.3,
            speed_ki: 0.1,
            brake_kp: 0.4,
            brake_deadband_mps: 0.15,
            candump_log: None,
            can_over_udp: None,
        }
    }
}

impl DriveByWireConfig {
    /// The command period, microseconds.
    pub fn period_us(&self) -> u64 {
        (1e6 / self.command_rate_hz).round() as u64
    }
}

impl Validate for DriveByWireConfig {
    fn validate(&self, v: &mut Validator) {
        v.check("interface", !self.interface.is_empty() && self.interface.len() < 16, "must be 1..=15 characters");
        v.range("command_rate_hz", self.command_rate_hz, 10.0, 100.0);
        v.check(
            "min_frame_gap_us",
            (500..=3000).contains(&self.min_frame_gap_us),
            "expected 500 ..= 3000 (PACMOD needs at least 500 µs between frames)",
        );
        v.check("deadman_ms", (50..=1000).contains(&self.deadman_ms), "expected 50 ..= 1000");
        v.range("deadman_brake", self.deadman_brake, 0.2, 1.0);
        v.check("stale_report_ms", (100..=5000).contains(&self.stale_report_ms), "expected 100 ..= 5000");
        v.check("engage_timeout_ms", (100..=10000).contains(&self.engage_timeout_ms), "expected 100 ..= 10000");
        v.range("standstill_mps", self.standstill_mps, 0.0, 0.5);
        v.range("shift_brake", self.shift_brake, 0.2, 1.0);
        v.range("max_accel_pedal", self.max_accel_pedal, 0.0, 1.0);
        v.range("speed_kp", self.speed_kp, 0.0, 10.0);
        v.range("speed_ki", self.speed_ki, 0.0, 10.0);
        v.range("brake_kp", self.brake_kp, 0.0, 10.0);
        v.range("brake_deadband_mps", self.brake_deadband_mps, 0.0, 1.0);
        if let Some(udp) = &self.can_over_udp {
            v.check(
                "can_over_udp.bind",
                udp.bind_addr().is_ok(),
                "expected an IP address and port, e.g. 0.0.0.0:20000",
            );
            v.check(
                "can_over_udp.peer",
                udp.peer_addr().is_ok_and(|a| a.port() != 0),
                "expected an IP address and a port other than 0, e.g. 192.168.1.20:20000",
            );
        }
        // Frames of one period must fit in it with their gaps.
        let frames_per_period = 8;
        v.check(
            "min_frame_gap_us",
            self.min_frame_gap_us * frames_per_period < self.period_us(),
            "eight frames with this gap do not fit one command period",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        let mut v = Validator::new();
        DriveByWireConfig::default().validate(&mut v);
        assert!(v.into_problems().is_empty());
        let bad = DriveByWireConfig { deadman_brake: 0.0, min_frame_gap_us: 100, ..Default::default() };
        let mut v = Validator::new();
        bad.validate(&mut v);
        let keys: Vec<String> = v.into_problems().into_iter().map(|(k, _)| k).collect();
        assert!(keys.contains(&"deadman_brake".to_owned()) && keys.contains(&"min_frame_gap_us".to_owned()));
    }

    fn problems(cfg: &DriveByWireConfig) -> Vec<String> {
        let mut v = Validator::new();
        cfg.validate(&mut v);
        v.into_problems().into_iter().map(|(k, _)| k).collect()
    }

    #[test]
    fn can_over_udp_takes_two_socket_addresses_and_nothing_else() {
        let json = r#"{"can_over_udp": {"bind": "0.0.0.0:20000", "peer": "[fd00::2]:20000"}}"#;
        let cfg: DriveByWireConfig = serde_json::from_str(json).expect("valid section");
        let udp = cfg.can_over_udp.as_ref().expect("set");
        assert_eq!(udp.bind_addr(), Ok("0.0.0.0:20000".parse().unwrap()));
        assert_eq!(udp.peer_addr(), Ok("[fd00::2]:20000".parse().unwrap()));
        assert!(problems(&cfg).is_empty(), "{:?}", problems(&cfg));
        assert_eq!(DriveByWireConfig::default().can_over_udp, None);

        let bad = |bind: &str, peer: &str| DriveByWireConfig {
            can_over_udp: Some(CanOverUdp { bind: bind.into(), peer: peer.into() }),
            ..DriveByWireConfig::default()
        };
        assert_eq!(problems(&bad("localhost:20000", "10.0.0.2:20000")), ["can_over_udp.bind"]);
        assert_eq!(problems(&bad("0.0.0.0:20000", "10.0.0.2")), ["can_over_udp.peer"]);
        assert_eq!(problems(&bad("0.0.0.0:20000", "10.0.0.2:0")), ["can_over_udp.peer"]);

        let unknown = r#"{"can_over_udp": {"bind": "0.0.0.0:1", "peer": "10.0.0.2:1", "port": 3}}"#;
        assert!(serde_json::from_str::<DriveByWireConfig>(unknown).is_err());
        let missing = r#"{"can_over_udp": {"bind": "0.0.0.0:1"}}"#;
        assert!(serde_json::from_str::<DriveByWireConfig>(missing).is_err());
    }
}
