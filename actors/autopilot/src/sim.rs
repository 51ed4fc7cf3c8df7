//! A simulated PX4 at the byte level, for the lock-step simulator and tests: it takes the
//! bridge's frames and gives PX4's, with no sockets and no runtime.
//!
//! It answers TIMESYNC (its boot clock runs `boot_offset_us` ahead of the companion's),
//! COMMAND_LONG (DO_SET_MODE to OFFBOARD, AUTO.MISSION, AUTO.LOITER, AUTO.RTL, AUTO.LAND or
//! POSCTL, arm, NAV_RETURN_TO_LAUNCH; with COMMAND_ACK), PARAM_REQUEST_READ for the failsafe
//! parameters and the mission upload protocol (`sim_mission`), records
//! SET_POSITION_TARGET_LOCAL_NED, and encodes telemetry (HEARTBEAT, ATTITUDE_QUATERNION,
//! GLOBAL_POSITION_INT, LOCAL_POSITION_NED, DISTANCE_SENSOR, GPS_GLOBAL_ORIGIN, at 1 Hz
//! SYS_STATUS and BATTERY_STATUS, and with a mission MISSION_CURRENT and
//! MISSION_ITEM_REACHED) from a pose the simulator sets. In AUTO.MISSION it advances through
//! the mission as the pose reaches each item; in AUTO.RTL and AUTO.LAND it flies home and
//! lands (`sim_return`), and disarms on the ground. Its battery (`sim_battery`) drains with
//! the time between telemetry rounds; at BAT_CRIT_THR it returns to launch by itself, at
//! BAT_EMERGEN_THR it lands, as PX4's battery failsafe does. In OFFBOARD, setpoints that
//! stop for COM_OF_LOSS_T trigger PX4's offboard-loss failsafe, the mode COM_OBL_RC_ACT
//! names ([`offboard_loss_mode`]); OFFBOARD is granted only while setpoints stream (the
//! newest within COM_OF_LOSS_T). Flying the vehicle toward
//! [`SimPx4::flight_setpoint_enu_m`] is the simulator's vehicle model, not this endpoint's.

use mavlink::dialects::common::{
    GpsFixType, MavAutopilot, MavCmd, MavDistanceSensor, MavMessage, MavModeFlag, MavParamType, MavResult,
    MavSensorOrientation, MavState, MavType, ATTITUDE_QUATERNION_DATA, COMMAND_ACK_DATA, DISTANCE_SENSOR_DATA,
    GLOBAL_POSITION_INT_DATA, GPS_GLOBAL_ORIGIN_DATA, GPS_RAW_INT_DATA, HEARTBEAT_DATA, LOCAL_POSITION_NED_DATA,
    MISSION_CURRENT_DATA, MISSION_ITEM_INT_DATA, MISSION_ITEM_REACHED_DATA, PARAM_VALUE_DATA, TIMESYNC_DATA,
};
use mavlink::MavHeader;
use nalgebra::{UnitQuaternion, Vector3};

use glide_params::Datum;

use crate::battery::{PX4_AUTO_SUB_MODE_LAND, PX4_AUTO_SUB_MODE_RTL};
use crate::bridge::PX4_MAIN_MODE_OFFBOARD;
use crate::codec::{self, Signer};
use crate::frames;
use crate::geodesy::FleetDatum;
use crate::mission::controller::{PX4_AUTO_SUB_MODE_MISSION, PX4_MAIN_MODE_AUTO};
pub use crate::sim_battery::{BatteryLevel, SimBattery, SimBatteryConfig};
use crate::sim_gnss::GnssError;
pub use crate::sim_gnss::GnssNoise;
use crate::sim_mission::SimMission;
pub use crate::sim_return::ReturnPhase;
use crate::sim_return::SimReturn;

/// PX4's main mode POSCTL.
const PX4_MAIN_MODE_POSCTL: u32 = 3;
/// PX4's AUTO sub-mode LOITER (hold).
const PX4_AUTO_SUB_MODE_LOITER: u32 = 3;
/// MISSION_CURRENT is sent at most this often, microseconds (PX4 streams it at about 1 Hz).
const MISSION_CURRENT_PERIOD_US: u64 = 500_000;
/// SYS_STATUS and BATTERY_STATUS are sent this often, microseconds (1 Hz).
const BATTERY_PERIOD_US: u64 = 1_000_000;
/// Steps of the battery longer than this are cut (a stalled simulator is not a discharge).
const MAX_BATTERY_STEP_US: u64 = 1_000_000;
/// PX4's COM_OF_LOSS_T default, seconds: what the offboard-loss timeout is when the
/// configuration leaves the parameter unanswered.
const DEFAULT_OF_LOSS_T_S: f32 = 1.0;

