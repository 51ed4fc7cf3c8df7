//! The bridge's pure core: frames in, frames out, given the companion's time.
//!
//! The actor shell feeds it every received frame and ticks it often (≥ the setpoint rate);
//! it answers with the frames to send. The lock-step simulator and the fuzz target drive it
//! the same way, with no sockets and no runtime.

use mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavFrame as CoordinateFrame, MavMessage, MavMissionResult, MavModeFlag, MavParamType,
    MavSensorOrientation, MavState, MavType, PositionTargetTypemask, COMMAND_LONG_DATA, HEARTBEAT_DATA,
    MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA,
    PARAM_REQUEST_READ_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA, TIMESYNC_DATA,
};
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw, MavHeader};
use nalgebra::Vector3;

use glide_messages::wire::ScoutTask;
use glide_params::Datum;

use crate::battery::{BatterySend, BatteryWatch};
use crate::clock::ClockSync;
use crate::codec::{self, DropCounts, DropReason, Signer};
use crate::config::AutopilotConfig;
use crate::frames;
use crate::geodesy::FleetDatum;
use crate::link_state::{ClockMode, LinkState, SystemLock};
use crate::mission::controller::{
    is_auto_mission, MissionSend, Px4Heartbeat, PX4_AUTO_SUB_MODE_MISSION, PX4_MAIN_MODE_AUTO,
};
use crate::mission::readback::ReadbackSend;
use crate::mission::upload::UploadSend;
use crate::mission::{Mission, MissionController};
use crate::offboard::{OffboardCommand, OffboardController, OffboardInputs, VehicleStatus};
use crate::telemetry::{local_sample_from_ned, PositionSample, TelemetryBuffer};
use crate::vehicle_state::{px4_mode_name, LatestValues, Signing, VehicleState};

/// PX4's main mode number for OFFBOARD (px4_custom_mode.h), in bits 16..24 of custom_mode.
pub const PX4_MAIN_MODE_OFFBOARD: u32 = 6;

/// The PX4 failsafe parameters read at start.
pub const FAILSAFE_PARAMS: [&str; 3] = ["COM_OF_LOSS_T", "COM_OBL_RC_ACT", "COM_OBL_ACT"];

/// Message ids whose rate is requested: ATTITUDE_QUATERNION, GLOBAL_POSITION_INT,
/// LOCAL_POSITION_NED, DISTANCE_SENSOR, and for the status SYS_STATUS and GPS_RAW_INT.
const STREAMED: [u32; 6] = [31, 33, 32, 132, 1, 24];
/// MISSION_CURRENT, streamed at [`MISSION_CURRENT_INTERVAL_US`] while a mission is
/// configured (the status panel's current item).
const MISSION_CURRENT_ID: u32 = 42;
/// How often MISSION_CURRENT is asked for, microseconds.
const MISSION_CURRENT_INTERVAL_US: f32 = 1e6;
/// GPS_GLOBAL_ORIGIN, requested once connected.
const GPS_GLOBAL_ORIGIN_ID: u32 = 49;
/// Failsafe parameters not answered this long after the first request are reported as
/// not answered yet (and asked for again, less and less often).
const PARAM_DEADLINE_US: u64 = 5_000_000;
/// Failsafe parameter requests back off up to this interval.
const PARAM_RETRY_MAX_US: u64 = 30_000_000;
/// Message intervals are re-requested this often (idempotent; survives a PX4 reboot).
const INTERVAL_REFRESH_US: u64 = 10_000_000;
/// TIMESYNC replies slower than this are not used.
const MAX_SYNC_RTT_US: i64 = 200_000;

/// A PX4 failsafe parameter's value as read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// An INT32 parameter.
    Int(i32),
    /// A REAL32 parameter.
    Real(f32),
}

#[derive(Debug, Default)]
struct Timers {
    heartbeat: Option<u64>,
    timesync: Option<u64>,
    setpoint: Option<u64>,
    intervals: Option<u64>,
    params_next: Option<u64>,
    params_started: Option<u64>,
}

