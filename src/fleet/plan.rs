//! What `glide fleet --simulate` starts: for each of the fleet's three vehicles, its shipped
//! config file and the `--set` settings that put it in this run (the world, loopback ports,
//! the run's directories, the simulated cameras' size). Pure: the ports are given.

use std::path::{Path, PathBuf};

use glide_runtime::config::Role;
use glide_sim::World;

/// How the run is set up.
#[derive(Debug, Clone)]
pub(crate) struct FleetOptions {
    /// The world file (absolute).
    pub(crate) world: PathBuf,
    /// The directory of the shipped vehicle files (`ugv.toml`, `uav-search.toml`, `uav-scout.toml`).
    pub(crate) config_dir: PathBuf,
    /// Where the run's sockets, outboxes, logs and results go (absolute).
    pub(crate) run_dir: PathBuf,
    /// The detector model the UAVs run (absolute).
    pub(crate) model: PathBuf,
    /// The goal searcher's survey altitude, metres.
    pub(crate) search_altitude_m: f64,
    /// The scout's altitude (the ground vehicle's `[scout_tasking]` asks for it), metres.
    pub(crate) scout_altitude_m: f64,
    /// The simulated cameras' image size and rate.
    pub(crate) camera: (u32, u32, f64),
    /// The survey's geofence stays this far inside the world's bounds, metres.
    pub(crate) search_inset_m: f64,
    /// The simulated UAVs' GNSS error, horizontal 1σ per axis, metres.
    pub(crate) gnss_sigma_m: f64,
}

/// Loopback ports of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Ports {
    /// Zenoh listen ports: ugv, uav-search, uav-scout.
    pub(crate) link: [u16; 3],
    /// The link's fault proxies: the searcher's way to the ground vehicle, and the ground
    /// vehicle's way to the searcher (cut together to cut that pair).
    pub(crate) proxy: [u16; 2],
    /// MAVLink (the companion's `udpin` port): uav-search, uav-scout.
    pub(crate) mavlink: [u16; 2],
    /// The ground vehicle's CAN-over-UDP tunnel: its end, the simulated PACMOD's end.
    pub(crate) can: [u16; 2],
    /// The ground vehicle's pose source (NMEA) and LiDAR driver (VLP-32C packets).
    pub(crate) senses: [u16; 2],
}

impl Ports {
    /// Where the cart's twin and the ground vehicle meet.
    pub(crate) fn cart(&self) -> crate::fleet::cart::CartAddrs {
        let at = |port: u16| std::net::SocketAddr::from(([127, 0, 0, 1], port));
        crate::fleet::cart::CartAddrs {
            vehicle_can: at(self.can[0]),
            pacmod_can: at(self.can[1]),
            nmea: at(self.senses[0]),
            lidar: at(self.senses[1]),
        }
    }
}

/// The run's fleet file: the shipped one's text with the world's operating area (every
/// vehicle of the run names it).
pub(crate) fn fleet_file(shipped: &str, world: &World) -> Result<String, toml::de::Error> {
    let mut fleet: toml::Table = toml::from_str(shipped)?;
    fleet.remove("area_wgs84_deg");
    let area: Vec<toml::Value> =
        world.area.vertices().iter().map(|p| toml::Value::Array(vec![p.x.into(), p.y.into()])).collect();
    fleet.insert("area_enu_m".into(), toml::Value::Array(area));
    Ok(format!("# The fleet of one `glide fleet` run: the shipped fleet with the world's area.\n{fleet}"))
}

/// One vehicle process of the run: `glide run` as on the vehicle, against the launcher's
/// simulated hardware.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct VehiclePlan {
    /// The vehicle's name.
    pub(crate) name: String,
    /// Its role.
    pub(crate) role: Role,
    /// Its shipped config file.
    pub(crate) config: PathBuf,
    /// The `--set` settings.
    pub(crate) settings: Vec<String>,
    /// Where its twin starts: `[x, y, heading_deg]` (for a UAV, hovering at its altitude).
    pub(crate) start: [f64; 3],
    /// Its flight altitude (0 for the ground vehicle), metres.
    pub(crate) altitude_m: f64,
}

impl VehiclePlan {
    /// Its log file in the run directory.
    pub(crate) fn log(&self, run_dir: &Path) -> PathBuf {
        run_dir.join(format!("{}.log", self.name))
    }
}

