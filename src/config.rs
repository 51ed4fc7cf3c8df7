//! The whole config of one vehicle's `glide` process: the fleet section every vehicle
//! shares, which vehicle this is, and one section per actor of its role.
//!
//! Each actor crate owns its section's type and validation; this file only composes them.
//! Unknown keys anywhere are errors, every number has the DESIGN.md default.

use std::path::{Path, PathBuf};

use glide_autopilot::AutopilotConfig;
use glide_camera::CameraSourceConfig;
use glide_detection::DetectionConfig;
use glide_drive_by_wire::DriveByWireConfig;
use glide_emergency_brake::EmergencyBrakeConfig;
use glide_geolocation::calibration::CameraConfig;
use glide_geolocation::GeolocationConfig;
use glide_heartbeat::HeartbeatConfig;
use glide_link::shell::LinkConfig;
use glide_mapping::MappingConfig;
use glide_ordering::OrderingConfig;
use glide_planner::PlannerConfig;
use glide_recovery::RecoveryConfig;
use glide_runtime::config::{self, ConfigError, FleetConfig, Role, UgvParams, Validate, Validator};
use glide_runtime::isolation::IsolationConfig;
use glide_runtime::shm::ShmConfig;
use glide_runtime::supervisor::{Isolation, SupervisorConfig};
use glide_scout_tasking::ScoutTaskingConfig;
use glide_tracking::TrackingConfig;
use serde::{Deserialize, Serialize};

/// Which vehicle of the fleet this process runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct VehicleSection {
    /// The vehicle's name in `fleet.vehicles`.
    pub(crate) name: String,
}

