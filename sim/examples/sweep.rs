//! One setting over many generated worlds (both difficulties, both λ), as a larger sample
//! than the ablation's 40 per cell: `cargo run --release -p glide-sim --example sweep --
//! ideal|field FROM TO [gt|local|glide] [--no-emergency-brake]` runs world seeds FROM..=TO on
//! two threads and prints, per cell, the success rate, mean duration and distance of the
//! successes, failures by reason (timeout/collision/no path/immobilised/boundary) and the
//! failing seeds, and how often the emergency brake engaged (`--no-emergency-brake`: the
//! vehicle without it).
use glide_sim::{generate, run_mission, Difficulty, Failure, RunOptions, Setting, SimConfig, TruthGrid};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
fn main() {
    let mut a: Vec<String> = std::env::args().collect();
    let brake = !a.iter().any(|s| s == "--no-emergency-brake");
    a.retain(|s| s != "--no-emergency-brake");
    let perception = a.get(1).map_or("field", |s| s).parse().expect("ideal or field");
    let from: u64 = a.get(2).map_or(1, |s| s.parse().expect("FROM"));
    let to: u64 = a.get(3).map_or(200, |s| s.parse().expect("TO"));
    let setting: Setting = a.get(4).map_or("glide", |s| s).parse().expect("gt, local or glide");
    let items: Vec<(Difficulty, u64)> =
        Difficulty::ALL.iter().flat_map(|&d| (from..=to).map(move |s| (d, s))).collect();
    let next = AtomicUsize::new(0);
    let out = Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(d, seed)) = items.get(i) else { break };
                let world = generate(d, seed).world;
                let truth = TruthGrid::new(&world, 0.5);
                for lambda in [1.0, 2.5] {
                    let mut cfg =
                        SimConfig { seed, lambda, setting, start_jitter_m: 0.0, perception, ..SimConfig::default() };
                    cfg.ugv.cores.emergency_brake.enabled = brake;
                    let (r, _) = run_mission(&world, &truth, &cfg, RunOptions::default());
                    out.lock().unwrap_or_else(|p| p.into_inner()).push((d, lambda, seed, r));
                }
            });
        }
    });
    let mut v = out.into_inner().unwrap_or_else(|p| p.into_inner());
    v.sort_by_key(|x| (x.0, x.1.to_bits(), x.2));
    let mut tot = [0usize; 5];
    for d in Difficulty::ALL {
        for l in [1.0, 2.5] {
            let c: Vec<_> = v.iter().filter(|x| x.0 == d && x.1 == l).collect();
            let ok = c.iter().filter(|x| x.3.success).count();
            let f = |k: Failure| c.iter().filter(|x| x.3.failure == Some(k)).count();
            let (t, co, np, im) =
                (f(Failure::Timeout), f(Failure::Collision), f(Failure::NoPath), f(Failure::Immobilised));
            let b = f(Failure::LeftArea) + f(Failure::StoppedShort) + f(Failure::FalseUnreachable);
            for (k, n) in [t, co, np, im, b].into_iter().enumerate() {
                tot[k] += n;
            }
            let dist: f64 = c.iter().filter(|x| x.3.success).map(|x| x.3.distance_m).sum::<f64>() / ok.max(1) as f64;
            let dur: f64 = c.iter().filter(|x| x.3.success).map(|x| x.3.duration_s).sum::<f64>() / ok.max(1) as f64;
            let bad: Vec<String> = c
                .iter()
                .filter(|x| !x.3.success)
                .map(|x| {
                    format!(
                        "{}{}",
                        x.2,
                        match x.3.failure {
                            Some(Failure::Collision) => "c",
                            Some(Failure::Timeout) => "t",
                            Some(Failure::NoPath) => "n",
                            Some(Failure::Immobilised) => "i",
                            _ => "b",
                        }
                    )
                })
                .collect();
            println!(
                "{} {l}: {:.1}% ({}/{}) dur {:.1} dist {:.1} t/c/n/i/b {t}/{co}/{np}/{im}/{b} [{}]",
                d.name(),
                100.0 * ok as f64 / c.len() as f64,
                ok,
                c.len(),
                dur,
                dist,
                bad.join(" ")
            );
        }
    }
    let braked = v.iter().filter(|x| x.3.emergency_brakes > 0).count();
    let brakes: u32 = v.iter().map(|x| x.3.emergency_brakes).sum();
    println!("emergency brake {}: engaged {brakes} times in {braked} trials", if brake { "on" } else { "off" });
    println!(
        "all cells: {} failures (timeout/collision/no path/immobilised/boundary {}/{}/{}/{}/{}) in {} trials",
        tot.iter().sum::<usize>(),
        tot[0],
        tot[1],
        tot[2],
        tot[3],
        tot[4],
        v.len()
    );
}
