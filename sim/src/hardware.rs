//! The paper's Table II in simulation: its two hardware scenes, a U-shaped corridor and a
//! line barrier (the world files `config/worlds/u-corridor.toml` and
//! `config/worlds/linear-barrier.toml`), with GT / Local / GLIDE at λ 1.0, over all cores.
//!
//! Trial `k` of a scene starts from the world file's start moved by up to
//! ± `start_jitter_m` per axis (`config/sim.toml`, 5 m), drawn from the seed `seed + k`: the
//! same start in every setting (paired, as the paper's runs from one marked start area), and
//! the same seed for the perception noise.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::cell_stats::{self, CellStats, Paired};
use crate::figures::bars::BarGroup;
use crate::mission::{run_mission, MissionResult, RunOptions};
use crate::paper::{self, PaperCell};
use crate::pool::run_items;
use crate::{PerceptionMode, Setting, SimConfig, TruthGrid, World, WorldError};

/// Table II's settings, in the paper's column order.
pub const SETTINGS: [Setting; 3] = [Setting::Gt, Setting::Local, Setting::Glide];

/// Table II's λ (the paper's hardware runs).
pub const LAMBDA: f64 = 1.0;

/// One of the paper's hardware scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scene {
    /// A U-shaped corridor of parked vehicles opening toward the start, the victim behind
    /// its closed end.
    UCorridor,
    /// A long barrier across the way from the start to the victim.
    LineBarrier,
}

impl Scene {
    /// Both, in the paper's row order.
    pub const ALL: [Scene; 2] = [Scene::UCorridor, Scene::LineBarrier];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Scene::UCorridor => "u-corridor",
            Scene::LineBarrier => "line-barrier",
        }
    }

    /// The paper's row title.
    pub fn title(self) -> &'static str {
        match self {
            Scene::UCorridor => "U corridor",
            Scene::LineBarrier => "line barrier",
        }
    }

    /// The scene's world file, in the worlds folder (`config/worlds`).
    pub fn file(self) -> &'static str {
        match self {
            Scene::UCorridor => "u-corridor.toml",
            Scene::LineBarrier => "linear-barrier.toml",
        }
    }
}

/// Both scenes' worlds, read from `dir` (the worlds folder, `config/worlds`).
pub fn load_scenes(dir: &Path) -> Result<Vec<(Scene, World)>, WorldError> {
    Scene::ALL.iter().map(|&s| Ok((s, World::load(&dir.join(s.file()))?))).collect()
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct HardwareSpec {
    /// The scenes and their worlds.
    pub scenes: Vec<(Scene, World)>,
    /// The settings to run (the table's columns: [`SETTINGS`]; GT must be among them for
    /// the paired ratios).
    pub settings: Vec<Setting>,
    /// Trials per cell (the paper ran 10).
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// Worker threads.
    pub jobs: usize,
    /// Scout perception.
    pub perception: PerceptionMode,
    /// Everything else (setting, λ and seed are set per trial; `start_jitter_m` applies).
    pub base: SimConfig,
}

/// One trial's identity and result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneTrial {
    /// Scene.
    pub scene: Scene,
    /// Trial index.
    pub index: usize,
    /// Result.
    pub result: MissionResult,
}

/// The aggregate of one cell of Table II.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneCell {
    /// Scene.
    pub scene: Scene,
    /// Setting.
    pub setting: Setting,
    /// λ.
    pub lambda: f64,
    /// The cell's figures.
    #[serde(flatten)]
    pub stats: CellStats,
    /// The paper's figures for this cell (Table II).
    pub paper: Option<PaperCell>,
    /// Against GT from the same starts (Local and GLIDE; `None` for GT itself).
    pub paired_vs_gt: Option<Paired>,
}

/// Table II reproduced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HardwareAblation {
    /// Trials per cell.
    pub trials: usize,
    /// Base seed.
    pub seed: u64,
    /// Perception.
    pub perception: PerceptionMode,
    /// The start jitter, ± metres per axis.
    pub start_jitter_m: f64,
    /// Cells in table order (scene, setting).
    pub cells: Vec<SceneCell>,
    /// Every trial.
    pub runs: Vec<SceneTrial>,
}

