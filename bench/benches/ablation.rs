//! The full ablation (2 difficulties x 2 λ x 3 settings x 40 trials = 480 lock-step
//! missions, seed 1, and the window-only Local beside them) on every core, beside a
//! single-thread baseline of 5 trials per cell measured in the same run: the wall time of
//! the whole table, the per-trial cost, the speed-up, and the table itself (ideal
//! perception, then field perception) in the result file. Target: the 480-trial run within
//! 60 s on the 2-core dev machine. Then Table II on the hardware scenes' world files
//! (`config/worlds`): 10 trials per cell as the paper ran, and 40 (ideal and field) for a
//! steadier figure.

use std::path::Path;
use std::time::Instant;

use glide_bench::{print_summary, round3};
use glide_sim::ablation::{run, AblationSpec};
use glide_sim::hardware::{self, HardwareAblation, HardwareSpec};
use glide_sim::{PerceptionMode, SimConfig};

fn spec(trials: usize, jobs: usize, perception: PerceptionMode) -> AblationSpec {
    AblationSpec { trials, seed: 1, jobs, perception, base: SimConfig::default() }
}

fn table2(trials: usize, jobs: usize, perception: PerceptionMode) -> (HardwareAblation, f64) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds");
    let scenes = hardware::load_scenes(&dir).unwrap_or_else(|e| panic!("{e}"));
    let spec = HardwareSpec {
        scenes,
        settings: hardware::SETTINGS.to_vec(),
        trials,
        seed: 1,
        jobs,
        perception,
        base: SimConfig::default(),
    };
    let t = Instant::now();
    let a = hardware::run(&spec, &|_, _| {});
    (a, t.elapsed().as_secs_f64())
}

fn table2_rows(a: &HardwareAblation) -> Vec<serde_json::Value> {
    a.cells
        .iter()
        .map(|c| {
            let s = &c.stats;
            serde_json::json!({
                "scene": c.scene,
                "lambda": c.lambda,
                "setting": c.setting,
                "trials": s.trials,
                "success_pct": round3(s.success_pct),
                "duration_s": round3(s.duration_s),
                "distance_m": round3(s.distance_m),
                "failures_timeout_collision_nopath_immobilised_boundary": s.failures,
                "success_ci95_pct": s.success_ci95_pct.map(round3),
                "paper": c.paper,
                "time_use_s": s.time_use_s,
                "paired_vs_gt": c.paired_vs_gt.map(|p| serde_json::json!({
                    "worlds": p.worlds,
                    "distance_ratio": round3(p.distance_ratio),
                    "duration_ratio": round3(p.duration_ratio),
                })),
            })
        })
        .collect()
}

fn main() {
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let t = Instant::now();
    let baseline = run(&spec(5, 1, PerceptionMode::Ideal), &|_, _| {});
    let baseline_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let full = run(&spec(40, jobs, PerceptionMode::Ideal), &|_, _| {});
    let full_s = t.elapsed().as_secs_f64();
    let per_trial_1 = baseline_s / baseline.runs.len() as f64;
    let per_trial_n = full_s / full.runs.len() as f64;
    let simulated_s: f64 = full.runs.iter().map(|r| r.result.duration_s).sum();
    let field = run(&spec(40, jobs, PerceptionMode::Field), &|_, _| {});
    let table = |a: &glide_sim::ablation::Ablation| {
        a.cells
            .iter()
            .map(|c| {
                serde_json::json!({
                    "world": format!("{:?}", c.difficulty).to_lowercase(),
                    "lambda": c.lambda,
                    "setting": c.setting,
                    "success_pct": round3(c.success_pct),
                    "duration_s": round3(c.duration_s),
                    "distance_m": round3(c.distance_m),
                    "failures_timeout_collision_nopath_immobilised_boundary": c.failures,
                    "success_ci95_pct": c.success_ci95_pct.map(round3),
                    "paper": c.paper,
                    "time_use_s": c.time_use_s,
                    "paired_vs_gt": c.paired_vs_gt.map(|p| serde_json::json!({
                        "worlds": p.worlds,
                        "distance_ratio": round3(p.distance_ratio),
                        "duration_ratio": round3(p.duration_ratio),
                    })),
                })
            })
            .collect::<Vec<_>>()
    };
    let (paper_count, _) = table2(10, jobs, PerceptionMode::Ideal);
    let (hw_ideal, hw_wall_s) = table2(40, jobs, PerceptionMode::Ideal);
    let (hw_field, _) = table2(40, jobs, PerceptionMode::Field);
    print_summary(
        "ablation",
        serde_json::json!({
            "trials": full.runs.len(),
            "jobs": jobs,
            "wall_s": round3(full_s),
            "per_trial_ms": round3(per_trial_n * 1e3),
            "baseline_single_thread_trials": baseline.runs.len(),
            "baseline_per_trial_ms": round3(per_trial_1 * 1e3),
            "speedup_vs_single_thread": round3(per_trial_1 / per_trial_n),
            "simulated_s_per_wall_s": round3(simulated_s / full_s),
            "target_wall_s": 60.0,
            "table_ideal": table(&full),
            "table_field": table(&field),
            "table2_start_jitter_m": hw_ideal.start_jitter_m,
            "table2_trials_40_wall_s": round3(hw_wall_s),
            "table2_ideal_10": table2_rows(&paper_count),
            "table2_ideal": table2_rows(&hw_ideal),
            "table2_field": table2_rows(&hw_field),
        }),
    );
}
