//! The ablation through the library: `cargo run --release -p glide-sim --example ablation --
//! [TRIALS] [JOBS] [ideal|field] [generated|hardware]` (`glide ablation` is the full command
//! with CSV/JSON output and figures). `hardware` runs Table II on the scenes' world files in
//! `config/worlds` (run it from the repository root).

use std::path::Path;

use glide_sim::ablation::{run, AblationSpec};
use glide_sim::hardware::{self, HardwareSpec};
use glide_sim::SimConfig;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let trials = args.get(1).map_or(40, |s| s.parse().expect("trials"));
    let jobs = args.get(2).map_or(2, |s| s.parse().expect("jobs"));
    let perception = args.get(3).map_or("ideal", |s| s).parse().expect("perception");
    let t = std::time::Instant::now();
    let (table, n) = if args.get(4).is_some_and(|s| s == "hardware") {
        let scenes = hardware::load_scenes(Path::new("config/worlds")).expect("the scenes' worlds");
        let spec = HardwareSpec {
            scenes,
            settings: hardware::SETTINGS.to_vec(),
            trials,
            seed: 1,
            jobs,
            perception,
            base: SimConfig::default(),
        };
        let a = hardware::run(&spec, &|_, _| {});
        for t in &a.runs {
            let r = &t.result;
            println!(
                "{} {} {} {} {:.1} s {:.1} m",
                t.scene.name(),
                t.index,
                r.setting.name(),
                r.failure.map_or("ok".to_string(), |f| f.to_string()),
                r.duration_s,
                r.distance_m
            );
        }
        (a.table(), a.runs.len())
    } else {
        let spec = AblationSpec { trials, seed: 1, jobs, perception, base: SimConfig::default() };
        let a = run(&spec, &|_, _| {});
        (a.table(), a.runs.len())
    };
    print!("{table}");
    println!("{n} trials in {:.1} s wall on {jobs} threads", t.elapsed().as_secs_f64());
}
