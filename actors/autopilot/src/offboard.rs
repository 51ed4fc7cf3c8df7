//! Offboard control of the terrain scout, as a pure state machine.
//!
//! PX4 accepts offboard mode only while setpoints already stream, and leaves it when they
//! stop for COM_OF_LOSS_T. So: once telemetry and a fresh [`ScoutTask`] are there, stream
//! position setpoints for `pre_stream_s`, ask for offboard mode, then (with `auto_arm`) arm;
//! resend unconfirmed commands every `command_retry_s`. If the pilot leaves offboard or
//! disarms, we never ask again (the pilot has the vehicle); setpoints keep streaming, frozen.
//!
//! The setpoint is a carrot: it starts at the vehicle and moves toward the (geofenced,
//! altitude-clamped) task target at no more than `max_speed_mps` horizontally and
//! `max_vertical_speed_mps` vertically, so PX4 is never asked for a jump. A task older than
//! `stale_task_timeout_s` freezes the carrot: the scout holds position.
//!
//! Frames: the carrot lives in fleet ENU. PX4 wants its own local NED, so
//! `local_ned = enu_to_ned(carrot − origin)` with `origin` PX4's local origin in fleet ENU
//! (GPS_GLOBAL_ORIGIN through the datum, or pairing GLOBAL_POSITION_INT with
//! LOCAL_POSITION_NED). Altitudes are above PX4's local origin, the take-off point, which is
//! taken as ground level.

use glide_messages::wire::ScoutTask;
use glide_messages::{Area, Point2};
use nalgebra::Vector3;

use crate::config::OffboardConfig;
use crate::frames::enu_to_ned;

/// Horizontal transit starts this close below `min_altitude_m`.
pub const AIRBORNE_MARGIN_M: f64 = 0.5;

/// What the autopilot's heartbeat says about the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VehicleStatus {
    /// MAV_MODE_FLAG_SAFETY_ARMED.
    pub armed: bool,
    /// PX4 main mode is OFFBOARD.
    pub offboard: bool,
}

/// Where the sequence is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OffboardPhase {
    /// Needs telemetry, PX4's local origin, a heartbeat and a fresh task.
    Waiting,
    /// Streaming setpoints before asking for the mode.
    PreStream {
        /// Streaming since (companion µs).
        since_us: u64,
    },
    /// Asked for offboard mode, not confirmed yet.
    RequestingOffboard,
    /// In offboard, not armed yet.
    RequestingArm,
    /// Flying our setpoints.
    Active,
    /// The pilot left offboard or disarmed: we no longer command modes.
    Released,
}

/// A command the shell sends as COMMAND_LONG.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OffboardCommand {
    /// MAV_CMD_DO_SET_MODE to PX4 OFFBOARD.
    SetOffboardMode,
    /// MAV_CMD_COMPONENT_ARM_DISARM, arm.
    Arm,
}

/// The inputs of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffboardInputs {
    /// Companion monotonic µs.
    pub now_us: u64,
    /// The vehicle's fleet-ENU position, if known now.
    pub vehicle_enu_m: Option<Vector3<f64>>,
    /// PX4's local origin in fleet ENU, if known.
    pub local_origin_enu_m: Option<Vector3<f64>>,
    /// From the newest heartbeat, if any.
    pub status: Option<VehicleStatus>,
}

/// What to send this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OffboardOutput {
    /// Position setpoint in PX4 local NED, metres.
    pub setpoint_local_ned_m: Option<Vector3<f64>>,
    /// A mode or arm command to send now.
    pub command: Option<OffboardCommand>,
    /// The task is stale (or absent while engaged): holding.
    pub holding: bool,
}

/// The scout's offboard controller.
#[derive(Debug, Clone)]
pub struct OffboardController {
    cfg: OffboardConfig,
    fence: Option<Area>,
    phase: OffboardPhase,
    carrot_enu_m: Option<Vector3<f64>>,
    task: Option<(ScoutTask, u64)>,
    last_tick_us: Option<u64>,
    last_command_us: Option<u64>,
}

impl OffboardController {
    /// A controller with `cfg`'s limits.
    pub fn new(cfg: OffboardConfig) -> Self {
        let fence = cfg.geofence();
        Self {
            cfg,
            fence,
            phase: OffboardPhase::Waiting,
            carrot_enu_m: None,
            task: None,
            last_tick_us: None,
            last_command_us: None,
        }
    }

    /// Where the sequence is.
    pub fn phase(&self) -> OffboardPhase {
        self.phase
    }

