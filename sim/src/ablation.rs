//! The paper's Table I: difficulty (easy, hard) x λ (1.0, 2.5) x setting (GT map, Local,
//! GLIDE, and the window-only Local for comparison) x trials, on generated worlds, over all
//! cores.
//!
//! Trial `k` of a difficulty uses the world `generate(difficulty, seed + k)` in every
//! setting and for both λ (paired comparison, as in the paper), and the trial's seed for the
//! perception noise. Generated worlds already draw the start within ± 5 m, so no extra
//! jitter is added.

use serde::{Deserialize, Serialize};

pub use crate::cell_stats::Paired;
use crate::cell_stats::{self, CellStats};
use crate::figures::bars::BarGroup;
use crate::generator::{generate, Difficulty};
use crate::mission::{run_mission, MissionResult, RunOptions};
use crate::paper::{self, PaperCell};
use crate::pool::run_items;
use crate::time_use::TimeUse;
use crate::{PerceptionMode, Setting, SimConfig, TruthGrid};

/// The λ values of the table.
pub const LAMBDAS: [f64; 2] = [1.0, 2.5];

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct AblationSpec {
    /// Trials per cell.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// Worker threads.
    pub jobs: usize,
    /// Scout perception.
    pub perception: PerceptionMode,
    /// Everything else (setting, λ and seed are overridden per trial).
    pub base: SimConfig,
}

/// One trial's identity and result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Difficulty.
    pub difficulty: Difficulty,
    /// Trial index.
    pub index: usize,
    /// Result.
    pub result: MissionResult,
}

/// The aggregate of one table cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Difficulty.
    pub difficulty: Difficulty,
    /// λ.
    pub lambda: f64,
    /// Setting.
    pub setting: Setting,
    /// Trials run.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// Success rate, percent.
    pub success_pct: f64,
    /// Mean duration of the successful trials, seconds.
    pub duration_s: f64,
    /// Mean driven distance of the successful trials, metres.
    pub distance_m: f64,
    /// Failures by reason: timeout, collision, no path, immobilised, a mission boundary
    /// broken (left the area, stopped short, a reachable victim given up).
    pub failures: [usize; 5],
    /// The success rate's Wilson 95 % interval, percent.
    pub success_ci95_pct: [f64; 2],
    /// The paper's figures for this cell (Table I).
    pub paper: Option<PaperCell>,
    /// Against GT on the same worlds (GLIDE and Local; `None` for GT itself).
    pub paired_vs_gt: Option<Paired>,
    /// Where the cell's time went, summed over its trials, seconds.
    pub time_use_s: TimeUse,
}

/// The whole ablation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ablation {
    /// Trials per cell.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// Perception.
    pub perception: PerceptionMode,
    /// Table cells, in table order (difficulty, λ, setting).
    pub cells: Vec<Cell>,
    /// Every trial.
    pub runs: Vec<Trial>,
}

impl Cell {
    /// The cell's aggregate figures.
    pub fn stats(&self) -> CellStats {
        CellStats {
            trials: self.trials,
            successes: self.successes,
            success_pct: self.success_pct,
            duration_s: self.duration_s,
            distance_m: self.distance_m,
            failures: self.failures,
            success_ci95_pct: self.success_ci95_pct,
            time_use_s: self.time_use_s,
        }
    }
}

/// Every (difficulty, λ, setting) in table order.
pub fn cells_in_order() -> Vec<(Difficulty, f64, Setting)> {
    let mut v = Vec::new();
    for d in Difficulty::ALL {
        for l in LAMBDAS {
            for s in Setting::ALL {
                v.push((d, l, s));
            }
        }
    }
    v
}

