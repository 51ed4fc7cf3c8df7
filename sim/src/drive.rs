//! The ground vehicle's drive chain in the lock-step loop: the drive-by-wire core (the same
//! [`glide_drive_by_wire::core::DriveByWire`] its actor wraps: envelope, deadman, enable
//! sequence, PACMOD codec) sends CAN frames to the drive-by-wire crate's simulated PACMOD,
//! which applies them to the bicycle model and answers with reports.

use std::io::Write;

use glide_drive_by_wire::bus::CandumpWriter;
use glide_drive_by_wire::codec::PacmodFrame;
use glide_drive_by_wire::core::{DbwInputs, DriveByWire, Mode, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::geometry::Pose2;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;

use crate::vehicle::{Actuation, BicycleModel};

/// The candump interface label of the simulated bus.
pub const SIM_CAN_IFACE: &str = "simcan0";

/// Drive-by-wire core, simulated PACMOD and the vehicle they move.
#[derive(Debug)]
pub struct DriveChain {
    dbw: DriveByWire,
    pacmod: SimPacmod,
    /// The vehicle.
    pub vehicle: BicycleModel,
    pending_reports: Vec<PacmodFrame>,
    log: Option<CandumpWriter<Vec<u8>>>,
    /// Frames the core sent.
    pub frames_sent: u64,
    /// Simulated time (µs) of the Unix-epoch origin used to stamp the CAN log.
    pub log_epoch_us: u64,
}

impl DriveChain {
    /// A parked vehicle at `pose`, PACMOD in manual, the drive-by-wire core on `config`;
    /// `log` keeps a `candump -L` log.
    pub fn new(config: DriveByWireConfig, ugv: UgvParams, pose: Pose2, log: bool) -> Self {
        let dbw = DriveByWire::new(config, ugv.clone());
        Self {
            dbw,
            pacmod: SimPacmod::new(SimPacmodScript::default()),
            vehicle: BicycleModel::new(ugv, pose),
            pending_reports: Vec::new(),
            log: log.then(|| CandumpWriter::new(Vec::new(), SIM_CAN_IFACE)),
            frames_sent: 0,
            log_epoch_us: 0,
        }
    }

    /// Where the enable sequence stands.
    pub fn mode(&self) -> Mode {
        self.dbw.mode()
    }

    /// True while PACMOD applies by-wire commands (false = manual).
    pub fn pacmod_enabled(&self) -> bool {
        self.pacmod.actuators().enabled
    }

    /// One period at `now_us`: the core reads PACMOD's reports since the last step and the
    /// newest `command` (none: the deadman counts), its frames go to PACMOD, and the vehicle
    /// moves `dt_s` under what PACMOD applies. While standing by it asks to engage (the
    /// mission's operator has engaged autonomy).
    pub fn step(&mut self, now_us: u64, dt_s: f64, command: Option<ControlCommand>, engage: bool) {
        let request = (engage && matches!(self.dbw.mode(), Mode::Standby)).then_some(OperatorRequest::Engage);
        let inputs =
            DbwInputs { frames: std::mem::take(&mut self.pending_reports), command, request, safe_state: false };
        let frames = self.dbw.step(now_us, &inputs);
        for f in &frames {
            self.pacmod.handle_frame(f, now_us);
            self.log_frame(now_us, f);
        }
        self.frames_sent += frames.len() as u64;
        // The simulated PACMOD keeps every command for tests; the mission does not need them.
        self.pacmod.received.clear();
        let act = self.actuation();
        self.vehicle.step(dt_s, &act);
        self.pacmod.script.speed_mps = Some(self.vehicle.speed_mps);
        let next = now_us + (dt_s * 1e6).round() as u64;
        let reports = self.pacmod.reports(next);
        for f in &reports {
            self.log_frame(next, f);
        }
        self.pending_reports = reports;
    }

    /// One period with the drive-by-wire process gone (crashed, killed): no frame reaches
    /// PACMOD, which keeps reporting and moving the vehicle under what it applies.
    pub fn step_without_controller(&mut self, now_us: u64, dt_s: f64) {
        self.pending_reports.clear();
        let next = now_us + (dt_s * 1e6).round() as u64;
        let _ = self.pacmod.reports(now_us);
        self.vehicle.step(dt_s, &self.actuation());
        self.pacmod.script.speed_mps = Some(self.vehicle.speed_mps);
        let _ = self.pacmod.reports(next);
    }

    /// What PACMOD applies now, as the vehicle model's input.
    pub fn actuation(&self) -> Actuation {
        Actuation::of_pacmod(&self.pacmod.actuators())
    }

    fn log_frame(&mut self, now_us: u64, f: &PacmodFrame) {
        if let Some(log) = &mut self.log {
            let _ = log.write(self.log_epoch_us + now_us, f);
        }
    }

    /// The `candump -L` log so far, if kept.
    pub fn take_log(&mut self) -> Option<Vec<u8>> {
        self.log.take().map(|mut l| {
            let _ = l.flush();
            l.into_inner()
        })
    }

    /// Write the log to `out`.
    pub fn write_log(&mut self, out: &mut dyn Write) -> std::io::Result<()> {
        if let Some(bytes) = self.take_log() {
            out.write_all(&bytes)?;
        }
        Ok(())
    }
}
