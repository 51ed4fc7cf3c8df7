//! `glide fleet --simulate --world FILE`: the whole fleet, three vehicle processes, on one
//! host against the simulated world; `glide fleet stop` ends a running one cleanly.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use glide_runtime::config::ConfigError;

use crate::fleet::plan::FleetOptions;

/// Arguments of `glide fleet`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct Args {
    /// `stop`: end the fleet run in `--out`.
    #[command(subcommand)]
    command: Option<Sub>,
    #[command(flatten)]
    run: RunArgs,
}

/// The subcommands of `glide fleet`.
#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Stop the running fleet in `--out`: its vehicles stop in order and it writes its summary.
    Stop {
        /// The run directory of the fleet to stop.
        #[arg(long, default_value_os_t = crate::fleet::default_run_dir())]
        out: PathBuf,
    },
}

/// Arguments of a fleet run.
#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Run against the simulated world (the only way to run the fleet on one host).
    #[arg(long)]
    simulate: bool,
    /// The world file.
    #[arg(long, default_value = "config/worlds/linear-barrier.toml")]
    world: PathBuf,
    /// The shipped vehicle files (`ugv.toml`, `uav-search.toml`, `uav-scout.toml`).
    #[arg(long, default_value = "config")]
    config_dir: PathBuf,
    /// The run directory: sockets, outboxes, each vehicle's log, `summary.json`, the picture.
    #[arg(long, default_value_os_t = crate::fleet::default_run_dir())]
    out: PathBuf,
    /// The detector model the UAVs run on the rendered cameras.
    #[arg(long, default_value = "models/squares-640.onnx")]
    model: PathBuf,
    /// Inject the faults (detector killed, searcher link cut, scout process killed).
    #[arg(long)]
    chaos: bool,
    /// Give up after this long, seconds.
    #[arg(long, default_value_t = 600.0)]
    timeout_s: f64,
    /// The goal searcher's survey altitude, metres.
    #[arg(long, default_value_t = 25.0)]
    search_altitude_m: f64,
    /// The simulated UAVs' GNSS error (horizontal, 1σ per axis, metres; a slowly wandering
    /// error, as a single-band receiver's; 0: exact, as RTK fixed).
    #[arg(long, default_value_t = 0.3)]
    gnss_sigma_m: f64,
}

pub(crate) fn main(args: Args) -> ExitCode {
    match args.command {
        Some(Sub::Stop { out }) => stop(&out),
        None => run(args.run),
    }
}

fn run(args: RunArgs) -> ExitCode {
    if !args.simulate {
        eprintln!("error: `glide fleet` runs the simulated fleet only: add --simulate (on the vehicles, `glide run`)");
        return ExitCode::from(ConfigError::EXIT_CODE);
    }
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    for (what, p) in [("world", &args.world), ("model", &args.model)] {
        if !p.is_file() {
            eprintln!("error: --{what}: no file at {} (the model comes from scripts/setup)", p.display());
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    }
    let opts = FleetOptions {
        world: absolute(&args.world),
        config_dir: absolute(&args.config_dir),
        run_dir: absolute(&args.out),
        model: absolute(&args.model),
        search_altitude_m: args.search_altitude_m,
        scout_altitude_m: 15.0,
        camera: (640, 360, 10.0),
        search_inset_m: 5.0,
        gnss_sigma_m: args.gnss_sigma_m,
    };
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().thread_name("glide-fleet").build() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    match runtime.block_on(crate::fleet::run(opts, args.chaos, args.timeout_s)) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(crate::fleet::FleetError::Config(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(ConfigError::EXIT_CODE)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Ask the launcher of the run in `out` to stop (SIGTERM), as Ctrl-C does.
fn stop(out: &Path) -> ExitCode {
    let file = out.join("fleet.pid");
    let pid = match std::fs::read_to_string(&file).map(|s| s.trim().parse::<i32>()) {
        Ok(Ok(pid)) => pid,
        _ => {
            eprintln!("error: no fleet runs in {} (no {})", out.display(), file.display());
            return ExitCode::FAILURE;
        }
    };
    // SAFETY: kill(2) has no memory-safety preconditions.
    if unsafe { libc::kill(pid, libc::SIGTERM) } != 0 {
        eprintln!("error: the fleet's launcher (pid {pid}) is not running: {}", std::io::Error::last_os_error());
        return ExitCode::FAILURE;
    }
    println!("fleet in {} (launcher pid {pid}) asked to stop", out.display());
    ExitCode::SUCCESS
}