/// Run Table II. `progress(done, total)` is called after every trial, from the worker
/// threads.
pub fn run(spec: &HardwareSpec, progress: &(dyn Fn(usize, usize) + Sync)) -> HardwareAblation {
    let items: Vec<(usize, usize)> =
        (0..spec.scenes.len()).flat_map(|s| (0..spec.trials).map(move |k| (s, k))).collect();
    let truths: Vec<TruthGrid> = spec.scenes.iter().map(|(_, w)| TruthGrid::new(w, 0.5)).collect();
    let total = items.len() * spec.settings.len();
    let work = |&(s, index): &(usize, usize), tick: &dyn Fn()| {
        let (scene, world) = &spec.scenes[s];
        spec.settings
            .iter()
            .map(|&setting| {
                let cfg = SimConfig {
                    setting,
                    lambda: LAMBDA,
                    seed: spec.seed.wrapping_add(index as u64),
                    perception: spec.perception,
                    ..spec.base.clone()
                };
                let (result, _) = run_mission(world, &truths[s], &cfg, RunOptions::default());
                tick();
                SceneTrial { scene: *scene, index, result }
            })
            .collect()
    };
    let runs = run_items(&items, spec.jobs, &work, &|n| progress(n, total));
    let cells = spec
        .scenes
        .iter()
        .flat_map(|(scene, _)| spec.settings.iter().map(|&setting| aggregate(&runs, *scene, setting)))
        .collect();
    HardwareAblation {
        trials: spec.trials,
        seed: spec.seed,
        perception: spec.perception,
        start_jitter_m: spec.base.start_jitter_m,
        cells,
        runs,
    }
}

fn aggregate(runs: &[SceneTrial], scene: Scene, setting: Setting) -> SceneCell {
    let of = |s: Setting| -> Vec<&SceneTrial> {
        runs.iter().filter(|t| t.scene == scene && t.result.setting == s).collect()
    };
    let these = of(setting);
    let gt = of(Setting::Gt);
    let pairs: Vec<(&MissionResult, &MissionResult)> =
        these.iter().filter_map(|t| Some((&t.result, &gt.iter().find(|g| g.index == t.index)?.result))).collect();
    SceneCell {
        scene,
        setting,
        lambda: LAMBDA,
        stats: CellStats::of(&these.iter().map(|t| &t.result).collect::<Vec<_>>()),
        paper: paper::table2(scene, setting),
        paired_vs_gt: (setting != Setting::Gt).then(|| Paired::of(&pairs)).flatten(),
    }
}

impl HardwareAblation {
    /// The table in the paper's layout, ours beside the paper's cell by cell (as
    /// [`crate::ablation::Ablation::table`]).
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Table II reproduced: {} trials per cell, seed {}, start ± {} m, λ {LAMBDA}, {:?} perception (in brackets: the paper's Table II, then our difference)",
            self.trials, self.seed, self.start_jitter_m, self.perception
        );
        let _ = writeln!(s, "{:<12}  {:<7}  {}", "scene", "set", cell_stats::header());
        for c in &self.cells {
            let _ = writeln!(
                s,
                "{:<12}  {:<7}  {}",
                c.scene.title(),
                c.setting.title(),
                cell_stats::row(&c.stats, c.paper, c.paired_vs_gt)
            );
        }
        s
    }

    /// Every trial as CSV.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "scene,trial,lambda,setting,success,failure,duration_s,distance_m,replans,scout_distance_m,seed,trajectory_hash\n",
        );
        for t in &self.runs {
            let r = &t.result;
            s.push_str(&format!(
                "{},{},{},{},{},{},{:.3},{:.3},{},{:.3},{},{:016x}\n",
                t.scene.name(),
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
                label: format!("{} {}", c.scene.title(), c.setting.title()),
                success_pct: c.stats.success_pct,
                success_ci95_pct: c.stats.success_ci95_pct,
                distance_m: c.stats.distance_m,
                paper: c.paper,
            })
            .collect()
    }

    /// The cell for a (scene, setting).
    pub fn cell(&self, scene: Scene, setting: Setting) -> Option<&SceneCell> {
        self.cells.iter().find(|c| c.scene == scene && c.setting == setting)
    }
}
