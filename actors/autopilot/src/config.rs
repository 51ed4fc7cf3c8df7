//! The `[autopilot]` config section: how to reach PX4, how often, signing, the scout's
//! offboard envelope (UAV limits from DESIGN.md §1: 5 m/s, 1 m/s vertical, 15 m altitude)
//! the goal searcher's mission (`[autopilot.mission]`, [`MissionConfig`]) and the
//! low-battery return (`[autopilot.battery]`, [`BatteryConfig`]).

use std::path::{Path, PathBuf};

use glide_messages::{Area, Point2};
use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

pub use crate::battery::BatteryConfig;
pub use crate::mission::MissionConfig;

/// Everything the autopilot bridge needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AutopilotConfig {
    /// MAVLink address: `udpin:HOST:PORT`, `udpout:HOST:PORT`, `tcpout:HOST:PORT` or
    /// `serial:PORT:BAUD`.
    pub connection: String,
    /// Our MAVLink system id (the companion shares the vehicle's system id).
    pub system_id: u8,
    /// Our MAVLink component id (191 = MAV_COMP_ID_ONBOARD_COMPUTER).
    pub component_id: u8,
    /// The flight controller's system id (PX4's `MAV_SYS_ID`, unique per vehicle in a
    /// fleet). 0 locks onto the first autopilot heartbeat from component
    /// `target_component_id` that is not a ground station, and needs `allow_any_system`:
    /// on a radio network shared by two UAVs it may be the other one's.
    pub target_system_id: u8,
    /// Allow `target_system_id = 0`.
    pub allow_any_system: bool,
    /// The autopilot's component id (1 = MAV_COMP_ID_AUTOPILOT1).
    pub target_component_id: u8,
    /// Our HEARTBEAT rate, Hz.
    pub heartbeat_rate_hz: f64,
    /// Rate asked for ATTITUDE_QUATERNION, GLOBAL_POSITION_INT, LOCAL_POSITION_NED,
    /// DISTANCE_SENSOR with MAV_CMD_SET_MESSAGE_INTERVAL, Hz.
    pub telemetry_rate_hz: f64,
    /// TIMESYNC request rate, Hz.
    pub timesync_rate_hz: f64,
    /// Telemetry is held back this long, from its first sample, while TIMESYNC has not
    /// answered; after it, samples are stamped when they are received, with
    /// `receive_time_error_s` as their time error, seconds.
    pub unsynced_wait_s: f64,
    /// The time error of a sample stamped when received: the link's and PX4's latency,
    /// seconds.
    pub receive_time_error_s: f64,
    /// The link counts as lost when no autopilot heartbeat came for this long, seconds.
    pub heartbeat_timeout_s: f64,
    /// How much telemetry history to keep for interpolation, seconds.
    pub history_s: f64,
    /// How far past the newest sample a query may extrapolate (attitude held, position
    /// along the last velocity), seconds. 0 = never.
    pub max_extrapolation_s: f64,
    /// Geoid height N (ellipsoid − AMSL) at the field, metres: PX4 reports AMSL altitudes,
    /// the fleet datum is ellipsoidal.
    pub geoid_undulation_m: f64,
    /// MAVLink 2 signing.
    pub signing: SigningSection,
    /// Offboard control (scout role only).
    pub offboard: OffboardConfig,
    /// The survey flown as a PX4 mission (goal-searching role only).
    pub mission: MissionConfig,
    /// When the companion commands return to launch on a low battery.
    pub battery: BatteryConfig,
}

impl AutopilotConfig {
    /// This config with its relative paths (the mission's plan file) taken relative to
    /// `dir`, the config file's folder.
    pub fn resolved(mut self, dir: &Path) -> Self {
        self.mission = self.mission.resolved(dir);
        self
    }
}

impl Default for AutopilotConfig {
    fn default() -> Self {
        Self {
            connection: "udpin:0.0.0.0:14540".into(),
            system_id: 1,
            component_id: 191,
            target_system_id: 1,
            allow_any_system: false,
            target_component_id: 1,
            heartbeat_rate_hz: 1.0,
            telemetry_rate_hz: 50.0,
            timesync_rate_hz: 2.0,
            unsynced_wait_s: 5.0,
            receive_time_error_s: 0.1,
            heartbeat_timeout_s: 3.0,
            history_s: 5.0,
            max_extrapolation_s: 0.1,
            geoid_undulation_m: 0.0,
            signing: SigningSection::default(),
            offboard: OffboardConfig::default(),
            mission: MissionConfig::default(),
            battery: BatteryConfig::default(),
        }
    }
}