/// The autopilot bridge's state and logic.
#[derive(Debug)]
pub struct AutopilotCore {
    cfg: AutopilotConfig,
    datum: FleetDatum,
    signer: Option<Signer>,
    telemetry: TelemetryBuffer,
    clock: ClockSync,
    offboard: OffboardController,
    mission: MissionController,
    battery: BatteryWatch,
    /// The newest heartbeat as the mission controller reads it.
    px4_heartbeat: Option<Px4Heartbeat>,
    target: Option<(u8, u8)>,
    lock: Option<SystemLock>,
    last_heartbeat_us: Option<u64>,
    /// When the link last came up.
    connected_since_us: Option<u64>,
    latest: LatestValues,
    status: Option<VehicleStatus>,
    gps_origin_enu_m: Option<Vector3<f64>>,
    params: [Option<ParamValue>; 3],
    params_reported: bool,
    params_warned: bool,
    param_requests: u32,
    accepted: u64,
    dropped: DropCounts,
    samples_before_sync: u64,
    /// When the first telemetry sample came while the clock was not synced.
    first_unsynced_us: Option<u64>,
    /// Since when samples are stamped at receive time.
    receive_time_since_us: Option<u64>,
    sequence: u8,
    timers: Timers,
}

impl AutopilotCore {
    /// A core for `cfg`, expressing positions about the fleet `datum`; `signer` from the key
    /// file when signing is configured.
    pub fn new(cfg: AutopilotConfig, datum: &Datum, signer: Option<Signer>) -> Self {
        let telemetry = TelemetryBuffer::new((cfg.history_s * 1e6) as u64, (cfg.max_extrapolation_s * 1e6) as u64);
        let offboard = OffboardController::new(cfg.offboard.clone());
        let mission = MissionController::new(cfg.mission.clone());
        let battery = BatteryWatch::new(cfg.battery.clone());
        Self {
            datum: FleetDatum::new(datum),
            signer,
            telemetry,
            clock: ClockSync::new(16, MAX_SYNC_RTT_US),
            offboard,
            mission,
            battery,
            px4_heartbeat: None,
            target: (cfg.target_system_id != 0).then_some((cfg.target_system_id, cfg.target_component_id)),
            lock: (cfg.target_system_id != 0).then_some(SystemLock::Configured),
            last_heartbeat_us: None,
            connected_since_us: None,
            latest: LatestValues::default(),
            status: None,
            gps_origin_enu_m: None,
            params: [None; 3],
            params_reported: false,
            params_warned: false,
            param_requests: 0,
            accepted: 0,
            dropped: DropCounts::default(),
            samples_before_sync: 0,
            first_unsynced_us: None,
            receive_time_since_us: None,
            sequence: 0,
            timers: Timers::default(),
            cfg,
        }
    }

    /// The interpolating telemetry store.
    pub fn telemetry(&self) -> &TelemetryBuffer {
        &self.telemetry
    }

    /// The clock estimator.
    pub fn clock(&self) -> &ClockSync {
        &self.clock
    }

    /// The offboard controller (scout).
    pub fn offboard(&self) -> &OffboardController {
        &self.offboard
    }

    /// The mission controller (goal searcher).
    pub fn mission(&self) -> &MissionController {
        &self.mission
    }

    /// The low-battery return.
    pub fn battery(&self) -> &BatteryWatch {
        &self.battery
    }

    /// The mission to upload and fly once PX4 answers (with `mission.enabled`; before the
    /// link comes up).
    pub fn set_mission(&mut self, mission: Mission) {
        self.mission.set_mission(mission);
    }

    /// The failsafe parameters read so far, in [`FAILSAFE_PARAMS`] order.
    pub fn failsafe_params(&self) -> [Option<ParamValue>; 3] {
        self.params
    }

    /// PX4's local origin in fleet ENU: GPS_GLOBAL_ORIGIN when PX4 sent it, else found by
    /// pairing GLOBAL_POSITION_INT with LOCAL_POSITION_NED at the same instant.
    pub fn local_origin_enu_m(&self) -> Option<Vector3<f64>> {
        self.gps_origin_enu_m.or_else(|| self.telemetry.local_origin_enu_from_pairing())
    }

    /// A new scout task (the shell passes only tasks for this vehicle).
    pub fn set_task(&mut self, task: ScoutTask, now_us: u64) {
        self.offboard.set_task(task, now_us);
    }

    /// How telemetry is stamped now.
    pub fn clock_mode(&self) -> ClockMode {
        if self.clock.best().is_some() {
            ClockMode::Synced
        } else if self.receive_time_since_us.is_some() {
            ClockMode::ReceiveTime
        } else {
            ClockMode::Waiting
        }
    }