/// What PX4 does on offboard loss, by COM_OBL_RC_ACT (PX4 1.14: 0 Position, 1 Altitude,
/// 2 Stabilized, 3 Return, 4 Land, 5 Hold, 6 Terminate, 7 Disarm). With no pilot sticks in
/// the simulation, Position, Altitude and Stabilized all hold where the vehicle is (as
/// [`Px4Mode::Position`]); `None`: disarm (Terminate and Disarm). An unknown value is
/// Position, PX4's default.
pub fn offboard_loss_mode(com_obl_rc_act: i32) -> Option<Px4Mode> {
    match com_obl_rc_act {
        3 => Some(Px4Mode::Return),
        4 => Some(Px4Mode::Land),
        5 => Some(Px4Mode::Loiter),
        6 | 7 => None,
        _ => Some(Px4Mode::Position),
    }
}

/// The simulated PX4's flight mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Px4Mode {
    /// POSCTL: holds where it is (no pilot sticks in the simulation).
    Position,
    /// OFFBOARD: flies the streamed setpoint.
    Offboard,
    /// AUTO.MISSION: flies the uploaded mission.
    Mission,
    /// AUTO.LOITER: holds where it is.
    Loiter,
    /// AUTO.RTL: climbs to the return altitude, flies home, lands, disarms.
    Return,
    /// AUTO.LAND: lands where it is, disarms.
    Land,
}

impl Px4Mode {
    /// The HEARTBEAT custom_mode PX4 reports for it.
    pub fn custom_mode(self) -> u32 {
        match self {
            Px4Mode::Position => PX4_MAIN_MODE_POSCTL << 16,
            Px4Mode::Offboard => PX4_MAIN_MODE_OFFBOARD << 16,
            Px4Mode::Mission => (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_MISSION << 24),
            Px4Mode::Loiter => (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_LOITER << 24),
            Px4Mode::Return => (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_RTL << 24),
            Px4Mode::Land => (PX4_MAIN_MODE_AUTO << 16) | (PX4_AUTO_SUB_MODE_LAND << 24),
        }
    }
}

/// The simulated vehicle's state, in the runtime's frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimPose {
    /// Fleet ENU, metres.
    pub position_enu_m: Vector3<f64>,
    /// ENU velocity, m/s.
    pub velocity_enu_mps: Vector3<f64>,
    /// FLU body to ENU world.
    pub attitude: UnitQuaternion<f64>,
    /// Height above the ground under the vehicle (the range sensor's answer), metres.
    pub height_above_ground_m: f64,
}

/// How the simulated PX4 is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPx4Config {
    /// Its MAVLink system id.
    pub system_id: u8,
    /// PX4 boot time − companion monotonic time, microseconds.
    pub boot_offset_us: i64,
    /// The fleet datum.
    pub datum: Datum,
    /// Where PX4's local origin (take-off point) is, in fleet ENU.
    pub local_origin_enu_m: Vector3<f64>,
    /// COM_OF_LOSS_T it reports (`None`: it does not answer).
    pub com_of_loss_t_s: Option<f32>,
    /// COM_OBL_RC_ACT it reports.
    pub com_obl_rc_act: Option<i32>,
    /// The most mission items it stores (a longer upload is refused: MAV_MISSION_NO_SPACE).
    pub mission_capacity: u16,
    /// A mission item counts as reached this close when it does not say, metres (PX4's
    /// NAV_ACC_RAD).
    pub acceptance_radius_m: f64,
    /// The GNSS receiver's error in the reported global position (zero: exact, RTK fixed).
    pub gnss: GnssNoise,
    /// The flight battery and PX4's battery failsafe thresholds.
    pub battery: SimBatteryConfig,
    /// RTL_RETURN_ALT: AUTO.RTL climbs to this height above home first if lower, metres.
    pub return_altitude_m: f64,
}

impl Default for SimPx4Config {
    fn default() -> Self {
        Self {
            system_id: 1,
            boot_offset_us: -1_000_000,
            datum: Datum::default(),
            local_origin_enu_m: Vector3::zeros(),
            com_of_loss_t_s: Some(1.0),
            com_obl_rc_act: Some(0),
            mission_capacity: 500,
            acceptance_radius_m: 2.0,
            gnss: GnssNoise::default(),
            battery: SimBatteryConfig::default(),
            // PX4's default is 60 m; the UAVs here fly at 15 m (DESIGN.md §1).
            return_altitude_m: 15.0,
        }
    }
}