/// The three vehicles of a run on `world`, in start order (the ground vehicle first).
pub(crate) fn plan(opts: &FleetOptions, world: &World, ports: Ports) -> Vec<VehiclePlan> {
    let tcp = |port: u16| format!("\"tcp/127.0.0.1:{port}\"");
    let [ugv_port, search_port, scout_port] = ports.link;
    let [search_to_ugv, ugv_to_search] = ports.proxy;
    let rt = opts.run_dir.join("rt");
    let common = |name: &str, listen: u16, connect: [u16; 2]| {
        vec![
            format!("supervisor.runtime_dir={}", toml_str(&rt)),
            format!("link.outbox_dir={}", toml_str(&opts.run_dir.join("state").join(name))),
            format!("recorder.dir={}", toml_str(&opts.run_dir.join("recordings").join(name))),
            format!("link.listen=[{}]", tcp(listen)),
            format!("link.connect=[{}, {}]", tcp(connect[0]), tcp(connect[1])),
            format!("shm.prefix=\"glide/fleet-{}/{name}\"", run_tag(&opts.run_dir)),
            format!("live.world={}", toml_str(&opts.world)),
            format!("fleet={}", toml_str(&opts.run_dir.join(FLEET_FILE))),
        ]
    };
    let s = world.start;
    let (w, h) = (world.bounds_m[0], world.bounds_m[1]);
    let (width, height, rate_hz) = opts.camera;
    // The cameras at the simulated size: the shipped 90° across the image.
    let fx = f64::from(width) / 2.0;
    let camera = vec![
        format!("camera.width={width}"),
        format!("camera.height={height}"),
        format!("camera.fx={fx}"),
        format!("camera.fy={fx}"),
        format!("camera.cx={}", f64::from(width) / 2.0 - 0.5),
        format!("camera.cy={}", f64::from(height) / 2.0 - 0.5),
        format!("camera.camera_info=\"\""),
        format!("live.camera_rate_hz={rate_hz}"),
        "detection.enabled=true".into(),
        format!("detection.model={}", toml_str(&opts.model)),
    ];
    let fence = |inset: f64| {
        format!(
            "[[{inset}, {inset}], [{}, {inset}], [{}, {}], [{inset}, {}]]",
            w - inset,
            w - inset,
            h - inset,
            h - inset
        )
    };

    let mut ugv = common("ugv", ugv_port, [ugv_to_search, scout_port]);
    ugv.extend([
        "live.announce_victims=false".into(),
        format!("scout_tasking.altitude_m={}", opts.scout_altitude_m),
        // The cart as the launcher simulates it: PACMOD through a CAN-over-UDP tunnel, the
        // GNSS receiver's NMEA and the VLP-32C's packets over UDP.
        format!(
            "drive_by_wire.can_over_udp={{ bind = \"127.0.0.1:{}\", peer = \"127.0.0.1:{}\" }}",
            ports.can[0], ports.can[1]
        ),
        "pose_source.kind=\"nmea-udp\"".into(),
        format!("pose_source.bind=\"127.0.0.1:{}\"", ports.senses[0]),
        format!("lidar.bind=\"127.0.0.1:{}\"", ports.senses[1]),
    ]);

    let mut search = common("uav-search", search_port, [search_to_ugv, scout_port]);
    search.extend(camera.clone());
    search.extend([
        format!("autopilot.connection=\"udpin:127.0.0.1:{}\"", ports.mavlink[0]),
        "autopilot.offboard.enabled=false".into(),
        format!("autopilot.offboard.geofence_enu_m={}", fence(opts.search_inset_m)),
        "autopilot.mission.enabled=true".into(),
        "autopilot.mission.auto_arm=true".into(),
        format!("autopilot.mission.altitude_m={}", opts.search_altitude_m),
        format!("autopilot.mission.max_altitude_m={}", opts.search_altitude_m.max(30.0)),
        format!("autopilot.offboard.max_altitude_m={}", opts.search_altitude_m.max(30.0)),
    ]);

    let mut scout = common("uav-scout", scout_port, [ugv_port, search_port]);
    scout.extend(camera);
    scout.extend([
        format!("autopilot.connection=\"udpin:127.0.0.1:{}\"", ports.mavlink[1]),
        "autopilot.offboard.auto_arm=true".into(),
        format!("autopilot.offboard.geofence_enu_m={}", fence(0.0)),
        // The simulated world's obstacles are the green targets ('car'); its victims (red,
        // 'pedestrian') are not obstacles.
        "detection.classes={ car = \"obstacle\" }".into(),
    ]);

    let file = |name: &str| opts.config_dir.join(format!("{name}.toml"));
    let start = [s.x, s.y, s.heading_rad.to_degrees()];
    vec![
        VehiclePlan { name: "ugv".into(), role: Role::Ugv, config: file("ugv"), settings: ugv, start, altitude_m: 0.0 },
        VehiclePlan {
            name: "uav-search".into(),
            role: Role::UavSearch,
            config: file("uav-search"),
            settings: search,
            start: [s.x + 2.0, s.y, start[2]],
            altitude_m: opts.search_altitude_m,
        },
        VehiclePlan {
            name: "uav-scout".into(),
            role: Role::UavScout,
            config: file("uav-scout"),
            settings: scout,
            start: [s.x - 2.0, s.y, start[2]],
            altitude_m: opts.scout_altitude_m,
        },
    ]
}

