//! The terrain scout in the lock-step loop: its autopilot bridge (the same
//! [`glide_autopilot::AutopilotCore`] its actor wraps) talking MAVLink 2 bytes to the
//! autopilot crate's simulated PX4, which hands the setpoints to the airframe model; its
//! camera producing obstacle reports and footprints; its end of the fleet link.

use std::collections::VecDeque;

use glide_autopilot::sim::{SimPose, SimPx4, SimPx4Config};
use glide_autopilot::{AutopilotConfig, AutopilotCore};
use glide_messages::geometry::Point2;
use glide_messages::wire::{Meta, WireMessage};
use glide_messages::VehicleId;
use glide_params::Datum;
use nalgebra::{UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;

use crate::config::{PerceptionMode, SimConfig};
use crate::fleet_link::{FleetHub, FleetLink, Inbox};
use crate::scout::{ScoutLimits, ScoutModel};
use crate::sensors::{aerial_frame, GeoregistrationError};
use crate::World;

/// Telemetry rounds per second from the simulated PX4.
const TELEMETRY_RATE_HZ: f64 = 10.0;

/// Counters of the scout's camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CameraStats {
    /// Frames taken.
    pub frames: u64,
    /// Frames dropped by the attitude gate.
    pub gated: u64,
    /// Obstacle reports sent.
    pub reports: u64,
}

/// One scout: bridge, simulated PX4, airframe, camera, link.
#[derive(Debug)]
pub struct ScoutStack {
    /// The scout's fleet id.
    id: VehicleId,
    bridge: AutopilotCore,
    px4: SimPx4,
    /// The airframe.
    pub model: ScoutModel,
    link: FleetLink,
    inbox: Inbox,
    next_telemetry_us: u64,
    next_frame_us: u64,
    last_frame_us: u64,
    frame_period_us: u64,
    footprint_m: f64,
    perception: PerceptionMode,
    field: crate::config::FieldPerception,
    georeg: Option<GeoregistrationError>,
    outbox: VecDeque<(u64, WireMessage)>,
    seq: u64,
    /// Camera counters.
    pub camera: CameraStats,
    /// Tasks received over the link.
    pub tasks_received: u64,
}

impl ScoutStack {
    /// Scout `id`, hovering at the flight altitude above `at`, attached to `hub`.
    pub fn new(
        cfg: &SimConfig,
        id: VehicleId,
        world: &World,
        at: Point2,
        hub: &FleetHub,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let altitude_m = cfg.ugv.cores.scout_tasking.altitude_m;
        let [w, h] = world.bounds_m;
        let margin = 30.0;
        let mut ap = AutopilotConfig { target_system_id: 1, ..AutopilotConfig::default() };
        ap.offboard.enabled = true;
        ap.offboard.auto_arm = true;
        ap.offboard.altitude_m = altitude_m;
        ap.offboard.geofence_enu_m =
            vec![[-margin, -margin], [w + margin, -margin], [w + margin, h + margin], [-margin, h + margin]];
        let datum = Datum::default();
        let origin = Vector3::new(at.x, at.y, 0.0);
        let px4 = SimPx4::new(SimPx4Config { datum, local_origin_enu_m: origin, ..SimPx4Config::default() }, None);
        let bridge = AutopilotCore::new(ap, &datum, None);
        let link = hub.endpoint(id);
        let inbox = link.subscribe();
        let model = ScoutModel::new(ScoutLimits::default(), [at.x, at.y, altitude_m]);
        let georeg = (cfg.perception == PerceptionMode::Field).then(|| GeoregistrationError::new(&cfg.field, rng));
        let frame_period_us = (1e6 / cfg.footprint_rate_hz).round() as u64;
        let mut s = Self {
            id,
            bridge,
            px4,
            model,
            link,
            inbox,
            next_telemetry_us: 0,
            next_frame_us: 0,
            last_frame_us: 0,
            frame_period_us,
            footprint_m: cfg.footprint_m,
            perception: cfg.perception,
            field: cfg.field.clone(),
            georeg,
            outbox: VecDeque::new(),
            seq: 0,
            camera: CameraStats::default(),
            tasks_received: 0,
        };
        s.publish_pose();
        s
    }

    fn publish_pose(&mut self) {
        let m = &self.model;
        // A multirotor accelerates by tilting its thrust toward the acceleration: rotate
        // body-up toward it about the horizontal axis perpendicular to it.
        let [ax, ay] = m.accel;
        let axis = Vector3::new(-ay, ax, 0.0);
        let attitude = match nalgebra::Unit::try_new(axis, 1e-9) {
            Some(axis) => UnitQuaternion::from_axis_angle(&axis, m.tilt_rad),
            None => UnitQuaternion::identity(),
        };
        self.px4.set_pose(SimPose {
            position_enu_m: Vector3::from(m.position),
            velocity_enu_mps: Vector3::from(m.velocity),
            attitude,
            height_above_ground_m: m.position[2],
        });
    }

