//! What a table cell says about its trials: success rate with its Wilson interval, the
//! successes' mean duration and distance, failures by reason, where the time went, and the
//! paired comparison against GT on the same worlds.

use serde::{Deserialize, Serialize};

use crate::mission::{Failure, MissionResult};
use crate::paper;
use crate::time_use::TimeUse;

/// The aggregate of one cell's trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellStats {
    /// Trials run.
    pub trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// Success rate, percent.
    pub success_pct: f64,
    /// Mean duration of the successful trials, seconds (NaN without one).
    pub duration_s: f64,
    /// Mean driven distance of the successful trials, metres (NaN without one).
    pub distance_m: f64,
    /// Failures by reason: timeout, collision, no path, immobilised, a mission boundary
    /// broken (left the area, stopped short, a reachable victim given up).
    pub failures: [usize; 5],
    /// The success rate's Wilson 95 % interval, percent.
    pub success_ci95_pct: [f64; 2],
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

impl CellStats {
    /// The aggregate of `these` trials.
    pub fn of(these: &[&MissionResult]) -> CellStats {
        let ok: Vec<&&MissionResult> = these.iter().filter(|r| r.success).collect();
        let mean = |f: &dyn Fn(&MissionResult) -> f64| {
            if ok.is_empty() {
                f64::NAN
            } else {
                ok.iter().map(|r| f(r)).sum::<f64>() / ok.len() as f64
            }
        };
        let mut failures = [0; 5];
        for r in these {
            match r.failure {
                Some(Failure::Timeout) => failures[0] += 1,
                Some(Failure::Collision) => failures[1] += 1,
                Some(Failure::NoPath) => failures[2] += 1,
                Some(Failure::Immobilised) => failures[3] += 1,
                Some(Failure::LeftArea | Failure::StoppedShort | Failure::FalseUnreachable) => failures[4] += 1,
                None => {}
            }
        }
        CellStats {
            trials: these.len(),
            successes: ok.len(),
            success_pct: if these.is_empty() { 0.0 } else { 100.0 * ok.len() as f64 / these.len() as f64 },
            duration_s: mean(&|r| r.duration_s),
            distance_m: mean(&|r| r.distance_m),
            failures,
            success_ci95_pct: paper::wilson_95(ok.len(), these.len()),
            time_use_s: these.iter().fold(TimeUse::default(), |t, r| t.plus(&r.time_use)),
        }
    }
}

impl Paired {
    /// The mean ratios over `(setting, GT)` result pairs of the same worlds, counting only
    /// the pairs where both succeeded; `None` when there is none.
    pub fn of(pairs: &[(&MissionResult, &MissionResult)]) -> Option<Paired> {
        let both: Vec<_> = pairs.iter().filter(|(a, g)| a.success && g.success).collect();
        if both.is_empty() {
            return None;
        }
        let n = both.len() as f64;
        Some(Paired {
            worlds: both.len(),
            distance_ratio: both.iter().map(|(a, g)| a.distance_m / g.distance_m).sum::<f64>() / n,
            duration_ratio: both.iter().map(|(a, g)| a.duration_s / g.duration_s).sum::<f64>() / n,
        })
    }
}

/// The column heads of [`row`], after the cell's own label columns.
pub(crate) fn header() -> String {
    format!(
        "{:>20}  {:>22}  {:>34}  {:>19}  failures t/c/n/i/b",
        "duration s", "distance m", "success % (95 % interval)", "vs GT: dist, dur"
    )
}

/// One cell's figures, each with the paper's in brackets and the difference, the success
/// interval, the paired ratios against GT (with the number of worlds) and the failures.
pub(crate) fn row(stats: &CellStats, paper: Option<paper::PaperCell>, paired: Option<Paired>) -> String {
    let p = paper.unwrap_or(paper::PaperCell { duration_s: f64::NAN, distance_m: f64::NAN, success_pct: f64::NAN });
    let pair = paired.map_or_else(
        || "-".to_string(),
        |q| format!("x{:.2}, x{:.2} ({})", q.distance_ratio, q.duration_ratio, q.worlds),
    );
    let c = stats;
    format!(
        "{:>5.1} [{:>5.1}] {:>+6.1}  {:>6.1} [{:>6.1}] {:>+6.1}  {:>5.1} ({:>5.1}-{:>5.1}) [{:>5.1}] {:>+6.1}  {:>19}  {}/{}/{}/{}/{}",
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
    )
}