/// MAVLink 2 signing: a 32-byte secret shared with the autopilot.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SigningSection {
    /// File holding the key (32 raw bytes or 64 hex digits); must not be readable or writable
    /// by group or others. `None` = no signing.
    pub key_path: Option<PathBuf>,
    /// Drop every unsigned or wrongly signed frame (needs `key_path`).
    pub required: bool,
    /// The link id we sign with.
    pub link_id: u8,
}

/// The scout's offboard envelope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OffboardConfig {
    /// Fly setpoints at all (the scout role); the goal-searching role flies PX4's own mission.
    pub enabled: bool,
    /// Setpoint stream rate, Hz (PX4 needs > 2 Hz).
    pub setpoint_rate_hz: f64,
    /// Altitude above the take-off point when a task does not say, metres.
    pub altitude_m: f64,
    /// Lowest altitude a setpoint may ask for, metres.
    pub min_altitude_m: f64,
    /// Highest altitude a setpoint may ask for, metres.
    pub max_altitude_m: f64,
    /// Horizontal speed of the setpoint carrot, m/s.
    pub max_speed_mps: f64,
    /// Vertical speed of the setpoint carrot (ascent and descent), m/s.
    pub max_vertical_speed_mps: f64,
    /// Largest tilt PX4 may use (logged against MPC_TILTMAX_AIR; PX4 enforces it), degrees.
    pub max_tilt_deg: f64,
    /// Setpoints stream this long before offboard mode is requested, seconds.
    pub pre_stream_s: f64,
    /// A task older than this is stale: the scout holds position, seconds.
    pub stale_task_timeout_s: f64,
    /// Arm the vehicle once in offboard mode. Off: the pilot arms.
    pub auto_arm: bool,
    /// Resend an unconfirmed mode or arm command after this long, seconds.
    pub command_retry_s: f64,
    /// Geofence polygon in fleet ENU (x east, y north), metres, at least 3 vertices;
    /// empty = the fleet's operating area (`area_enu_m` of the fleet file; see
    /// [`OffboardConfig::fence_or_area`]), or no fence when the fleet gives none. Setpoints
    /// outside are moved to the nearest point inside.
    pub geofence_enu_m: Vec<[f64; 2]>,
}

impl OffboardConfig {
    /// The geofence: `geofence_enu_m` when given (and valid), else none. The mission's
    /// items must lie inside it too.
    pub fn geofence(&self) -> Option<Area> {
        Area::new(points(&self.geofence_enu_m)).ok()
    }

    /// This config with the fleet's operating area as its geofence when it gives none.
    pub fn fence_or_area(mut self, area: Option<&Area>) -> Self {
        if let (true, Some(a)) = (self.geofence_enu_m.is_empty(), area) {
            self.geofence_enu_m = a.vertices().iter().map(|p| [p.x, p.y]).collect();
        }
        self
    }
}

fn points(vertices: &[[f64; 2]]) -> Vec<Point2> {
    vertices.iter().map(|v| Point2::new(v[0], v[1])).collect()
}

impl Default for OffboardConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            setpoint_rate_hz: 10.0,
            altitude_m: 15.0,
            min_altitude_m: 5.0,
            max_altitude_m: 30.0,
            max_speed_mps: 5.0,
            max_vertical_speed_mps: 1.0,
            max_tilt_deg: 30.0,
            pre_stream_s: 1.0,
            stale_task_timeout_s: 3.0,
            auto_arm: false,
            command_retry_s: 1.0,
            geofence_enu_m: Vec::new(),
        }
    }
}

fn is_connection_string(s: &str) -> bool {
    let Some((scheme, rest)) = s.split_once(':') else { return false };
    let Some((host, port)) = rest.rsplit_once(':') else { return false };
    let port_ok = match scheme {
        "serial" => port.parse::<u32>().is_ok_and(|b| b > 0),
        "udpin" | "udpout" | "tcpout" | "tcpin" => port.parse::<u16>().is_ok(),
        _ => false,
    };
    !host.is_empty() && port_ok
}

