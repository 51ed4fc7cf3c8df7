//! GLIDE's detour against GT under field perception, on the generated worlds: world seeds
//! 1..=400 (both difficulties, both λ, start jitter 0, as `sim/examples/sweep.rs`), each
//! world driven by GT and by GLIDE, paired per world. GLIDE runs twice in the same process:
//! as shipped, and as the baseline without the two measures that narrow its detour (aerial
//! hits discarding free belief, `mapping.aerial_hits_discard_free = true`, and no departure
//! check, `departure.scout_frames = 0`). GT uses no scout, so one GT sweep serves both.
//!
//! Reported per cell (difficulty, λ) and GLIDE variant: successes with their Wilson 95 %
//! interval, failures by name, and over the worlds where GLIDE and GT both succeed the mean
//! per-world distance and duration ratios (GLIDE / GT). The target: every cell's paired
//! distance ratio ≤ 1.08 as shipped, and no success rate outside the baseline's interval.
//!
//! `cargo bench -p glide-bench --bench field_detour [-- FROM TO]` (default 1 400).

use glide_bench::{print_summary, round3, world_sweep};
use glide_sim::paper::wilson_95;
use glide_sim::{run_mission, Difficulty, MissionResult, PerceptionMode, RunOptions, Setting, SimConfig};
use serde_json::json;

/// Worker threads (the machine this runs on has two cores).
const THREADS: usize = 2;

/// The λ of the paper's simulation cells.
const LAMBDAS: [f64; 2] = [1.0, 2.5];

/// The paired distance ratio every shipped cell must stay within.
const MAX_DISTANCE_RATIO: f64 = 1.08;

/// One trial's key: difficulty, λ, world seed.
type Key = (Difficulty, u64, u64);

/// Every trial of `setting` on seeds `from..=to` under `cfg`, sorted by key, and the wall time.
fn sweep(from: u64, to: u64, setting: Setting, cfg: &SimConfig) -> (Vec<(Key, MissionResult)>, f64) {
    let (mut v, wall_s) = world_sweep(from, to, THREADS, &|d, seed, world, truth| {
        LAMBDAS
            .iter()
            .map(|&lambda| {
                let trial = SimConfig { seed, lambda, setting, start_jitter_m: 0.0, ..cfg.clone() };
                ((d, lambda.to_bits(), seed), run_mission(world, truth, &trial, RunOptions::default()).0)
            })
            .collect()
    });
    v.sort_by_key(|(k, _)| *k);
    (v, wall_s)
}

/// One cell of a GLIDE sweep against GT's.
fn cell(glide: &[&(Key, MissionResult)], gt: &[(Key, MissionResult)]) -> serde_json::Value {
    let ok = glide.iter().filter(|(_, r)| r.success).count();
    let both: Vec<(&MissionResult, &MissionResult)> = glide
        .iter()
        .filter_map(|(k, r)| gt.iter().find(|(g, _)| g == k).map(|(_, g)| (r, g)))
        .filter(|(r, g)| r.success && g.success)
        .collect();
    let n = both.len().max(1) as f64;
    let failing: Vec<String> = glide
        .iter()
        .filter(|(_, r)| !r.success)
        .map(|((d, _, seed), r)| {
            format!("{}-{seed} {}", d.name(), r.failure.map_or_else(String::new, |f| f.to_string()))
        })
        .collect();
    json!({
        "trials": glide.len(),
        "successes": ok,
        "success_ci95_pct": wilson_95(ok, glide.len()).map(round3),
        "failing": failing,
        "paired_worlds": both.len(),
        "distance_ratio": round3(both.iter().map(|(r, g)| r.distance_m / g.distance_m).sum::<f64>() / n),
        "duration_ratio": round3(both.iter().map(|(r, g)| r.duration_s / g.duration_s).sum::<f64>() / n),
    })
}

/// The cells of one GLIDE sweep, keyed `easy-1`, `hard-2.5`, ….
fn cells(glide: &[(Key, MissionResult)], gt: &[(Key, MissionResult)]) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    for d in Difficulty::ALL {
        for lambda in LAMBDAS {
            let of: Vec<&(Key, MissionResult)> =
                glide.iter().filter(|((dd, l, _), _)| *dd == d && *l == lambda.to_bits()).collect();
            m.insert(format!("{}-{lambda}", d.name()), cell(&of, gt));
        }
    }
    m
}

fn main() {
    let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (from, to) = (args.first().copied().unwrap_or(1), args.get(1).copied().unwrap_or(400));
    let shipped = SimConfig { perception: PerceptionMode::Field, ..SimConfig::default() };
    let mut baseline = shipped.clone();
    baseline.ugv.cores.mapping.aerial_hits_discard_free = true;
    baseline.ugv.cores.departure.scout_frames = 0;

    let (gt, gt_s) = sweep(from, to, Setting::Gt, &shipped);
    let (before, before_s) = sweep(from, to, Setting::Glide, &baseline);
    let (after, after_s) = sweep(from, to, Setting::Glide, &shipped);
    let gt_ok = gt.iter().filter(|(_, r)| r.success).count();
    let (before_cells, after_cells) = (cells(&before, &gt), cells(&after, &gt));
    let mut met = true;
    for (name, a) in &after_cells {
        let b = &before_cells[name];
        let lo = b["success_ci95_pct"][0].as_f64().unwrap_or(0.0);
        let hi = b["success_ci95_pct"][1].as_f64().unwrap_or(100.0);
        let pct = 100.0 * a["successes"].as_f64().unwrap_or(0.0) / a["trials"].as_f64().unwrap_or(1.0);
        let ratio = a["distance_ratio"].as_f64().unwrap_or(f64::INFINITY);
        met &= ratio <= MAX_DISTANCE_RATIO && (lo..=hi).contains(&pct);
        eprintln!(
            "{name}: distance x{} -> x{}, duration x{} -> x{}, success {} -> {} of {}",
            b["distance_ratio"],
            a["distance_ratio"],
            b["duration_ratio"],
            a["duration_ratio"],
            b["successes"],
            a["successes"],
            a["trials"]
        );
    }
    let trials = gt.len() + before.len() + after.len();
    print_summary(
        "field_detour",
        json!({
            "setup": {
                "perception": "field",
                "seeds": [from, to],
                "difficulties": ["easy", "hard"],
                "lambdas": LAMBDAS,
                "start_jitter_m": 0.0,
                "threads": THREADS,
                "baseline": "mapping.aerial_hits_discard_free = true, departure.scout_frames = 0",
            },
            "gt": { "trials": gt.len(), "successes": gt_ok },
            "glide_baseline": before_cells,
            "glide_shipped": after_cells,
            "target": {
                "every_cell_distance_ratio_le": MAX_DISTANCE_RATIO,
                "success_within_baseline_interval": true,
                "met": met,
            },
            "thread_ms_per_trial": round3(1e3 * (gt_s + before_s + after_s) * THREADS as f64 / trials.max(1) as f64),
        }),
    );
}
