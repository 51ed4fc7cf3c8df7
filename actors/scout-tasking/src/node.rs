//! The scout-tasking actor's input handling as a pure node: it keeps the latest plan, pose
//! and order, and on each `Tick` asks the tasker whether a task is due. The actor shell and
//! the lock-step simulator both drive it, so the per-message logic is the same in both.
//!
//! Time is an argument (`now_us`, the vehicle's monotonic microseconds); the node reads no
//! clock and holds no link: a due task comes out as the wire message for the caller to send.

use glide_messages::local::Plan;
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};

use crate::config::ScoutTaskingConfig;
use crate::tasker::{extension_target, ScoutInputs, ScoutTasker, TaskerState};

/// What the scout-tasking node (and its actor) accepts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum ScoutTaskingMsg {
    /// The planner's latest plan.
    Plan(Plan),
    /// The vehicle's pose and speed (m/s).
    Pose(Pose2, f64),
    /// The first and second victims of the current order.
    Order(Option<Point2>, Option<Point2>),
    /// Time to check whether a task is due (every [`ScoutTaskingNode::period_us`], 4x the
    /// task rate so the core's rate decides).
    Tick,
}

/// The scout tasker with the latest inputs it tasks from.
#[derive(Debug, Clone)]
pub struct ScoutTaskingNode {
    tasker: ScoutTasker,
    period_us: u64,
    plan: Option<Plan>,
    pose: Option<(Pose2, f64)>,
    order: (Option<Point2>, Option<Point2>),
}

/// What a [`ScoutTaskingNode`] knows between inputs: its tasker's counters and the latest
/// plan, pose and order.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ScoutTaskingState {
    tasker: TaskerState,
    plan: Option<Plan>,
    pose: Option<(Pose2, f64)>,
    order: (Option<Point2>, Option<Point2>),
}

impl ScoutTaskingNode {
    /// A node on vehicle `me` (boot `boot_epoch`) tasking `scout`, with no inputs yet.
    pub fn new(config: ScoutTaskingConfig, me: VehicleId, boot_epoch: u64, scout: VehicleId) -> Self {
        let period_us = ((0.25e6 / config.rate_hz).round() as u64).max(1);
        let tasker = ScoutTasker::new(config, me, boot_epoch, scout);
        Self { tasker, period_us, plan: None, pose: None, order: (None, None) }
    }

    /// What the node knows so far (see [`ScoutTaskingState`]); its config is the setup's.
    pub fn snapshot(&self) -> ScoutTaskingState {
        ScoutTaskingState {
            tasker: self.tasker.snapshot(),
            plan: self.plan.clone(),
            pose: self.pose,
            order: self.order,
        }
    }

    /// Take up `state` in place of what the node knows.
    pub fn restore(&mut self, state: ScoutTaskingState) {
        self.tasker.restore(state.tasker);
        self.plan = state.plan;
        self.pose = state.pose;
        self.order = state.order;
    }

    /// One input at `now_us`. `Plan`, `Pose` and `Order` replace the latest ones. On `Tick`
    /// with a pose known: the task when one is due (the tasker's rule), as the wire message
    /// to send; nothing without a pose.
    pub fn handle(&mut self, now_us: u64, msg: ScoutTaskingMsg, emit: &mut dyn FnMut(WireMessage)) {
        match msg {
            ScoutTaskingMsg::Plan(p) => self.plan = Some(p),
            ScoutTaskingMsg::Pose(p, v) => self.pose = Some((p, v)),
            ScoutTaskingMsg::Order(a, b) => self.order = (a, b),
            ScoutTaskingMsg::Tick => {
                let Some((vehicle, speed_mps)) = self.pose else { return };
                let plan = self.plan.as_ref();
                let beyond = extension_target(plan, self.order.0, self.order.1);
                let inputs = ScoutInputs { vehicle, speed_mps, plan, beyond, grid: None };
                let now_s = now_us as f64 / 1e6;
                if let Some(task) = self.tasker.due(now_s, &inputs) {
                    emit(WireMessage::ScoutTask(task));
                }
            }
        }
    }

    /// The shell's tick period: `0.25 / rate_hz` seconds (4x the task rate so the core's
    /// rate decides), integer microseconds, rounded, at least 1.
    pub fn period_us(&self) -> u64 {
        self.period_us
    }
}
