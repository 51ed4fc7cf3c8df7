//! The terrain scout in the lock-step loop: its autopilot bridge (the same
//! [`glide_autopilot::AutopilotCore`] its actor wraps) talking MAVLink 2 bytes to the
//! autopilot crate's simulated PX4, which hands the setpoints to the airframe model; its
//! camera, whose obstacle boxes ([`crate::aerial_detector`], from the true pose) go through
//! the vehicle's own geolocation core ([`glide_geolocation::Geolocator`], with the pose
//! from the bridge's telemetry) into obstacle reports and observed footprints; its end of
//! the fleet link. The airframe flies where PX4 flies: the offboard setpoints, or PX4's own
//! return to launch or landing (its battery failsafe, or the companion's return command).

use std::collections::VecDeque;

use glide_autopilot::sim::{SimPose, SimPx4, SimPx4Config};
use glide_autopilot::{AutopilotConfig, AutopilotCore};
use glide_geolocation::calibration::{CameraModel, Distortion, Intrinsics};
use glide_geolocation::wire::to_wire;
use glide_geolocation::{
    BoxKind, CameraPose, Dropped, GeoFrame, GeoReport, GeolocationConfig, Geolocator, GnssFix, PixelBox, Projector,
};
use glide_messages::geometry::Point2;
use glide_messages::wire::{Meta, ObstacleClass, WireMessage};
use glide_messages::VehicleId;
use glide_params::Datum;
use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::aerial_detector::{obstacle_boxes, BoxModel, ObstacleBox};
use crate::camera::{RenderCamera, TruePose};
use crate::config::{PerceptionMode, SimConfig};
use crate::fleet_link::{FleetHub, FleetLink, Inbox};
use crate::scout::{ScoutLimits, ScoutModel};
use crate::sensors::{attitude_error, gauss, GeoregistrationError};
use crate::World;

/// Telemetry rounds per second from the simulated PX4.
const TELEMETRY_RATE_HZ: f64 = 10.0;

/// Counters of the scout's camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CameraStats {
    /// Frames taken.
    pub frames: u64,
    /// Frames dropped by geolocation's attitude gate.
    pub gated: u64,
    /// Obstacle boxes the detector gave.
    pub boxes: u64,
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
    camera_model: RenderCamera,
    box_model: BoxModel,
    geolocator: Geolocator,
    boxes: Vec<ObstacleBox>,
    pixel_boxes: Vec<PixelBox>,
    reports: Vec<GeoReport>,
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
        let battery = cfg.scout_battery.clone();
        let px4 =
            SimPx4::new(SimPx4Config { datum, local_origin_enu_m: origin, battery, ..SimPx4Config::default() }, None);
        let bridge = AutopilotCore::new(ap, &datum, None);
        let link = hub.endpoint(id);
        let inbox = link.subscribe();
        let model = ScoutModel::new(ScoutLimits::default(), [at.x, at.y, altitude_m]);
        let georeg = (cfg.perception == PerceptionMode::Field).then(|| GeoregistrationError::new(&cfg.field, rng));
        let frame_period_us = (1e6 / cfg.footprint_rate_hz).round() as u64;
        let (camera_model, box_model, geolocator) = scout_camera(cfg, altitude_m);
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
            camera_model,
            box_model,
            geolocator,
            boxes: Vec::new(),
            pixel_boxes: Vec::new(),
            reports: Vec::new(),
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
        let attitude = self.model.attitude();
        let m = &self.model;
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
        // Where PX4 flies: the offboard setpoint, or its own return or landing; else it holds.
        let hold = [self.model.position[0], self.model.position[1], self.model.position[2]];
        let setpoint = self.px4.flight_setpoint_enu_m().map_or(hold, |sp| [sp.x, sp.y, sp.z]);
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
        // Where the scout believes it is and how it is tilted: the bridge's telemetry at the
        // capture instant, as the vehicle's geolocation takes it.
        let Ok(believed) = self.bridge.telemetry().pose_at(now_us) else { return };
        let dt_s = (now_us.saturating_sub(self.last_frame_us)) as f64 * 1e-6;
        self.last_frame_us = now_us;
        // Ideal: a stabilised camera, level in truth and in belief. Field: fixed to the
        // airframe, seen through the estimator's errors.
        let (true_attitude, attitude, gps) = match (&mut self.georeg, field) {
            (Some(g), true) => {
                let gps = g.next(&self.field, dt_s, rng);
                (self.model.attitude(), believed.attitude * attitude_error(&self.field, rng), gps)
            }
            _ => (UnitQuaternion::identity(), UnitQuaternion::identity(), [0.0, 0.0]),
        };
        let truth =
            TruePose { position_enu_m: self.model.position, attitude_flu_to_enu: true_attitude, ground_z_m: 0.0 };
        self.boxes.clear();
        let reach = self.geolocator.config().max_ground_range_m;
        obstacle_boxes(world, &self.camera_model, &truth, self.box_model, reach, &mut self.boxes);
        self.camera.boxes += self.boxes.len() as u64;
        self.pixel_boxes.clear();
        for b in &self.boxes {
            if field && rng.gen::<f64>() < self.field.miss_probability {
                continue;
            }
            let sigma = if field { self.field.box_sigma_px } else { 0.0 };
            let mut bbox = b.bbox.map(|e| (e + sigma * gauss(rng)) as f32);
            if bbox[0] > bbox[2] {
                bbox.swap(0, 2);
            }
            if bbox[1] > bbox[3] {
                bbox.swap(1, 3);
            }
            self.pixel_boxes.push(PixelBox { kind: BoxKind::Obstacle(ObstacleClass::Other), score: 1.0, bbox });
        }
        let position = believed.position_enu_m + Vector3::new(gps[0], gps[1], 0.0);
        let frame = GeoFrame {
            capture_us: now_us,
            pose: CameraPose {
                attitude,
                position_enu_m: position,
                height_above_ground_m: believed.height_above_ground_m,
            },
            height_from_range: believed.height_from_range,
            fix: self.bridge.gnss_fix_type().map_or(GnssFix::None, GnssFix::from_mavlink),
            boxes: &self.pixel_boxes,
        };
        self.reports.clear();
        if let Err(Dropped::Tilt(..)) = self.geolocator.on_frame(&frame, &mut self.reports) {
            self.camera.gated += 1;
            return;
        }
        let latency_us = if field { (self.field.latency_s * 1e6) as u64 } else { 0 };
        let due = now_us + latency_us;
        for r in &self.reports {
            self.seq += 1;
            let meta = Meta { source: self.id, boot_epoch: 1, seq: self.seq, stamp_us: now_us };
            let msg = to_wire(r, meta);
            if let WireMessage::ObstacleReport(_) = msg {
                self.camera.reports += 1;
            }
            self.outbox.push_back((due, msg));
        }
    }

    /// The scout's ground position.
    pub fn ground(&self) -> Point2 {
        Point2::new(self.model.position[0], self.model.position[1])
    }

    /// Setpoints the simulated PX4 received.
    pub fn setpoints_received(&self) -> u64 {
        self.px4.setpoints_received()
    }

    /// The simulated PX4 (its mode, battery, arming).
    pub fn px4(&self) -> &SimPx4 {
        &self.px4
    }
}

