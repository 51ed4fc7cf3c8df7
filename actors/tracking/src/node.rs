//! The tracking actor's input handling as a pure node: it keeps the latest plan and pose
//! and steps the controller on each `Tick`. The actor shell and the lock-step simulator
//! both drive it, so the per-message logic is the same in both.
//!
//! Time is an argument (`now_us`, the vehicle's monotonic microseconds); the node reads no
//! clock and owns no timer or channel.

use glide_messages::local::{ControlCommand, Plan};
use glide_messages::Pose2;
use glide_params::UgvParams;

use crate::config::TrackingConfig;
use crate::controller::{Arrival, ControllerState, TrackingController};

/// What the tracking node (and its actor) accepts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum TrackingMsg {
    /// The planner's latest plan.
    Plan(Plan),
    /// The vehicle's pose and measured speed (m/s).
    Pose(Pose2, f64),
    /// Control tick (every [`TrackingNode::period_us`]).
    Tick,
}

/// What the tracking node emits.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackingOut {
    /// The command for this tick (for the drive-by-wire actor and recovery).
    Command(ControlCommand),
    /// The vehicle reached the goal of the plan it followed.
    Arrival(Arrival),
}

/// The tracking controller with the latest inputs it steps on.
#[derive(Debug, Clone)]
pub struct TrackingNode {
    controller: TrackingController,
    period_us: u64,
    plan: Option<Plan>,
    pose: Option<(Pose2, f64)>,
}

/// What a [`TrackingNode`] knows between inputs: its controller's state and the latest
/// plan and pose.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct TrackingState {
    controller: ControllerState,
    plan: Option<Plan>,
    pose: Option<(Pose2, f64)>,
}

impl TrackingNode {
    /// What the node knows so far (see [`TrackingState`]); its config is the setup's.
    pub fn snapshot(&self) -> TrackingState {
        TrackingState { controller: self.controller.snapshot(), plan: self.plan.clone(), pose: self.pose }
    }

    /// Take up `state` in place of what the node knows.
    pub fn restore(&mut self, state: TrackingState) {
        self.controller.restore(state.controller);
        self.plan = state.plan;
        self.pose = state.pose;
    }

    /// A node at rest, road wheels straight, with no plan or pose yet.
    pub fn new(config: TrackingConfig, ugv: &UgvParams) -> Self {
        let period_us = period_us(config.rate_hz);
        Self { controller: TrackingController::new(config, ugv), period_us, plan: None, pose: None }
    }

    /// One input at `now_us`. `Plan` and `Pose` replace the latest ones. On `Tick`: one
    /// `Command` (always), then an `Arrival` when the controller reports one. Without a pose
    /// the controller sees a non-finite pose and brakes.
    pub fn handle(&mut self, now_us: u64, msg: TrackingMsg, emit: &mut dyn FnMut(TrackingOut)) {
        match msg {
            TrackingMsg::Plan(p) => self.plan = Some(p),
            TrackingMsg::Pose(p, v) => self.pose = Some((p, v)),
            TrackingMsg::Tick => {
                // No pose yet reads as a non-finite pose: the controller brakes.
                let (pose, speed) = self.pose.unwrap_or((Pose2::new(f64::NAN, f64::NAN, f64::NAN), f64::NAN));
                let now_s = now_us as f64 / 1e6;
                emit(TrackingOut::Command(self.controller.step(now_s, pose, speed, self.plan.as_ref())));
                if let Some(a) = self.controller.take_arrival() {
                    emit(TrackingOut::Arrival(a));
                }
            }
        }
    }

    /// The tick period from `rate_hz`: integer microseconds, rounded, at least 1.
    pub fn period_us(&self) -> u64 {
        self.period_us
    }

    /// What set the speed of the last command.
    pub fn speed_limit(&self) -> crate::controller::SpeedLimit {
        self.controller.speed_limit()
    }
}

/// `1 / rate_hz` in microseconds, rounded, at least 1 (a non-finite or non-positive rate
/// saturates instead of panicking; the config's validation rejects such rates).
fn period_us(rate_hz: f64) -> u64 {
    ((1e6 / rate_hz).round() as u64).max(1)
}