    /// The time error of the telemetry's stamps, seconds: half the round trip of the sync
    /// exchange in use, or `receive_time_error_s` while stamping at receive time; `None`
    /// while telemetry is held back. Georeferencing widens its bounds by it.
    pub fn stamp_error_s(&self) -> Option<f64> {
        match self.clock_mode() {
            ClockMode::Synced => self.clock.best().map(|b| b.rtt_us as f64 * 0.5e-6),
            ClockMode::ReceiveTime => Some(self.cfg.receive_time_error_s),
            ClockMode::Waiting => None,
        }
    }

    /// PX4's newest heartbeat, however old: armed, and its custom mode.
    pub fn px4_mode(&self) -> Option<(bool, u32)> {
        self.latest.heartbeat.as_ref().map(|(_, armed, custom_mode)| (*armed, *custom_mode))
    }

    /// The latest GPS_RAW_INT fix type (MAVLink `GPS_FIX_TYPE`), if one arrived.
    pub fn gnss_fix_type(&self) -> Option<u8> {
        self.latest.gnss.map(|(fix, _)| fix)
    }

    /// The flight controller's state at `now_us`, for `glide status`.
    pub fn vehicle_state(&self, now_us: u64) -> VehicleState {
        let link = self.link_state(now_us);
        let timeout_us = (self.cfg.heartbeat_timeout_s * 1e6) as u64;
        let since =
            if link.connected { self.connected_since_us } else { self.last_heartbeat_us.map(|t| t + timeout_us) };
        let hb = self.latest.heartbeat.as_ref();
        let best = self.clock.best();
        let mut s = VehicleState {
            connected: link.connected,
            for_s: since.map(|t| now_us.saturating_sub(t) as f64 * 1e-6),
            system_id: link.system_id,
            lock: link.lock,
            vehicle_type: hb.map(|h| h.0.clone()),
            armed: hb.map(|h| h.1),
            flight_mode: hb.map(|h| px4_mode_name(h.2)),
            offboard: link.offboard_mode,
            signing: Signing {
                required: link.signing_required,
                accepted: link.frames_accepted,
                rejected: link.frames_dropped.unsigned + link.frames_dropped.bad_signature,
            },
            attitude_deg: None,
            position: None,
            distance_m: None,
            battery: None,
            battery_return: self.battery.status(),
            gnss: None,
            clock: link.clock,
            clock_offset_us: best.map(|b| b.offset_us),
            clock_offset_age_s: best.map(|b| now_us.saturating_sub(b.at_us) as f64 * 1e-6),
            mission: self.mission.status(),
        };
        self.latest.fill(&mut s);
        s
    }

    /// The link's health at `now_us`.
    pub fn link_state(&self, now_us: u64) -> LinkState {
        let age = self.last_heartbeat_us.map(|t| now_us.saturating_sub(t) as f64 * 1e-6);
        let best = self.clock.best();
        LinkState {
            connected: age.is_some_and(|a| a <= self.cfg.heartbeat_timeout_s),
            heartbeat_age_s: age,
            system_id: self.target.map(|t| t.0),
            lock: self.lock,
            clock: self.clock_mode(),
            stamp_error_s: self.stamp_error_s(),
            clock_offset_us: best.map(|b| b.offset_us),
            clock_rtt_us: best.map(|b| b.rtt_us),
            frames_accepted: self.accepted,
            frames_dropped: self.dropped,
            samples_before_sync: self.samples_before_sync,
            armed: self.status.is_some_and(|s| s.armed),
            offboard_mode: self.status.is_some_and(|s| s.offboard),
            offboard_phase: self.cfg.offboard.enabled.then(|| format!("{:?}", self.offboard.phase())),
            signing_required: self.signer.as_ref().is_some_and(Signer::required),
        }
    }