/// Run the ablation. `progress(done, total)` is called after every trial, from the worker
/// threads.
pub fn run(spec: &AblationSpec, progress: &(dyn Fn(usize, usize) + Sync)) -> Ablation {
    // Work items: (difficulty, trial) share one world; each runs all eight (λ, setting).
    let items: Vec<(Difficulty, usize)> =
        Difficulty::ALL.iter().flat_map(|&d| (0..spec.trials).map(move |k| (d, k))).collect();
    let total = items.len() * LAMBDAS.len() * Setting::ALL.len();
    let work = |&(difficulty, index): &(Difficulty, usize), tick: &dyn Fn()| {
        let trial_seed = spec.seed.wrapping_add(index as u64);
        let world = generate(difficulty, trial_seed).world;
        let truth = TruthGrid::new(&world, 0.5);
        let mut out = Vec::with_capacity(LAMBDAS.len() * Setting::ALL.len());
        for lambda in LAMBDAS {
            for setting in Setting::ALL {
                let cfg = SimConfig {
                    setting,
                    lambda,
                    seed: trial_seed,
                    start_jitter_m: 0.0,
                    perception: spec.perception,
                    ..spec.base.clone()
                };
                let (result, _) = run_mission(&world, &truth, &cfg, RunOptions::default());
                out.push(Trial { difficulty, index, result });
                tick();
            }
        }
        out
    };
    let runs = run_items(&items, spec.jobs, &work, &|n| progress(n, total));
    let cells = cells_in_order().into_iter().map(|(d, l, s)| aggregate(&runs, d, l, s)).collect();
    Ablation { trials: spec.trials, seed: spec.seed, perception: spec.perception, cells, runs }
}

fn aggregate(runs: &[Trial], difficulty: Difficulty, lambda: f64, setting: Setting) -> Cell {
    let of = |s: Setting| -> Vec<&Trial> {
        runs.iter()
            .filter(|t| t.difficulty == difficulty && t.result.lambda == lambda && t.result.setting == s)
            .collect()
    };
    let these = of(setting);
    let stats = CellStats::of(&these.iter().map(|t| &t.result).collect::<Vec<_>>());
    let gt = of(Setting::Gt);
    let pairs: Vec<(&MissionResult, &MissionResult)> =
        these.iter().filter_map(|t| Some((&t.result, &gt.iter().find(|g| g.index == t.index)?.result))).collect();
    Cell {
        difficulty,
        lambda,
        setting,
        trials: stats.trials,
        successes: stats.successes,
        success_pct: stats.success_pct,
        duration_s: stats.duration_s,
        distance_m: stats.distance_m,
        failures: stats.failures,
        success_ci95_pct: stats.success_ci95_pct,
        paper: paper::table1(difficulty, lambda, setting),
        paired_vs_gt: (setting != Setting::Gt).then(|| Paired::of(&pairs)).flatten(),
        time_use_s: stats.time_use_s,
    }
}

impl Ablation {
    /// The table in the paper's layout, ours beside the paper's cell by cell: each figure
    /// with the paper's in brackets and the difference, the success rate's 95 % interval,
    /// and GLIDE's and Local's distance and duration against GT on the same worlds.
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Table I reproduced: {} trials per cell, seed {}, {:?} perception (in brackets: the paper's Table I, then our difference)",
            self.trials, self.seed, self.perception
        );
        let _ = writeln!(s, "{:<5} {:>3}  {:<7}  {}", "world", "λ", "set", cell_stats::header());
        for c in &self.cells {
            let _ = writeln!(
                s,
                "{:<5} {:>3.1}  {:<7}  {}",
                c.difficulty.name(),
                c.lambda,
                c.setting.title(),
                cell_stats::row(&c.stats(), c.paper, c.paired_vs_gt)
            );
        }
        s
    }

    /// Every trial as CSV.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "difficulty,trial,lambda,setting,success,failure,duration_s,distance_m,replans,scout_distance_m,seed,trajectory_hash\n",
        );
        for t in &self.runs {
            let r = &t.result;
            s.push_str(&format!(
                "{},{},{},{},{},{},{:.3},{:.3},{},{:.3},{},{:016x}\n",
                t.difficulty.name(),
                t.index,
                r.lambda,
                r.setting.name(),
                r.success,
                r.failure.map_or(String::new(), |f| f.to_string()),
                r.duration_s,
                r.distance_m,
                r.replans,
                r.scout_distance_m,
                r.seed,
                r.trajectory_hash
            ));
        }
        s
    }

    /// The cells as the bar chart shows them ([`crate::figures::bars`]).
    pub fn bar_groups(&self) -> Vec<BarGroup> {
        self.cells
            .iter()
            .map(|c| BarGroup {
                label: format!("{} λ{} {}", c.difficulty.name(), c.lambda, c.setting.title()),
                success_pct: c.success_pct,
                success_ci95_pct: c.success_ci95_pct,
                distance_m: c.distance_m,
                paper: c.paper,
            })
            .collect()
    }

    /// The cell for a (difficulty, λ, setting).
    pub fn cell(&self, difficulty: Difficulty, lambda: f64, setting: Setting) -> Option<&Cell> {
        self.cells.iter().find(|c| c.difficulty == difficulty && c.lambda == lambda && c.setting == setting)
    }
}
