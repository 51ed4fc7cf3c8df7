//! The simulation config (`config/sim.toml`): setting, λ, seed, step, timeouts, perception.

use glide_geolocation::calibration::{CameraConfig, Distortion, Intrinsics};
use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// What the ground vehicle knows of the world (the paper's three columns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Setting {
    /// The whole map known from the start; 300 x 300 planning window.
    Gt,
    /// Onboard LiDAR only (the paper's 10 x 10 m window): what it has seen stays in the map,
    /// planned over on the 300 x 300 window with the unknown as free.
    Local,
    /// LiDAR plus the terrain scout's map; 300 x 300 planning window.
    Glide,
    /// Onboard LiDAR only, planned inside the LiDAR's own window (20 x 20 cells at 0.5 m):
    /// what lies behind the window is not planned around. Not one of the paper's columns:
    /// a reading of "Local" the paper's figures rule out, kept for comparison.
    #[serde(rename = "local-window")]
    LocalWindow,
}

impl Setting {
    /// The paper's three, in its column order, then the window-only variant.
    pub const ALL: [Setting; 4] = [Setting::Gt, Setting::Local, Setting::Glide, Setting::LocalWindow];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Setting::Gt => "gt",
            Setting::Local => "local",
            Setting::Glide => "glide",
            Setting::LocalWindow => "local-window",
        }
    }

    /// The paper's column title.
    pub fn title(self) -> &'static str {
        match self {
            Setting::Gt => "GT Map",
            Setting::Local => "Local",
            Setting::Glide => "GLIDE",
            Setting::LocalWindow => "Local-W",
        }
    }
}

impl std::str::FromStr for Setting {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Setting::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| format!("unknown setting `{s}` (gt, local, glide, local-window)"))
    }
}

/// How the scout's obstacle detection behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PerceptionMode {
    /// The paper's simulation: a stabilised nadir camera whose whole 50 x 50 m footprint is
    /// used, every obstacle boxed, the true attitude and the telemetry position, no latency.
    Ideal,
    /// Field-like: the camera fixed to the airframe (it tilts as the scout accelerates, and
    /// the 15° gate drops frames), attitude and GPS error, missed boxes, box noise, the
    /// central region only, latency.
    Field,
}

impl std::str::FromStr for PerceptionMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ideal" => Ok(PerceptionMode::Ideal),
            "field" => Ok(PerceptionMode::Field),
            _ => Err(format!("unknown perception `{s}` (ideal, field)")),
        }
    }
}

/// The field-perception model's numbers (see config/sim.toml for the reasoning).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldPerception {
    /// 1σ roll and pitch error of the scout's attitude estimate, degrees (white per frame).
    pub attitude_sigma_deg: f64,
    /// 1σ horizontal GPS error per axis, metres.
    pub gps_sigma_m: f64,
    /// Correlation time of the GPS error, seconds (GPS error wanders slowly; it is not
    /// white from frame to frame).
    pub gps_correlation_s: f64,
    /// Probability that the detector misses one obstacle box in one frame.
    pub miss_probability: f64,
    /// 1σ noise of each box edge, pixels.
    pub box_sigma_px: f64,
    /// Geolocation admits boxes whose centre lies in this central fraction of the image's
    /// width and height; the reported observed ground is that region.
    pub centre_fraction: f64,
    /// From capture to the report reaching the ground vehicle's map, seconds.
    pub latency_s: f64,
    /// Frames with roll or pitch above this are dropped, degrees (DESIGN.md §1).
    pub attitude_gate_deg: f64,
}

impl Default for FieldPerception {
    fn default() -> Self {
        Self {
            attitude_sigma_deg: 1.0,
            gps_sigma_m: 0.5,
            gps_correlation_s: 30.0,
            miss_probability: 0.2,
            box_sigma_px: 2.0,
            centre_fraction: 0.9,
            latency_s: 0.5,
            attitude_gate_deg: 15.0,
        }
    }
}

