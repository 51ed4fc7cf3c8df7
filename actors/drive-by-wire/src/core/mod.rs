//! The drive-by-wire core: a pure state machine. [`DriveByWire::step`] takes the time and
//! what happened since the last step, and returns the frames to send this period. The
//! actor shell calls it at 30 Hz over a CAN bus; the lock-step simulator and the tests call
//! it directly with [`crate::sim_pacmod::SimPacmod`] on the other side.

mod envelope;
mod frames;
mod inputs;
mod reports;
mod status;

pub use envelope::{Pedals, SpeedLoop, SteeringLimiter};
pub use inputs::{DbwInputs, OperatorRequest};
pub use reports::{ReportBook, Seen};
pub use status::{Alarm, DbwStatus, EngageRefusal, HoldReason, Mode};

use glide_messages::local::ControlCommand;
use glide_params::UgvParams;

use crate::codec::{self, firmware_support, FirmwareSupport, Gear, PacmodFrame, RollingCounter};
use crate::config::DriveByWireConfig;
use envelope::finite_or;
use frames::{Actuation, FrameSet};

/// PACMOD's own command timeout: without commands for this long it reverts to manual.
const COMMAND_TIMEOUT_US: u64 = 100_000;

/// The drive-by-wire state machine. See the crate docs for the safety rules it follows.
#[derive(Debug, Clone)]
pub struct DriveByWire {
    cfg: DriveByWireConfig,
    ugv: UgvParams,
    mode: Mode,
    firmware: Option<FirmwareSupport>,
    reports: ReportBook,
    last_refusal: Option<EngageRefusal>,
    engaging_since_us: u64,
    engaged_since_us: u64,
    supervisory_sent: u32,
    last_command: Option<(u64, ControlCommand)>,
    rejected_latest: bool,
    motion_locked: bool,
    resuming_since_us: Option<u64>,
    rejected_commands: u64,
    decode_errors: u64,
    bus_error: bool,
    steering: SteeringLimiter,
    speed: SpeedLoop,
    gear: Option<Gear>,
    last: Actuation,
    hold: Option<HoldReason>,
    alarms: Vec<Alarm>,
    last_step_us: Option<u64>,
    global_counter: RollingCounter,
    supervisory_counter: RollingCounter,
}

impl DriveByWire {
    /// A core waiting for PACMOD's firmware report.
    pub fn new(cfg: DriveByWireConfig, ugv: UgvParams) -> Self {
        let steering = SteeringLimiter::new(
            0.0,
            ugv.max_road_wheel_angle_deg.to_radians(),
            ugv.max_steering_rate_dps.to_radians(),
            ugv.max_steering_accel_dps2.to_radians(),
        );
        let speed = SpeedLoop {
            kp: cfg.speed_kp,
            ki: cfg.speed_ki,
            brake_kp: cfg.brake_kp,
            deadband_mps: cfg.brake_deadband_mps,
            max_accel: cfg.max_accel_pedal,
            standstill_brake: cfg.shift_brake,
            standstill_mps: cfg.standstill_mps,
            ..SpeedLoop::default_gains()
        };
        Self {
            cfg,
            ugv,
            mode: Mode::AwaitingFirmware,
            firmware: None,
            reports: ReportBook::default(),
            last_refusal: None,
            engaging_since_us: 0,
            engaged_since_us: 0,
            supervisory_sent: 0,
            last_command: None,
            rejected_latest: false,
            motion_locked: false,
            resuming_since_us: None,
            rejected_commands: 0,
            decode_errors: 0,
            bus_error: false,
            steering,
            speed,
            gear: None,
            last: Actuation::default(),
            hold: None,
            alarms: Vec::new(),
            last_step_us: None,
            global_counter: RollingCounter::new(),
            supervisory_counter: RollingCounter::new(),
        }
    }

