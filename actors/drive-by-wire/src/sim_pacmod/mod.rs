//! The simulator's PACMOD: applies commands the way PACMOD 3 does and answers with reports.
//!
//! [`SimPacmod`] is pure and steppable: the lock-step simulator calls
//! [`SimPacmod::handle_frame`] with every frame the drive-by-wire core emits and
//! [`SimPacmod::reports`] each tick; [`SimPacmodBus`] wraps it as a [`crate::bus::CanBus`] on
//! tokio's clock for the actor shell; [`serve_udp`] serves a shared one at the far end of a
//! cannelloni tunnel, for a drive-by-wire actor in another process. It models what the
//! safety rules depend on:
//!
//! * a system is enabled only while ENABLE commands keep arriving (~100 ms timeout) and the
//!   system is ready, no fault is active, the e-stop is released, no override is latched,
//!   and (when `supervisory_enable_required`) SUPERVISORY_CTRL enables with a good counter;
//! * a human override disables everything and latches until CLEAR_OVERRIDE(S) arrives while
//!   the human has let go;
//! * disabled (manual), the actuators follow the human: zero pedals unless told otherwise;
//! * reports at 30 Hz (VEHICLE_SPEED_RPT from the speed it is told), SOFTWARE_VERSION_RPT
//!   once a second (and with the first reports).

#[cfg(feature = "shell")]
mod bus;
#[cfg(feature = "shell")]
mod udp;

#[cfg(feature = "shell")]
pub use bus::SimPacmodBus;
#[cfg(feature = "shell")]
pub use udp::serve_udp;

use crate::codec::{
    self, ComponentRpt, EstopRpt, FirmwareVersion, Gear, GearReading, GlobalRpt2, Message, PacmodFrame, Pedal,
    PedalRpt, Reading, ShiftRpt, SoftwareVersionRpt, SteeringRpt, SystemStatus, Tristate, TurnRpt, VehicleSpeedRpt,
};

/// Commands older than this and the system reverts to manual (PACMOD's own timeout).
pub const COMMAND_TIMEOUT_US: u64 = 100_000;
/// Report period, µs (30 Hz).
pub const REPORT_PERIOD_US: u64 = 33_333;
/// SOFTWARE_VERSION_RPT period, µs.
pub const VERSION_PERIOD_US: u64 = 1_000_000;

/// The knobs a test or the simulator turns, and the vehicle's state PACMOD reports.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPacmodScript {
    /// Firmware reported in SOFTWARE_VERSION_RPT_00.
    pub firmware: FirmwareVersion,
    /// GLOBAL_RPT_2 SYSTEM_READY.
    pub ready: bool,
    /// A human is on the controls (sets and latches the override).
    pub human_override: bool,
    /// A fault is active (GLOBAL_RPT_2 SYSTEM_FAULT_ACTIVE, BRAKE_RPT PACMOD_FAULT).
    pub fault: bool,
    /// The e-stop is pressed.
    pub estop: bool,
    /// GLOBAL_RPT_2 SUPERVISORY_ENABLE_REQUIRED.
    pub supervisory_enable_required: bool,
    /// Stop sending reports (a dead PACMOD or a cut wire).
    pub silent: bool,
    /// Vehicle speed to report, m/s; `None` sends the NOT_AVAIL code.
    pub speed_mps: Option<f64>,
}

impl Default for SimPacmodScript {
    fn default() -> Self {
        Self {
            firmware: FirmwareVersion { major: 14, minor: 1, patch: 0, build: *b"0000" },
            ready: true,
            human_override: false,
            fault: false,
            estop: false,
            supervisory_enable_required: false,
            silent: false,
            speed_mps: Some(0.0),
        }
    }
}

/// What PACMOD currently applies to the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimActuators {
    /// By-wire control is enabled.
    pub enabled: bool,
    /// Accelerator ratio applied.
    pub accel: f64,
    /// Brake ratio applied.
    pub brake: f64,
    /// Steering-wheel angle applied, radians.
    pub steering_wheel_rad: f64,
    /// Gear engaged.
    pub gear: Option<Gear>,
}

