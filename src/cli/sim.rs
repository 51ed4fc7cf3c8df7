//! `glide sim`: one lock-step GLIDE mission on a world file, its summary, and its picture.

pub(crate) mod mcap;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use glide_runtime::config::ConfigError;
use glide_sim::mission::{flow_setup, run_mission, run_mission_tapped, RunOptions};
use glide_sim::svg::{render, Picture};
use glide_sim::{PerceptionMode, Setting, SimConfig, TruthGrid, World};

/// The simulation config read when `--config` is not given (if it exists).
pub(crate) const DEFAULT_SIM_CONFIG: &str = "config/sim.toml";

/// Arguments of `glide sim`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Simulation config (TOML); defaults to config/sim.toml when present.
    #[arg(long)]
    config: Option<PathBuf>,
    /// World file (overrides the config's `world`).
    #[arg(long)]
    world: Option<PathBuf>,
    /// What the ground vehicle knows: gt, local or glide.
    #[arg(long)]
    setting: Option<Setting>,
    /// The planner's heading weight λ.
    #[arg(long)]
    lambda: Option<f64>,
    /// Trial seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Scout perception: ideal or field.
    #[arg(long)]
    perception: Option<PerceptionMode>,
    /// Print one JSON result line instead of the summary.
    #[arg(long)]
    json: bool,
    /// Where to write the picture (SVG).
    #[arg(long, default_value = "out/sim.svg")]
    svg: PathBuf,
    /// Where to write the picture as PNG too (`none`: no PNG).
    #[arg(long, default_value = "out/sim.png")]
    png: PathBuf,
    /// Write every drive-by-wire frame as a `candump -L` log, stamped in simulated time.
    #[arg(long)]
    can_log: Option<PathBuf>,
    /// Write the flight recording (MCAP: every core's inputs and outputs for `glide
    /// replay`, and views for Foxglove), stamped in simulated time from 2025-01-01T00:00:00Z.
    #[arg(long)]
    mcap: Option<PathBuf>,
    /// Seconds of simulated time between the recording's keyframes (every node's state,
    /// where `glide replay --extract` slices start); 0: none.
    #[arg(long, value_name = "SECONDS", default_value_t = glide_sim::record::KEYFRAME_EVERY_US as f64 / 1e6, value_parser = keyframe_seconds)]
    keyframe_every: f64,
}

/// A keyframe interval: finite, not negative.
fn keyframe_seconds(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("`{text}` is not a number of seconds (0 or more)")),
    }
}

/// Load the simulation config and the vehicle file it names: `path`, else config/sim.toml
/// if it exists, else defaults (which are what config/ugv.toml states).
pub(crate) fn load_sim_config(path: Option<&Path>) -> Result<SimConfig, ConfigError> {
    match path {
        Some(p) => SimConfig::load(p),
        None if Path::new(DEFAULT_SIM_CONFIG).exists() => SimConfig::load(Path::new(DEFAULT_SIM_CONFIG)),
        None => Ok(SimConfig::default()),
    }
}