    /// A core for a restarted incarnation (the actor restarts with no backoff). It trusts
    /// `firmware`, which the previous incarnation checked, so it can answer within PACMOD's
    /// 100 ms command timeout instead of waiting a second for SOFTWARE_VERSION_RPT. If the
    /// first GLOBAL_RPT_2 says PACMOD is still enabled (and not overridden), it goes straight
    /// to [`Mode::Engaged`] holding the brake ([`HoldReason::AwaitingEngage`]) until an
    /// explicit engage; otherwise to [`Mode::Standby`].
    pub fn resume(cfg: DriveByWireConfig, ugv: UgvParams, firmware: codec::FirmwareVersion) -> Self {
        let mut core = Self::new(cfg, ugv);
        core.reports.firmware = Some(firmware);
        core.firmware = firmware_support(&firmware);
        core.mode = if core.firmware.is_some() { Mode::Resuming } else { Mode::FirmwareRejected };
        core
    }

    /// The firmware PACMOD reported (what [`DriveByWire::resume`] needs after a restart).
    pub fn firmware(&self) -> Option<codec::FirmwareVersion> {
        self.reports.firmware
    }

    /// The configuration.
    pub fn config(&self) -> &DriveByWireConfig {
        &self.cfg
    }

    /// Where the enable sequence stands.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The latest reports.
    pub fn reports(&self) -> &ReportBook {
        &self.reports
    }

    /// The shell's word on the bus (bus-off, write errors): raises [`Alarm::BusError`].
    pub fn set_bus_error(&mut self, error: bool) {
        self.bus_error = error;
    }

    /// Advance to `now_us` (µs of a monotonic clock) with what happened since the last step;
    /// returns the frames to send this period, in order (brake before accelerator).
    pub fn step(&mut self, now_us: u64, inputs: &DbwInputs) -> Vec<PacmodFrame> {
        let period_s = 1.0 / self.cfg.command_rate_hz;
        let dt_s = match self.last_step_us {
            Some(prev) => (now_us.saturating_sub(prev) as f64 * 1e-6).clamp(0.0, 4.0 * period_s),
            None => period_s,
        };
        self.last_step_us = Some(now_us);
        self.ingest(now_us, inputs);
        self.update_firmware();
        self.apply_request(now_us, inputs.request, inputs.safe_state);
        self.advance_resuming(now_us);
        self.watch_override(now_us);
        self.advance_engaging(now_us, inputs.safe_state);
        let frames = self.actuate(now_us, dt_s, inputs.safe_state);
        self.update_alarms(now_us, inputs.safe_state);
        frames
    }

    fn ingest(&mut self, now_us: u64, inputs: &DbwInputs) {
        for f in &inputs.frames {
            match codec::decode(f) {
                Ok(msg) => self.reports.record(&msg, now_us),
                // Other nodes may share the bus: unknown ids are not errors here.
                Err(codec::DecodeError::UnknownId(_)) => {}
                Err(_) => self.decode_errors += 1,
            }
        }
        if let Some(cmd) = inputs.command {
            if cmd.is_finite() {
                self.last_command = Some((now_us, cmd));
                self.rejected_latest = false;
            } else {
                self.rejected_commands += 1;
                self.rejected_latest = true;
            }
        }
    }

    fn update_firmware(&mut self) {
        let Some(version) = self.reports.firmware else { return };
        self.firmware = firmware_support(&version);
        match (self.mode, self.firmware) {
            (Mode::AwaitingFirmware, Some(_)) => self.mode = Mode::Standby,
            (Mode::AwaitingFirmware | Mode::Resuming | Mode::Standby | Mode::Overridden | Mode::Engaging, None) => {
                self.mode = Mode::FirmwareRejected;
            }
            // Engaged and the firmware report changed to an unknown one: keep braking
            // (see `hold_reason`) rather than releasing the vehicle.
            _ => {}
        }
    }

    fn apply_request(&mut self, now_us: u64, request: Option<OperatorRequest>, safe_state: bool) {
        match request {
            Some(OperatorRequest::Engage) => match self.mode {
                Mode::Standby | Mode::Overridden => {
                    if safe_state {
                        self.last_refusal = Some(EngageRefusal::SafeState);
                    } else {
                        self.mode = Mode::Engaging;
                        self.engaging_since_us = now_us;
                        self.supervisory_sent = 0;
                        self.last_refusal = None;
                    }
                }
                Mode::AwaitingFirmware | Mode::Resuming => {
                    self.last_refusal = Some(EngageRefusal::FirmwareNotReported);
                }
                Mode::FirmwareRejected => self.last_refusal = Some(EngageRefusal::UnknownFirmware),
                // Engaged after a restart: the operator's engage releases the brake hold.
                Mode::Engaged => self.motion_locked = false,
                Mode::Engaging => {}
            },
            Some(OperatorRequest::Disengage) => {
                if matches!(self.mode, Mode::Engaging | Mode::Engaged | Mode::Overridden) {
                    self.mode = Mode::Standby;
                }
            }
            None => {}
        }
    }