/// The run's fleet file's name in the run directory.
pub(crate) const FLEET_FILE: &str = "fleet.toml";

/// `path` as a TOML basic string (JSON's escapes are TOML's).
fn toml_str(path: &Path) -> String {
    serde_json::Value::String(path.display().to_string()).to_string()
}

/// A short tag naming the run in shared-memory service names (two runs on one host never
/// share a service).
fn run_tag(run_dir: &Path) -> String {
    let h = run_dir
        .display()
        .to_string()
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325_u64, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3));
    format!("{:08x}", h as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VehicleConfig;

    fn options(dir: &Path) -> FleetOptions {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        FleetOptions {
            world: root.join("config/worlds/linear-barrier.toml"),
            config_dir: root.join("config"),
            run_dir: dir.to_path_buf(),
            model: root.join("models/squares-640.onnx"),
            search_altitude_m: 25.0,
            scout_altitude_m: 15.0,
            camera: (640, 360, 10.0),
            search_inset_m: 5.0,
            gnss_sigma_m: 0.3,
        }
    }

    #[test]
    fn every_vehicle_loads_with_its_settings_and_they_reach_each_other() {
        let dir = tempfile::tempdir().unwrap();
        let opts = options(dir.path());
        let world = World::load(&opts.world).unwrap();
        let ports = Ports {
            link: [1001, 1002, 1003],
            proxy: [1004, 1005],
            mavlink: [1006, 1007],
            can: [1008, 1009],
            senses: [1010, 1011],
        };
        let shipped = std::fs::read_to_string(opts.config_dir.join("fleet.toml")).unwrap();
        std::fs::write(dir.path().join(FLEET_FILE), fleet_file(&shipped, &world).unwrap()).unwrap();
        let vehicles = plan(&opts, &world, ports);
        assert_eq!(vehicles.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["ugv", "uav-search", "uav-scout"]);
        let cfgs: Vec<VehicleConfig> = vehicles
            .iter()
            .map(|v| VehicleConfig::load_with(&v.config, &v.settings).unwrap_or_else(|e| panic!("{}: {e}", v.name)))
            .collect();
        for (v, cfg) in vehicles.iter().zip(&cfgs) {
            assert_eq!(cfg.role(), v.role);
            assert_eq!(cfg.live.world.as_deref(), Some(opts.world.as_path()));
            assert!(cfg.shm.prefix.ends_with(&format!("/{}", v.name)), "{}", cfg.shm.prefix);
        }
        // The searcher reaches the ground vehicle only through the fault proxy, and the
        // ground vehicle the searcher too; everyone else directly.
        assert_eq!(cfgs[1].link.connect, ["tcp/127.0.0.1:1004", "tcp/127.0.0.1:1003"]);
        assert_eq!(cfgs[0].link.connect, ["tcp/127.0.0.1:1005", "tcp/127.0.0.1:1003"]);
        assert_eq!(cfgs[2].link.connect, ["tcp/127.0.0.1:1001", "tcp/127.0.0.1:1002"]);
        assert!(!cfgs[0].live.announce_victims, "the ground vehicle learns victims from the search");
        assert_eq!(cfgs[0].live.senses, glide_sim_live::Senses::Packets, "the cart's own pose source and LiDAR run");
        // The ground vehicle reaches the cart's twin through the tunnel and the sensors' ports.
        let tunnel = cfgs[0].drive_by_wire.can_over_udp.as_ref().expect("the CAN tunnel");
        assert_eq!((tunnel.bind.as_str(), tunnel.peer.as_str()), ("127.0.0.1:1008", "127.0.0.1:1009"));
        assert_eq!(cfgs[0].pose_source.bind, "127.0.0.1:1010");
        assert_eq!(cfgs[0].lidar.bind, "127.0.0.1:1011");
        // The run's fleet file gives everyone the world's operating area.
        for cfg in &cfgs {
            assert_eq!(cfg.area().map(|a| a.vertices().to_vec()), Some(world.area.vertices().to_vec()));
        }
        assert!(cfgs[1].autopilot.mission.enabled && !cfgs[1].autopilot.offboard.enabled);
        assert!(cfgs[1].detection.enabled && cfgs[2].detection.enabled);
        assert_eq!((cfgs[1].camera.width, cfgs[1].camera.height), (640, 360));
    }
}