/// One vehicle's config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct VehicleConfig {
    /// The fleet file this vehicle belongs to (`fleet = "fleet.toml"`, relative to this
    /// file; every vehicle of the fleet names the same one). Without it, the default fleet.
    #[serde(rename = "fleet", default)]
    pub(crate) fleet_file: Option<PathBuf>,
    /// The fleet, as loaded from `fleet_file`.
    #[serde(skip)]
    pub(crate) fleet: FleetConfig,
    /// Which vehicle this is.
    pub(crate) vehicle: VehicleSection,
    /// Ground-vehicle limits (used by the UGV's planner, controller and drive-by-wire).
    #[serde(default)]
    pub(crate) ugv: UgvParams,
    /// The root supervisor: strategy, restart intensity and backoff, per-child overrides,
    /// the control socket's runtime directory.
    #[serde(default)]
    pub(crate) supervisor: SupervisorConfig,
    /// The heartbeat every tree starts with.
    #[serde(default)]
    pub(crate) heartbeat: HeartbeatConfig,
    /// UGV: the mission map and its planning window.
    #[serde(default)]
    pub(crate) mapping: MappingConfig,
    /// UGV: the lattice planner and its replan rule.
    #[serde(default)]
    pub(crate) planner: PlannerConfig,
    /// UGV: the victim visit order.
    #[serde(default)]
    pub(crate) ordering: OrderingConfig,
    /// UGV: the scout's tasks along the plan.
    #[serde(default)]
    pub(crate) scout_tasking: ScoutTaskingConfig,
    /// UGV: the path-tracking controller.
    #[serde(default)]
    pub(crate) tracking: TrackingConfig,
    /// UGV: the immobilisation watchdog and local recovery.
    #[serde(default)]
    pub(crate) recovery: RecoveryConfig,
    /// UGV: emergency braking on the LiDAR, between arbitration and drive-by-wire.
    #[serde(default)]
    pub(crate) emergency_brake: EmergencyBrakeConfig,
    /// UGV: waiting for the scout's first look before setting off.
    #[serde(default)]
    pub(crate) departure: glide_roles::ugv::DepartureConfig,
    /// UGV: where the pose comes from (NMEA-0183 over UDP or serial, the iceoryx2 pose
    /// service) and the pose-quality gate on autonomous motion.
    #[serde(default)]
    pub(crate) pose_source: glide_pose::PoseSourceConfig,
    /// UGV: the Velodyne VLP-32C (its socket, calibration, mount, ground band, window).
    #[serde(default)]
    pub(crate) lidar: glide_lidar::LidarConfig,
    /// UGV: PACMOD over SocketCAN.
    #[serde(default)]
    pub(crate) drive_by_wire: DriveByWireConfig,
    /// UAVs: the PX4 bridge (MAVLink).
    #[serde(default)]
    pub(crate) autopilot: AutopilotConfig,
    /// UAVs: the detector on the camera's frames (ONNX Runtime, in its own process).
    #[serde(default)]
    pub(crate) detection: DetectionConfig,
    /// UAVs: the camera's intrinsics and distortion (inline, or a ROS camera_info file).
    #[serde(default)]
    pub(crate) camera: CameraConfig,
    /// UAVs: what publishes into the camera service (another process, an image folder, a
    /// V4L2 camera).
    #[serde(default)]
    pub(crate) camera_source: CameraSourceConfig,
    /// UAVs: boxes in pixels → victims, obstacles and observed ground (mount, gates, consensus).
    #[serde(default)]
    pub(crate) geolocation: GeolocationConfig,
    /// The in-vehicle shared-memory transport (iceoryx2).
    #[serde(default)]
    pub(crate) shm: ShmConfig,
    /// `--simulate` only: the live simulated world (ignored on real hardware).
    #[serde(default)]
    pub(crate) live: glide_sim_live::LiveConfig,
    /// The channel to process-isolated actors (`isolation = "process"`).
    #[serde(default)]
    pub(crate) isolation: IsolationConfig,
    /// The inter-vehicle link: the in-process hub, or Zenoh through the durable outbox.
    #[serde(default)]
    pub(crate) link: LinkConfig,
    /// The flight recorder: MCAP files of what the vehicle knew and decided. A relative
    /// `dir` is under the vehicle's state directory, as the link's outbox
    /// ([`glide_link::shell::config::default_data_dir`]).
    #[serde(default)]
    pub(crate) recorder: glide_recorder::RecorderConfig,
    /// The file this config was loaded from (absolute), for isolated children to load.
    #[serde(skip)]
    pub(crate) source: Option<PathBuf>,
    /// The `--set KEY=VALUE` settings laid over the file, which isolated children load too.
    #[serde(skip)]
    pub(crate) overrides: Vec<String>,
}

/// The actors whose core can run in a child process (`isolation = "process"`).
pub(crate) const ISOLATABLE: &[&str] = &[glide_planner::isolated::CHILD_NAME];

impl VehicleConfig {
    /// Load and validate `path`.
    pub(crate) fn load(path: &Path) -> Result<Self, ConfigError> {
        Self::load_with(path, &[])
    }