    /// The carrot (commanded position) in fleet ENU.
    pub fn carrot_enu_m(&self) -> Option<Vector3<f64>> {
        self.carrot_enu_m
    }

    /// A new task for this scout, received at `now_us`.
    pub fn set_task(&mut self, task: ScoutTask, now_us: u64) {
        self.task = Some((task, now_us));
    }

    fn fresh_task(&self, now_us: u64) -> Option<&ScoutTask> {
        let (task, at) = self.task.as_ref()?;
        let age_s = now_us.saturating_sub(*at) as f64 * 1e-6;
        (age_s <= self.cfg.stale_task_timeout_s).then_some(task)
    }

    /// The clamped target of `task` in fleet ENU, given PX4's origin.
    pub fn target_enu_m(&self, task: &ScoutTask, origin_enu_m: Vector3<f64>) -> Vector3<f64> {
        let xy = match &self.fence {
            Some(f) => f.clamp(task.target),
            None => task.target,
        };
        let asked = f64::from(task.altitude_m);
        let asked = if asked.is_finite() && asked > 0.0 { asked } else { self.cfg.altitude_m };
        let alt = asked.clamp(self.cfg.min_altitude_m, self.cfg.max_altitude_m);
        Vector3::new(xy.x, xy.y, origin_enu_m.z + alt)
    }

    fn command_due(&mut self, now_us: u64) -> bool {
        let due =
            self.last_command_us.is_none_or(|t| now_us.saturating_sub(t) as f64 * 1e-6 >= self.cfg.command_retry_s);
        if due {
            self.last_command_us = Some(now_us);
        }
        due
    }

    /// One step: advance the sequence and the carrot, say what to send.
    pub fn tick(&mut self, inp: OffboardInputs) -> OffboardOutput {
        let now = inp.now_us;
        // Steps are bounded so a stalled loop does not turn into a jump.
        let dt_s = self.last_tick_us.map_or(0.0, |t| (now.saturating_sub(t) as f64 * 1e-6).min(0.5));
        self.last_tick_us = Some(now);
        let mut out = OffboardOutput::default();
        if !self.cfg.enabled {
            return out;
        }
        let Some(origin) = inp.local_origin_enu_m else { return out };
        let task = self.fresh_task(now).copied();
        if self.phase == OffboardPhase::Waiting {
            match (inp.vehicle_enu_m, inp.status, task) {
                (Some(v), Some(_), Some(_)) => {
                    self.carrot_enu_m = Some(v);
                    self.phase = OffboardPhase::PreStream { since_us: now };
                }
                _ => return out,
            }
        }
        let Some(carrot) = self.carrot_enu_m else { return out };
        let flying_ours = !matches!(self.phase, OffboardPhase::Released);
        let carrot = match task {
            Some(task) if flying_ours => self.advance(carrot, self.target_enu_m(&task, origin), origin.z, dt_s),
            _ => {
                out.holding = true;
                carrot
            }
        };
        self.carrot_enu_m = Some(carrot);
        out.setpoint_local_ned_m = Some(enu_to_ned(carrot - origin));
        let status = inp.status.unwrap_or_default();
        match self.phase {
            OffboardPhase::Waiting | OffboardPhase::Released => {}
            OffboardPhase::PreStream { since_us } => {
                if now.saturating_sub(since_us) as f64 * 1e-6 >= self.cfg.pre_stream_s {
                    self.phase = OffboardPhase::RequestingOffboard;
                    self.last_command_us = None;
                }
            }
            OffboardPhase::RequestingOffboard => {}
            OffboardPhase::RequestingArm => {
                if !status.offboard {
                    self.phase = OffboardPhase::Released;
                }
            }
            OffboardPhase::Active => {
                if !status.offboard || !status.armed {
                    self.phase = OffboardPhase::Released;
                }
            }
        }
        if self.phase == OffboardPhase::RequestingOffboard && status.offboard {
            self.phase = OffboardPhase::RequestingArm;
            self.last_command_us = None;
        }
        if self.phase == OffboardPhase::RequestingArm && status.armed {
            self.phase = OffboardPhase::Active;
        }
        let phase = self.phase;
        out.command = match phase {
            OffboardPhase::RequestingOffboard if self.command_due(now) => Some(OffboardCommand::SetOffboardMode),
            OffboardPhase::RequestingArm if self.cfg.auto_arm && self.command_due(now) => Some(OffboardCommand::Arm),
            _ => None,
        };
        out
    }

