//! The emergency brake as a pure node: it keeps the freshest LiDAR evidence and pose and
//! answers every command on its way to drive-by-wire, with the command itself or a full
//! brake. The actor shell and the lock-step simulator both drive it.
//!
//! Time is an argument (`now_us`, the vehicle's monotonic microseconds); the node reads no
//! clock. Evidence without a capture time counts from the instant it arrives.

use glide_messages::local::ControlCommand;
use glide_messages::Pose2;
use glide_params::UgvParams;

use crate::config::EmergencyBrakeConfig;
use crate::envelope::StoppingEnvelope;
use crate::evidence::{EvidenceError, ObstaclePoints};
use crate::reason::{BrakeReason, Release};
use crate::sweep::Footprint;

/// The brake pedal ratio of an emergency stop.
pub const EMERGENCY_BRAKE: f64 = 1.0;

/// What the node (and its actor) accepts.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EmergencyBrakeMsg {
    /// The LiDAR's latest observation (replaces the one before).
    Obstacles(ObstaclePoints),
    /// The vehicle's body-centre pose and measured speed (m/s, signed).
    Pose {
        /// Body-centre pose, fleet ENU.
        pose: Pose2,
        /// Measured speed, m/s.
        speed_mps: f64,
    },
    /// The arbitrated command on its way to drive-by-wire: answered at once.
    Command(ControlCommand),
}

/// What the node emits.
#[derive(Debug, Clone, PartialEq)]
pub enum EmergencyBrakeOut {
    /// The command for drive-by-wire: the one answered, or a full brake with the wheels
    /// held (one for every `Command`).
    Command(ControlCommand),
    /// Braking started (after the braking command that started it).
    Engaged(BrakeReason),
    /// Braking let go (before the first command passed again).
    Released(Release),
}

/// Why an input was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InputError {
    /// A point cloud that cannot be evidence.
    #[error("obstacle points refused: {0}")]
    Evidence(#[from] EvidenceError),
    /// A pose or speed that is not finite.
    #[error("a pose or speed that is not finite")]
    BadPose,
}

/// What the node has done since it started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct BrakeCounters {
    /// Commands answered.
    pub commands: u64,
    /// Of those, answered with a brake.
    pub braked: u64,
    /// Times braking started.
    pub engagements: u64,
    /// Inputs refused.
    pub rejected: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Braking {
    since_us: u64,
    reason: BrakeReason,
    wheel_rad: f64,
    clear_since_us: Option<u64>,
}

/// The emergency brake with the latest evidence and pose it checks commands against.
#[derive(Debug, Clone)]
pub struct EmergencyBrakeNode {
    config: EmergencyBrakeConfig,
    ugv: UgvParams,
    footprint: Footprint,
    evidence: Option<(u64, ObstaclePoints)>,
    pose: Option<(u64, Pose2, f64)>,
    braking: Option<Braking>,
    wheel_rad: f64,
    counters: BrakeCounters,
}

/// What an [`EmergencyBrakeNode`] knows between inputs: the latest evidence and pose (with
/// when they came), whether and why it brakes, the road-wheel angle it last commanded and
/// its counters (its config and the footprint are the setup's).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EmergencyBrakeState {
    evidence: Option<(u64, ObstaclePoints)>,
    pose: Option<(u64, Pose2, f64)>,
    braking: Option<Braking>,
    wheel_rad: f64,
    counters: BrakeCounters,
}

impl EmergencyBrakeNode {
    /// What the node knows so far (see [`EmergencyBrakeState`]).
    pub fn snapshot(&self) -> EmergencyBrakeState {
        EmergencyBrakeState {
            evidence: self.evidence.clone(),
            pose: self.pose,
            braking: self.braking,
            wheel_rad: self.wheel_rad,
            counters: self.counters,
        }
    }

    /// Take up `state` in place of what the node knows; its config stays its own.
    pub fn restore(&mut self, state: EmergencyBrakeState) {
        self.evidence = state.evidence;
        self.pose = state.pose;
        self.braking = state.braking;
        self.wheel_rad = state.wheel_rad;
        self.counters = state.counters;
    }

    /// A node with no evidence or pose yet: it brakes until both arrive.
    pub fn new(config: EmergencyBrakeConfig, ugv: &UgvParams) -> Self {
        Self {
            config,
            footprint: Footprint::of(ugv),
            ugv: ugv.clone(),
            evidence: None,
            pose: None,
            braking: None,
            wheel_rad: 0.0,
            counters: BrakeCounters::default(),
        }
    }

