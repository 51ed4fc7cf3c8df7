//! `[live]`: the simulated world of `glide run --simulate`.

use std::path::{Path, PathBuf};

use glide_autopilot::sim::SimBatteryConfig;
use glide_pose::FixQuality;
use glide_runtime::config::{Validate, Validator};
use glide_sim::world::{StartEntry, VictimEntry, WorldFile};
use glide_sim::{World, WorldError};
use serde::{Deserialize, Serialize};

/// How the simulated vehicle's senses reach the UGV's wiring.
///
/// `Packets`, the default, runs the vehicle's real pose source and LiDAR driver as on the
/// cart; `Direct` skips both (a test of the cores alone).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Senses {
    /// The world hands its true pose and its truth-grid LiDAR window to the wiring.
    Direct,
    /// The world sends NMEA-0183 over UDP to `[pose_source] bind` and VLP-32C data packets
    /// over UDP to `[lidar] bind`; the vehicle's own `pose` and `lidar` children decode them.
    Packets,
}

/// A stretch where the simulated GNSS receiver reports a worse fix (`senses = "packets"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixDrop {
    /// Starts once the cart has driven this far, metres.
    pub after_m: f64,
    /// Lasts this long, seconds.
    pub for_s: f64,
    /// The quality reported meanwhile.
    pub quality: FixQuality,
}

/// A box that appears in front of the cart once it has driven `after_m` (`senses = "packets"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PopUp {
    /// Appears once the cart has driven this far, metres.
    pub after_m: f64,
    /// Its near face this far ahead of the cart's front, metres.
    pub ahead_m: f64,
    /// Depth along the cart's heading, metres.
    pub length_m: f64,
    /// Width across it, metres.
    pub width_m: f64,
}

/// Settings of the live simulated world (read only with `--simulate`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LiveConfig {
    /// A world file (config/worlds/*.toml), relative to the working directory. None: an
    /// open field of `field_m` with the vehicle at `start` and the `victims` below.
    pub world: Option<PathBuf>,
    /// Side of the open field when no world file is given, metres.
    pub field_m: f64,
    /// Start `[x, y, heading_deg]` in the open field.
    pub start: [f64; 3],
    /// Victims `[[x, y], ...]` in the open field (ignored with a world file, which has its own).
    pub victims: Vec<[f64; 2]>,
    /// World steps per second (vehicle model, pose out).
    pub rate_hz: f64,
    /// LiDAR windows per second.
    pub lidar_rate_hz: f64,
    /// Side of the square LiDAR window, metres (the paper's 10 m).
    pub lidar_window_m: f64,
    /// Ask drive-by-wire to engage when PACMOD stands by (the safety driver's button).
    pub engage: bool,
    /// The UGV knows the world's victims from the start, as a mission file would give
    /// them. Off: it learns them only from the fleet's detections over the link.
    pub announce_victims: bool,
    /// UAVs: the simulated airframe starts hovering this high above its start, metres (0: on
    /// the ground, as a real one does before take-off).
    pub airborne_m: f64,
    /// UAVs: render the world from the simulated airframe's true pose into the camera
    /// service (`camera-sim`), with the `[camera]` intrinsics. Off: frames come from
    /// `[camera_source]` or an external publisher, as on the vehicle.
    pub camera: bool,
    /// Rendered frames per second.
    pub camera_rate_hz: f64,
    /// A rendered victim's side on the ground, metres.
    pub victim_size_m: f64,
    /// UGV: how the pose and the LiDAR reach the vehicle.
    pub senses: Senses,
    /// UGV, `senses = "packets"`: NMEA epochs (GGA, RMC, HDT) per second.
    pub nmea_rate_hz: f64,
    /// UGV, `senses = "packets"`: the fix quality the simulated receiver reports.
    pub nmea_fix_quality: FixQuality,
    /// UGV, `senses = "packets"`: a stretch of worse fix quality (none by default).
    pub fix_drop: Option<FixDrop>,
    /// UGV, `senses = "packets"`: height of the world's obstacles for the LiDAR, metres.
    pub obstacle_height_m: f64,
    /// UGV, `senses = "packets"`: an obstacle that appears in front of the cart (none by default).
    pub pop_up: Option<PopUp>,
    /// UAVs: the simulated PX4's flight battery and its battery failsafe thresholds
    /// (`[live.battery]`).
    pub battery: SimBatteryConfig,
}