    fn header(&mut self) -> MavHeader {
        let h = MavHeader {
            system_id: u32::from(self.cfg.system_id),
            component_id: self.cfg.component_id,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        h
    }

    fn encode(&mut self, msg: &MavMessage) -> MAVLinkV2MessageRaw {
        let h = self.header();
        codec::encode(h, msg, self.signer.as_ref())
    }

    /// Bytes in (a datagram or chunk), frames' bytes out: the fuzz and simulator entry.
    pub fn handle_bytes(&mut self, bytes: &[u8], now_us: u64) -> Vec<Vec<u8>> {
        codec::split_frames(bytes)
            .iter()
            .flat_map(|raw| self.handle_raw(raw, now_us))
            .map(|f| f.raw_bytes().to_vec())
            .collect()
    }

    /// One received frame; returns the frames to send in answer (TIMESYNC replies).
    pub fn handle_raw(&mut self, raw: &MAVLinkMessageRaw, now_us: u64) -> Vec<MAVLinkV2MessageRaw> {
        match codec::accept(raw, self.signer.as_ref()).and_then(|(h, m)| self.check_source(h, &m).map(|_| (h, m))) {
            Ok((header, msg)) => {
                self.accepted += 1;
                self.handle_message(header, msg, now_us).into_iter().map(|m| self.encode(&m)).collect()
            }
            Err(reason) => {
                self.dropped.count(reason);
                Vec::new()
            }
        }
    }

    fn check_source(&mut self, h: MavHeader, msg: &MavMessage) -> Result<(), DropReason> {
        match self.target {
            Some((sys, _)) if u32::from(sys) != h.system_id => Err(DropReason::OtherSystem),
            Some(_) => Ok(()),
            None => {
                // `target_system_id = 0` (allowed by `allow_any_system`): lock onto the first
                // autopilot heartbeat from the autopilot component; a ground station or a
                // companion (autopilot INVALID) is never adopted.
                if let MavMessage::HEARTBEAT(hb) = msg {
                    let autopilot = hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
                        && hb.mavtype != MavType::MAV_TYPE_GCS
                        && h.component_id == self.cfg.target_component_id;
                    if autopilot && (1..=255).contains(&h.system_id) {
                        self.target = Some((h.system_id as u8, h.component_id));
                        self.lock = Some(SystemLock::FirstAutopilotHeard);
                        tracing::warn!(
                            system_id = h.system_id,
                            "locked onto the first autopilot heard (target_system_id = 0): name its MAV_SYS_ID \
                             in the config so another vehicle's cannot be taken"
                        );
                        return Ok(());
                    }
                }
                Err(DropReason::OtherSystem)
            }
        }
    }

    /// The companion time of a sample PX4 stamped `time_boot_ms`, received at `now_us`:
    /// through the clock offset once synced; while not, held back (`None`) for
    /// `unsynced_wait_s` from the first such sample, then the receive time.
    fn companion_time(&mut self, time_boot_ms: u32, now_us: u64) -> Option<u64> {
        if let Some(t) = self.clock.to_companion_us(u64::from(time_boot_ms) * 1000) {
            if self.receive_time_since_us.take().is_some() {
                tracing::info!("autopilot clock synced: telemetry stamped by PX4's clock again, history cleared");
                self.telemetry.clear();
            } else if self.first_unsynced_us.take().is_some() {
                tracing::info!(held_back = self.samples_before_sync, "autopilot clock synced");
            }
            return Some(t);
        }
        let wait_us = (self.cfg.unsynced_wait_s * 1e6) as u64;
        let first = *self.first_unsynced_us.get_or_insert_with(|| {
            tracing::debug!(wait_s = self.cfg.unsynced_wait_s, "telemetry before TIMESYNC answered: held back");
            now_us
        });
        if now_us.saturating_sub(first) < wait_us {
            self.samples_before_sync += 1;
            return None;
        }
        if self.receive_time_since_us.is_none() {
            tracing::warn!(
                error_s = self.cfg.receive_time_error_s,
                "the autopilot does not answer TIMESYNC: telemetry stamped when received"
            );
            self.receive_time_since_us = Some(now_us);
        }
        Some(now_us)
    }

    fn handle_message(&mut self, header: MavHeader, msg: MavMessage, now_us: u64) -> Option<MavMessage> {
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                if hb.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID {
                    return None; // a GCS or another companion on the same system
                }
                let timeout_us = (self.cfg.heartbeat_timeout_s * 1e6) as u64;
                if self.last_heartbeat_us.is_none_or(|t| now_us.saturating_sub(t) > timeout_us) {
                    self.connected_since_us = Some(now_us);
                    tracing::info!(system_id = header.system_id, "autopilot heartbeat: link up");
                }
                self.last_heartbeat_us = Some(now_us);
                let armed = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                let kind = format!("{:?}", hb.mavtype);
                let kind = kind.trim_start_matches("MAV_TYPE_").to_lowercase();
                self.latest.heartbeat = Some((kind, armed, hb.custom_mode));
                let custom = hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED);
                self.status = Some(VehicleStatus {
                    armed: hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                    offboard: custom && (hb.custom_mode >> 16) & 0xff == PX4_MAIN_MODE_OFFBOARD,
                });
                self.px4_heartbeat =
                    Some(Px4Heartbeat { armed, auto_mission: custom && is_auto_mission(hb.custom_mode) });
            }
            MavMessage::TIMESYNC(ts) if ts.tc1 == 0 => {
                // PX4 syncing to us: answer with our time, its stamp echoed.
                return Some(MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: (now_us as i64) * 1000, ts1: ts.ts1 }));
            }
            MavMessage::TIMESYNC(ts) => {
                let before = self.clock.offset_us();
                match self.clock.on_reply(ts.tc1, ts.ts1, now_us) {
                    Ok(_) => {
                        let after = self.clock.offset_us();
                        if before.zip(after).is_some_and(|(b, a)| (b - a).abs() > 1_000_000) {
                            tracing::warn!("autopilot clock jumped (reboot?): telemetry history cleared");
                            self.telemetry.clear();
                            self.gps_origin_enu_m = None;
                        }
                    }
                    Err(e) => tracing::debug!(%e, "TIMESYNC reply unused"),
                }
            }
            MavMessage::ATTITUDE_QUATERNION(a) => {
                self.latest.attitude = Some([a.q1, a.q2, a.q3, a.q4]);
                let t = self.companion_time(a.time_boot_ms, now_us)?;
                if let Some(q) = frames::attitude_enu_flu([a.q1, a.q2, a.q3, a.q4]) {
                    self.telemetry.push_attitude(t, q);
                }
            }
            MavMessage::GLOBAL_POSITION_INT(g) => {
                let enu_m = self.geodetic_to_enu(g.lat, g.lon, g.alt)?;
                self.latest.position = Some((g.lat, g.lon, g.relative_alt, [enu_m.x, enu_m.y, enu_m.z]));
                let t = self.companion_time(g.time_boot_ms, now_us)?;
                let v_ned = Vector3::new(f64::from(g.vx), f64::from(g.vy), f64::from(g.vz)) * 0.01;
                self.telemetry.push_global(t, PositionSample { enu_m, velocity_mps: frames::ned_to_enu(v_ned) });
            }
            MavMessage::LOCAL_POSITION_NED(l) => {
                let t = self.companion_time(l.time_boot_ms, now_us)?;
                let p = Vector3::new(f64::from(l.x), f64::from(l.y), f64::from(l.z));
                let v = Vector3::new(f64::from(l.vx), f64::from(l.vy), f64::from(l.vz));
                if p.iter().chain(v.iter()).all(|c| c.is_finite()) {
                    self.telemetry.push_local(t, local_sample_from_ned(p, v));
                }
            }
            MavMessage::DISTANCE_SENSOR(d) => {
                let downward = d.orientation == MavSensorOrientation::MAV_SENSOR_ROTATION_PITCH_270;
                let valid = d.current_distance >= d.min_distance && d.current_distance <= d.max_distance;
                if downward && valid {
                    self.latest.range_m = Some(f64::from(d.current_distance) * 0.01);
                    let t = self.companion_time(d.time_boot_ms, now_us)?;
                    self.telemetry.push_range(t, f64::from(d.current_distance) * 0.01);
                }
            }
            MavMessage::SYS_STATUS(st) => {
                self.latest.battery = Some((st.voltage_battery, st.battery_remaining));
                self.battery.on_remaining(st.battery_remaining, now_us);
            }
            MavMessage::GPS_RAW_INT(g) => self.latest.gnss = Some((g.fix_type as u8, g.satellites_visible)),
            MavMessage::GPS_GLOBAL_ORIGIN(o) => {
                self.gps_origin_enu_m = self.geodetic_to_enu(o.latitude, o.longitude, o.altitude);
            }
            MavMessage::PARAM_VALUE(p) => {
                let name = p.param_id.to_str().unwrap_or("").trim_end_matches('\0').to_owned();
                if let Some(i) = FAILSAFE_PARAMS.iter().position(|n| *n == name) {
                    // PX4 sends integer parameters bit-cast into the float field.
                    let v = if p.param_type == MavParamType::MAV_PARAM_TYPE_INT32 {
                        ParamValue::Int(i32::from_ne_bytes(p.param_value.to_ne_bytes()))
                    } else {
                        ParamValue::Real(p.param_value)
                    };
                    if self.params[i].is_none() {
                        tracing::info!(param = %name, value = ?v, "PX4 failsafe parameter");
                    }
                    self.params[i] = Some(v);
                }
            }
            MavMessage::COMMAND_ACK(ack) => {
                tracing::debug!(command = ?ack.command, result = ?ack.result, system = header.system_id, "command ack");
                self.mission.on_command_ack(ack.command, ack.result);
                self.battery.on_command_ack(ack.command, ack.result);
            }
            MavMessage::MISSION_REQUEST_INT(r) if self.addressed_to_us(r.target_system, r.target_component) => {
                let send = self.mission.on_request(r.seq, now_us)?;
                return self.mission_message(send);
            }
            // The older request: answered with MISSION_ITEM_INT all the same, as the protocol allows.
            #[allow(deprecated)]
            MavMessage::MISSION_REQUEST(r) if self.addressed_to_us(r.target_system, r.target_component) => {
                let send = self.mission.on_request(r.seq, now_us)?;
                return self.mission_message(send);
            }
            MavMessage::MISSION_ACK(a) if self.addressed_to_us(a.target_system, a.target_component) => {
                let send = self.mission.on_ack(a.mavtype, now_us)?;
                return self.mission_message(send);
            }
            // The read-back of the mission PX4 flies when we connect.
            MavMessage::MISSION_COUNT(c) if self.addressed_to_us(c.target_system, c.target_component) => {
                let send = self.mission.on_px4_count(c.count, now_us)?;
                return self.mission_message(send);
            }
            MavMessage::MISSION_ITEM_INT(item) if self.addressed_to_us(item.target_system, item.target_component) => {
                let send = self.mission.on_px4_item(&item, now_us)?;
                return self.mission_message(send);
            }
            MavMessage::MISSION_CURRENT(c) => self.mission.on_current(c.seq),
            MavMessage::MISSION_ITEM_REACHED(r) => self.mission.on_reached(r.seq),
            _ => {}
        }
        None
    }

    /// A mission message addressed to this companion (a ground station's upload on the same
    /// link is not ours to answer).
    fn addressed_to_us(&self, system: u8, component: u8) -> bool {
        system == self.cfg.system_id && (component == self.cfg.component_id || component == 0)
    }

    /// The MAVLink message for a mission step, to the locked autopilot.
    fn mission_message(&self, send: MissionSend) -> Option<MavMessage> {
        let (sys, comp) = self.target?;
        Some(match send {
            MissionSend::Upload(UploadSend::ClearAll) => {
                MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA { target_system: sys, target_component: comp })
            }
            MissionSend::Upload(UploadSend::Count(count)) => {
                MavMessage::MISSION_COUNT(MISSION_COUNT_DATA { count, target_system: sys, target_component: comp })
            }
            MissionSend::Upload(UploadSend::Item(seq)) => self.mission.mission()?.item(seq)?.message(seq, (sys, comp)),
            MissionSend::SetMissionMode => {
                tracing::info!("asking PX4 for AUTO.MISSION");
                let flag = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
                let (main, sub) = (PX4_MAIN_MODE_AUTO as f32, PX4_AUTO_SUB_MODE_MISSION as f32);
                command(sys, comp, MavCmd::MAV_CMD_DO_SET_MODE, [flag, main, sub])
            }
            MissionSend::Arm => {
                tracing::info!("arming for the mission");
                command(sys, comp, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0])
            }
            MissionSend::Readback(ReadbackSend::RequestList) => {
                MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                    target_system: sys,
                    target_component: comp,
                })
            }
            MissionSend::Readback(ReadbackSend::RequestItem(seq)) => {
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq,
                    target_system: sys,
                    target_component: comp,
                })
            }
            MissionSend::Readback(ReadbackSend::Ack) => MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: sys,
                target_component: comp,
                mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
            }),
        })
    }

    fn geodetic_to_enu(&self, lat_e7: i32, lon_e7: i32, alt_mm: i32) -> Option<Vector3<f64>> {
        let lat = f64::from(lat_e7) * 1e-7;
        let lon = f64::from(lon_e7) * 1e-7;
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return None;
        }
        // PX4 altitudes are AMSL; the datum is ellipsoidal: h = H + N.
        Some(self.datum.to_enu(lat, lon, f64::from(alt_mm) * 1e-3 + self.cfg.geoid_undulation_m))
    }

    fn due(last: &mut Option<u64>, now_us: u64, rate_hz: f64) -> bool {
        let period = (1e6 / rate_hz) as u64;
        let due = last.is_none_or(|t| now_us.saturating_sub(t) >= period);
        if due {
            // Keep the phase when on time, so a 10 Hz stream does not drift to 9.x Hz.
            *last = Some(match *last {
                Some(t) if now_us.saturating_sub(t) < 2 * period => t + period,
                _ => now_us,
            });
        }
        due
    }

    /// Periodic work at `now_us`: heartbeat, TIMESYNC, rate requests, parameter reads, the
    /// low-battery return, setpoints, the mission's upload resends, and mode commands.
    /// Returns the frames to send.
    pub fn tick(&mut self, now_us: u64) -> Vec<MAVLinkV2MessageRaw> {
        let mut out: Vec<MavMessage> = Vec::new();
        if Self::due(&mut self.timers.heartbeat, now_us, self.cfg.heartbeat_rate_hz) {
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        if Self::due(&mut self.timers.timesync, now_us, self.cfg.timesync_rate_hz) {
            out.push(MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: 0, ts1: (now_us as i64) * 1000 }));
        }
        if let Some((sys, comp)) = self.target.filter(|_| self.last_heartbeat_us.is_some()) {
            if Self::due(&mut self.timers.intervals, now_us, 1e6 / INTERVAL_REFRESH_US as f64) {
                let interval_us = (1e6 / self.cfg.telemetry_rate_hz) as f32;
                for id in STREAMED {
                    out.push(command(sys, comp, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [id as f32, interval_us, 0.0]));
                }
                if self.cfg.mission.enabled {
                    let (id, every) = (MISSION_CURRENT_ID as f32, MISSION_CURRENT_INTERVAL_US);
                    out.push(command(sys, comp, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [id, every, 0.0]));
                }
                if self.gps_origin_enu_m.is_none() {
                    out.push(command(
                        sys,
                        comp,
                        MavCmd::MAV_CMD_REQUEST_MESSAGE,
                        [GPS_GLOBAL_ORIGIN_ID as f32, 0.0, 0.0],
                    ));
                }
            }
            self.read_params(sys, comp, now_us, &mut out);
            let px4 = self.latest.heartbeat.as_ref().filter(|_| self.link_state(now_us).connected);
            if let Some(BatterySend::ReturnToLaunch) = self.battery.tick(now_us, px4.map(|h| (h.1, h.2))) {
                tracing::info!(sent = self.battery.commands_sent(), "sending MAV_CMD_NAV_RETURN_TO_LAUNCH");
                out.push(command(sys, comp, MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 3]));
            }
            if self.cfg.offboard.enabled
                && Self::due(&mut self.timers.setpoint, now_us, self.cfg.offboard.setpoint_rate_hz)
            {
                self.offboard_step(sys, comp, now_us, &mut out);
            }
            if self.cfg.mission.enabled {
                let heartbeat = self.px4_heartbeat.filter(|_| self.link_state(now_us).connected);
                for send in self.mission.tick(now_us, heartbeat) {
                    // A mode or arm command would undo the return; the upload flies nothing.
                    let command = matches!(send, MissionSend::SetMissionMode | MissionSend::Arm);
                    if !(command && self.battery.holds_commands()) {
                        out.extend(self.mission_message(send));
                    }
                }
            }
        }
        out.iter().map(|m| self.encode(m)).collect()
    }

    /// Ask for the failsafe parameters until PX4 has answered COM_OF_LOSS_T and one of the
    /// two loss actions (a PX4 has one or the other): at once, then backing off (1 s, 2 s,
    /// 4 s, … up to 30 s). Past 5 s without answers a warning names what is missing; the
    /// values are reported once they are in.
    fn read_params(&mut self, sys: u8, comp: u8, now_us: u64, out: &mut Vec<MavMessage>) {
        if self.params_reported {
            return;
        }
        let [loss_t, rc_act, act] = self.params;
        if loss_t.is_some() && (rc_act.is_some() || act.is_some()) {
            self.params_reported = true;
            self.report_params();
            return;
        }
        let started = *self.timers.params_started.get_or_insert(now_us);
        if !self.params_warned && now_us.saturating_sub(started) >= PARAM_DEADLINE_US {
            self.params_warned = true;
            let missing: Vec<&str> =
                FAILSAFE_PARAMS.iter().zip(&self.params).filter(|(_, v)| v.is_none()).map(|(n, _)| *n).collect();
            tracing::warn!(
                ?missing,
                requests = self.param_requests,
                "PX4 failsafe parameters not answered yet: the offboard-loss behaviour is unknown; still asking"
            );
        }
        if self.timers.params_next.is_some_and(|t| now_us < t) {
            return;
        }
        for (i, name) in FAILSAFE_PARAMS.iter().enumerate() {
            if self.params[i].is_none() {
                out.push(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    param_index: -1,
                    target_system: sys,
                    target_component: comp,
                    param_id: (*name).into(),
                }));
            }
        }
        let backoff_us = (1_000_000u64 << self.param_requests.min(5)).min(PARAM_RETRY_MAX_US);
        self.param_requests += 1;
        self.timers.params_next = Some(now_us + backoff_us);
    }

    fn report_params(&self) {
        let [loss_t, rc_act, act] = self.params;
        match loss_t {
            Some(ParamValue::Real(t)) if t > 0.0 => tracing::info!(com_of_loss_t_s = t, "offboard-loss timeout"),
            other => {
                tracing::warn!(value = ?other, "COM_OF_LOSS_T not positive: PX4's offboard-loss failsafe may not trigger")
            }
        }
        tracing::info!(com_obl_rc_act = ?rc_act, com_obl_act = ?act, "offboard-loss action");
    }

    fn offboard_step(&mut self, sys: u8, comp: u8, now_us: u64, out: &mut Vec<MavMessage>) {
        let vehicle = self
            .telemetry
            .position_at(now_us)
            .ok()
            .or_else(|| self.telemetry.latest_stamps().1.and_then(|t| self.telemetry.position_at(t).ok()))
            .map(|p| p.enu_m);
        let step = self.offboard.tick(OffboardInputs {
            now_us,
            vehicle_enu_m: vehicle,
            local_origin_enu_m: self.local_origin_enu_m(),
            status: self.status,
        });
        // Low battery: PX4 returns (no setpoints), or is being asked to (no mode commands).
        if let (Some(sp), false) = (step.setpoint_local_ned_m, self.battery.stops_work()) {
            out.push(setpoint_message(sys, comp, sp, now_us));
        }
        match step.command.filter(|_| !self.battery.holds_commands()) {
            Some(OffboardCommand::SetOffboardMode) => {
                let main = PX4_MAIN_MODE_OFFBOARD as f32;
                let flag = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
                tracing::info!("asking PX4 for offboard mode");
                out.push(command(sys, comp, MavCmd::MAV_CMD_DO_SET_MODE, [flag, main, 0.0]));
            }
            Some(OffboardCommand::Arm) => {
                tracing::info!("arming");
                out.push(command(sys, comp, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0]));
            }
            None => {}
        }
    }
}

fn command(sys: u8, comp: u8, command: MavCmd, p: [f32; 3]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command,
        target_system: sys,
        target_component: comp,
        confirmation: 0,
    })
}

/// SET_POSITION_TARGET_LOCAL_NED for a position-only setpoint (velocity, acceleration and
/// yaw ignored: PX4 keeps its heading).
pub fn setpoint_message(sys: u8, comp: u8, local_ned_m: Vector3<f64>, now_us: u64) -> MavMessage {
    let ignore = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VX_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VY_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_VZ_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: (now_us / 1000) as u32,
        x: local_ned_m.x as f32,
        y: local_ned_m.y as f32,
        z: local_ned_m.z as f32,
        vx: 0.0,
        vy: 0.0,
        vz: 0.0,
        afx: 0.0,
        afy: 0.0,
        afz: 0.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        type_mask: ignore,
        target_system: sys,
        target_component: comp,
        coordinate_frame: CoordinateFrame::MAV_FRAME_LOCAL_NED,
    })
}