    fn advance_resuming(&mut self, now_us: u64) {
        if self.mode != Mode::Resuming {
            return;
        }
        let since = *self.resuming_since_us.get_or_insert(now_us);
        match self.reports.global {
            Some(g) if now_us.saturating_sub(g.at_us) <= self.stale_us() => {
                if g.value.system_enabled && !self.reports.any_override(now_us, self.stale_us()) {
                    self.mode = Mode::Engaged;
                    self.engaged_since_us = now_us;
                    self.motion_locked = true;
                    self.speed.reset();
                    self.gear = self.reports.shift.and_then(|s| s.value.output.gear());
                    let wheel = self.reported_road_wheel_angle().unwrap_or(0.0);
                    self.steering.reset(wheel);
                } else {
                    self.mode = Mode::Standby;
                }
            }
            // PACMOD has long reverted to manual by now: start over.
            _ if now_us.saturating_sub(since) > 2 * COMMAND_TIMEOUT_US => self.mode = Mode::Standby,
            _ => {}
        }
    }

    fn stale_us(&self) -> u64 {
        self.cfg.stale_report_ms * 1000
    }

    fn watch_override(&mut self, now_us: u64) {
        // The first period after enabling may still carry the latched override PACMOD
        // clears on our CLEAR_OVERRIDE; give it the time of two reports.
        let settle_us = 2 * self.cfg.period_us();
        if self.mode == Mode::Engaged
            && now_us.saturating_sub(self.engaged_since_us) > settle_us
            && self.reports.any_override(now_us, self.stale_us())
        {
            self.mode = Mode::Overridden;
        }
    }

    /// Why enabling is not possible now, or `None` when it is.
    fn engage_blocker(&self, now_us: u64, safe_state: bool) -> Option<EngageRefusal> {
        let stale = self.stale_us();
        let Some(fw) = self.firmware else { return Some(EngageRefusal::UnknownFirmware) };
        if safe_state {
            return Some(EngageRefusal::SafeState);
        }
        if !self.reports.essentials_fresh(now_us, stale) {
            return Some(EngageRefusal::StaleReports);
        }
        let global = self.reports.global?.value;
        if !global.system_ready || global.disable_all_systems {
            return Some(EngageRefusal::NotReady);
        }
        if self.reports.estop_pressed() {
            return Some(EngageRefusal::EstopPressed);
        }
        if self.reports.any_fault(now_us, stale) || self.reports.speed_mps().is_none() {
            return Some(EngageRefusal::Fault);
        }
        if self.reports.any_override(now_us, stale) {
            return Some(EngageRefusal::OverrideActive);
        }
        if global.supervisory_enable_required && !fw.supervisory_ctrl {
            return Some(EngageRefusal::SupervisoryUnsupported);
        }
        if self.reports.shift.and_then(|s| s.value.output.gear()).is_none() {
            return Some(EngageRefusal::GearUnknown);
        }
        None
    }

    fn advance_engaging(&mut self, now_us: u64, safe_state: bool) {
        if self.mode != Mode::Engaging {
            return;
        }
        let supervisory_needed = self.reports.global.is_some_and(|g| g.value.supervisory_enable_required);
        match self.engage_blocker(now_us, safe_state) {
            // Supervisory enable must have gone out before ENABLE is raised.
            None if supervisory_needed && self.supervisory_sent == 0 => {}
            None => {
                self.mode = Mode::Engaged;
                self.engaged_since_us = now_us;
                self.motion_locked = false;
                self.speed.reset();
                self.gear = self.reports.shift.and_then(|s| s.value.output.gear());
                let wheel = self.reported_road_wheel_angle().unwrap_or(self.steering.angle_rad);
                self.steering.reset(wheel);
            }
            Some(refusal) => {
                if now_us.saturating_sub(self.engaging_since_us) >= self.cfg.engage_timeout_ms * 1000 {
                    self.mode = Mode::Standby;
                    self.last_refusal = Some(refusal);
                }
            }
        }
    }