    /// Load `path` with the `--set KEY=VALUE` `settings` laid over it, and validate the whole.
    pub(crate) fn load_with(path: &Path, settings: &[String]) -> Result<Self, ConfigError> {
        let overrides = config::parse_overrides(path, settings)?;
        let mut cfg: Self = config::load_toml_with_then(path, &overrides, Self::with_fleet(path))?;
        cfg.source = Some(std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()));
        cfg.overrides = settings.to_vec();
        Ok(cfg)
    }

    /// Load `path` (with `settings` laid over it) for a subcommand: on error, say why on
    /// stderr and give the config error's exit code (2).
    pub(crate) fn load_or_exit(path: &Path, settings: &[String]) -> Result<Self, std::process::ExitCode> {
        Self::load_with(path, settings).map_err(|e| {
            eprintln!("error: {e}");
            std::process::ExitCode::from(ConfigError::EXIT_CODE)
        })
    }

    /// This vehicle's role (validated to exist at load).
    pub(crate) fn role(&self) -> Role {
        self.fleet.vehicle(&self.vehicle.name).map(|v| v.role).unwrap_or(Role::Ugv)
    }

    /// Parse from a string, for tests.
    #[cfg(test)]
    pub(crate) fn parse(src: &str) -> Result<Self, ConfigError> {
        let path = Path::new("test.toml");
        config::parse_toml_then(path, src, Self::with_fleet(path))
    }

    /// The settings of the UGV's cores (the sections of the same names).
    pub(crate) fn ugv_cores(&self) -> glide_roles::ugv::UgvConfig {
        glide_roles::ugv::UgvConfig {
            ugv: self.ugv.clone(),
            mapping: self.mapping.clone(),
            planner: self.planner.clone(),
            ordering: self.ordering.clone(),
            scout_tasking: self.scout_tasking.clone(),
            tracking: self.tracking.clone(),
            recovery: self.recovery.clone(),
            emergency_brake: self.emergency_brake.clone(),
            departure: self.departure.clone(),
        }
    }

    /// The fleet's operating area, if its file gives one (validated at load).
    pub(crate) fn area(&self) -> Option<glide_messages::Area> {
        self.fleet.area().ok().flatten()
    }

    /// Load the fleet file the vehicle file at `path` names (before the whole is validated:
    /// the vehicle must be one of the fleet's); a UAV without its own geofence takes the
    /// fleet's operating area as its fence.
    fn with_fleet(path: &Path) -> impl FnOnce(&mut Self) -> Result<(), ConfigError> + '_ {
        move |cfg| {
            cfg.fleet = FleetConfig::load_named(path, cfg.fleet_file.as_deref())?;
            // The detector's and the mission's files are relative to this file; the detector's
            // class map defaults to the role's.
            let dir = path.parent().unwrap_or(Path::new("."));
            cfg.detection = cfg.detection.clone().resolved(dir);
            cfg.camera = cfg.camera.clone().resolved(dir);
            cfg.camera_source = cfg.camera_source.clone().resolved(dir);
            cfg.autopilot = cfg.autopilot.clone().resolved(dir);
            cfg.link = cfg.link.clone().resolved(dir);
            if cfg.recorder.dir.is_relative() {
                cfg.recorder.dir = glide_link::shell::config::default_data_dir().join(&cfg.recorder.dir);
            }
            if cfg.detection.classes.is_empty() {
                cfg.detection.classes = match cfg.role() {
                    Role::UavScout => glide_detection::obstacle_classes(),
                    _ => glide_detection::victim_classes(),
                };
            }
            // Without its own `shm.prefix`, a vehicle's services are `glide/<fleet>/<vehicle>`
            // (two vehicles on one host never share one).
            if cfg.shm.prefix == ShmConfig::default().prefix {
                cfg.shm.prefix = ShmConfig::prefix_for(&cfg.fleet.name, &cfg.vehicle.name);
            }
            let area = cfg.area();
            cfg.autopilot.offboard = cfg.autopilot.offboard.clone().fence_or_area(area.as_ref());
            Ok(())
        }
    }
}