    fn advance(&self, carrot: Vector3<f64>, target: Vector3<f64>, ground_z: f64, dt_s: f64) -> Vector3<f64> {
        let d = Point2::new(target.x - carrot.x, target.y - carrot.y);
        let dist = (d.x * d.x + d.y * d.y).sqrt();
        // Take off before transit: no horizontal motion below the lowest allowed altitude.
        let airborne = carrot.z - ground_z >= self.cfg.min_altitude_m - AIRBORNE_MARGIN_M;
        let step = if airborne { self.cfg.max_speed_mps * dt_s } else { 0.0 };
        let (x, y) = if dist <= step {
            (target.x, target.y)
        } else {
            (carrot.x + d.x / dist * step, carrot.y + d.y / dist * step)
        };
        let dz = (target.z - carrot.z)
            .clamp(-self.cfg.max_vertical_speed_mps * dt_s, self.cfg.max_vertical_speed_mps * dt_s);
        Vector3::new(x, y, carrot.z + dz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_messages::{Meta, VehicleId};

    fn task(x: f64, y: f64, alt: f32) -> ScoutTask {
        ScoutTask {
            meta: Meta { source: VehicleId(1), boot_epoch: 0, seq: 0, stamp_us: 0 },
            scout: VehicleId(3),
            target: Point2::new(x, y),
            altitude_m: alt,
            lead_offset_m: 15.0,
        }
    }

    fn cfg() -> OffboardConfig {
        OffboardConfig {
            enabled: true,
            auto_arm: true,
            geofence_enu_m: vec![[-50.0, -50.0], [50.0, -50.0], [50.0, 50.0], [-50.0, 50.0]],
            ..Default::default()
        }
    }

    fn inputs(now_us: u64, status: VehicleStatus) -> OffboardInputs {
        at_height(now_us, status, 10.0)
    }

    fn at_height(now_us: u64, status: VehicleStatus, height_m: f64) -> OffboardInputs {
        OffboardInputs {
            now_us,
            vehicle_enu_m: Some(Vector3::new(0.0, 0.0, 2.0 + height_m)),
            local_origin_enu_m: Some(Vector3::new(0.0, 0.0, 2.0)),
            status: Some(status),
        }
    }

    #[test]
    fn target_is_fenced_and_altitude_clamped() {
        let c = OffboardController::new(cfg());
        let origin = Vector3::new(0.0, 0.0, 2.0);
        assert_eq!(c.target_enu_m(&task(80.0, 10.0, 15.0), origin), Vector3::new(50.0, 10.0, 17.0));
        assert_eq!(c.target_enu_m(&task(10.0, 10.0, 100.0), origin).z, 32.0);
        assert_eq!(c.target_enu_m(&task(10.0, 10.0, 1.0), origin).z, 7.0);
        // NaN or non-positive altitude: the configured default.
        assert_eq!(c.target_enu_m(&task(10.0, 10.0, f32::NAN), origin).z, 17.0);
    }

    #[test]
    fn without_its_own_fence_the_scout_is_fenced_by_the_fleets_area() {
        let area = Area::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(60.0, 0.0),
            Point2::new(60.0, 30.0),
            Point2::new(0.0, 30.0),
        ])
        .unwrap();
        let open = OffboardConfig { geofence_enu_m: Vec::new(), ..cfg() };
        let c = OffboardController::new(open.clone().fence_or_area(Some(&area)));
        let origin = Vector3::new(0.0, 0.0, 2.0);
        assert_eq!(c.target_enu_m(&task(80.0, 10.0, 15.0), origin), Vector3::new(60.0, 10.0, 17.0));
        assert_eq!(c.target_enu_m(&task(20.0, -5.0, 15.0), origin), Vector3::new(20.0, 0.0, 17.0));
        // Its own fence wins; with neither, no fence.
        assert_eq!(cfg().fence_or_area(Some(&area)).geofence_enu_m, cfg().geofence_enu_m);
        let unfenced = OffboardController::new(open.fence_or_area(None));
        assert_eq!(unfenced.target_enu_m(&task(80.0, 10.0, 15.0), origin).x, 80.0);
    }