impl Validate for FieldPerception {
    fn validate(&self, v: &mut Validator) {
        v.range("attitude_sigma_deg", self.attitude_sigma_deg, 0.0, 20.0);
        v.range("gps_sigma_m", self.gps_sigma_m, 0.0, 20.0);
        v.range("gps_correlation_s", self.gps_correlation_s, 0.01, 10_000.0);
        v.range("miss_probability", self.miss_probability, 0.0, 0.99);
        v.range("box_sigma_px", self.box_sigma_px, 0.0, 100.0);
        v.range("centre_fraction", self.centre_fraction, 0.01, 1.0);
        v.range("latency_s", self.latency_s, 0.0, 10.0);
        v.range("attitude_gate_deg", self.attitude_gate_deg, 1.0, 90.0);
    }
}

/// Everything a lock-step mission needs besides the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// World file for `glide sim`, relative to the working directory.
    pub world: String,
    /// Which knowledge the ground vehicle has.
    pub setting: Setting,
    /// The planner's heading weight λ.
    pub lambda: f64,
    /// Trial seed: start jitter, perception noise.
    pub seed: u64,
    /// The ground vehicle's file (`glide run`'s config), relative to the working directory:
    /// every core runs with its parameters and at its configured rate.
    pub vehicle: String,
    /// What `vehicle` holds (loaded by [`SimConfig::load`]; defaults otherwise, which are what
    /// `config/ugv.toml` states).
    #[serde(skip)]
    pub ugv: crate::UgvFile,
    /// The pose period of the lock-step mission, seconds: sensing, mapping, planning and scout
    /// tasking take the vehicle's pose this often. Tracking and drive-by-wire run at their
    /// own configured rates, the vehicle model at drive-by-wire's.
    pub step_s: f64,
    /// Simulated-time limit, seconds; the mission gets the larger of this and
    /// `tour_time_factor` x the straight-line tour time at full speed.
    pub timeout_s: f64,
    /// See `timeout_s`.
    pub tour_time_factor: f64,
    /// Start pose jitter for world files, ± metres per axis (generated worlds already draw
    /// their start).
    pub start_jitter_m: f64,
    /// Side of the LiDAR window, metres.
    pub lidar_window_m: f64,
    /// LiDAR windows per second.
    pub lidar_rate_hz: f64,
    /// Side of the scout camera's ground footprint from its flight altitude when level,
    /// metres: with the altitude, it sets the lens's field of view.
    pub footprint_m: f64,
    /// The scout camera's image side, pixels (a square image).
    pub camera_px: u32,
    /// The obstacle detector's boxes: a box its piece of obstacle fills less of is split.
    pub obstacle_box_fill: f64,
    /// The obstacle detector's smallest box, metres on the ground from the flight altitude.
    pub obstacle_box_min_m: f64,
    /// Scout camera frames (footprints) per second that reach the map.
    pub footprint_rate_hz: f64,
    /// Scout perception model.
    pub perception: PerceptionMode,
    /// Process the flow's nodes at each microstep in an order drawn from this seed instead of
    /// their rank order (a conformance check: the outcome must not change).
    #[serde(skip)]
    pub permute_seed: Option<u64>,
    /// The field model's numbers.
    pub field: FieldPerception,
    /// `gt` only: the world's obstacles (indices into its list) that the given map leaves
    /// out, as a prior map made before they were there. The LiDAR sees them (in `gt` its
    /// points reach only the emergency brake) and the judge counts them; indices past the
    /// list name nothing.
    pub unmapped_obstacles: Vec<usize>,
    /// The scout's flight battery and its simulated PX4's battery failsafe (full, 10 Ah,
    /// by default: enough for any mission here).
    pub scout_battery: glide_autopilot::sim::SimBatteryConfig,
    /// The terrain scout's vehicle file (`glide run`'s config for it), relative to the working
    /// directory: when set, the scout's camera is that file's `[camera]` pinhole, as the live
    /// scout's, in place of the square `footprint_m` x `camera_px` image. Empty: the square.
    pub scout_vehicle: String,
    /// The camera `scout_vehicle` describes (loaded by [`SimConfig::load`]).
    #[serde(skip)]
    pub scout_camera: Option<Intrinsics>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            world: "config/worlds/default.toml".into(),
            setting: Setting::Glide,
            lambda: 1.0,
            seed: 1,
            vehicle: "config/ugv.toml".into(),
            ugv: crate::UgvFile::default(),
            step_s: 0.05,
            timeout_s: 180.0,
            tour_time_factor: 3.0,
            start_jitter_m: 5.0,
            lidar_window_m: 10.0,
            lidar_rate_hz: 10.0,
            footprint_m: 50.0,
            camera_px: 1000,
            obstacle_box_fill: 0.75,
            obstacle_box_min_m: 1.0,
            footprint_rate_hz: 2.0,
            perception: PerceptionMode::Ideal,
            permute_seed: None,
            field: FieldPerception::default(),
            unmapped_obstacles: Vec::new(),
            scout_battery: glide_autopilot::sim::SimBatteryConfig::default(),
            scout_vehicle: String::new(),
            scout_camera: None,
        }
    }
}

