//! The flight controller's state as `glide status` shows it: the latest of what PX4 sent,
//! kept raw by the core and turned into one structured document on request.

use serde::Serialize;

use crate::battery::BatteryReturnStatus;
use crate::link_state::{ClockMode, SystemLock};
use crate::mission::MissionStatus;

/// The latest values of the messages the status shows, as received.
#[derive(Debug, Clone, Default)]
pub struct LatestValues {
    /// HEARTBEAT: the MAV_TYPE's name, armed, custom mode.
    pub heartbeat: Option<(String, bool, u32)>,
    /// ATTITUDE_QUATERNION (w, x, y, z), NED / FRD.
    pub attitude: Option<[f32; 4]>,
    /// GLOBAL_POSITION_INT: lat, lon (1e-7 degrees), relative altitude (mm), and the fleet
    /// ENU position it gives, metres.
    pub position: Option<(i32, i32, i32, [f64; 3])>,
    /// DISTANCE_SENSOR downward, metres.
    pub range_m: Option<f64>,
    /// SYS_STATUS: battery voltage (mV, `u16::MAX` unknown), remaining (%, -1 unknown).
    pub battery: Option<(u16, i8)>,
    /// GPS_RAW_INT: fix type (GPS_FIX_TYPE), satellites visible (255 unknown).
    pub gnss: Option<(u8, u8)>,
}

/// Attitude, degrees (PX4's NED / FRD Euler angles, yaw clockwise from north).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AttitudeDeg {
    /// Roll, degrees.
    pub roll: f64,
    /// Pitch, degrees.
    pub pitch: f64,
    /// Yaw, degrees from north.
    pub yaw: f64,
}

/// Position as PX4 reported it and in the fleet frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PositionFix {
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Height above the home position, metres.
    pub relative_altitude_m: f64,
    /// Fleet ENU, metres.
    pub enu_m: [f64; 3],
}

/// The battery as SYS_STATUS reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Battery {
    /// Volts (`None` when PX4 does not know).
    pub voltage_v: Option<f64>,
    /// Percent remaining (`None` when PX4 does not know).
    pub remaining_pct: Option<i8>,
}

/// The GNSS receiver as GPS_RAW_INT reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gnss {
    /// `no-fix`, `2d`, `3d`, `dgps`, `rtk-float`, `rtk-fixed`, … (GPS_FIX_TYPE).
    pub fix: String,
    /// Satellites used (`None` when PX4 does not know).
    pub satellites: Option<u8>,
}

/// The MAVLink signing counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Signing {
    /// Received frames must be signed.
    pub required: bool,
    /// Frames accepted.
    pub accepted: u64,
    /// Frames rejected as unsigned or wrongly signed.
    pub rejected: u64,
}

/// The `autopilot` panel of `glide status`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleState {
    /// An autopilot heartbeat arrived within `heartbeat_timeout_s`.
    pub connected: bool,
    /// How long the link has been in that state, seconds (`None` before any heartbeat).
    pub for_s: Option<f64>,
    /// The system locked onto.
    pub system_id: Option<u8>,
    /// Why that one.
    pub lock: Option<SystemLock>,
    /// MAV_TYPE, e.g. `quadrotor`.
    pub vehicle_type: Option<String>,
    /// Armed.
    pub armed: Option<bool>,
    /// PX4's flight mode, e.g. `POSCTL`, `AUTO.LOITER`, `OFFBOARD`.
    pub flight_mode: Option<String>,
    /// PX4 in offboard mode.
    pub offboard: bool,
    /// Signing.
    pub signing: Signing,
    /// The latest attitude.
    pub attitude_deg: Option<AttitudeDeg>,
    /// The latest position.
    pub position: Option<PositionFix>,
    /// The latest downward range, metres.
    pub distance_m: Option<f64>,
    /// The battery.
    pub battery: Option<Battery>,
    /// The companion's low-battery return (`[autopilot.battery]`).
    pub battery_return: BatteryReturnStatus,
    /// The GNSS receiver.
    pub gnss: Option<Gnss>,
    /// How telemetry is stamped.
    pub clock: ClockMode,
    /// PX4 time − companion time, microseconds.
    pub clock_offset_us: Option<i64>,
    /// Seconds since the exchange that offset comes from.
    pub clock_offset_age_s: Option<f64>,
    /// The goal searcher's mission: state, current item, items (`None` without one).
    pub mission: Option<MissionStatus>,
}

