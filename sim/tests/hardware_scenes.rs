//! The paper's hardware scenes (Table II): the world files are calibrated to the paper's GT
//! distances, and a small Table II carries the paper's cells beside ours.

use std::path::Path;

use glide_sim::hardware::{self, HardwareSpec, Scene, SETTINGS};
use glide_sim::{paper, PerceptionMode, Setting, SimConfig};

fn spec(trials: usize, settings: &[Setting]) -> HardwareSpec {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/worlds");
    HardwareSpec {
        scenes: hardware::load_scenes(&dir).unwrap(),
        settings: settings.to_vec(),
        trials,
        seed: 1,
        jobs: 2,
        perception: PerceptionMode::Ideal,
        base: SimConfig::default(),
    }
}

#[test]
fn gt_drives_the_papers_distance_on_both_hardware_scenes() {
    // The paper's 10 runs per setting: GT's mean distance within 5 % of its Table II.
    let t = hardware::run(&spec(10, &[Setting::Gt]), &|_, _| {});
    assert_eq!(t.runs.len(), 20);
    for scene in Scene::ALL {
        let c = t.cell(scene, Setting::Gt).unwrap();
        let want = paper::table2(scene, Setting::Gt).unwrap().distance_m;
        assert_eq!(c.stats.successes, 10, "{scene:?}: {c:?}");
        let off = c.stats.distance_m / want - 1.0;
        assert!(off.abs() < 0.05, "{scene:?}: {:.1} m against the paper's {want} m", c.stats.distance_m);
    }
    // The starts are jittered: the ten trials of a scene do not drive the same distance.
    let d: Vec<f64> = t.runs.iter().filter(|r| r.scene == Scene::UCorridor).map(|r| r.result.distance_m).collect();
    let spread = d.iter().fold(f64::MIN, |a, &b| a.max(b)) - d.iter().fold(f64::MAX, |a, &b| a.min(b));
    assert!(spread > 2.0, "{d:?}");
}

#[test]
fn a_small_table_ii_carries_the_papers_cells_intervals_and_paired_ratios() {
    let t = hardware::run(&spec(2, &SETTINGS), &|_, _| {});
    assert_eq!((t.runs.len(), t.cells.len()), (12, 6));
    assert_eq!(t.start_jitter_m, 5.0, "config/sim.toml's jitter");
    for c in &t.cells {
        assert_eq!(c.lambda, 1.0);
        assert_eq!(c.paper, paper::table2(c.scene, c.setting));
        assert!(c.paper.is_some(), "{c:?}");
        let [lo, hi] = c.stats.success_ci95_pct;
        assert!(lo <= c.stats.success_pct && c.stats.success_pct <= hi, "{c:?}");
        match (c.setting, c.paired_vs_gt) {
            (Setting::Gt, p) => assert_eq!(p, None),
            (_, Some(p)) => assert!(p.worlds <= c.stats.successes && p.distance_ratio > 0.9, "{p:?}"),
            (_, None) => assert_eq!(c.stats.successes, 0, "{c:?}"),
        }
    }
    // GLIDE succeeds on both scenes from both starts, paired with GT on each.
    for scene in Scene::ALL {
        let g = t.cell(scene, Setting::Glide).unwrap();
        assert_eq!((g.stats.successes, g.paired_vs_gt.map(|p| p.worlds)), (2, Some(2)), "{g:?}");
    }
    // A trial's settings share its seed (so its start); trials differ.
    let seeds: Vec<u64> = t.runs.iter().map(|r| r.result.seed).collect();
    assert_eq!(seeds, [1, 1, 1, 2, 2, 2, 1, 1, 1, 2, 2, 2]);
    let json = serde_json::to_value(&t).unwrap();
    let cell = &json["cells"][2];
    assert_eq!(cell["scene"], "u-corridor");
    for key in ["paper", "success_pct", "success_ci95_pct", "distance_m", "paired_vs_gt", "time_use_s"] {
        assert!(!cell[key].is_null(), "`{key}` missing from {cell}");
    }
    let table = t.table();
    assert!(table.contains("Table II") && table.contains("[ 102.4]") && table.contains("[  87.6]"), "{table}");
    assert_eq!(t.csv().lines().count(), 13);
}

#[test]
fn local_escapes_the_u_corridor_given_time_and_the_window_only_local_does_not() {
    // Local maps the U wall by wall from inside it and needs several recoveries to turn out
    // (sim/README.md, Table II), far beyond the table's 180 s limit; given 900 s it gets out
    // from most starts. Local-W plans only inside its LiDAR window and forgets what lies
    // behind, so it drives back into the U's closed end.
    let mut spec = spec(20, &[Setting::Gt, Setting::Local, Setting::LocalWindow]);
    spec.scenes.retain(|(s, _)| *s == Scene::UCorridor);
    spec.base.timeout_s = 900.0;
    let t = hardware::run(&spec, &|_, _| {});
    let escaped = |setting| t.cell(Scene::UCorridor, setting).map(|c| c.stats.successes);
    let (local, window) = (escaped(Setting::Local), escaped(Setting::LocalWindow));
    assert!(local >= Some(12), "Local reached the victim from {local:?} of 20 starts");
    assert!(window <= Some(4), "Local-W reached the victim from {window:?} of 20 starts");
}