    fn reported_road_wheel_angle(&self) -> Option<f64> {
        let s = self.reports.steering?.value;
        s.output.value().map(|w| w / self.ugv.steering_ratio)
    }

    fn hold_reason(&self, now_us: u64, safe_state: bool) -> Option<HoldReason> {
        let stale = self.stale_us();
        if self.reports.estop_pressed() {
            return Some(HoldReason::Estop);
        }
        if self.firmware.is_none()
            || !self.reports.essentials_fresh(now_us, stale)
            || self.reports.any_fault(now_us, stale)
            || self.reports.speed_mps().is_none()
        {
            return Some(HoldReason::Fault);
        }
        if safe_state {
            return Some(HoldReason::SafeState);
        }
        if self.motion_locked {
            return Some(HoldReason::AwaitingEngage);
        }
        if self.rejected_latest {
            return Some(HoldReason::RejectedCommand);
        }
        match self.last_command {
            Some((at, _)) if now_us.saturating_sub(at) <= self.cfg.deadman_ms * 1000 => None,
            _ => Some(HoldReason::Deadman),
        }
    }

    fn actuate(&mut self, now_us: u64, dt_s: f64, safe_state: bool) -> Vec<PacmodFrame> {
        match self.mode {
            Mode::AwaitingFirmware | Mode::FirmwareRejected | Mode::Resuming => {
                self.hold = None;
                Vec::new()
            }
            Mode::Standby | Mode::Overridden | Mode::Engaging => {
                self.hold = None;
                if let Some(w) = self.reported_road_wheel_angle() {
                    self.steering.reset(w);
                }
                let engaging = self.mode == Mode::Engaging;
                self.last =
                    Actuation { accel: 0.0, brake: 0.0, road_wheel_rad: self.steering.angle_rad, gear: self.gear };
                if engaging {
                    self.supervisory_sent += 1;
                }
                let shift = self.reports.shift.and_then(|s| s.value.output.gear());
                let set = FrameSet::new(&self.cfg, &self.ugv, self.firmware, self.reports.global.map(|g| g.value));
                set.disabled(&self.last, shift, engaging, &mut self.global_counter, &mut self.supervisory_counter)
            }
            Mode::Engaged => {
                let act = self.envelope(now_us, dt_s, safe_state);
                let set = FrameSet::new(&self.cfg, &self.ugv, self.firmware, self.reports.global.map(|g| g.value));
                let frames = set.enabled(&act, self.hold, &mut self.global_counter, &mut self.supervisory_counter);
                self.last = act;
                frames
            }
        }
    }