    /// One input at `now_us`. `Obstacles` and `Pose` replace the latest ones (a refused one
    /// leaves the latest in place, to age). On `Command`: one `Command` out, preceded by
    /// `Released` when braking lets go and followed by `Engaged` when it starts.
    pub fn handle(
        &mut self,
        now_us: u64,
        msg: EmergencyBrakeMsg,
        emit: &mut dyn FnMut(EmergencyBrakeOut),
    ) -> Result<(), InputError> {
        let refused = match msg {
            EmergencyBrakeMsg::Obstacles(cloud) => match cloud.validate(now_us) {
                Ok(()) => {
                    self.evidence = Some((cloud.captured_us.unwrap_or(now_us), cloud));
                    Ok(())
                }
                Err(e) => Err(e.into()),
            },
            EmergencyBrakeMsg::Pose { pose, speed_mps } => {
                if pose.x.is_finite() && pose.y.is_finite() && pose.heading_rad.is_finite() && speed_mps.is_finite() {
                    self.pose = Some((now_us, pose, speed_mps));
                    Ok(())
                } else {
                    Err(InputError::BadPose)
                }
            }
            EmergencyBrakeMsg::Command(cmd) => {
                self.answer(now_us, cmd, emit);
                Ok(())
            }
        };
        if refused.is_err() {
            self.counters.rejected += 1;
        }
        refused
    }

    /// True while braking.
    pub fn braking(&self) -> bool {
        self.braking.is_some()
    }

    /// What the node has done since it started.
    pub fn counters(&self) -> BrakeCounters {
        self.counters
    }

    fn answer(&mut self, now_us: u64, cmd: ControlCommand, emit: &mut dyn FnMut(EmergencyBrakeOut)) {
        self.counters.commands += 1;
        if !self.config.enabled {
            emit(EmergencyBrakeOut::Command(cmd));
            return;
        }
        match self.braking {
            None => match self.hazard(now_us, &cmd) {
                None => self.pass(cmd, emit),
                Some(reason) => {
                    let b = Braking { since_us: now_us, reason, wheel_rad: self.wheel_rad, clear_since_us: None };
                    self.braking = Some(b);
                    self.counters.engagements += 1;
                    self.brake(&cmd, b.wheel_rad, emit);
                    emit(EmergencyBrakeOut::Engaged(reason));
                }
            },
            Some(mut b) => {
                let clear = self.hazard(now_us, &cmd).is_none();
                b.clear_since_us = if clear { b.clear_since_us.or(Some(now_us)) } else { None };
                let held = b.clear_since_us.is_none_or(|t| now_us - t < self.config.clear_hold_us());
                if held {
                    self.braking = Some(b);
                    self.brake(&cmd, b.wheel_rad, emit);
                } else {
                    self.braking = None;
                    let braked_s = (now_us - b.since_us) as f64 * 1e-6;
                    emit(EmergencyBrakeOut::Released(Release { reason: b.reason, braked_s }));
                    self.pass(cmd, emit);
                }
            }
        }
    }

    fn pass(&mut self, cmd: ControlCommand, emit: &mut dyn FnMut(EmergencyBrakeOut)) {
        self.wheel_rad = cmd.road_wheel_angle_rad;
        emit(EmergencyBrakeOut::Command(cmd));
    }

    fn brake(&mut self, cmd: &ControlCommand, wheel_rad: f64, emit: &mut dyn FnMut(EmergencyBrakeOut)) {
        self.counters.braked += 1;
        let stamp_us = cmd.stamp_us;
        emit(EmergencyBrakeOut::Command(ControlCommand {
            stamp_us,
            target_speed_mps: 0.0,
            road_wheel_angle_rad: wheel_rad,
            brake: EMERGENCY_BRAKE,
        }));
    }

    /// Why `cmd` must not pass at `now_us`, if it must not: a command that is not finite,
    /// stale evidence or pose, or an obstacle inside its stopping envelope.
    fn hazard(&self, now_us: u64, cmd: &ControlCommand) -> Option<BrakeReason> {
        if !cmd.is_finite() {
            return Some(BrakeReason::BadCommand);
        }
        let max_age = self.config.max_evidence_age_us();
        let age_s = |at: u64| now_us.saturating_sub(at) as f64 * 1e-6;
        let Some((_, pose, speed)) = self.pose.filter(|p| now_us.saturating_sub(p.0) <= max_age) else {
            return Some(BrakeReason::NoPose { age_s: self.pose.map(|p| age_s(p.0)) });
        };
        let Some((_, cloud)) = self.evidence.as_ref().filter(|e| now_us.saturating_sub(e.0) <= max_age) else {
            return Some(BrakeReason::NoEvidence { age_s: self.evidence.as_ref().map(|e| age_s(e.0)) });
        };
        let envelope = StoppingEnvelope::new(&self.config, &self.ugv, pose, speed, cmd);
        envelope.first_contact(&self.footprint, &cloud.points, cloud.extent_m).map(|c| BrakeReason::Obstacle {
            point: c.point,
            distance_m: c.distance_m,
            reach_m: c.motion.reach_m,
            speed_mps: c.motion.speed_mps,
            measured_mps: speed,
            direction: c.motion.direction,
        })
    }
}
