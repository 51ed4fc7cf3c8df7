//! The immobilisation and no-path watchdog and the local recovery it drives.

use std::collections::VecDeque;

use glide_messages::local::{ControlCommand, PlanStatus};
use glide_messages::wire::{Meta, RecoveryReason, RecoveryRequest};
use glide_messages::{Point2, Pose2, VehicleId, WireMessage};
use glide_params::UgvParams;

use crate::blocking::BlockingArea;
use crate::config::RecoveryConfig;

/// Where the recovery stands.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum RecoveryPhase {
    /// Watching progress; the tracking controller drives.
    Monitoring,
    /// Immobilised: standing still until `until_s`.
    Stopping {
        /// When backing off starts.
        until_s: f64,
    },
    /// Reversing straight back from `from` until far enough or `until_s`.
    BackingOff {
        /// Where backing off started.
        from: Point2,
        /// When it ends at the latest.
        until_s: f64,
    },
}

/// What one step asks for. While `command` is `Some`, it replaces the tracking
/// controller's command (recovery owns the vehicle).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct RecoveryStep {
    /// A `RecoveryRequest` for the fleet: once per immobilisation or no-path episode.
    pub request: Option<WireMessage>,
    /// The command to send instead of the tracking controller's.
    pub command: Option<ControlCommand>,
    /// Cells to mark occupied: reported once, when immobilisation is detected (never for a
    /// no-path episode: nothing blocks the bumper, the map already holds what stops the plan).
    pub blocked: Option<BlockingArea>,
    /// Ask the planner for a new plan: once, when the local recovery is done.
    pub replan: bool,
}

/// The back-off the current recovery runs.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct BackOff {
    distance_m: f64,
    timeout_s: f64,
    /// Reverse (true) or forward, straight.
    reverse: bool,
}

/// A no-path episode: from its first recovery until the vehicle has driven
/// `rearm_progress_m` under tracking.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct NoPathEpisode {
    attempts: u32,
    driven_m: f64,
}

/// Watches commanded motion against progress, and the planner's `NoPath` against a standing
/// vehicle, and runs the local recovery.
#[derive(Debug, Clone)]
pub struct RecoveryWatchdog {
    config: RecoveryConfig,
    ugv: UgvParams,
    source: VehicleId,
    boot_epoch: u64,
    next_seq: u64,
    phase: RecoveryPhase,
    /// (time, position) while motion was commanded, oldest first.
    history: VecDeque<(f64, Point2)>,
    /// Distance driven under tracking since the last request; `None` = armed (no request
    /// outstanding). Backing off does not count: it must not re-arm by itself.
    driven_since_request_m: Option<f64>,
    reversing: bool,
    back_off: BackOff,
    /// The latest plan said `NoPath`.
    no_path: bool,
    /// When and where the current stationary `NoPath` stretch began.
    no_path_since: Option<(f64, Point2)>,
    /// `None` = armed: the next no-path recovery sends a request.
    no_path_episode: Option<NoPathEpisode>,
    /// Free straight travel (forward, reverse) the shell last reported, metres.
    clearance_m: (f64, f64),
}

/// What a [`RecoveryWatchdog`] carries between steps: its phase, the motion history, the
/// episode bookkeeping and the request counter (its config and the vehicle ids are the
/// setup's).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WatchdogState {
    next_seq: u64,
    phase: RecoveryPhase,
    history: VecDeque<(f64, Point2)>,
    driven_since_request_m: Option<f64>,
    reversing: bool,
    back_off: BackOff,
    no_path: bool,
    no_path_since: Option<(f64, Point2)>,
    no_path_episode: Option<NoPathEpisode>,
    clearance_m: (f64, f64),
}

impl RecoveryWatchdog {
    /// What the watchdog carries between steps (see [`WatchdogState`]).
    pub fn snapshot(&self) -> WatchdogState {
        WatchdogState {
            next_seq: self.next_seq,
            phase: self.phase,
            history: self.history.clone(),
            driven_since_request_m: self.driven_since_request_m,
            reversing: self.reversing,
            back_off: self.back_off,
            no_path: self.no_path,
            no_path_since: self.no_path_since,
            no_path_episode: self.no_path_episode,
            clearance_m: self.clearance_m,
        }
    }

    /// Take up `state` in place of what the watchdog carries; its config stays its own.
    pub fn restore(&mut self, state: WatchdogState) {
        self.next_seq = state.next_seq;
        self.phase = state.phase;
        self.history = state.history;
        self.driven_since_request_m = state.driven_since_request_m;
        self.reversing = state.reversing;
        self.back_off = state.back_off;
        self.no_path = state.no_path;
        self.no_path_since = state.no_path_since;
        self.no_path_episode = state.no_path_episode;
        self.clearance_m = state.clearance_m;
    }