impl Validate for VehicleConfig {
    fn validate(&self, v: &mut Validator) {
        // The fleet file was validated when it was loaded.
        v.check(
            "vehicle.name",
            self.fleet.vehicle(&self.vehicle.name).is_some(),
            format!("`{}` is not one of the fleet's vehicles", self.vehicle.name),
        );
        v.section("ugv", &self.ugv);
        v.section("supervisor", &self.supervisor);
        let children = crate::tree::child_names(self.role());
        for name in self.supervisor.children.keys() {
            v.check(
                &format!("supervisor.children.{name}"),
                children.contains(&name.as_str()),
                format!("`{name}` is not an actor of this role (expected one of: {})", children.join(", ")),
            );
            v.check(
                &format!("supervisor.children.{name}.isolation"),
                self.supervisor.isolation_of(name) == Isolation::InProcess || ISOLATABLE.contains(&name.as_str()),
                format!("`{name}` cannot run in its own process (only: {})", ISOLATABLE.join(", ")),
            );
        }
        v.section("heartbeat", &self.heartbeat);
        v.section("recorder", &self.recorder);
        v.section("mapping", &self.mapping);
        v.section("planner", &self.planner);
        v.section("ordering", &self.ordering);
        v.section("scout_tasking", &self.scout_tasking);
        v.section("tracking", &self.tracking);
        v.section("recovery", &self.recovery);
        v.section("emergency_brake", &self.emergency_brake);
        v.section("departure", &self.departure);
        v.section("pose_source", &self.pose_source);
        v.section("lidar", &self.lidar);
        v.section("drive_by_wire", &self.drive_by_wire);
        v.section("autopilot", &self.autopilot);
        v.section("detection", &self.detection);
        v.check(
            "detection.enabled",
            !(self.detection.enabled && self.role() == Role::Ugv),
            "only the UAVs run a detector",
        );
        v.section("camera", &self.camera);
        v.section("camera_source", &self.camera_source);
        v.check(
            "camera_source.kind",
            !(self.camera_source.runs_a_source() && self.role() == Role::Ugv),
            "only the UAVs have a camera service",
        );
        if let Some(bytes) = self.camera_source.fixed_frame_bytes() {
            v.check(
                "camera_source.v4l2.width",
                bytes <= self.shm.camera.max_payload_bytes as u64,
                format!(
                    "a {}×{} RGB8 frame takes {bytes} bytes, more than shm.camera.max_payload_bytes ({})",
                    self.camera_source.v4l2.width, self.camera_source.v4l2.height, self.shm.camera.max_payload_bytes
                ),
            );
        }
        v.section("geolocation", &self.geolocation);
        v.section("shm", &self.shm);
        v.section("live", &self.live);
        v.check(
            "live.camera",
            !(self.live.camera && (self.camera_source.runs_a_source() || self.role() == Role::Ugv)),
            "the rendered camera is a UAV's only camera: it and `[camera_source]` would both publish the camera service",
        );
        v.section("isolation", &self.isolation);
        v.section("link", &self.link);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glide_runtime::config::ConfigErrorKind;

    #[test]
    fn minimal_config_takes_defaults() {
        let cfg = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n").unwrap();
        assert_eq!(cfg.role(), Role::Ugv);
        assert_eq!(cfg.ugv.max_speed_mps, 2.0);
    }

    #[test]
    fn supervisor_section_is_validated() {
        let cfg = VehicleConfig::parse(
            "[vehicle]\nname = \"ugv\"\n[supervisor]\nstrategy = \"rest_for_one\"\n[supervisor.children.heartbeat]\nbackoff_initial_ms = 0\n",
        )
        .unwrap();
        assert_eq!(cfg.supervisor.strategy, glide_runtime::supervisor::Strategy::RestForOne);
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[supervisor.children.tank]\nmax_restarts = 2\n")
            .unwrap_err();
        assert_eq!(e.key_path, "supervisor.children.tank");
        let e =
            VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[supervisor.children.mapping]\nisolation = \"process\"\n")
                .unwrap_err();
        assert_eq!(e.key_path, "supervisor.children.mapping.isolation");
        let cfg =
            VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[supervisor.children.planner]\nisolation = \"process\"\n")
                .unwrap();
        assert_eq!(cfg.supervisor.isolation_of("planner"), Isolation::Process);
        assert_eq!(cfg.supervisor.isolation_of("mapping"), Isolation::InProcess);
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[heartbeat]\nrate_hz = 0.0\n").unwrap_err();
        assert_eq!(e.key_path, "heartbeat.rate_hz");
        assert_eq!(e.line, Some(4));
    }

    fn shipped(file: &str) -> VehicleConfig {
        VehicleConfig::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("config").join(file)).unwrap()
    }

    #[test]
    fn shipped_ugv_file_states_the_defaults() {
        let cfg = shipped("ugv.toml");
        assert_eq!(cfg.role(), Role::Ugv);
        assert_eq!(cfg.mapping, MappingConfig::default());
        assert_eq!(cfg.planner, PlannerConfig::default());
        assert_eq!(cfg.ordering, OrderingConfig::default());
        assert_eq!(cfg.scout_tasking, ScoutTaskingConfig::default());
        assert_eq!(cfg.tracking, TrackingConfig::default());
        assert_eq!(cfg.recovery, RecoveryConfig::default());
        assert_eq!(cfg.emergency_brake, EmergencyBrakeConfig::default());
        assert_eq!(cfg.drive_by_wire, DriveByWireConfig::default());
        assert_eq!(cfg.pose_source, glide_pose::PoseSourceConfig::default());
        assert_eq!(cfg.lidar, glide_lidar::LidarConfig::default());
        assert_eq!(cfg.shm, ShmConfig::default());
        assert_eq!(cfg.live, glide_sim_live::LiveConfig::default());
        assert_eq!(cfg.isolation, IsolationConfig::default());
    }

    #[test]
    fn shipped_uav_files_differ_from_the_defaults_only_where_the_role_needs() {
        // Each UAV names its own flight controller's MAV_SYS_ID (and shares it).
        for (file, role, port, offboard, system) in
            [("uav-search.toml", Role::UavSearch, 14540, false, 2), ("uav-scout.toml", Role::UavScout, 14541, true, 3)]
        {
            let cfg = shipped(file);
            assert_eq!(cfg.role(), role);
            let mut expected = AutopilotConfig {
                connection: format!("udpin:0.0.0.0:{port}"),
                system_id: system,
                target_system_id: system,
                ..Default::default()
            };
            expected.offboard.enabled = offboard;
            assert_eq!(cfg.autopilot, expected, "{file}");
            let shm = ShmConfig { prefix: format!("glide/glide/{}", cfg.vehicle.name), ..ShmConfig::default() };
            assert_eq!(cfg.shm, shm, "{file}");
            assert_eq!(cfg.live.start, glide_sim_live::LiveConfig::default().start);
            assert_eq!(cfg.live.battery, glide_autopilot::sim::SimBatteryConfig::default(), "{file}");
            let classes = match role {
                Role::UavScout => glide_detection::obstacle_classes(),
                _ => glide_detection::victim_classes(),
            };
            let detection = DetectionConfig {
                model: PathBuf::from("/etc/glide/models/detector.onnx"),
                classes,
                ..Default::default()
            };
            assert_eq!(cfg.detection, detection, "{file}");
            assert_eq!(cfg.camera, CameraConfig::default(), "{file}");
            assert_eq!(cfg.camera_source, CameraSourceConfig::default(), "{file}: an external publisher");
            assert_eq!(cfg.geolocation, GeolocationConfig::default(), "{file}");
        }
    }

    #[test]
    fn shipped_files_link_the_three_vehicles_over_zenoh_on_distinct_loopback_ports() {
        use glide_link::shell::LinkKind;
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("config");
        let cfgs: Vec<VehicleConfig> = ["ugv.toml", "uav-search.toml", "uav-scout.toml"].map(shipped).into();
        let listens: Vec<&str> = cfgs.iter().map(|c| c.link.listen[0].as_str()).collect();
        for (i, cfg) in cfgs.iter().enumerate() {
            assert_eq!(cfg.link.kind, LinkKind::Zenoh);
            assert_eq!(cfg.link.key_file, Some(dir.join("fleet.key")), "beside the fleet file");
            assert!(listens[i].starts_with("tcp/127.0.0.1:"));
            let mut others: Vec<&str> = listens.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, l)| *l).collect();
            let mut connect: Vec<&str> = cfg.link.connect.iter().map(String::as_str).collect();
            others.sort_unstable();
            connect.sort_unstable();
            assert_eq!(connect, others, "{} connects to the other two", cfg.vehicle.name);
        }
        let mut distinct = listens.clone();
        distinct.dedup();
        assert_eq!(distinct.len(), 3);
        // A file without `[link]` runs the vehicle alone on the in-process hub.
        assert_eq!(VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n").unwrap().link.kind, LinkKind::InProcess);
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[link]\nkind = \"zenoh\"\n").unwrap_err();
        assert_eq!(e.key_path, "link.key_file");
    }

    #[test]
    fn the_shm_prefix_defaults_to_the_fleet_and_vehicle() {
        let cfg = VehicleConfig::parse("[vehicle]\nname = \"uav-scout\"\n").unwrap();
        assert_eq!(cfg.shm.prefix, format!("glide/{}/uav-scout", cfg.fleet.name));
        let own = VehicleConfig::parse("[vehicle]\nname = \"uav-scout\"\n[shm]\nprefix = \"glide/x/y\"\n").unwrap();
        assert_eq!(own.shm.prefix, "glide/x/y");
    }

    #[test]
    fn detection_paths_are_relative_to_the_file_and_only_uavs_detect() {
        let cfg =
            VehicleConfig::parse("[vehicle]\nname = \"uav-scout\"\n[detection]\nenabled = true\nmodel = \"m.onnx\"\n")
                .unwrap();
        assert_eq!(cfg.detection.model, PathBuf::from("m.onnx"), "test.toml lies in the current directory");
        assert_eq!(cfg.detection.classes, glide_detection::obstacle_classes(), "the scout's default map");
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[detection]\nenabled = true\nmodel = \"m.onnx\"\n")
            .unwrap_err();
        assert_eq!(e.key_path, "detection.enabled");
        let e = VehicleConfig::parse("[vehicle]\nname = \"uav-search\"\n[detection]\nenabled = true\n").unwrap_err();
        assert_eq!(e.key_path, "detection.model");
    }

    #[test]
    fn camera_sources_are_checked_where_they_are_written() {
        let uav = "[vehicle]\nname = \"uav-search\"\n";
        let cfg = VehicleConfig::parse(&format!(
            "{uav}[camera_source]\nkind = \"folder\"\n[camera_source.folder]\npath = \"frames\"\nrate_hz = 2.0\n"
        ))
        .unwrap();
        assert!(cfg.camera_source.runs_a_source());
        assert_eq!(cfg.camera_source.folder.path, PathBuf::from("frames"), "test.toml lies in the current directory");
        let e = VehicleConfig::parse(&format!("{uav}[camera_source]\nkind = \"folder\"\n")).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("camera_source.folder.path", Some(3)), "the section's line");
        let e = VehicleConfig::parse(&format!(
            "{uav}[camera_source]\nkind = \"folder\"\n[camera_source.folder]\npath = \"f\"\nrate_hz = -1.0\n"
        ))
        .unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("camera_source.folder.rate_hz", Some(7)));
        let e = VehicleConfig::parse(&format!("{uav}[camera_source]\nkind = \"usb\"\n")).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("camera_source.kind", Some(4)));
        let ugv =
            "[vehicle]\nname = \"ugv\"\n[camera_source]\nkind = \"folder\"\n[camera_source.folder]\npath = \"f\"\n";
        let e = VehicleConfig::parse(ugv).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("camera_source.kind", Some(4)), "only the UAVs: {e}");
    }

    #[test]
    fn a_v4l2_camera_needs_the_feature_and_must_fit_the_service() {
        let uav = "[vehicle]\nname = \"uav-scout\"\n[camera_source]\nkind = \"v4l2\"\n";
        let r = VehicleConfig::parse(uav);
        if glide_camera::V4L2_BUILT {
            r.unwrap();
        } else {
            let e = r.unwrap_err();
            assert_eq!((e.key_path.as_str(), e.line), ("camera_source.kind", Some(4)));
            assert!(e.to_string().contains("--features v4l2"), "{e}");
        }
        let big = format!("{uav}[camera_source.v4l2]\nwidth = 3840\nheight = 2160\nfourcc = \"mjpeg\"\n");
        let e = VehicleConfig::parse(&big).unwrap_err();
        if glide_camera::V4L2_BUILT {
            assert_eq!((e.key_path.as_str(), e.line), ("camera_source.v4l2.width", Some(6)));
            assert!(e.to_string().contains("max_payload_bytes (6220800)"), "{e}");
        }
    }

    #[test]
    fn a_bad_emergency_brake_value_names_its_key_and_line() {
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[emergency_brake]\ndecel_mps2 = 0.0\n").unwrap_err();
        assert_eq!(
            (e.kind, e.key_path.as_str(), e.line),
            (ConfigErrorKind::OutOfRange, "emergency_brake.decel_mps2", Some(4))
        );
        assert!(e.to_string().contains("expected 0.1 ..= 15"), "{e}");
        let e = VehicleConfig::parse("[vehicle]\nname = \"ugv\"\n[emergency_brake]\nreaction = 0.3\n").unwrap_err();
        assert_eq!(e.key_path, "emergency_brake.reaction", "unknown keys are errors: {e}");
    }

    #[test]
    fn the_senses_sections_are_validated_where_they_are_written() {
        let ugv = "[vehicle]\nname = \"ugv\"\n";
        let cfg = VehicleConfig::parse(&format!(
            "{ugv}[pose_source]\nkind = \"nmea-udp\"\nbind = \"127.0.0.1:0\"\n[lidar]\nbind = \"127.0.0.1:0\"\nwindow_side_m = 30.0\n[live]\nsenses = \"packets\"\n"
        ))
        .unwrap();
        assert_eq!(cfg.pose_source.kind, glide_pose::SourceKind::NmeaUdp);
        assert_eq!(cfg.lidar.window_side_m, 30.0);
        assert_eq!(cfg.live.senses, glide_sim_live::Senses::Packets);
        let e = VehicleConfig::parse(&format!("{ugv}[pose_source]\nkind = \"nmea-serial\"\n")).unwrap_err();
        assert_eq!(e.key_path, "pose_source.device");
        let e = VehicleConfig::parse(&format!("{ugv}[pose_source.gate]\nmax_age_s = 0.0\n")).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("pose_source.gate.max_age_s", Some(4)));
        let e = VehicleConfig::parse(&format!("{ugv}[lidar]\nmin_hits = 0\n")).unwrap_err();
        assert_eq!(e.key_path, "lidar.min_hits");
        let e = VehicleConfig::parse(&format!(
            "{ugv}[live]\nsenses = \"direct\"\n[live.fix_drop]\nafter_m = 1.0\nfor_s = 1.0\nquality = \"single\"\n"
        ))
        .unwrap_err();
        assert_eq!(e.key_path, "live.fix_drop", "a receiver's report: packets only");
    }

    #[test]
    fn the_simulated_battery_is_validated_where_it_is_written() {
        let uav = "[vehicle]\nname = \"uav-scout\"\n";
        let cfg = VehicleConfig::parse(&format!("{uav}[live.battery]\ninitial_percent = 30.0\n")).unwrap();
        assert_eq!(cfg.live.battery.initial_percent, 30.0);
        assert_eq!(cfg.live.battery.capacity_mah, glide_autopilot::sim::SimBatteryConfig::default().capacity_mah);
        let e = VehicleConfig::parse(&format!("{uav}[live.battery]\ncritical_percent = 4.0\n")).unwrap_err();
        assert_eq!((e.key_path.as_str(), e.line), ("live.battery.emergency_percent", Some(3)));
        let e = VehicleConfig::parse(&format!("{uav}[live.battery]\ncells = 0\n")).unwrap_err();
        assert_eq!(e.key_path, "live.battery.cells");
    }

    #[test]
    fn unknown_vehicle_is_out_of_range() {
        let e = VehicleConfig::parse("[vehicle]\nname = \"tank\"\n").unwrap_err();
        assert_eq!(e.kind, ConfigErrorKind::OutOfRange);
        assert_eq!(e.key_path, "vehicle.name");
        assert_eq!(e.line, Some(2));
    }
}
