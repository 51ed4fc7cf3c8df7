//! The paper's Table I (simulation) and Table II (hardware), cell by cell
//! (`../shared/DESIGN.md` §1): what `glide ablation` prints beside its own figures.

use serde::{Deserialize, Serialize};

use crate::generator::Difficulty;
use crate::hardware::Scene;
use crate::Setting;

/// One cell of the paper's table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperCell {
    /// Mean duration, seconds.
    pub duration_s: f64,
    /// Mean distance, metres.
    pub distance_m: f64,
    /// Success rate, percent.
    pub success_pct: f64,
}

/// The paper's Table I (simulation) for a difficulty, λ (1.0 or 2.5) and setting; `None`
/// for a λ or a setting the paper did not run.
pub fn table1(difficulty: Difficulty, lambda: f64, setting: Setting) -> Option<PaperCell> {
    let cell = |duration_s, distance_m, success_pct| Some(PaperCell { duration_s, distance_m, success_pct });
    let l = if lambda == 1.0 {
        1
    } else if lambda == 2.5 {
        2
    } else {
        return None;
    };
    match (difficulty, l, setting) {
        (_, _, Setting::LocalWindow) => None,
        (Difficulty::Easy, 1, Setting::Gt) => cell(50.08, 66.89, 100.0),
        (Difficulty::Easy, 1, Setting::Local) => cell(59.25, 92.10, 70.0),
        (Difficulty::Easy, 1, Setting::Glide) => cell(51.28, 74.55, 100.0),
        (Difficulty::Easy, _, Setting::Gt) => cell(53.73, 67.34, 100.0),
        (Difficulty::Easy, _, Setting::Local) => cell(60.08, 86.76, 75.0),
        (Difficulty::Easy, _, Setting::Glide) => cell(56.80, 72.99, 100.0),
        (Difficulty::Hard, 1, Setting::Gt) => cell(52.54, 73.76, 100.0),
        (Difficulty::Hard, 1, Setting::Local) => cell(63.50, 105.64, 65.0),
        (Difficulty::Hard, 1, Setting::Glide) => cell(59.37, 84.23, 90.0),
        (Difficulty::Hard, _, Setting::Gt) => cell(57.60, 81.00, 95.0),
        (Difficulty::Hard, _, Setting::Local) => cell(64.98, 108.91, 75.0),
        (Difficulty::Hard, _, Setting::Glide) => cell(59.82, 91.43, 95.0),
    }
}

/// The paper's Table II (hardware, λ 1.0) for a scene and setting; `None` for a setting the
/// paper did not run.
pub fn table2(scene: Scene, setting: Setting) -> Option<PaperCell> {
    let cell = |duration_s, distance_m, success_pct| Some(PaperCell { duration_s, distance_m, success_pct });
    match (scene, setting) {
        (_, Setting::LocalWindow) => None,
        (Scene::UCorridor, Setting::Gt) => cell(43.9, 102.40, 100.0),
        (Scene::UCorridor, Setting::Local) => cell(51.27, 117.8, 20.0),
        (Scene::UCorridor, Setting::Glide) => cell(47.17, 106.20, 100.0),
        (Scene::LineBarrier, Setting::Gt) => cell(44.70, 87.59, 100.0),
        (Scene::LineBarrier, Setting::Local) => cell(56.70, 146.45, 60.0),
        (Scene::LineBarrier, Setting::Glide) => cell(50.29, 108.73, 100.0),
    }
}

/// The Wilson score interval of `successes` out of `trials` at 95 % confidence, percent.
pub fn wilson_95(successes: usize, trials: usize) -> [f64; 2] {
    if trials == 0 {
        return [0.0, 100.0];
    }
    let (n, p) = (trials as f64, successes as f64 / trials as f64);
    let z2 = 1.96f64 * 1.96;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = 1.96 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [100.0 * (centre - half).max(0.0), 100.0 * (centre + half).min(1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_of_both_tables_is_there_and_wilson_matches_a_worked_example() {
        for d in Difficulty::ALL {
            for l in [1.0, 2.5] {
                for s in [Setting::Gt, Setting::Local, Setting::Glide] {
                    assert!(table1(d, l, s).is_some(), "{d:?} {l} {s:?}");
                }
            }
        }
        assert_eq!(table1(Difficulty::Hard, 1.0, Setting::Glide).unwrap().distance_m, 84.23);
        assert_eq!(table1(Difficulty::Easy, 3.0, Setting::Gt), None);
        // 38 of 40: 83.5 % to 98.6 % (Wilson, z = 1.96).
        let [lo, hi] = wilson_95(38, 40);
        assert!((lo - 83.5).abs() < 0.1 && (hi - 98.6).abs() < 0.1, "{lo} {hi}");
        assert_eq!(wilson_95(0, 0), [0.0, 100.0]);
        for scene in Scene::ALL {
            for s in [Setting::Gt, Setting::Local, Setting::Glide] {
                assert!(table2(scene, s).is_some(), "{scene:?} {s:?}");
            }
            assert_eq!(table2(scene, Setting::LocalWindow), None);
        }
        assert_eq!(table2(Scene::LineBarrier, Setting::Local).unwrap().distance_m, 146.45);
        assert_eq!(table2(Scene::UCorridor, Setting::Gt).unwrap().distance_m, 102.40);
        let [lo, hi] = wilson_95(40, 40);
        assert!(hi == 100.0 && (lo - 91.2).abs() < 0.1, "{lo}");
    }
}