    /// A watchdog on vehicle `source` in boot `boot_epoch` (for the request's `Meta`).
    pub fn new(config: RecoveryConfig, ugv: &UgvParams, source: VehicleId, boot_epoch: u64) -> Self {
        Self {
            config,
            ugv: ugv.clone(),
            source,
            boot_epoch,
            next_seq: 0,
            phase: RecoveryPhase::Monitoring,
            history: VecDeque::new(),
            driven_since_request_m: None,
            reversing: false,
            back_off: BackOff { distance_m: 0.0, timeout_s: 0.0, reverse: true },
            no_path: false,
            no_path_since: None,
            no_path_episode: None,
            clearance_m: (f64::INFINITY, f64::INFINITY),
        }
    }

    /// How far the vehicle can drive straight from where it stands before its footprint
    /// meets a known obstacle, forward and in reverse, metres (from the shell's map; not
    /// reported: unlimited). Backing off ends once the clearance in its direction is at most
    /// `min_back_off_clearance_m`: recovery never reverses into what the map knows is there.
    /// Holds until replaced or the recovery ends; NaN counts as no room.
    pub fn set_clearance(&mut self, ahead_m: f64, behind_m: f64) {
        let room = |m: f64| if m.is_nan() { 0.0 } else { m };
        self.clearance_m = (room(ahead_m), room(behind_m));
    }

    /// The clearance in the current back-off's direction has run out.
    fn no_room(&self) -> bool {
        let room = if self.back_off.reverse { self.clearance_m.1 } else { self.clearance_m.0 };
        room <= self.config.min_back_off_clearance_m
    }

    /// The status of the plan the tracking controller now follows (`Idle` when it has none):
    /// `NoPath` arms the no-path trigger, anything else disarms it.
    pub fn plan_status(&mut self, status: PlanStatus) {
        self.no_path = status == PlanStatus::NoPath;
        if !self.no_path {
            self.no_path_since = None;
        }
    }

    /// No-path recoveries in the current episode (0 outside one).
    pub fn no_path_attempts(&self) -> u32 {
        self.no_path_episode.map_or(0, |e| e.attempts)
    }

    /// The current phase.
    pub fn phase(&self) -> RecoveryPhase {
        self.phase
    }

    /// True while recovery owns the vehicle.
    pub fn recovering(&self) -> bool {
        self.phase != RecoveryPhase::Monitoring
    }

    /// One step at `now_s` (seconds; the request's stamp is it in microseconds) with the
    /// measured `pose` and the command the tracking controller made this step.
    ///
    /// Immobilised (motion commanded, no progress): request, stop, report the blocking area,
    /// back off `back_off_distance_m`, replan. No path (see [`Self::plan_status`]) for
    /// `no_path_s` while standing: request (once per episode), stop, back off
    /// `no_path_back_off_m` straight in reverse, replan; at most `max_no_path_attempts`
    /// times per episode. Backing off needs `UgvParams::max_reverse_speed_mps > 0`.
    ///
    /// A non-finite time or pose detects nothing; during a recovery it commands a stop.
    pub fn step(&mut self, now_s: f64, pose: Pose2, commanded: &ControlCommand) -> RecoveryStep {
        let here = pose.position();
        if !now_s.is_finite() || !pose.is_finite() {
            self.history.clear();
            self.no_path_since = None;
            let command = self.recovering().then(|| ControlCommand::stop(stamp_us(now_s), self.config.stop_brake));
            return RecoveryStep { command, ..Default::default() };
        }
        match self.phase {
            RecoveryPhase::Monitoring => self.monitor(now_s, pose, commanded),
            RecoveryPhase::Stopping { until_s } => {
                if now_s < until_s {
                    return self.stop_step(now_s);
                }
                let reverse = self.config.back_off_speed_mps.min(self.ugv.max_reverse_speed_mps);
                if self.back_off.distance_m > 0.0 && reverse > 0.0 && !self.no_room() {
                    self.phase = RecoveryPhase::BackingOff { from: here, until_s: now_s + self.back_off.timeout_s };
                    self.back_off_step(now_s, reverse)
                } else {
                    self.finish(now_s)
                }
            }
            RecoveryPhase::BackingOff { from, until_s } => {
                if here.distance(from) >= self.back_off.distance_m || now_s >= until_s || self.no_room() {
                    self.finish(now_s)
                } else {
                    let reverse = self.config.back_off_speed_mps.min(self.ugv.max_reverse_speed_mps);
                    self.back_off_step(now_s, reverse)
                }
            }
        }
    }

    fn monitor(&mut self, now_s: f64, pose: Pose2, commanded: &ControlCommand) -> RecoveryStep {
        let here = pose.position();
        let moving = commanded.target_speed_mps.abs() >= self.config.min_commanded_speed_mps
            && commanded.brake <= 0.0
            && commanded.is_finite();
        if !moving {
            self.history.clear();
            return self.watch_no_path(now_s, pose);
        }
        self.no_path_since = None;
        self.reversing = commanded.target_speed_mps < 0.0;
        if self.history.back().is_some_and(|&(t, _)| now_s < t) {
            self.history.clear();
        }
        if let Some(&(_, last)) = self.history.back() {
            let step_m = last.distance(here);
            if let Some(driven) = self.driven_since_request_m.as_mut() {
                *driven += step_m;
                if *driven >= self.config.rearm_progress_m {
                    self.driven_since_request_m = None;
                }
            }
            if let Some(episode) = self.no_path_episode.as_mut() {
                episode.driven_m += step_m;
                if episode.driven_m >= self.config.rearm_progress_m {
                    self.no_path_episode = None;
                }
            }
        }
        self.history.push_back((now_s, here));
        // Keep exactly one sample at or before the window's start.
        let start = now_s - self.config.progress_window_s;
        while self.history.len() >= 2 && self.history[1].0 <= start {
            self.history.pop_front();
        }
        let &(t0, p0) = self.history.front().expect("just pushed");
        if t0 > start || p0.distance(here) >= self.config.min_progress_m {
            return RecoveryStep::default();
        }
        self.immobilised(now_s, pose)
    }