/// The simulated PACMOD.
#[derive(Debug, Clone)]
pub struct SimPacmod {
    /// The knobs; change them between steps.
    pub script: SimPacmodScript,
    actuators: SimActuators,
    override_latched: bool,
    last_enable_us: Option<u64>,
    last_supervisory_us: Option<u64>,
    commanded: SimActuators,
    next_report_us: u64,
    next_version_us: u64,
    component_counter: u8,
    /// Every command frame received, decoded, with its time (for tests).
    pub received: Vec<(u64, Message)>,
}

impl SimPacmod {
    /// A PACMOD in manual mode, gear Park, following `script`.
    pub fn new(script: SimPacmodScript) -> Self {
        Self {
            script,
            actuators: SimActuators { gear: Some(Gear::Park), ..SimActuators::default() },
            override_latched: false,
            last_enable_us: None,
            last_supervisory_us: None,
            commanded: SimActuators { gear: Some(Gear::Park), ..SimActuators::default() },
            next_report_us: 0,
            next_version_us: 0,
            component_counter: 0,
            received: Vec::new(),
        }
    }

    /// When the next reports are due, µs.
    pub fn next_report_us(&self) -> u64 {
        self.next_report_us
    }

    /// What is applied now.
    pub fn actuators(&self) -> SimActuators {
        self.actuators
    }

    /// Apply one frame received at `now_us`. Frames that are not commands are ignored.
    pub fn handle_frame(&mut self, frame: &PacmodFrame, now_us: u64) {
        let Ok(msg) = codec::decode(frame) else { return };
        if msg.is_report() {
            return;
        }
        self.received.push((now_us, msg));
        match msg {
            Message::GlobalCmd(g, ok) if ok && g.clear_overrides && !self.script.human_override => {
                self.override_latched = false;
            }
            Message::SupervisoryCtrl(s, ok) => {
                if ok && s.enable {
                    self.last_supervisory_us = Some(now_us);
                } else {
                    self.last_supervisory_us = None;
                }
            }
            Message::PedalCmd(c) => {
                self.system_flags(c.flags, now_us);
                match c.pedal {
                    Pedal::Accel => self.commanded.accel = c.ratio,
                    Pedal::Brake => self.commanded.brake = c.ratio,
                }
            }
            Message::SteeringCmd(c) => {
                self.system_flags(c.flags, now_us);
                self.commanded.steering_wheel_rad = c.position_rad;
            }
            Message::ShiftCmd(c) => {
                self.system_flags(c.flags, now_us);
                self.commanded.gear = Some(c.gear);
            }
            Message::TurnCmd(c) => self.system_flags(c.flags, now_us),
            _ => {}
        }
        self.update(now_us);
    }

    fn system_flags(&mut self, flags: codec::CommandFlags, now_us: u64) {
        if flags.clear_override && !self.script.human_override {
            self.override_latched = false;
        }
        if flags.enable {
            self.last_enable_us = Some(now_us);
        } else {
            self.last_enable_us = None;
        }
    }

    fn may_enable(&self, now_us: u64) -> bool {
        let fresh = |t: Option<u64>| t.is_some_and(|t| now_us.saturating_sub(t) <= COMMAND_TIMEOUT_US);
        self.script.ready
            && !self.script.fault
            && !self.script.estop
            && !self.override_latched
            && fresh(self.last_enable_us)
            && (!self.script.supervisory_enable_required || fresh(self.last_supervisory_us))
    }

    fn update(&mut self, now_us: u64) {
        if self.script.human_override {
            self.override_latched = true;
        }
        if self.may_enable(now_us) {
            // Gears change only at rest with the brake applied, as on the vehicle.
            let at_rest = self.script.speed_mps.is_some_and(|v| v.abs() < 0.05) && self.commanded.brake > 0.2;
            let gear = if at_rest { self.commanded.gear } else { self.actuators.gear };
            self.actuators = SimActuators { enabled: true, gear, ..self.commanded };
        } else {
            // Manual: the human's pedals (none on an unmanned cart); wheel and gear stay.
            self.actuators = SimActuators { enabled: false, accel: 0.0, brake: 0.0, ..self.actuators };
        }
    }