/// The scout's camera: the scout vehicle file's pinhole when the config names one, else a
/// square pinhole image whose level footprint from `altitude_m` is `cfg.footprint_m` across;
/// the detector's box model; the geolocation core for it, with the gates of the perception
/// mode (ideal: the whole image, a stabilised camera; field: the central region and the
/// attitude gate).
fn scout_camera(cfg: &SimConfig, altitude_m: f64) -> (RenderCamera, BoxModel, Geolocator) {
    let intrinsics = cfg.scout_camera.unwrap_or_else(|| {
        let px = cfg.camera_px;
        let hfov_deg = 2.0 * (cfg.footprint_m / 2.0 / altitude_m).atan().to_degrees();
        let cam = RenderCamera::with_hfov(px, px, hfov_deg);
        Intrinsics { width: px, height: px, fx: cam.fx, fy: cam.fy, cx: cam.cx, cy: cam.cy }
    });
    let Intrinsics { width, height, fx, fy, cx, cy } = intrinsics;
    let cam = RenderCamera { width, height, fx, fy, cx, cy };
    let px_per_m = cam.fx / altitude_m;
    let box_model = BoxModel { fill: cfg.obstacle_box_fill, min_side_px: cfg.obstacle_box_min_m * px_per_m };
    let model = CameraModel::new(intrinsics, Distortion::None)
        .expect("validated: the square pinhole of footprint_m and camera_px, or the scout file's checked model");
    let mut config =
        GeolocationConfig { attitude_sigma_deg: cfg.field.attitude_sigma_deg, ..GeolocationConfig::default() };
    match cfg.perception {
        PerceptionMode::Ideal => {
            config.centre_fraction = 1.0;
            config.max_tilt_deg = 90.0;
        }
        PerceptionMode::Field => {
            config.centre_fraction = cfg.field.centre_fraction;
            config.max_tilt_deg = cfg.field.attitude_gate_deg;
        }
    }
    let projector = Projector::new(model, &config.mount);
    (cam, box_model, Geolocator::new(config, projector))
}