    /// Advance to `now_us` by `dt_s`: take tasks off the link, exchange MAVLink with the
    /// simulated PX4, fly, take a camera frame when due and send what is due on the link.
    pub fn step(&mut self, now_us: u64, dt_s: f64, world: &World, rng: &mut ChaCha8Rng) {
        while let Some(d) = self.inbox.try_recv() {
            if let WireMessage::ScoutTask(task) = d.message {
                if task.scout == self.id {
                    self.tasks_received += 1;
                    self.bridge.set_task(task, now_us);
                }
            }
        }
        for frame in self.bridge.tick(now_us) {
            for reply in self.px4.receive(frame.raw_bytes(), now_us) {
                let _ = self.bridge.handle_bytes(&reply, now_us);
            }
        }
        let hold = [self.model.position[0], self.model.position[1], self.model.position[2]];
        let setpoint = match self.px4.setpoint_enu_m() {
            Some(sp) if self.px4.armed() && self.px4.offboard() => [sp.x, sp.y, sp.z],
            _ => hold,
        };
        self.model.step(dt_s, setpoint);
        self.publish_pose();
        if now_us >= self.next_telemetry_us {
            self.next_telemetry_us = now_us + (1e6 / TELEMETRY_RATE_HZ) as u64;
            for bytes in self.px4.telemetry(now_us) {
                for reply in self.bridge.handle_bytes(&bytes, now_us) {
                    let _ = self.px4.receive(&reply, now_us);
                }
            }
        }
        if now_us >= self.next_frame_us {
            self.next_frame_us = now_us + self.frame_period_us;
            self.camera_frame(now_us, world, rng);
        }
        while self.outbox.front().is_some_and(|(due, _)| *due <= now_us) {
            let (_, msg) = self.outbox.pop_front().expect("front exists");
            // The fleet link delivers at once; a framing error would be a bug in the report
            // (vertex cap), dropped like a lost radio packet.
            let _ = self.link.send(msg);
        }
    }

    fn camera_frame(&mut self, now_us: u64, world: &World, rng: &mut ChaCha8Rng) {
        self.camera.frames += 1;
        let field = self.perception == PerceptionMode::Field;
        // Where the scout believes it is, and how it is tilted: from its decoded telemetry,
        // as geolocation would use them.
        let telemetry = self.bridge.telemetry();
        let position = telemetry.position_at(now_us).ok().map(|p| p.enu_m);
        let attitude = telemetry.attitude_at(now_us).ok();
        let Some(position) = position else { return };
        if field {
            let tilt_deg = attitude.map_or(0.0, |q| {
                let up = q * Vector3::z();
                up.z.clamp(-1.0, 1.0).acos().to_degrees()
            });
            if tilt_deg > self.field.attitude_gate_deg {
                self.camera.gated += 1;
                return;
            }
        }
        let dt_s = (now_us.saturating_sub(self.last_frame_us)) as f64 * 1e-6;
        self.last_frame_us = now_us;
        let offset = match (&mut self.georeg, field) {
            (Some(g), true) => g.next(&self.field, dt_s, rng),
            _ => [0.0, 0.0],
        };
        let miss = if field { self.field.miss_probability } else { 0.0 };
        let latency_us = if field { (self.field.latency_s * 1e6) as u64 } else { 0 };
        let (seq, source) = (&mut self.seq, self.id);
        let mut meta = || {
            *seq += 1;
            Meta { source, boot_epoch: 1, seq: *seq, stamp_us: now_us }
        };
        // The camera looks straight down from the true position; the report is placed
        // through the scout's own (telemetry) position, plus the georegistration error.
        let truth = Point2::new(self.model.position[0], self.model.position[1]);
        let believed = [position.x - truth.x + offset[0], position.y - truth.y + offset[1]];
        let frame = aerial_frame(world, truth, self.footprint_m, believed, miss, &mut meta, rng);
        self.camera.reports += frame.obstacles.len() as u64;
        let due = now_us + latency_us;
        for r in frame.obstacles {
            self.outbox.push_back((due, WireMessage::ObstacleReport(r)));
        }
        self.outbox.push_back((due, WireMessage::ObservedArea(frame.area)));
    }

    /// The scout's ground position.
    pub fn ground(&self) -> Point2 {
        Point2::new(self.model.position[0], self.model.position[1])
    }

    /// Setpoints the simulated PX4 received.
    pub fn setpoints_received(&self) -> u64 {
        self.px4.setpoints_received()
    }
}
