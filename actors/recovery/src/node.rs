//! The recovery actor's input handling as a pure node: it keeps the latest pose, forwards
//! plan status and clearance to the watchdog, and steps the watchdog on every command the
//! tracking controller makes. The actor shell and the lock-step simulator both drive it, so
//! the per-message logic is the same in both.
//!
//! Time is an argument (`now_us`, the vehicle's monotonic microseconds); the node reads no
//! clock and holds no link: the request comes out as an emission for the caller to send.

use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::{Pose2, VehicleId, WireMessage};
use glide_params::UgvParams;

use crate::config::RecoveryConfig;
use crate::watchdog::{RecoveryStep, RecoveryWatchdog, WatchdogState};

/// What the recovery node (and its actor) accepts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum RecoveryMsg {
    /// The vehicle's pose.
    Pose(Pose2),
    /// The command the tracking controller just made: one watchdog step.
    Command(ControlCommand),
    /// The status of the plan the tracking controller now follows (`Idle` without one):
    /// `NoPath` arms the no-path recovery.
    PlanStatus(PlanStatus),
    /// Free straight travel from the current pose on the vehicle's map, forward and in
    /// reverse, metres: caps backing off (see `RecoveryWatchdog::set_clearance`).
    Clearance {
        /// Forward, metres.
        ahead_m: f64,
        /// In reverse, metres.
        behind_m: f64,
    },
}

/// What the recovery node emits.
#[derive(Debug, Clone, PartialEq)]
pub enum RecoveryOut {
    /// The RecoveryRequest for the fleet link (taken out of the step).
    Request(WireMessage),
    /// The step answering one tracking command (emitted for every `Command`, its `request`
    /// field `None`).
    Step {
        /// The tracking command this step answers.
        answered: ControlCommand,
        /// The watchdog's step for it.
        step: RecoveryStep,
    },
}

/// The recovery watchdog with the latest pose it steps on.
#[derive(Debug, Clone)]
pub struct RecoveryNode {
    watchdog: RecoveryWatchdog,
    pose: Option<Pose2>,
}

/// What a [`RecoveryNode`] knows between inputs: its watchdog's state and the latest pose.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RecoveryState {
    watchdog: WatchdogState,
    pose: Option<Pose2>,
}

impl RecoveryNode {
    /// What the node knows so far (see [`RecoveryState`]); its config is the setup's.
    pub fn snapshot(&self) -> RecoveryState {
        RecoveryState { watchdog: self.watchdog.snapshot(), pose: self.pose }
    }

    /// Take up `state` in place of what the node knows.
    pub fn restore(&mut self, state: RecoveryState) {
        self.watchdog.restore(state.watchdog);
        self.pose = state.pose;
    }

    /// A node watching for vehicle `source` (boot `boot_epoch`), with no pose yet.
    pub fn new(config: RecoveryConfig, ugv: &UgvParams, source: VehicleId, boot_epoch: u64) -> Self {
        Self { watchdog: RecoveryWatchdog::new(config, ugv, source, boot_epoch), pose: None }
    }

    /// One input at `now_us`. `Pose` replaces the latest pose; `PlanStatus` and `Clearance`
    /// go to the watchdog. On `Command`: one watchdog step with the latest pose (non-finite
    /// without one), emitting its `Request` when it makes one, then always the `Step`.
    pub fn handle(&mut self, now_us: u64, msg: RecoveryMsg, emit: &mut dyn FnMut(RecoveryOut)) {
        match msg {
            RecoveryMsg::Pose(p) => self.pose = Some(p),
            RecoveryMsg::PlanStatus(status) => self.watchdog.plan_status(status),
            RecoveryMsg::Clearance { ahead_m, behind_m } => self.watchdog.set_clearance(ahead_m, behind_m),
            RecoveryMsg::Command(cmd) => {
                let pose = self.pose.unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
                let now_s = now_us as f64 / 1e6;
                let mut step = self.watchdog.step(now_s, pose, &cmd);
                if let Some(request) = step.request.take() {
                    emit(RecoveryOut::Request(request));
                }
                emit(RecoveryOut::Step { answered: cmd, step });
            }
        }
    }

    /// True while recovery owns the vehicle (the watchdog's).
    pub fn recovering(&self) -> bool {
        self.watchdog.recovering()
    }
}
