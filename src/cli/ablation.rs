//! `glide ablation`: the paper's Table I on generated worlds, or its Table II on the hardware
//! scenes' world files, over all cores; the table beside the paper's, every trial as CSV,
//! cells and trials as JSON, the table as a chart and a trajectories picture.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use glide_runtime::config::ConfigError;
use glide_sim::figures::bars;
use glide_sim::hardware::{self, HardwareSpec};
use glide_sim::{ablation, generate, Difficulty, PerceptionMode, SimConfig, World};
use indicatif::{ProgressBar, ProgressStyle};

use super::figures::{write_svg_and_png, write_trajectories};
use super::sim::{load_sim_config, write_file};

/// Which table to reproduce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Scenes {
    /// Table I: generated easy and hard worlds, λ 1.0 and 2.5.
    Generated,
    /// Table II: the hardware scenes' world files (U corridor, line barrier), λ 1.0, starts
    /// jittered by the config's `start_jitter_m`.
    Hardware,
}

/// Arguments of `glide ablation`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// Which table: generated (Table I) or hardware (Table II).
    #[arg(long, value_enum, default_value = "generated")]
    scenes: Scenes,
    /// Trials per table cell (default: 40 for Table I; 10 for Table II, as the paper).
    #[arg(long)]
    trials: Option<usize>,
    /// Base seed: trial k uses seed + k (Table I: the worlds generated from it; Table II: the
    /// start jitter).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: the available parallelism).
    #[arg(long)]
    jobs: Option<usize>,
    /// Scout perception: ideal (the paper's) or field.
    #[arg(long, default_value = "ideal")]
    perception: PerceptionMode,
    /// Simulation config (step, timeouts, sensors); defaults to config/sim.toml when present.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The folder holding the hardware scenes' world files (u-corridor.toml,
    /// linear-barrier.toml).
    #[arg(long, default_value = "config/worlds")]
    worlds: PathBuf,
    /// The world of the trajectories picture (default: Table I's first hard world; with
    /// `--scenes hardware`, each scene).
    #[arg(long)]
    figure_world: Option<PathBuf>,
    /// Where to write the results: ablation.{csv,json,svg,png} (Table I) or
    /// ablation-hardware.{csv,json,svg,png} (Table II), and trajectories-<world>.{svg,png}.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// A table ready to print and write.
struct Output {
    stem: &'static str,
    table: String,
    csv: String,
    json: Result<String, serde_json::Error>,
    chart_title: String,
    groups: Vec<bars::BarGroup>,
    trials: usize,
}

pub(crate) fn main(args: Args) -> ExitCode {
    let base = match load_sim_config(args.config.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(ConfigError::EXIT_CODE);
        }
    };
    let trials = args.trials.unwrap_or(match args.scenes {
        Scenes::Generated => 40,
        Scenes::Hardware => 10,
    });
    if trials == 0 {
        eprintln!("error: --trials must be at least 1");
        return ExitCode::from(ConfigError::EXIT_CODE);
    }
    let load = |path: &Path| {
        World::load(path).map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(ConfigError::EXIT_CODE)
        })
    };
    let figure_world = match args.figure_world.as_deref().map(load).transpose() {
        Ok(w) => w,
        Err(code) => return code,
    };
    let scenes = match args.scenes {
        Scenes::Generated => Vec::new(),
        Scenes::Hardware => match hardware::load_scenes(&args.worlds) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(ConfigError::EXIT_CODE);
            }
        },
    };
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(0) };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let started = std::time::Instant::now();
    // The trajectories pictures: (world, the config its runs use).
    let mut pictures: Vec<(World, SimConfig)> = Vec::new();
    let perception_cfg = SimConfig { seed: args.seed, perception: args.perception, ..base.clone() };
    let out = match args.scenes {
        Scenes::Generated => {
            let spec = ablation::AblationSpec { trials, seed: args.seed, jobs, perception: args.perception, base };
            let a = ablation::run(&spec, &progress);
            match figure_world {
                Some(w) => pictures.push((w, perception_cfg)),
                None => pictures.push((
                    generate(Difficulty::Hard, args.seed).world,
                    SimConfig { start_jitter_m: 0.0, ..perception_cfg },
                )),
            }
            Output {
                stem: "ablation",
                table: a.table(),
                csv: a.csv(),
                json: serde_json::to_string_pretty(&a),
                chart_title: format!(
                    "Table I (generated worlds): ours beside the paper's\n{trials} trials per cell, seed {}, {:?} perception",
                    a.seed,
                    a.perception
                ),
                groups: a.bar_groups(),
                trials: a.runs.len(),
            }
        }
        Scenes::Hardware => {
            let spec = HardwareSpec {
                scenes,
                settings: hardware::SETTINGS.to_vec(),
                trials,
                seed: args.seed,
                jobs,
                perception: args.perception,
                base,
            };
            let a = hardware::run(&spec, &progress);
            match figure_world {
                Some(w) => pictures.push((w, perception_cfg)),
                None => pictures.extend(spec.scenes.iter().map(|(_, w)| (w.clone(), perception_cfg.clone()))),
            }
            Output {
                stem: "ablation-hardware",
                table: a.table(),
                csv: a.csv(),
                json: serde_json::to_string_pretty(&a),
                chart_title: format!(
                    "Table II (hardware scenes): ours beside the paper's\n{trials} trials per cell, seed {}, λ 1, start ± {} m, {:?} perception",
                    a.seed, a.start_jitter_m, a.perception
                ),
                groups: a.bar_groups(),
                trials: a.runs.len(),
            }
        }
    };
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    print!("{}", out.table);
    println!("{} trials in {wall:.1} s wall on {jobs} threads", out.trials);
    let json_text = match out.json {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let csv = args.out.join(format!("{}.csv", out.stem));
    let json = args.out.join(format!("{}.json", out.stem));
    for (path, bytes) in [(&csv, out.csv.as_bytes()), (&json, json_text.as_bytes())] {
        if let Err(e) = write_file(path, bytes) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    println!("wrote {} and {}", csv.display(), json.display());
    let mut written = Vec::new();
    match write_svg_and_png(&args.out, out.stem, &bars::render(&out.chart_title, &out.groups)) {
        Ok(paths) => written.extend(paths),
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    for (world, cfg) in &pictures {
        match write_trajectories(&args.out, world, cfg) {
            Ok(paths) => written.extend(paths),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("figures {}", names.join(", "));
    ExitCode::SUCCESS
}