/// The simulated PX4 endpoint.
#[derive(Debug)]
pub struct SimPx4 {
    cfg: SimPx4Config,
    datum: FleetDatum,
    signer: Option<Signer>,
    pose: SimPose,
    armed: bool,
    mode: Px4Mode,
    mission: SimMission,
    last_mission_current_us: Option<u64>,
    setpoint_ned_m: Option<Vector3<f64>>,
    setpoints_received: u64,
    /// When the newest setpoint arrived, companion µs.
    last_setpoint_us: Option<u64>,
    /// Offboard losses the failsafe acted on.
    offboard_losses: u32,
    sequence: u8,
    gnss: GnssError,
    battery: SimBattery,
    /// The worst battery level the failsafe has acted on.
    battery_acted: BatteryLevel,
    /// The companion time of the last telemetry round (the battery's clock).
    last_step_us: Option<u64>,
    last_battery_report_us: Option<u64>,
    /// The return or landing flown in AUTO.RTL / AUTO.LAND.
    flight: Option<SimReturn>,
}

impl SimPx4 {
    /// A PX4 on the ground at its origin, disarmed; signs its frames with `signer` if given.
    pub fn new(cfg: SimPx4Config, signer: Option<Signer>) -> Self {
        let pose = SimPose {
            position_enu_m: cfg.local_origin_enu_m,
            velocity_enu_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            height_above_ground_m: 0.0,
        };
        let datum = FleetDatum::new(&cfg.datum);
        let gnss = GnssError::new(cfg.gnss);
        let battery = SimBattery::new(cfg.battery.clone());
        Self {
            datum,
            mission: SimMission::new(cfg.mission_capacity, cfg.acceptance_radius_m, datum, cfg.local_origin_enu_m),
            cfg,
            signer,
            pose,
            armed: false,
            mode: Px4Mode::Position,
            last_mission_current_us: None,
            setpoint_ned_m: None,
            setpoints_received: 0,
            last_setpoint_us: None,
            offboard_losses: 0,
            sequence: 0,
            gnss,
            battery,
            battery_acted: BatteryLevel::Normal,
            last_step_us: None,
            last_battery_report_us: None,
            flight: None,
        }
    }

    /// The simulator moved the vehicle; flying a mission, the items it reached are done.
    pub fn set_pose(&mut self, pose: SimPose) {
        self.pose = pose;
        if self.armed && self.mode == Px4Mode::Mission {
            self.mission.advance(pose.position_enu_m);
        }
        if let (true, Px4Mode::Return | Px4Mode::Land, Some(f)) = (self.armed, self.mode, self.flight.as_mut()) {
            f.advance(pose.position_enu_m);
        }
    }

    /// The flight battery.
    pub fn battery(&self) -> &SimBattery {
        &self.battery
    }

    /// Where the return or landing is, in AUTO.RTL or AUTO.LAND.
    pub fn return_phase(&self) -> Option<ReturnPhase> {
        matches!(self.mode, Px4Mode::Return | Px4Mode::Land).then(|| self.flight.as_ref().map(SimReturn::phase))?
    }

    /// Home (where AUTO.RTL lands), fleet ENU: the take-off point.
    pub fn home_enu_m(&self) -> Vector3<f64> {
        self.cfg.local_origin_enu_m
    }

    /// The flight mode.
    pub fn mode(&self) -> Px4Mode {
        self.mode
    }

    /// The mission it stores, as received.
    pub fn mission_items(&self) -> &[MISSION_ITEM_INT_DATA] {
        self.mission.items()
    }

    /// The mission item it flies (or would fly) now.
    pub fn mission_current(&self) -> u16 {
        self.mission.current()
    }

    /// Missions uploaded to it and accepted so far.
    pub fn missions_accepted(&self) -> u32 {
        self.mission.downloads()
    }

    /// Times its stored mission was read back to the end (MISSION_REQUEST_LIST, every item).
    pub fn missions_read_back(&self) -> u32 {
        self.mission.uploads()
    }

    /// Where the airframe should fly now, fleet ENU: the offboard setpoint in OFFBOARD, the
    /// current mission item in AUTO.MISSION, when armed; `None`: hold where it is.
    pub fn flight_setpoint_enu_m(&self) -> Option<Vector3<f64>> {
        match self.mode {
            _ if !self.armed => None,
            Px4Mode::Offboard => self.setpoint_enu_m(),
            Px4Mode::Mission => self.mission.target_enu_m(self.pose.position_enu_m),
            Px4Mode::Return | Px4Mode::Land => self.flight.as_ref().map(SimReturn::target_enu_m),
            Px4Mode::Position | Px4Mode::Loiter => None,
        }
    }

    /// Armed.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// In offboard mode.
    pub fn offboard(&self) -> bool {
        self.mode == Px4Mode::Offboard
    }

