//! The paper's Table I: difficulty (easy, hard) x λ (1.0, 2.5) x setting (GT map, Local,
//! GLIDE, and the window-only Local for comparison) x trials, on generated worlds, over all
//! cores.
//!
//! Trial `k` of a difficulty uses the world `generate(difficulty, seed + k)` in every
//! setting and for both λ (paired comparison, as in the paper), and the trial's seed for the
//! perception noise. Generated worlds already draw the start within ± 5 m, so no extra
//! jitter is added.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use crate::generator::{generate, Difficulty};
use crate::mission::{run_mission, Failure, MissionResult, RunOptions};
use crate::paper::{self, PaperCell};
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

/// A setting against GT on the same worlds, over the worlds where both succeeded: a setting
/// cannot look short by failing its long detours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Paired {
    /// Worlds where both succeeded.
    pub worlds: usize,
    /// Mean of the per-world distance ratios (setting / GT).
    pub distance_ratio: f64,
    /// Mean of the per-world duration ratios (setting / GT).
    pub duration_ratio: f64,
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
    // Work items: (difficulty, trial) share one world; each runs all six (λ, setting).
    let items: Vec<(Difficulty, usize)> =
        Difficulty::ALL.iter().flat_map(|&d| (0..spec.trials).map(move |k| (d, k))).collect();
    let total = items.len() * LAMBDAS.len() * Setting::ALL.len();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let out: Mutex<Vec<Trial>> = Mutex::new(Vec::with_capacity(total));
    let jobs = spec.jobs.max(1).min(items.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(difficulty, index)) = items.get(i) else { break };
                let trial_seed = spec.seed.wrapping_add(index as u64);
                let world = generate(difficulty, trial_seed).world;
                let truth = TruthGrid::new(&world, 0.5);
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
                        out.lock().unwrap_or_else(|p| p.into_inner()).push(Trial { difficulty, index, result });
                        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                        progress(n, total);
                    }
                }
            });
        }
    });
    let mut runs = out.into_inner().unwrap_or_else(|p| p.into_inner());
    // Threads finish in any order: sort for a reproducible report.
    runs.sort_by(|a, b| {
        (a.difficulty, a.index, a.result.lambda.to_bits(), a.result.setting).cmp(&(
            b.difficulty,
            b.index,
            b.result.lambda.to_bits(),
            b.result.setting,
        ))
    });
    let cells = cells_in_order().into_iter().map(|(d, l, s)| aggregate(&runs, d, l, s)).collect();
    Ablation { trials: spec.trials, seed: spec.seed, perception: spec.perception, cells, runs }
}

fn aggregate(runs: &[Trial], difficulty: Difficulty, lambda: f64, setting: Setting) -> Cell {
    let these: Vec<&MissionResult> = runs
        .iter()
        .filter(|t| t.difficulty == difficulty && t.result.lambda == lambda && t.result.setting == setting)
        .map(|t| &t.result)
        .collect();
    let ok: Vec<&&MissionResult> = these.iter().filter(|r| r.success).collect();
    let mean = |f: &dyn Fn(&MissionResult) -> f64| {
        if ok.is_empty() {
            f64::NAN
        } else {
            ok.iter().map(|r| f(r)).sum::<f64>() / ok.len() as f64
        }
    };
    let mut failures = [0; 5];
    for r in &these {
        match r.failure {
            Some(Failure::Timeout) => failures[0] += 1,
            Some(Failure::Collision) => failures[1] += 1,
            Some(Failure::NoPath) => failures[2] += 1,
            Some(Failure::Immobilised) => failures[3] += 1,
            Some(Failure::LeftArea | Failure::StoppedShort | Failure::FalseUnreachable) => failures[4] += 1,
            None => {}
        }
    }
    Cell {
        difficulty,
        lambda,
        setting,
        trials: these.len(),
        successes: ok.len(),
        success_pct: if these.is_empty() { 0.0 } else { 100.0 * ok.len() as f64 / these.len() as f64 },
        duration_s: mean(&|r| r.duration_s),
        distance_m: mean(&|r| r.distance_m),
        failures,
        success_ci95_pct: paper::wilson_95(ok.len(), these.len()),
        paper: paper::table1(difficulty, lambda, setting),
        paired_vs_gt: (setting != Setting::Gt).then(|| paired(runs, difficulty, lambda, setting)).flatten(),
        time_use_s: these.iter().fold(TimeUse::default(), |t, r| t.plus(&r.time_use)),
    }
}

/// `setting` against GT on the worlds (trial indices) of `difficulty` and `lambda` where
/// both succeeded; `None` when there is none.
fn paired(runs: &[Trial], difficulty: Difficulty, lambda: f64, setting: Setting) -> Option<Paired> {
    let success = |s: Setting, index: usize| {
        runs.iter()
            .find(|t| {
                t.difficulty == difficulty && t.index == index && t.result.lambda == lambda && t.result.setting == s
            })
            .map(|t| &t.result)
            .filter(|r| r.success)
    };
    let pairs: Vec<(&MissionResult, &MissionResult)> = runs
        .iter()
        .filter(|t| t.difficulty == difficulty && t.result.lambda == lambda && t.result.setting == setting)
        .filter_map(|t| Some((success(setting, t.index)?, success(Setting::Gt, t.index)?)))
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let n = pairs.len() as f64;
    Some(Paired {
        worlds: pairs.len(),
        distance_ratio: pairs.iter().map(|(a, g)| a.distance_m / g.distance_m).sum::<f64>() / n,
        duration_ratio: pairs.iter().map(|(a, g)| a.duration_s / g.duration_s).sum::<f64>() / n,
    })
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
        let _ = writeln!(
            s,
            "{:<5} {:>3}  {:<6}  {:>20}  {:>22}  {:>34}  {:>19}  failures t/c/n/i/b",
            "world", "λ", "set", "duration s", "distance m", "success % (95 % interval)", "vs GT: dist, dur"
        );
        for c in &self.cells {
            let p = c.paper.unwrap_or(PaperCell { duration_s: f64::NAN, distance_m: f64::NAN, success_pct: f64::NAN });
            let pair = c.paired_vs_gt.map_or_else(
                || "-".to_string(),
                |q| format!("x{:.2}, x{:.2} ({})", q.distance_ratio, q.duration_ratio, q.worlds),
            );
            let _ = writeln!(
                s,
                "{:<5} {:>3.1}  {:<6}  {:>5.1} [{:>5.1}] {:>+6.1}  {:>6.1} [{:>6.1}] {:>+6.1}  {:>5.1} ({:>5.1}-{:>5.1}) [{:>5.1}] {:>+6.1}  {:>19}  {}/{}/{}/{}/{}",
                c.difficulty.name(),
                c.lambda,
                c.setting.title(),
                c.duration_s,
                p.duration_s,
                c.duration_s - p.duration_s,
                c.distance_m,
                p.distance_m,
                c.distance_m - p.distance_m,
                c.success_pct,
                c.success_ci95_pct[0],
                c.success_ci95_pct[1],
                p.success_pct,
                c.success_pct - p.success_pct,
                pair,
                c.failures[0],
                c.failures[1],
                c.failures[2],
                c.failures[3],
                c.failures[4]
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

    /// The cell for a (difficulty, λ, setting).
    pub fn cell(&self, difficulty: Difficulty, lambda: f64, setting: Setting) -> Option<&Cell> {
        self.cells.iter().find(|c| c.difficulty == difficulty && c.lambda == lambda && c.setting == setting)
    }
}