    /// The safety envelope: everything commanded while engaged goes through here.
    fn envelope(&mut self, now_us: u64, dt_s: f64, safe_state: bool) -> Actuation {
        let hold = self.hold_reason(now_us, safe_state);
        let measured = self.reports.speed_mps().unwrap_or(0.0);
        let standstill = measured.abs() < self.cfg.standstill_mps;
        let reported_gear = self.reports.shift.and_then(|s| s.value.output.gear());
        // Outside a gear change, SHIFT_CMD repeats the gear PACMOD reports engaged, so no
        // frame ever asks for a change while moving.
        if reported_gear.is_some() {
            self.gear = reported_gear;
        }
        if let Some(reason) = hold {
            self.hold = Some(reason);
            self.speed.reset();
            // Hold the wheel where it is (decelerating within the limits), brake, no throttle.
            let wheel = self.steering.step(self.steering.angle_rad, dt_s);
            return Actuation { accel: 0.0, brake: self.cfg.deadman_brake, road_wheel_rad: wheel, gear: self.gear };
        }
        let Some((_, cmd)) = self.last_command else {
            // Unreachable: no command means a deadman hold above. Brake regardless.
            self.hold = Some(HoldReason::Deadman);
            return Actuation {
                accel: 0.0,
                brake: self.cfg.deadman_brake,
                road_wheel_rad: self.steering.angle_rad,
                gear: self.gear,
            };
        };
        let max_rw = self.ugv.max_road_wheel_angle_deg.to_radians();
        let wheel_target = finite_or(cmd.road_wheel_angle_rad, 0.0).clamp(-max_rw, max_rw);
        let target =
            finite_or(cmd.target_speed_mps, 0.0).clamp(-self.ugv.max_reverse_speed_mps, self.ugv.max_speed_mps);
        let extra_brake = finite_or(cmd.brake, 0.0).clamp(0.0, 1.0);
        let current = self.gear.unwrap_or(Gear::Park);
        let wanted = if target > 0.0 {
            Gear::Forward
        } else if target < 0.0 {
            Gear::Reverse
        } else {
            current
        };
        if wanted != current {
            // Gear change: stop, hold the brake, shift only at a standstill with the brake
            // already held in the previous period, then wait for SHIFT_RPT to confirm.
            self.hold = Some(HoldReason::Shifting);
            self.speed.reset();
            let brake = self.cfg.shift_brake.max(extra_brake);
            let brake_held = self.last.brake >= self.cfg.shift_brake;
            let gear = if standstill && brake_held { Some(wanted) } else { self.gear };
            let wheel = self.steering.step(wheel_target, dt_s);
            return Actuation { accel: 0.0, brake, road_wheel_rad: wheel, gear };
        }
        self.hold = None;
        let (along, cap) = match current {
            Gear::Forward | Gear::Low => (measured, self.ugv.max_speed_mps),
            Gear::Reverse => (-measured, self.ugv.max_reverse_speed_mps),
            // Park or neutral and a zero target: stay braked.
            Gear::Park | Gear::Neutral => (measured.abs(), 0.0),
        };
        let mut pedals = self.speed.step(target.abs(), along, cap, dt_s);
        pedals.brake = pedals.brake.max(extra_brake);
        if pedals.brake > 0.0 {
            pedals.accel = 0.0;
        }
        let wheel = self.steering.step(wheel_target, dt_s);
        Actuation { accel: pedals.accel, brake: pedals.brake, road_wheel_rad: wheel, gear: self.gear }
    }

    fn update_alarms(&mut self, now_us: u64, safe_state: bool) {
        let stale = self.stale_us();
        let mut a = Vec::new();
        let watching = !matches!(self.mode, Mode::AwaitingFirmware | Mode::Resuming);
        if watching && !self.reports.essentials_fresh(now_us, stale) {
            a.push(Alarm::StaleReports);
        }
        if self.reports.any_fault(now_us, stale) {
            a.push(Alarm::ReportedFault);
        }
        if self.reports.speed.is_some() && self.reports.speed_mps().is_none() {
            a.push(Alarm::SpeedUnavailable);
        }
        if self.reports.firmware.is_some() && self.firmware.is_none() {
            a.push(Alarm::UnknownFirmware);
        }
        if self.reports.estop_pressed() {
            a.push(Alarm::EstopPressed);
        }
        if self.mode == Mode::Overridden {
            a.push(Alarm::HumanOverride);
        }
        if self.rejected_latest {
            a.push(Alarm::RejectedCommand);
        }
        if self.mode == Mode::Engaged && self.hold == Some(HoldReason::Deadman) {
            a.push(Alarm::DeadmanBraking);
        }
        if safe_state {
            a.push(Alarm::SafeState);
        }
        let enabled = self.reports.global.is_some_and(|g| g.value.system_enabled);
        if self.mode == Mode::Engaged && !enabled && now_us.saturating_sub(self.engaged_since_us) > 300_000 {
            a.push(Alarm::PacmodNotEnabled);
        }
        if self.bus_error {
            a.push(Alarm::BusError);
        }
        a.sort();
        self.alarms = a;
    }

    /// A snapshot for `glide status`.
    pub fn status(&self) -> DbwStatus {
        DbwStatus {
            mode: self.mode,
            firmware: self.reports.firmware,
            pacmod_enabled: self.reports.global.is_some_and(|g| g.value.system_enabled),
            hold: if self.mode == Mode::Engaged { self.hold } else { None },
            alarms: self.alarms.clone(),
            last_refusal: self.last_refusal,
            speed_mps: self.reports.speed_mps(),
            accel: self.last.accel,
            brake: self.last.brake,
            road_wheel_angle_rad: self.last.road_wheel_rad,
            gear: self.gear,
            rejected_commands: self.rejected_commands,
            decode_errors: self.decode_errors,
        }
    }
}