    /// Setpoints received so far.
    pub fn setpoints_received(&self) -> u64 {
        self.setpoints_received
    }

    /// Times the offboard-loss failsafe took the vehicle out of OFFBOARD.
    pub fn offboard_losses(&self) -> u32 {
        self.offboard_losses
    }

    fn offboard_loss_timeout_us(&self) -> u64 {
        (f64::from(self.cfg.com_of_loss_t_s.unwrap_or(DEFAULT_OF_LOSS_T_S)) * 1e6) as u64
    }

    /// Setpoints stream: the newest arrived within COM_OF_LOSS_T of `now_us`.
    fn setpoints_fresh(&self, now_us: u64) -> bool {
        self.last_setpoint_us.is_some_and(|t| now_us.saturating_sub(t) <= self.offboard_loss_timeout_us())
    }

    /// The newest setpoint in PX4 local NED.
    pub fn setpoint_local_ned_m(&self) -> Option<Vector3<f64>> {
        self.setpoint_ned_m
    }

    /// The newest setpoint in fleet ENU (for the simulator's vehicle model).
    pub fn setpoint_enu_m(&self) -> Option<Vector3<f64>> {
        self.setpoint_ned_m.map(|n| frames::ned_to_enu(n) + self.cfg.local_origin_enu_m)
    }

    fn px4_us(&self, now_us: u64) -> u64 {
        (now_us as i64 + self.cfg.boot_offset_us).max(0) as u64
    }

    fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        let h = MavHeader { system_id: u32::from(self.cfg.system_id), component_id: 1, sequence: self.sequence };
        self.sequence = self.sequence.wrapping_add(1);
        codec::encode_bytes(h, msg, self.signer.as_ref())
    }

    /// Frames from the bridge (any bytes); returns PX4's answers.
    pub fn receive(&mut self, bytes: &[u8], now_us: u64) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        for raw in codec::split_frames(bytes) {
            let Ok((header, msg)) = codec::accept(&raw, self.signer.as_ref()) else { continue };
            let peer = (header.system_id as u8, header.component_id);
            if let Some(reply) = self.mission.receive(&msg, peer).or_else(|| self.answer(msg, now_us)) {
                out.push(self.encode(&reply));
            }
        }
        out
    }

    fn answer(&mut self, msg: MavMessage, now_us: u64) -> Option<MavMessage> {
        match msg {
            MavMessage::TIMESYNC(ts) if ts.tc1 == 0 => {
                Some(MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: self.px4_us(now_us) as i64 * 1000, ts1: ts.ts1 }))
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => {
                self.setpoint_ned_m = Some(Vector3::new(f64::from(sp.x), f64::from(sp.y), f64::from(sp.z)));
                self.setpoints_received += 1;
                self.last_setpoint_us = Some(now_us);
                None
            }
            MavMessage::COMMAND_LONG(c) => {
                let result = match c.command {
                    MavCmd::MAV_CMD_DO_SET_MODE => self.set_mode(c.param2 as u32, c.param3 as u32, now_us),
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                        self.armed = c.param1 > 0.5;
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => self.enter(Px4Mode::Return),
                    MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL | MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                        MavResult::MAV_RESULT_ACCEPTED
                    }
                    _ => MavResult::MAV_RESULT_DENIED,
                };
                Some(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command: c.command, result }))
            }
            MavMessage::PARAM_REQUEST_READ(p) => {
                let name = p.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_owned();
                let (value, param_type) = match name.as_str() {
                    "COM_OF_LOSS_T" => (self.cfg.com_of_loss_t_s?, MavParamType::MAV_PARAM_TYPE_REAL32),
                    "COM_OBL_RC_ACT" => {
                        (f32::from_ne_bytes(self.cfg.com_obl_rc_act?.to_ne_bytes()), MavParamType::MAV_PARAM_TYPE_INT32)
                    }
                    _ => return None,
                };
                Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                    param_value: value,
                    param_count: 2,
                    param_index: 0,
                    param_id: name.as_str().into(),
                    param_type,
                }))
            }
            _ => None,
        }
    }

    /// DO_SET_MODE to PX4 main mode `main`, sub-mode `sub`. PX4 refuses OFFBOARD unless
    /// setpoints are streaming and AUTO.MISSION without a mission.
    fn set_mode(&mut self, main: u32, sub: u32, now_us: u64) -> MavResult {
        let mode = match (main, sub) {
            (PX4_MAIN_MODE_OFFBOARD, _) if self.setpoints_fresh(now_us) => Px4Mode::Offboard,
            (PX4_MAIN_MODE_AUTO, PX4_AUTO_SUB_MODE_MISSION) if !self.mission.items().is_empty() => Px4Mode::Mission,
            (PX4_MAIN_MODE_AUTO, PX4_AUTO_SUB_MODE_LOITER) => Px4Mode::Loiter,
            (PX4_MAIN_MODE_AUTO, PX4_AUTO_SUB_MODE_RTL) => return self.enter(Px4Mode::Return),
            (PX4_MAIN_MODE_AUTO, PX4_AUTO_SUB_MODE_LAND) => return self.enter(Px4Mode::Land),
            (PX4_MAIN_MODE_POSCTL, _) => Px4Mode::Position,
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        self.mode = mode;
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Switch to AUTO.RTL or AUTO.LAND from where the vehicle is. Refused disarmed (there is
    /// nothing to fly home; this simulation does not model PX4's landed-state handling).
    /// Asked again for the mode it is in, it goes on with the return it flies.
    fn enter(&mut self, mode: Px4Mode) -> MavResult {
        if !self.armed {
            return MavResult::MAV_RESULT_DENIED;
        }
        if self.mode != mode || self.flight.is_none() {
            let at = self.pose.position_enu_m;
            let home = self.cfg.local_origin_enu_m;
            self.flight = Some(match mode {
                Px4Mode::Land => SimReturn::land_here(at, home.z),
                _ => SimReturn::to_launch(at, home, self.cfg.return_altitude_m, self.cfg.acceptance_radius_m),
            });
            self.mode = mode;
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Time passes to `now_us`: in OFFBOARD with setpoints stopped for COM_OF_LOSS_T, the
    /// offboard-loss failsafe acts; the battery drains for the time since the last round; the
    /// battery failsafe acts on a level worse than it acted on before (critical: AUTO.RTL
    /// unless already returning or landing; emergency: AUTO.LAND); on the ground after a
    /// return or landing it disarms.
    fn step_time(&mut self, now_us: u64) {
        if self.armed && self.mode == Px4Mode::Offboard && !self.setpoints_fresh(now_us) {
            self.offboard_losses += 1;
            let action = offboard_loss_mode(self.cfg.com_obl_rc_act.unwrap_or(0));
            tracing::warn!(?action, "simulated PX4: offboard setpoints lost (COM_OF_LOSS_T): failsafe");
            match action {
                Some(mode @ (Px4Mode::Return | Px4Mode::Land)) => {
                    self.enter(mode);
                }
                Some(mode) => self.mode = mode,
                None => {
                    self.armed = false;
                    self.mode = Px4Mode::Position;
                }
            }
        }
        let dt_us = self.last_step_us.map_or(0, |t| now_us.saturating_sub(t).min(MAX_BATTERY_STEP_US));
        self.last_step_us = Some(now_us);
        self.battery.step(dt_us as f64 * 1e-6, self.armed, self.pose.velocity_enu_mps.norm());
        let level = self.battery.level();
        if self.armed && level > self.battery_acted {
            self.battery_acted = level;
            let pct = self.battery.remaining_percent();
            match level {
                BatteryLevel::Critical if !matches!(self.mode, Px4Mode::Return | Px4Mode::Land) => {
                    tracing::warn!(remaining_pct = pct, "simulated PX4: battery critical (BAT_CRIT_THR): returning");
                    self.enter(Px4Mode::Return);
                }
                BatteryLevel::Emergency if self.mode != Px4Mode::Land => {
                    tracing::warn!(remaining_pct = pct, "simulated PX4: battery emergency (BAT_EMERGEN_THR): landing");
                    self.enter(Px4Mode::Land);
                }
                _ => {}
            }
        }
        let landing = matches!(self.mode, Px4Mode::Return | Px4Mode::Land);
        if let (true, true, Some(f)) = (self.armed, landing, self.flight.as_mut()) {
            if f.disarm_due(now_us) {
                tracing::info!("simulated PX4: landed, disarmed");
                self.armed = false;
            }
        }
    }

    /// One round of telemetry stamped at companion time `now_us`, from the current pose.
    pub fn telemetry(&mut self, now_us: u64) -> Vec<Vec<u8>> {
        self.step_time(now_us);
        let boot_ms = (self.px4_us(now_us) / 1000) as u32;
        let p = self.pose;
        // The receiver's error moves the global position only (the local one is the EKF's,
        // relative to where it took off).
        let (lat, lon, alt) = self.datum.to_geodetic(p.position_enu_m + self.gnss.at(now_us));
        let (olat, olon, oalt) = self.datum.to_geodetic(self.cfg.local_origin_enu_m);
        let v_ned = frames::enu_to_ned(p.velocity_enu_mps);
        let local_ned = frames::enu_to_ned(p.position_enu_m - self.cfg.local_origin_enu_m);
        let q = frames::attitude_ned_frd(&p.attitude);
        let exact = self.cfg.gnss.sigma_m <= 0.0 && self.cfg.gnss.vertical_sigma_m <= 0.0;
        let mut base_mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self.armed {
            base_mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        let msgs = [
            MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: self.mode.custom_mode(),
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
                base_mode,
                system_status: if self.armed { MavState::MAV_STATE_ACTIVE } else { MavState::MAV_STATE_STANDBY },
                mavlink_version: 3,
            }),
            MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
                time_boot_ms: boot_ms,
                q1: q[0],
                q2: q[1],
                q3: q[2],
                q4: q[3],
                rollspeed: 0.0,
                pitchspeed: 0.0,
                yawspeed: 0.0,
            }),
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                time_boot_ms: boot_ms,
                lat: (lat * 1e7).round() as i32,
                lon: (lon * 1e7).round() as i32,
                alt: (alt * 1e3).round() as i32,
                relative_alt: ((alt - oalt) * 1e3).round() as i32,
                vx: (v_ned.x * 100.0).round() as i16,
                vy: (v_ned.y * 100.0).round() as i16,
                vz: (v_ned.z * 100.0).round() as i16,
                hdg: u16::MAX,
            }),
            MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                time_boot_ms: boot_ms,
                x: local_ned.x as f32,
                y: local_ned.y as f32,
                z: local_ned.z as f32,
                vx: v_ned.x as f32,
                vy: v_ned.y as f32,
                vz: v_ned.z as f32,
            }),
            MavMessage::DISTANCE_SENSOR(DISTANCE_SENSOR_DATA {
                time_boot_ms: boot_ms,
                min_distance: 10,
                max_distance: 4000,
                current_distance: (p.height_above_ground_m * 100.0).round().clamp(0.0, 65535.0) as u16,
                mavtype: MavDistanceSensor::MAV_DISTANCE_SENSOR_LASER,
                id: 0,
                orientation: MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270,
                covariance: 0,
            }),
            // A simulated receiver: RTK fixed when exact, else a 3D fix with its error as EPH.
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                time_usec: u64::from(boot_ms) * 1000,
                lat: (lat * 1e7).round() as i32,
                lon: (lon * 1e7).round() as i32,
                alt: (alt * 1e3).round() as i32,
                eph: if exact { 70 } else { (self.cfg.gnss.sigma_m * 100.0).clamp(70.0, 9999.0) as u16 },
                epv: if exact { 120 } else { (self.cfg.gnss.vertical_sigma_m * 100.0).clamp(120.0, 9999.0) as u16 },
                vel: u16::MAX,
                cog: u16::MAX,
                fix_type: if exact { GpsFixType::GPS_FIX_TYPE_RTK_FIXED } else { GpsFixType::GPS_FIX_TYPE_3D_FIX },
                satellites_visible: 18,
            }),
            MavMessage::GPS_GLOBAL_ORIGIN(GPS_GLOBAL_ORIGIN_DATA {
                latitude: (olat * 1e7).round() as i32,
                longitude: (olon * 1e7).round() as i32,
                altitude: (oalt * 1e3).round() as i32,
            }),
        ];
        let mut frames: Vec<Vec<u8>> = msgs.iter().map(|m| self.encode(m)).collect();
        for seq in self.mission.take_reached() {
            frames.push(self.encode(&MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq })));
        }
        let due = self.last_mission_current_us.is_none_or(|t| now_us.saturating_sub(t) >= MISSION_CURRENT_PERIOD_US);
        if due && !self.mission.items().is_empty() {
            self.last_mission_current_us = Some(now_us);
            let seq = self.mission.current();
            frames.push(self.encode(&MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA { seq })));
        }
        if self.last_battery_report_us.is_none_or(|t| now_us.saturating_sub(t) >= BATTERY_PERIOD_US) {
            self.last_battery_report_us = Some(now_us);
            frames.push(self.encode(&MavMessage::SYS_STATUS(self.battery.sys_status())));
            frames.push(self.encode(&MavMessage::BATTERY_STATUS(self.battery.battery_status())));
        }
        frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bridge::{AutopilotCore, ParamValue};
    use crate::config::{AutopilotConfig, OffboardConfig};
    use crate::offboard::OffboardPhase;
    use glide_messages::wire::ScoutTask;
    use glide_messages::{Meta, Point2, VehicleId};

    fn scout_cfg() -> AutopilotConfig {
        AutopilotConfig {
            offboard: OffboardConfig { enabled: true, auto_arm: true, ..Default::default() },
            ..Default::default()
        }
    }

    fn exchange(core: &mut AutopilotCore, px4: &mut SimPx4, now: u64) {
        for f in px4.telemetry(now) {
            for back in core.handle_bytes(&f, now) {
                px4.receive(&back, now);
            }
        }
        for f in core.tick(now) {
            for back in px4.receive(f.raw_bytes(), now) {
                core.handle_bytes(&back, now);
            }
        }
    }

    #[test]
    fn lock_step_mission_telemetry_clock_and_offboard() {
        let origin = Vector3::new(20.0, -10.0, 1.5);
        let mut px4 = SimPx4::new(
            SimPx4Config { local_origin_enu_m: origin, boot_offset_us: -700_000_000, ..Default::default() },
            None,
        );
        let mut core = AutopilotCore::new(scout_cfg(), &Datum::default(), None);
        let task = ScoutTask {
            meta: Meta { source: VehicleId(1), boot_epoch: 1, seq: 1, stamp_us: 0 },
            scout: VehicleId(3),
            target: Point2::new(60.0, 20.0),
            altitude_m: 15.0,
            lead_offset_m: 15.0,
        };
        let t0 = 1_000_000_000u64;
        let mut pos = origin;
        let yaw = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7);
        for k in 0..400u64 {
            let now = t0 + k * 50_000;
            core.set_task(task, now);
            // The simulator's vehicle model: follow the setpoint exactly.
            if let Some(sp) = px4.setpoint_enu_m() {
                pos = sp;
            }
            px4.set_pose(SimPose {
                position_enu_m: pos,
                velocity_enu_mps: Vector3::zeros(),
                attitude: yaw,
                height_above_ground_m: pos.z - origin.z,
            });
            exchange(&mut core, &mut px4, now);
        }
        let now = t0 + 399 * 50_000;
        assert_eq!(core.clock().offset_us().map(|o| (o + 700_000_000).abs() < 1_000), Some(true));
        let pose = core.telemetry().pose_at(now).unwrap();
        assert!((pose.position_enu_m - pos).norm() < 0.05, "{:?} vs {pos:?}", pose.position_enu_m);
        assert!(pose.attitude.angle_to(&yaw) < 1e-3);
        assert!(pose.height_from_range && (pose.height_above_ground_m - (pos.z - origin.z)).abs() < 0.02);
        assert!((core.local_origin_enu_m().unwrap() - origin).norm() < 0.05);
        assert!(px4.armed() && px4.offboard());
        assert_eq!(core.offboard().phase(), OffboardPhase::Active);
        // 20 s at ≤ 5 m/s and 1 m/s up: climbing to 15 m takes 15 s, the target is reached.
        let carrot = core.offboard().carrot_enu_m().unwrap();
        assert!((carrot - Vector3::new(60.0, 20.0, origin.z + 15.0)).norm() < 1.5, "{carrot:?}");
        assert_eq!(core.failsafe_params()[0], Some(ParamValue::Real(1.0)));
        assert_eq!(core.failsafe_params()[1], Some(ParamValue::Int(0)));
        let link = core.link_state(now);
        assert!(link.connected && link.frames_dropped.total() == 0 && link.system_id == Some(1));
    }

    /// A COMMAND_LONG from the companion; PX4's COMMAND_ACK result.
    fn command(px4: &mut SimPx4, command: MavCmd, p: [f32; 3], now: u64) -> Option<MavResult> {
        let msg = MavMessage::COMMAND_LONG(mavlink::dialects::common::COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            command,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        let bytes = codec::encode_bytes(MavHeader { system_id: 1, component_id: 191, sequence: 0 }, &msg, None);
        px4.receive(&bytes, now).iter().flat_map(|b| codec::split_frames(b)).find_map(|raw| {
            match codec::accept(&raw, None) {
                Ok((_, MavMessage::COMMAND_ACK(a))) if a.command == command => Some(a.result),
                _ => None,
            }
        })
    }

    /// A SET_POSITION_TARGET_LOCAL_NED from the companion at `now`.
    fn setpoint(px4: &mut SimPx4, now: u64) {
        let msg = crate::bridge::setpoint_message(1, 1, Vector3::new(0.0, 0.0, -10.0), now);
        let bytes = codec::encode_bytes(MavHeader { system_id: 1, component_id: 191, sequence: 0 }, &msg, None);
        px4.receive(&bytes, now);
    }

    /// Armed in OFFBOARD at `t` (setpoints streaming from `t - 0.5 s`).
    fn offboard_at(cfg: SimPx4Config, t: u64) -> SimPx4 {
        let mut px4 = SimPx4::new(cfg, None);
        setpoint(&mut px4, t - 500_000);
        let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        assert_eq!(command(&mut px4, arm, [1.0, 0.0, 0.0], t), Some(MavResult::MAV_RESULT_ACCEPTED));
        let offboard = [1.0, PX4_MAIN_MODE_OFFBOARD as f32, 0.0];
        assert_eq!(command(&mut px4, MavCmd::MAV_CMD_DO_SET_MODE, offboard, t), Some(MavResult::MAV_RESULT_ACCEPTED));
        assert!(px4.offboard());
        px4
    }

    #[test]
    fn setpoints_stopped_for_com_of_loss_t_take_px4_out_of_offboard_as_com_obl_rc_act_says() {
        let t = 10_000_000;
        // Default COM_OBL_RC_ACT 0: Position mode, which holds with no sticks.
        let mut px4 = offboard_at(SimPx4Config::default(), t);
        px4.telemetry(t + 400_000);
        assert!(px4.offboard(), "0.9 s after the last setpoint is within COM_OF_LOSS_T (1 s)");
        setpoint(&mut px4, t + 450_000);
        px4.telemetry(t + 1_400_000);
        assert!(px4.offboard(), "a setpoint restarted the timeout");
        px4.telemetry(t + 1_500_000);
        assert_eq!((px4.mode(), px4.offboard_losses()), (Px4Mode::Position, 1));
        assert!(px4.armed() && px4.flight_setpoint_enu_m().is_none(), "it holds where it is");
        // OFFBOARD is refused until setpoints stream again.
        let offboard = [1.0, PX4_MAIN_MODE_OFFBOARD as f32, 0.0];
        let t2 = t + 2_000_000;
        assert_eq!(command(&mut px4, MavCmd::MAV_CMD_DO_SET_MODE, offboard, t2), Some(MavResult::MAV_RESULT_DENIED));
        setpoint(&mut px4, t2);
        assert_eq!(command(&mut px4, MavCmd::MAV_CMD_DO_SET_MODE, offboard, t2), Some(MavResult::MAV_RESULT_ACCEPTED));

        // COM_OBL_RC_ACT 3 returns to launch; 5 holds (AUTO.LOITER); 7 disarms.
        for (act, mode, armed) in
            [(3, Px4Mode::Return, true), (5, Px4Mode::Loiter, true), (7, Px4Mode::Position, false)]
        {
            let cfg = SimPx4Config { com_obl_rc_act: Some(act), com_of_loss_t_s: Some(0.5), ..Default::default() };
            let mut px4 = offboard_at(cfg, t);
            px4.telemetry(t + 100_000);
            assert_eq!((px4.mode(), px4.armed()), (mode, armed), "COM_OBL_RC_ACT {act}");
        }
        assert_eq!(offboard_loss_mode(42), Some(Px4Mode::Position));
    }

    #[test]
    fn rtl_is_refused_disarmed_climbs_first_and_an_emergency_battery_lands_where_it_is() {
        let battery = SimBatteryConfig { capacity_mah: 100.0, initial_percent: 9.0, ..Default::default() };
        let mut px4 = SimPx4::new(SimPx4Config { battery, ..Default::default() }, None);
        let rtl = MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH;
        assert_eq!(command(&mut px4, rtl, [0.0; 3], 0), Some(MavResult::MAV_RESULT_DENIED));
        assert_eq!(px4.mode(), Px4Mode::Position);
        assert_eq!(
            command(&mut px4, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0], 0),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        let at = Vector3::new(30.0, 0.0, 10.0);
        px4.set_pose(SimPose {
            position_enu_m: at,
            velocity_enu_mps: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            height_above_ground_m: 10.0,
        });
        // DO_SET_MODE to AUTO.RTL, as a ground station's button sends it.
        let (flag, auto, sub) = (1.0, PX4_MAIN_MODE_AUTO as f32, PX4_AUTO_SUB_MODE_RTL as f32);
        assert_eq!(
            command(&mut px4, MavCmd::MAV_CMD_DO_SET_MODE, [flag, auto, sub], 0),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert_eq!((px4.mode(), px4.return_phase()), (Px4Mode::Return, Some(ReturnPhase::Climb)));
        assert_eq!(px4.flight_setpoint_enu_m(), Some(Vector3::new(30.0, 0.0, 15.0)));
        // 100 mAh at 18 A is 1 % every 0.2 s: within 2 s it is at the emergency level.
        for k in 0..20 {
            px4.telemetry(k * 100_000);
        }
        assert!(px4.battery().level() == BatteryLevel::Emergency);
        assert_eq!((px4.mode(), px4.return_phase()), (Px4Mode::Land, Some(ReturnPhase::Descend)));
        assert_eq!(px4.flight_setpoint_enu_m(), Some(Vector3::new(30.0, 0.0, 0.0)));
        assert!(px4.armed());
    }
}
