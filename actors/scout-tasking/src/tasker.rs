//! Emitting `ScoutTask`s at the configured rate.

use glide_messages::grid::{CellState, GridView};
use glide_messages::local::{Plan, PlanStatus};
use glide_messages::wire::{Meta, ScoutTask};
use glide_messages::{Point2, Pose2, VehicleId};

use crate::config::ScoutTaskingConfig;
use crate::path::{self, lead_point};

/// What the tasker needs to know at one step.
#[derive(Debug, Clone, Copy)]
pub struct ScoutInputs<'a> {
    /// The ground vehicle's pose.
    pub vehicle: Pose2,
    /// Its speed, m/s (adaptive lead only).
    pub speed_mps: f64,
    /// Its current plan, if any.
    pub plan: Option<&'a Plan>,
    /// Where the scout heads past the plan's end (see [`extension_target`]).
    pub beyond: Option<Point2>,
    /// The occupancy window (adaptive lead only: how much of the path ahead is unknown).
    pub grid: Option<GridView<'a>>,
}

/// The point past the plan's end toward which the scout continues: the victim itself when
/// the plan ends at a proxy goal on the window boundary, the next victim in the order when
/// the plan reaches its victim, and the first victim when there is no usable plan.
pub fn extension_target(
    plan: Option<&Plan>,
    first_victim: Option<Point2>,
    next_victim: Option<Point2>,
) -> Option<Point2> {
    match plan.map(|p| p.status) {
        Some(PlanStatus::ReachesGoal) => next_victim.or(first_victim),
        _ => first_victim,
    }
}

/// Makes `ScoutTask`s for one scout, numbered in this vehicle's boot.
#[derive(Debug, Clone)]
pub struct ScoutTasker {
    config: ScoutTaskingConfig,
    source: VehicleId,
    boot_epoch: u64,
    scout: VehicleId,
    next_seq: u64,
    next_due_s: Option<f64>,
}

/// What a [`ScoutTasker`] counts between tasks: the next task number and when the next task
/// is due (the rest is its config and the vehicle ids).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TaskerState {
    next_seq: u64,
    next_due_s: Option<f64>,
}

impl ScoutTasker {
    /// A tasker on vehicle `source` (boot `boot_epoch`) sending tasks to `scout`.
    pub fn new(config: ScoutTaskingConfig, source: VehicleId, boot_epoch: u64, scout: VehicleId) -> Self {
        Self { config, source, boot_epoch, scout, next_seq: 0, next_due_s: None }
    }

    /// The next task number and when the next task is due.
    pub fn snapshot(&self) -> TaskerState {
        TaskerState { next_seq: self.next_seq, next_due_s: self.next_due_s }
    }

    /// Take up `state` in place of the tasker's counters.
    pub fn restore(&mut self, state: TaskerState) {
        self.next_seq = state.next_seq;
        self.next_due_s = state.next_due_s;
    }

    /// The lead offset for these inputs: the fixed `lead_offset_m`, or the adaptive one.
    pub fn lead_offset_m(&self, inputs: &ScoutInputs<'_>) -> f64 {
        let base = self.config.lead_offset_m;
        let a = &self.config.adaptive;
        if !a.enabled {
            return base;
        }
        let speed = if inputs.speed_mps.is_finite() { inputs.speed_mps.abs() } else { 0.0 };
        let known = known_fraction_ahead(inputs, base);
        (base + a.speed_gain_s * speed + a.known_gain_m * known).clamp(a.min_m, a.max_m)
    }

    /// Where the scout should look now, if anywhere.
    pub fn target(&self, inputs: &ScoutInputs<'_>) -> Option<Point2> {
        let poses = inputs.plan.map_or(&[][..], |p| &p.poses[..]);
        lead_point(poses, inputs.vehicle.position(), self.lead_offset_m(inputs), inputs.beyond).map(|l| l.target)
    }

    /// The task due at `now_s` (seconds; the stamp is `now_s` in microseconds), or `None`
    /// when the last one was sent less than `1 / rate_hz` ago, there is no target, or
    /// `now_s` is not finite. The first call with a target sends at once; after a gap the
    /// next task is one period after the one sent, never a burst.
    pub fn due(&mut self, now_s: f64, inputs: &ScoutInputs<'_>) -> Option<ScoutTask> {
        if !now_s.is_finite() || self.next_due_s.is_some_and(|t| now_s < t) {
            return None;
        }
        let target = self.target(inputs)?;
        self.next_due_s = Some(now_s + 1.0 / self.config.rate_hz);
        let seq = self.next_seq;
        self.next_seq += 1;
        let stamp_us = if now_s > 0.0 { (now_s * 1e6).round() as u64 } else { 0 };
        Some(ScoutTask {
            meta: Meta { source: self.source, boot_epoch: self.boot_epoch, seq, stamp_us },
            scout: self.scout,
            target,
            altitude_m: self.config.altitude_m as f32,
            lead_offset_m: self.lead_offset_m(inputs) as f32,
        })
    }
}

/// Share of observed (free or occupied) cells along the next `ahead_m` of the plan, sampled
/// every half cell; 0 with no grid or no plan.
fn known_fraction_ahead(inputs: &ScoutInputs<'_>, ahead_m: f64) -> f64 {
    let (Some(grid), Some(plan)) = (inputs.grid, inputs.plan) else { return 0.0 };
    let Some(proj) = path::project(&plan.poses, inputs.vehicle.position()) else { return 0.0 };
    let step = (grid.geometry.resolution_m * 0.5).max(0.05);
    let samples = (ahead_m / step).ceil().max(1.0) as usize;
    let known = (0..samples)
        .filter_map(|k| path::point_at(&plan.poses, proj.arc_m + k as f64 * step))
        .filter(|p| grid.state_at(*p) != CellState::Unknown)
        .count();
    known as f64 / samples as f64
}
