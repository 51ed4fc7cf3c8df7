//! Lock-step harness: the core against the simulated PACMOD, no tokio.
#![allow(dead_code, unreachable_pub)]

use glide_drive_by_wire::codec::{self, Message, PacmodFrame};
use glide_drive_by_wire::core::{DbwInputs, DriveByWire, OperatorRequest};
use glide_drive_by_wire::sim_pacmod::{SimPacmod, SimPacmodScript};
use glide_drive_by_wire::DriveByWireConfig;
use glide_messages::local::ControlCommand;
use glide_params::UgvParams;

pub const PERIOD_US: u64 = 33_333;

pub struct Rig {
    pub core: DriveByWire,
    pub sim: SimPacmod,
    pub now_us: u64,
    /// Every frame the core emitted, with its time.
    pub sent: Vec<(u64, PacmodFrame)>,
    pub safe_state: bool,
}

impl Rig {
    pub fn new(script: SimPacmodScript) -> Self {
        Self::with(DriveByWireConfig::default(), script)
    }

    pub fn with(cfg: DriveByWireConfig, script: SimPacmodScript) -> Self {
        Self {
            core: DriveByWire::new(cfg, UgvParams::default()),
            sim: SimPacmod::new(script),
            now_us: 1_000,
            sent: Vec::new(),
            safe_state: false,
        }
    }

    /// One period: reports in, core steps, its frames go to the simulated PACMOD.
    pub fn step(&mut self, command: Option<ControlCommand>, request: Option<OperatorRequest>) -> Vec<PacmodFrame> {
        self.now_us += PERIOD_US;
        let frames = self.sim.reports(self.now_us);
        let inputs = DbwInputs { frames, command, request, safe_state: self.safe_state };
        let out = self.core.step(self.now_us, &inputs);
        for f in &out {
            self.sim.handle_frame(f, self.now_us);
            self.sent.push((self.now_us, *f));
        }
        out
    }

    pub fn steps(&mut self, n: usize, command: Option<ControlCommand>) {
        for _ in 0..n {
            self.step(command, None);
        }
    }

    /// Engage and run `n` periods with `command`.
    pub fn engage(&mut self, command: Option<ControlCommand>) {
        self.steps(3, command);
        self.step(command, Some(OperatorRequest::Engage));
        self.steps(5, command);
    }
}

pub fn cmd(speed: f64, wheel: f64) -> ControlCommand {
    ControlCommand { stamp_us: 0, target_speed_mps: speed, road_wheel_angle_rad: wheel, brake: 0.0 }
}

/// Decoded (pedal ratio) of the last BRAKE_CMD / ACCEL_CMD in `frames`, with ENABLE.
pub fn pedal(frames: &[PacmodFrame], brake: bool) -> Option<(bool, f64)> {
    frames.iter().rev().find_map(|f| match codec::decode(f) {
        Ok(Message::PedalCmd(c)) if (c.pedal == codec::Pedal::Brake) == brake => Some((c.flags.enable, c.ratio)),
        _ => None,
    })
}

pub fn any_enabled(frames: &[PacmodFrame]) -> bool {
    frames.iter().any(|f| match codec::decode(f) {
        Ok(Message::PedalCmd(c)) => c.flags.enable,
        Ok(Message::SteeringCmd(c)) => c.flags.enable,
        Ok(Message::ShiftCmd(c)) => c.flags.enable,
        Ok(Message::TurnCmd(c)) => c.flags.enable,
        _ => false,
    })
}