impl Default for LiveConfig {
    fn default() -> Self {
        Self {
            world: None,
            field_m: 100.0,
            start: [50.0, 50.0, 0.0],
            victims: Vec::new(),
            rate_hz: 50.0,
            lidar_rate_hz: 10.0,
            lidar_window_m: 10.0,
            engage: true,
            announce_victims: true,
            airborne_m: 0.0,
            camera: false,
            camera_rate_hz: 10.0,
            victim_size_m: 1.0,
            senses: Senses::Packets,
            nmea_rate_hz: 10.0,
            nmea_fix_quality: FixQuality::RtkFixed,
            fix_drop: None,
            obstacle_height_m: 1.5,
            pop_up: None,
            battery: SimBatteryConfig::default(),
        }
    }
}

impl LiveConfig {
    /// The world to simulate: the file, or the open field.
    pub fn load_world(&self) -> Result<World, WorldError> {
        match &self.world {
            Some(p) => World::load(Path::new(p)),
            None => Ok(World::from_file(&WorldFile {
                name: "open-field".into(),
                bounds_m: [self.field_m, self.field_m],
                start: StartEntry { x: self.start[0], y: self.start[1], heading_deg: self.start[2] },
                victims: self.victims.iter().map(|v| VictimEntry { x: v[0], y: v[1] }).collect(),
                obstacles: Vec::new(),
                area: None,
            })),
        }
    }
}

impl Validate for LiveConfig {
    fn validate(&self, v: &mut Validator) {
        if let Some(p) = &self.world {
            v.check("world", p.is_file(), format!("no world file at {}", p.display()));
        }
        v.range("field_m", self.field_m, 10.0, 10_000.0);
        v.check(
            "start",
            self.start.iter().all(|x| x.is_finite())
                && (0.0..=self.field_m).contains(&self.start[0])
                && (0.0..=self.field_m).contains(&self.start[1]),
            "the start must lie in the field",
        );
        v.check(
            "victims",
            self.victims.iter().flatten().all(|x| x.is_finite() && (0.0..=self.field_m).contains(x)),
            "every victim must lie in the field",
        );
        v.range("rate_hz", self.rate_hz, 5.0, 200.0);
        v.range("lidar_rate_hz", self.lidar_rate_hz, 0.5, 50.0);
        v.range("lidar_window_m", self.lidar_window_m, 2.0, 100.0);
        v.range("airborne_m", self.airborne_m, 0.0, 120.0);
        v.range("camera_rate_hz", self.camera_rate_hz, 0.1, 60.0);
        v.range("victim_size_m", self.victim_size_m, 0.05, 10.0);
        v.range("nmea_rate_hz", self.nmea_rate_hz, 1.0, 50.0);
        v.range("obstacle_height_m", self.obstacle_height_m, 0.1, 20.0);
        if let Some(d) = &self.fix_drop {
            v.range("fix_drop.after_m", d.after_m, 0.0, 100_000.0);
            v.range("fix_drop.for_s", d.for_s, 0.0, 3600.0);
        }
        if let Some(p) = &self.pop_up {
            v.range("pop_up.after_m", p.after_m, 0.0, 100_000.0);
            v.range("pop_up.ahead_m", p.ahead_m, 0.0, 100.0);
            v.range("pop_up.length_m", p.length_m, 0.05, 50.0);
            v.range("pop_up.width_m", p.width_m, 0.05, 50.0);
        }
        v.section("battery", &self.battery);
        let packets = self.senses == Senses::Packets;
        v.check(
            "fix_drop",
            packets || self.fix_drop.is_none(),
            "needs senses = \"packets\" (it is a receiver's report)",
        );
        v.check(
            "pop_up",
            packets || self.pop_up.is_none(),
            "needs senses = \"packets\" (the truth-grid window is fixed)",
        );
    }
}