    #[test]
    fn sequence_streams_first_then_mode_then_arm() {
        let mut c = OffboardController::new(cfg());
        let ground = VehicleStatus::default();
        assert_eq!(c.tick(inputs(0, ground)).setpoint_local_ned_m, None, "no task: nothing");
        c.set_task(task(40.0, 0.0, 15.0), 0);
        let mut t = 0;
        let mut commands = vec![];
        while t <= 900_000 {
            let o = c.tick(inputs(t, ground));
            assert!(o.setpoint_local_ned_m.is_some());
            commands.extend(o.command);
            t += 100_000;
        }
        assert!(commands.is_empty(), "no mode switch before 1 s of streaming");
        c.set_task(task(40.0, 0.0, 15.0), t);
        let o = c.tick(inputs(1_000_000, ground));
        assert_eq!(o.command, Some(OffboardCommand::SetOffboardMode));
        assert_eq!(c.tick(inputs(1_100_000, ground)).command, None, "retry waits");
        assert_eq!(c.tick(inputs(2_000_000, ground)).command, Some(OffboardCommand::SetOffboardMode));
        let off = VehicleStatus { armed: false, offboard: true };
        assert_eq!(c.tick(inputs(2_100_000, off)).command, Some(OffboardCommand::Arm));
        let flying = VehicleStatus { armed: true, offboard: true };
        assert_eq!(c.tick(inputs(2_200_000, flying)).command, None);
        assert_eq!(c.phase(), OffboardPhase::Active);
        // The pilot switches to position mode: released for good.
        c.tick(inputs(2_300_000, VehicleStatus { armed: true, offboard: false }));
        assert_eq!(c.phase(), OffboardPhase::Released);
        for k in 0..30 {
            assert_eq!(
                c.tick(inputs(2_400_000 + k * 100_000, VehicleStatus { armed: true, offboard: false })).command,
                None
            );
        }
    }

    #[test]
    fn carrot_respects_speed_limits_and_holds_when_stale() {
        let mut c = OffboardController::new(cfg());
        let st = VehicleStatus { armed: true, offboard: true };
        c.set_task(task(40.0, 0.0, 15.0), 0);
        let mut prev = c.tick(inputs(0, st)).setpoint_local_ned_m.unwrap();
        for k in 1..=20u64 {
            let sp = c.tick(inputs(k * 100_000, st)).setpoint_local_ned_m.unwrap();
            let horiz = ((sp.x - prev.x).powi(2) + (sp.y - prev.y).powi(2)).sqrt();
            assert!(horiz <= 5.0 * 0.1 + 1e-9 && (sp.z - prev.z).abs() <= 1.0 * 0.1 + 1e-9);
            assert!(sp.y > prev.y, "moves east (NED y) toward the target");
            prev = sp;
        }
        // From 10 m up: 2 s at 5 m/s east, 1 m/s up.
        assert!((prev.y - 10.0).abs() < 1e-9 && (prev.z + 12.0).abs() < 1e-9, "{prev:?}");
        // No new task for longer than the stale timeout (3 s): the carrot freezes.
        let t0 = 3_100_000;
        let held = c.tick(inputs(t0, st));
        assert!(held.holding);
        let again = c.tick(inputs(t0 + 500_000, st));
        assert_eq!(held.setpoint_local_ned_m, again.setpoint_local_ned_m);
    }

    #[test]
    fn climbs_before_transit() {
        let mut c = OffboardController::new(cfg());
        let st = VehicleStatus { armed: true, offboard: true };
        c.set_task(task(40.0, 0.0, 15.0), 0);
        let mut k = 0;
        let mut sp = c.tick(at_height(0, st, 0.0)).setpoint_local_ned_m.unwrap();
        // Below min_altitude_m − margin (4.5 m) the setpoint only climbs.
        while -sp.z < 4.4 {
            assert!(k < 100, "never climbed: {sp:?}");
            k += 1;
            c.set_task(task(40.0, 0.0, 15.0), k * 100_000);
            sp = c.tick(at_height(k * 100_000, st, 0.0)).setpoint_local_ned_m.unwrap();
            assert!(sp.x == 0.0 && sp.y == 0.0, "moved sideways at {} m: {sp:?}", -sp.z);
        }
        assert!((43..=45).contains(&k), "{k}");
        for j in 1..=3 {
            c.set_task(task(40.0, 0.0, 15.0), (k + j) * 100_000);
            sp = c.tick(at_height((k + j) * 100_000, st, 0.0)).setpoint_local_ned_m.unwrap();
        }
        assert!(sp.y > 0.0, "{sp:?}");
    }

    #[test]
    fn disabled_sends_nothing() {
        let mut c = OffboardController::new(OffboardConfig::default());
        c.set_task(task(1.0, 1.0, 15.0), 0);
        assert_eq!(c.tick(inputs(0, VehicleStatus::default())), OffboardOutput::default());
    }
}
