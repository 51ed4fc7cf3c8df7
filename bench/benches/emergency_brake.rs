//! Emergency braking over the generated worlds: the GLIDE setting on world seeds 1..=400
//! (both difficulties, both λ: 1600 trials per perception mode, as
//! `sim/examples/sweep.rs`), field and ideal perception, each run twice in the same
//! process: with the emergency brake and, as the baseline, without it
//! (`emergency_brake.enabled = false`, which passes every command through unchanged).
//!
//! Reported per perception mode and brake setting: successes, failures by reason
//! (timeout / collision / no path / immobilised / boundary), the failing trials
//! (`difficulty-seed λ reason`), how often the brake engaged and in how many trials, the
//! mean duration and distance of the successes; paired, over the trials that succeed both
//! with and without the brake, the mean duration and distance of each (what braking costs
//! where it was not needed to avoid a failure); and the time per trial (wall time × threads
//! / trials, on a machine shared with other work: a rough cost, not a benchmark figure).
//!
//! `cargo bench -p glide-bench --bench emergency_brake [-- FROM TO]` (default 1 400).

use glide_bench::{print_summary, round3, world_sweep};
use glide_sim::{run_mission, Difficulty, Failure, MissionResult, PerceptionMode, RunOptions, Setting, SimConfig};
use serde_json::json;

/// Worker threads (the machine this runs on has two cores).
const THREADS: usize = 2;

/// Every trial of seeds `from..=to` under `perception`, with or without the brake, in a
/// fixed order; and the wall time they took, seconds.
fn sweep(from: u64, to: u64, perception: PerceptionMode, brake: bool) -> (Vec<(Difficulty, MissionResult)>, f64) {
    let (mut v, wall_s) = world_sweep(from, to, THREADS, &|d, seed, world, truth| {
        [1.0, 2.5]
            .into_iter()
            .map(|lambda| {
                let mut cfg = SimConfig {
                    seed,
                    lambda,
                    setting: Setting::Glide,
                    start_jitter_m: 0.0,
                    perception,
                    ..SimConfig::default()
                };
                cfg.ugv.cores.emergency_brake.enabled = brake;
                (d, run_mission(world, truth, &cfg, RunOptions::default()).0)
            })
            .collect()
    });
    v.sort_by_key(|(d, r)| (*d, r.lambda.to_bits(), r.seed));
    (v, wall_s)
}

/// The summary of one sweep.
fn summary(trials: &[(Difficulty, MissionResult)], wall_s: f64) -> serde_json::Value {
    let count = |f: &dyn Fn(&MissionResult) -> bool| trials.iter().filter(|(_, r)| f(r)).count();
    let reason = |k: Failure| count(&|r| r.failure == Some(k));
    let boundary = reason(Failure::LeftArea) + reason(Failure::StoppedShort) + reason(Failure::FalseUnreachable);
    let ok: Vec<&MissionResult> = trials.iter().map(|(_, r)| r).filter(|r| r.success).collect();
    let mean = |f: &dyn Fn(&MissionResult) -> f64| ok.iter().map(|r| f(r)).sum::<f64>() / ok.len().max(1) as f64;
    let failing: Vec<String> = trials
        .iter()
        .filter(|(_, r)| !r.success)
        .map(|(d, r)| {
            let why = r.failure.map_or_else(|| "unfinished".to_owned(), |f| f.to_string());
            format!("{}-{} λ{} {why}", d.name(), r.seed, r.lambda)
        })
        .collect();
    json!({
        "trials": trials.len(),
        "successes": ok.len(),
        "failures": trials.len() - ok.len(),
        "timeout": reason(Failure::Timeout),
        "collision": reason(Failure::Collision),
        "no_path": reason(Failure::NoPath),
        "immobilised": reason(Failure::Immobilised),
        "boundary": boundary,
        "failing": failing,
        "emergency_brakes": trials.iter().map(|(_, r)| u64::from(r.emergency_brakes)).sum::<u64>(),
        "trials_braked": count(&|r| r.emergency_brakes > 0),
        "mean_success_duration_s": round3(mean(&|r| r.duration_s)),
        "mean_success_distance_m": round3(mean(&|r| r.distance_m)),
        "thread_ms_per_trial": round3(1e3 * wall_s * THREADS as f64 / trials.len().max(1) as f64),
    })
}

/// Mean duration and distance of each sweep over the trials that succeed in both (the two
/// sweeps list the same trials in the same order).
fn paired(without: &[(Difficulty, MissionResult)], with: &[(Difficulty, MissionResult)]) -> serde_json::Value {
    let both: Vec<(&MissionResult, &MissionResult)> =
        without.iter().zip(with).map(|((_, a), (_, b))| (a, b)).filter(|(a, b)| a.success && b.success).collect();
    let n = both.len().max(1) as f64;
    let mean = |f: &dyn Fn(&(&MissionResult, &MissionResult)) -> f64| round3(both.iter().map(f).sum::<f64>() / n);
    json!({
        "trials": both.len(),
        "duration_s_without": mean(&|(a, _)| a.duration_s),
        "duration_s_with": mean(&|(_, b)| b.duration_s),
        "distance_m_without": mean(&|(a, _)| a.distance_m),
        "distance_m_with": mean(&|(_, b)| b.distance_m),
        "unchanged": both.iter().filter(|(a, b)| a.trajectory_hash == b.trajectory_hash).count(),
    })
}

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (from, to) = (args.first().copied().unwrap_or(1), args.get(1).copied().unwrap_or(400));
    let mut modes = serde_json::Map::new();
    for (name, perception) in [("field", PerceptionMode::Field), ("ideal", PerceptionMode::Ideal)] {
        let (without, without_s) = sweep(from, to, perception, false);
        let (with, with_s) = sweep(from, to, perception, true);
        let cell = json!({
            "without_brake": summary(&without, without_s),
            "with_brake": summary(&with, with_s),
            "paired_successes": paired(&without, &with),
        });
        eprintln!("{name}: {cell}");
        modes.insert(name.into(), cell);
    }
    let setup = json!({
        "setting": "glide",
        "seeds": [from, to],
        "difficulties": ["easy", "hard"],
        "lambdas": [1.0, 2.5],
        "start_jitter_m": 0.0,
        "threads": THREADS,
    });
    print_summary("emergency_brake", json!({ "setup": setup, "perception": modes }));
}
