//! A small ablation end to end (4 trials per cell of the paper's 12, 64 with the
//! window-only Local): every cell is there, with the paper's figures beside ours, the success
//! interval around our rate, and the other settings against GT on the same worlds.

use glide_sim::ablation::{run, AblationSpec};
use glide_sim::{PerceptionMode, Setting, SimConfig};

#[test]
fn a_small_ablation_carries_the_papers_cells_intervals_and_paired_ratios() {
    let spec =
        AblationSpec { trials: 4, seed: 1, jobs: 2, perception: PerceptionMode::Ideal, base: SimConfig::default() };
    let a = run(&spec, &|_, _| {});
    assert_eq!((a.runs.len(), a.cells.len()), (64, 16));
    for c in &a.cells {
        match (c.setting, c.paper) {
            (Setting::LocalWindow, p) => assert_eq!(p, None, "not one of the paper's columns"),
            (_, Some(p)) => assert!(p.duration_s > 40.0 && p.distance_m > 60.0 && p.success_pct >= 65.0, "{p:?}"),
            (_, None) => panic!("no paper figure for {c:?}"),
        }
        let [lo, hi] = c.success_ci95_pct;
        assert!(lo <= c.success_pct && c.success_pct <= hi && hi - lo > 10.0, "4 trials: a wide interval, {c:?}");
        match (c.setting, c.paired_vs_gt) {
            (Setting::Gt, p) => assert_eq!(p, None),
            (_, Some(p)) => {
                assert!(p.worlds >= 1 && p.worlds <= c.successes, "{c:?}");
                assert!(p.distance_ratio > 0.8 && p.duration_ratio > 0.8, "{p:?}");
            }
            (_, None) => assert_eq!(c.successes, 0, "paired whenever both succeeded somewhere: {c:?}"),
        }
    }
    for t in &a.runs {
        let r = &t.result;
        // Counted per vehicle-model step until the end: within a step of the duration.
        assert!((r.time_use.total_s() - r.duration_s).abs() < 0.05, "{:?} vs {} s", r.time_use, r.duration_s);
    }
    let gt = &a.cells[0];
    assert!(gt.time_use_s.cruise_s > 0.0 && gt.time_use_s.total_s() > 4.0 * 40.0, "{:?}", gt.time_use_s);
    let json = serde_json::to_value(&a).unwrap();
    let cell = &json["cells"][2];
    for key in ["paper", "success_ci95_pct", "paired_vs_gt", "time_use_s"] {
        assert!(!cell[key].is_null(), "`{key}` missing from {cell}");
    }
    let table = a.table();
    assert!(table.contains("[ 51.3]") && table.contains("vs GT"), "{table}");
}