    fn status(&self, enabled: bool) -> SystemStatus {
        SystemStatus {
            enabled,
            override_active: self.override_latched,
            pacmod_fault: self.script.fault,
            command_timeout: !enabled && self.last_enable_us.is_some(),
            ..SystemStatus::default()
        }
    }

    /// The reports due at `now_us` (empty between report times). Call at least every 33 ms.
    pub fn reports(&mut self, now_us: u64) -> Vec<PacmodFrame> {
        self.update(now_us);
        if now_us < self.next_report_us {
            return Vec::new();
        }
        self.next_report_us = now_us + REPORT_PERIOD_US;
        if self.script.silent {
            return Vec::new();
        }
        let a = self.actuators;
        let st = self.status(a.enabled);
        let mut out = vec![
            GlobalRpt2 {
                system_enabled: a.enabled,
                system_override_active: self.override_latched,
                system_fault_active: self.script.fault,
                supervisory_enable_required: self.script.supervisory_enable_required,
                system_ready: self.script.ready,
                enable_method: 1,
                override_mode: true,
                ..GlobalRpt2::default()
            }
            .encode(),
            PedalRpt {
                pedal: Pedal::Accel,
                status: SystemStatus { pacmod_fault: false, ..st },
                manual_input: Reading::Value(0.0),
                commanded: Reading::Value(self.commanded.accel),
                output: Reading::Value(a.accel),
            }
            .encode(),
            PedalRpt {
                pedal: Pedal::Brake,
                status: st,
                manual_input: Reading::Value(0.0),
                commanded: Reading::Value(self.commanded.brake),
                output: Reading::Value(a.brake),
            }
            .encode(),
            SteeringRpt {
                status: SystemStatus { pacmod_fault: false, ..st },
                manual_input: Reading::Value(a.steering_wheel_rad),
                commanded: Reading::Value(self.commanded.steering_wheel_rad),
                output: Reading::Value(a.steering_wheel_rad),
            }
            .encode(),
            ShiftRpt {
                status: SystemStatus { pacmod_fault: false, ..st },
                manual_input: gear_reading(a.gear),
                commanded: gear_reading(self.commanded.gear),
                output: gear_reading(a.gear),
            }
            .encode(),
            TurnRpt { status: SystemStatus { pacmod_fault: false, ..st }, manual_input: 1, commanded: 1, output: 1 }
                .encode(),
            VehicleSpeedRpt { speed_mps: self.script.speed_mps.map_or(Reading::NotAvailable, Reading::Value) }.encode(),
            EstopRpt { pressed: self.script.estop, fault: false }.encode(),
            self.component_report(a.enabled),
        ];
        if now_us >= self.next_version_us {
            self.next_version_us = now_us + VERSION_PERIOD_US;
            out.push(SoftwareVersionRpt { component: 0, version: self.script.firmware }.encode());
        }
        out
    }

    fn component_report(&mut self, enabled: bool) -> PacmodFrame {
        let counter = self.component_counter;
        self.component_counter = (counter + 1) & 0x0F;
        let yes_no = |b: bool| if b { Tristate::Yes } else { Tristate::No };
        ComponentRpt {
            component: 0,
            system_enabled: yes_no(enabled),
            system_override_active: yes_no(self.override_latched),
            system_fault_active: yes_no(self.script.fault),
            config_fault: Tristate::No,
            internal_supply_voltage_fault: Tristate::No,
            component_ready: yes_no(self.script.ready),
            state: if enabled { 2 } else { 4 },
            watchdog_sanity_fault: Tristate::No,
            counter,
            complement: !counter & 0x0F,
            warning_level: 0,
        }
        .encode()
    }
}

fn gear_reading(g: Option<Gear>) -> GearReading {
    g.map_or(GearReading::Other(255), GearReading::Gear)
}