impl Validate for AutopilotConfig {
    fn validate(&self, v: &mut Validator) {
        v.check(
            "connection",
            is_connection_string(&self.connection),
            "expected udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT or serial:PORT:BAUD",
        );
        v.check("system_id", self.system_id != 0, "0 is the broadcast id");
        v.check(
            "target_system_id",
            self.target_system_id != 0 || self.allow_any_system,
            "0 locks onto whichever autopilot heartbeats first (on a shared radio, maybe another vehicle's): \
             give the flight controller's MAV_SYS_ID, or set allow_any_system = true",
        );
        v.range("unsynced_wait_s", self.unsynced_wait_s, 0.0, 600.0);
        v.range("receive_time_error_s", self.receive_time_error_s, 0.0, 10.0);
        v.range("heartbeat_rate_hz", self.heartbeat_rate_hz, 0.2, 10.0);
        v.range("telemetry_rate_hz", self.telemetry_rate_hz, 1.0, 250.0);
        v.range("timesync_rate_hz", self.timesync_rate_hz, 0.1, 20.0);
        v.range("heartbeat_timeout_s", self.heartbeat_timeout_s, 0.5, 60.0);
        v.range("history_s", self.history_s, 0.5, 600.0);
        v.range("max_extrapolation_s", self.max_extrapolation_s, 0.0, 1.0);
        v.range("geoid_undulation_m", self.geoid_undulation_m, -120.0, 120.0);
        v.section("signing", &self.signing);
        v.section("offboard", &self.offboard);
        v.section("mission", &self.mission);
        v.section("battery", &self.battery);
        v.check(
            "mission.enabled",
            !(self.mission.enabled && self.offboard.enabled),
            "a UAV flies either a PX4 mission or offboard setpoints: set offboard.enabled = false",
        );
    }
}

impl Validate for SigningSection {
    fn validate(&self, v: &mut Validator) {
        v.check("required", !self.required || self.key_path.is_some(), "signing.required needs signing.key_path");
    }
}

impl Validate for OffboardConfig {
    fn validate(&self, v: &mut Validator) {
        // PX4 leaves offboard when setpoints come slower than 2 Hz.
        v.range("setpoint_rate_hz", self.setpoint_rate_hz, 2.5, 50.0);
        v.range("min_altitude_m", self.min_altitude_m, 1.0, 120.0);
        v.range("max_altitude_m", self.max_altitude_m, 1.0, 120.0);
        v.check("max_altitude_m", self.max_altitude_m >= self.min_altitude_m, "must be >= min_altitude_m");
        v.range("altitude_m", self.altitude_m, self.min_altitude_m, self.max_altitude_m);
        v.range("max_speed_mps", self.max_speed_mps, 0.1, 5.0);
        v.range("max_vertical_speed_mps", self.max_vertical_speed_mps, 0.1, 1.0);
        v.range("max_tilt_deg", self.max_tilt_deg, 1.0, 30.0);
        v.range("pre_stream_s", self.pre_stream_s, 1.0, 10.0);
        v.range("stale_task_timeout_s", self.stale_task_timeout_s, 0.2, 60.0);
        v.range("command_retry_s", self.command_retry_s, 0.1, 10.0);
        if !self.geofence_enu_m.is_empty() {
            if let Err(e) = Area::new(points(&self.geofence_enu_m)) {
                v.fail("geofence_enu_m", e.to_string());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &AutopilotConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn defaults_are_valid() {
        assert!(problems(&AutopilotConfig::default()).is_empty());
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = AutopilotConfig { connection: "http://x".into(), ..Default::default() };
        c.offboard.max_speed_mps = 9.0;
        c.offboard.geofence_enu_m = vec![[0.0, 0.0], [1.0, 0.0]];
        c.signing.required = true;
        c.mission.enabled = true;
        c.offboard.enabled = true;
        c.mission.altitude_m = 40.0;
        c.battery.return_at_percent = 120.0;
        let keys: Vec<String> = problems(&c).into_iter().map(|p| p.0).collect();
        for k in [
            "connection",
            "offboard.max_speed_mps",
            "offboard.geofence_enu_m",
            "signing.required",
            "mission.enabled",
            "mission.altitude_m",
            "battery.return_at_percent",
        ] {
            assert!(keys.iter().any(|x| x == k), "{k} missing from {keys:?}");
        }
    }

    #[test]
    fn connection_strings() {
        for ok in
            ["udpin:0.0.0.0:14540", "udpout:127.0.0.1:14580", "tcpout:10.0.0.2:5760", "serial:/dev/ttyTHS1:921600"]
        {
            assert!(is_connection_string(ok), "{ok}");
        }
        for bad in ["udpin:14540", "serial:/dev/ttyS0:fast", "ftp:a:1", "udpin::1"] {
            assert!(!is_connection_string(bad), "{bad}");
        }
    }
}