    /// No motion commanded: run the no-path clock while the plan says `NoPath` and the
    /// vehicle stands (nearly) still.
    fn watch_no_path(&mut self, now_s: f64, pose: Pose2) -> RecoveryStep {
        let here = pose.position();
        if !self.no_path || self.no_path_attempts() >= self.config.max_no_path_attempts {
            self.no_path_since = None;
            return RecoveryStep::default();
        }
        let (since, at) = *self.no_path_since.get_or_insert((now_s, here));
        if now_s < since || here.distance(at) > self.config.no_path_stationary_m {
            self.no_path_since = Some((now_s, here));
            return RecoveryStep::default();
        }
        if now_s - since < self.config.no_path_s {
            return RecoveryStep::default();
        }
        self.no_path_since = None;
        let episode = self.no_path_episode.get_or_insert(NoPathEpisode { attempts: 0, driven_m: 0.0 });
        episode.attempts += 1;
        let request = (episode.attempts == 1).then(|| self.request(now_s, pose, RecoveryReason::NoPath));
        self.back_off = BackOff {
            distance_m: self.config.no_path_back_off_m,
            timeout_s: self.config.no_path_back_off_timeout_s,
            reverse: true,
        };
        self.phase = RecoveryPhase::Stopping { until_s: now_s + self.config.stop_hold_s };
        RecoveryStep { request, ..self.stop_step(now_s) }
    }

    fn request(&mut self, now_s: f64, pose: Pose2, reason: RecoveryReason) -> WireMessage {
        let seq = self.next_seq;
        self.next_seq += 1;
        WireMessage::RecoveryRequest(RecoveryRequest {
            meta: Meta { source: self.source, boot_epoch: self.boot_epoch, seq, stamp_us: stamp_us(now_s) },
            reason,
            pose,
        })
    }

    fn immobilised(&mut self, now_s: f64, pose: Pose2) -> RecoveryStep {
        self.history.clear();
        self.no_path_since = None;
        let request = self.driven_since_request_m.is_none().then(|| {
            self.driven_since_request_m = Some(0.0);
            self.request(now_s, pose, RecoveryReason::Immobilised)
        });
        // Straight back, and away from what blocked us: forward when we were reversing.
        self.back_off = BackOff {
            distance_m: self.config.back_off_distance_m,
            timeout_s: self.config.back_off_timeout_s,
            reverse: !self.reversing,
        };
        let c = &self.config;
        let half_width = 0.5 * self.ugv.width_m + c.blocking_margin_m;
        let blocked = if self.reversing {
            let rear = c.front_of_pose_m - self.ugv.length_m;
            BlockingArea::ahead_of(pose, rear, rear - c.blocking_depth_m, half_width)
        } else {
            BlockingArea::ahead_of(pose, c.front_of_pose_m, c.front_of_pose_m + c.blocking_depth_m, half_width)
        };
        self.phase = RecoveryPhase::Stopping { until_s: now_s + c.stop_hold_s };
        RecoveryStep { request, blocked: Some(blocked), ..self.stop_step(now_s) }
    }

    fn stop_step(&self, now_s: f64) -> RecoveryStep {
        RecoveryStep {
            command: Some(ControlCommand::stop(stamp_us(now_s), self.config.stop_brake)),
            ..Default::default()
        }
    }

    fn back_off_step(&self, now_s: f64, reverse_mps: f64) -> RecoveryStep {
        let speed = if self.back_off.reverse { -reverse_mps } else { reverse_mps.min(self.ugv.max_speed_mps) };
        let command = ControlCommand {
            stamp_us: stamp_us(now_s),
            target_speed_mps: speed,
            road_wheel_angle_rad: 0.0,
            brake: 0.0,
        };
        RecoveryStep { command: Some(command), ..Default::default() }
    }

    fn finish(&mut self, now_s: f64) -> RecoveryStep {
        self.phase = RecoveryPhase::Monitoring;
        self.history.clear();
        self.no_path_since = None;
        self.clearance_m = (f64::INFINITY, f64::INFINITY);
        RecoveryStep { replan: true, ..self.stop_step(now_s) }
    }
}

/// Seconds to microseconds, saturating (negative → 0).
fn stamp_us(now_s: f64) -> u64 {
    if now_s > 0.0 {
        (now_s * 1e6).round() as u64
    } else {
        0
    }
}