pub(crate) fn main(args: Args) -> ExitCode {
    let mut cfg = match load_sim_config(args.config.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    };
    if let Some(s) = args.setting {
        cfg.setting = s;
    }
    if let Some(l) = args.lambda {
        if !(l.is_finite() && (0.0..=100.0).contains(&l)) {
            eprintln!("error: --lambda {l} is out of range: expected 0 ..= 100");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
        cfg.lambda = l;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    if let Some(p) = args.perception {
        cfg.perception = p;
    }
    let world_path = args.world.clone().unwrap_or_else(|| PathBuf::from(&cfg.world));
    let world = match World::load(&world_path) {
        Ok(w) => w,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    };
    let truth = TruthGrid::new(&world, 0.5);
    let recording = match &args.mcap {
        Some(path) => match start_recording(path, &world, &cfg, args.keyframe_every) {
            Ok(tap) => Some(tap),
            Err(e) => {
                eprintln!("error: cannot record {}: {e}", path.display());
                return ExitCode::FAILURE;
            }
        },
        None => None,
    };
    let started = std::time::Instant::now();
    let opts = RunOptions { trace: true, can_log: args.can_log.is_some() };
    let (result, trace) = match &recording {
        Some(tap) => run_mission_tapped(&world, &truth, &cfg, opts, Box::new(tap.clone())),
        None => run_mission(&world, &truth, &cfg, opts),
    };
    let wall = started.elapsed();
    if let (Some(tap), Some(path)) = (&recording, &args.mcap) {
        if let Err(e) = tap.finish() {
            eprintln!("error: cannot record {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    if let Some(path) = &args.can_log {
        if let Err(e) = write_file(path, trace.can_log.as_deref().unwrap_or_default()) {
            eprintln!("error: cannot write the CAN log {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    let title = format!(
        "{} | {} | λ {} | seed {} | {} in {:.1} s, {:.1} m",
        world.name,
        cfg.setting.title(),
        cfg.lambda,
        cfg.seed,
        match result.failure {
            None => "reached".to_owned(),
            Some(f) => format!("failed ({f})"),
        },
        result.duration_s,
        result.distance_m
    );
    let (cells, w, h, res) = &trace.known;
    let svg = render(
        &world,
        &Picture {
            title,
            known: Some((cells, *w, *h, *res)),
            ugv: &trace.ugv,
            scout: &trace.scout,
            failure_at: result.failure.map(|_| trace.end),
        },
    );
    if let Err(e) = write_file(&args.svg, svg.as_bytes()) {
        eprintln!("error: cannot write the picture {}: {e}", args.svg.display());
        return ExitCode::FAILURE;
    }
    let png = (args.png.as_os_str() != "none").then_some(&args.png);
    if let Some(path) = png {
        let written = crate::png::svg_to_png(&svg, 2.0)
            .map_err(|e| e.to_string())
            .and_then(|bytes| write_file(path, &bytes).map_err(|e| e.to_string()));
        if let Err(e) = written {
            eprintln!("error: cannot write the picture {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    if args.json {
        match serde_json::to_string(&result) {
            Ok(line) => println!("{line}"),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    } else {
        println!("GLIDE lock-step mission on `{}` ({})", world.name, world_path.display());
        println!(
            "  setting          {} (λ {}, seed {}, {:?} perception)",
            cfg.setting.title(),
            cfg.lambda,
            cfg.seed,
            cfg.perception
        );
        match result.failure {
            None => println!(
                "  result           SUCCESS: {}/{} victims reached",
                result.victims_reached, result.victims_total
            ),
            Some(f) => println!(
                "  result           FAILED ({f}): {}/{} victims reached",
                result.victims_reached, result.victims_total
            ),
        }
        if result.standoff_arrivals > 0 {
            println!(
                "  standoff         {} victim(s) reached from the closest drivable pose",
                result.standoff_arrivals
            );
        }
        if result.victims_unreachable > 0 {
            println!(
                "  unreachable      {} victim(s) given up: no way to them inside the operating area",
                result.victims_unreachable
            );
        }
        println!(
            "  duration         {:.1} s simulated (limit {:.0} s), {:.2} s wall",
            result.duration_s,
            result.time_limit_s,
            wall.as_secs_f64()
        );
        println!("  distance         {:.1} m driven", result.distance_m);
        println!("  replans          {}", result.replans);
        println!(
            "  scout distance   {:.1} m flown, {} MAVLink setpoints, {} obstacle reports",
            result.scout_distance_m, result.scout_setpoints, result.obstacle_reports
        );
        println!("  drive-by-wire    {} CAN frames to PACMOD", result.can_frames);
        match png {
            Some(p) => println!("  picture          {}, {}", args.svg.display(), p.display()),
            None => println!("  picture          {}", args.svg.display()),
        }
        if let Some(p) = &args.can_log {
            println!("  CAN log          {}", p.display());
        }
        if let (Some(tap), Some(p)) = (&recording, &args.mcap) {
            let (messages, bytes) = tap.written();
            println!("  recording        {}: {messages} messages, {bytes} bytes before compression", p.display());
        }
    }
    if result.success {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

/// The flight recording of a trial of `world` under `cfg` at `path`: the flow's setup, the
/// vehicle file's text and the simulated PX4's datum in its metadata, a keyframe every
/// `keyframe_every_s` of simulated time (0: none).
fn start_recording(
    path: &Path,
    world: &World,
    cfg: &SimConfig,
    keyframe_every_s: f64,
) -> Result<mcap::McapTap, String> {
    let setup = flow_setup(world, cfg);
    let config_text = std::fs::read_to_string(&cfg.vehicle).unwrap_or_else(|_| format!("{:#?}", cfg.ugv));
    let datum = glide_runtime::config::Datum::default();
    let datum = (datum.latitude_deg, datum.longitude_deg, datum.altitude_m);
    let keyframe_every_us = Some((keyframe_every_s * 1e6).round() as u64).filter(|&us| us > 0);
    mcap::McapTap::create(path, &setup, &config_text, datum, keyframe_every_us).map_err(|e| e.to_string())
}

/// Write `bytes` to `path`, creating its directory.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, bytes)
}