impl Validate for SimConfig {
    fn validate(&self, v: &mut Validator) {
        v.range("lambda", self.lambda, 0.0, 100.0);
        v.range("step_s", self.step_s, 0.001, 0.1);
        v.range("timeout_s", self.timeout_s, 1.0, 100_000.0);
        v.range("tour_time_factor", self.tour_time_factor, 1.0, 100.0);
        v.range("start_jitter_m", self.start_jitter_m, 0.0, 50.0);
        v.range("lidar_window_m", self.lidar_window_m, 2.0, 200.0);
        v.range("lidar_rate_hz", self.lidar_rate_hz, 0.1, 100.0);
        v.range("footprint_m", self.footprint_m, 1.0, 500.0);
        v.range("camera_px", f64::from(self.camera_px), 16.0, 10_000.0);
        v.range("obstacle_box_fill", self.obstacle_box_fill, 0.0, 1.0);
        v.range("obstacle_box_min_m", self.obstacle_box_min_m, 0.05, 100.0);
        v.range("footprint_rate_hz", self.footprint_rate_hz, 0.1, 60.0);
        v.section("field", &self.field);
        v.section("scout_battery", &self.scout_battery);
    }
}

impl SimConfig {
    /// Load `path` and the vehicle file it names (relative to the working directory).
    pub fn load(path: &std::path::Path) -> Result<Self, glide_params::ConfigError> {
        let mut cfg: Self = glide_params::load_toml(path)?;
        cfg.ugv = crate::UgvFile::load(std::path::Path::new(&cfg.vehicle))?;
        cfg.load_scout_camera()?;
        Ok(cfg)
    }

    /// Read the camera of `scout_vehicle` into `scout_camera` (none when it is empty).
    pub fn load_scout_camera(&mut self) -> Result<(), glide_params::ConfigError> {
        self.scout_camera = None;
        if self.scout_vehicle.is_empty() {
            return Ok(());
        }
        let path = std::path::Path::new(&self.scout_vehicle);
        let file: ScoutFile = glide_params::load_toml(path)?;
        let dir = path.parent().unwrap_or(std::path::Path::new(""));
        let invalid = |message: String| glide_params::ConfigError {
            file: path.to_owned(),
            key_path: "camera".into(),
            line: None,
            kind: glide_params::ConfigErrorKind::OutOfRange,
            message,
        };
        let model = file.camera.resolved(dir).model().map_err(|e| invalid(e.to_string()))?;
        if model.distortion != Distortion::None {
            return Err(invalid(
                "the lock-step scout renders an undistorted pinhole: the camera has distortion".into(),
            ));
        }
        self.scout_camera = Some(model.intrinsics);
        Ok(())
    }
}

/// The section of the scout's vehicle file the lock-step scout takes; the others are the
/// live process's.
#[derive(Debug, Deserialize)]
struct ScoutFile {
    #[serde(default)]
    camera: CameraConfig,
    #[serde(flatten)]
    _rest: toml::Table,
}

impl Validate for ScoutFile {
    fn validate(&self, v: &mut Validator) {
        v.section("camera", &self.camera);
    }
}