/// PX4's flight mode name for a HEARTBEAT custom mode (px4_custom_mode.h).
pub fn px4_mode_name(custom_mode: u32) -> String {
    let main = (custom_mode >> 16) & 0xff;
    let sub = (custom_mode >> 24) & 0xff;
    let name = match main {
        1 => "MANUAL",
        2 => "ALTCTL",
        3 => "POSCTL",
        4 => match sub {
            1 => "AUTO.READY",
            2 => "AUTO.TAKEOFF",
            3 => "AUTO.LOITER",
            4 => "AUTO.MISSION",
            5 => "AUTO.RTL",
            6 => "AUTO.LAND",
            8 => "AUTO.FOLLOW_TARGET",
            9 => "AUTO.PRECLAND",
            _ => "AUTO",
        },
        5 => "ACRO",
        6 => "OFFBOARD",
        7 => "STABILIZED",
        8 => "RATTITUDE",
        _ => return format!("custom {custom_mode:#x}"),
    };
    name.to_string()
}

/// The GPS_FIX_TYPE name.
pub fn fix_name(fix_type: u8) -> String {
    match fix_type {
        0 => "no-gps",
        1 => "no-fix",
        2 => "2d",
        3 => "3d",
        4 => "dgps",
        5 => "rtk-float",
        6 => "rtk-fixed",
        7 => "static",
        8 => "ppp",
        _ => return format!("type {fix_type}"),
    }
    .to_string()
}

/// Roll, pitch, yaw of a NED / FRD quaternion (w, x, y, z), degrees (ZYX).
pub fn euler_deg(q: [f32; 4]) -> AttitudeDeg {
    let [w, x, y, z] = q.map(f64::from);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    AttitudeDeg { roll: roll.to_degrees(), pitch: pitch.to_degrees(), yaw: yaw.to_degrees() }
}

impl LatestValues {
    /// The attitude, position, range, battery and GNSS fields of the panel.
    pub fn fill(&self, s: &mut VehicleState) {
        s.attitude_deg = self.attitude.map(euler_deg);
        s.position = self.position.map(|(lat, lon, rel_mm, enu)| PositionFix {
            latitude_deg: f64::from(lat) * 1e-7,
            longitude_deg: f64::from(lon) * 1e-7,
            relative_altitude_m: f64::from(rel_mm) * 1e-3,
            enu_m: enu,
        });
        s.distance_m = self.range_m;
        s.battery = self.battery.map(|(mv, pct)| Battery {
            voltage_v: (mv != u16::MAX).then(|| f64::from(mv) * 1e-3),
            remaining_pct: (pct >= 0).then_some(pct),
        });
        s.gnss =
            self.gnss.map(|(fix, sats)| Gnss { fix: fix_name(fix), satellites: (sats != u8::MAX).then_some(sats) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_modes_fixes_and_attitudes_read_as_people_say_them() {
        assert_eq!(px4_mode_name(6 << 16), "OFFBOARD");
        assert_eq!(px4_mode_name((4 << 16) | (3 << 24)), "AUTO.LOITER");
        assert_eq!(px4_mode_name(42 << 16), format!("custom {:#x}", 42u32 << 16));
        assert_eq!(fix_name(6), "rtk-fixed");
        // 30° of yaw about down, then 10° of roll: (w, x, y, z) of the ZYX rotation.
        let (r, y) = (10f64.to_radians() / 2.0, 30f64.to_radians() / 2.0);
        let q = [
            (r.cos() * y.cos()) as f32,
            (r.sin() * y.cos()) as f32,
            (r.sin() * y.sin()) as f32,
            (r.cos() * y.sin()) as f32,
        ];
        let a = euler_deg(q);
        assert!((a.roll - 10.0).abs() < 1e-3 && a.pitch.abs() < 1e-3 && (a.yaw - 30.0).abs() < 1e-3, "{a:?}");
    }
}
