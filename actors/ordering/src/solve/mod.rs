//! The visiting order: exact up to a size, heuristic beyond.
//!
//! Every solver takes a [`TimeMatrix`] whose legs are all finite (see
//! [`TimeMatrix::reachable_subset`]); [`OrderSolver::solve`] splits off the unreachable
//! victims first.

mod brute;
mod exact;
mod heuristic;

pub use brute::brute_force_order;
pub use heuristic::heuristic_order;

use crate::config::Objective;
use crate::matrix::TimeMatrix;

/// Largest victim count Held-Karp accepts: 2^16 · 16 states of 9 bytes is about 9 MB.
pub const MAX_EXACT_VICTIMS: usize = 16;

/// How an order was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// No victim, or one: nothing to choose.
    Trivial,
    /// Held-Karp: optimal for the objective.
    Exact,
    /// Nearest neighbour + 2-opt / or-opt: no optimality guarantee.
    Heuristic,
}

/// The order to visit victims in.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VisitOrder {
    /// Reachable victims, by index into the victim list given, first to visit first. The
    /// planner plans to `sequence[0]`.
    pub sequence: Vec<usize>,
    /// Victims the vehicle cannot reach on the current map, by ascending index. They are
    /// excluded from `sequence` (not appended: no time could be promised for them) and
    /// re-enter it when a map change makes them reachable.
    pub unreachable: Vec<usize>,
    /// Arrival time at each victim of `sequence`, seconds from now at top speed.
    pub arrival_s: Vec<f64>,
    /// The objective's value for `sequence`, seconds.
    pub cost_s: f64,
    /// What was minimised.
    pub objective: Objective,
    /// How.
    pub method: Method,
}

impl VisitOrder {
    /// The victim to drive to now, if any is reachable.
    pub fn first(&self) -> Option<usize> {
        self.sequence.first().copied()
    }

    /// The victim after `first()`, for the scout's extension past the plan's end.
    pub fn second(&self) -> Option<usize> {
        self.sequence.get(1).copied()
    }
}

/// Arrival times along `sequence` (indices into `m`).
pub fn arrivals(m: &TimeMatrix, sequence: &[usize]) -> Vec<f64> {
    let mut t = 0.0;
    let mut prev: Option<usize> = None;
    sequence
        .iter()
        .map(|&k| {
            t += match prev {
                None => m.from_vehicle(k),
                Some(p) => m.between(p, k),
            };
            prev = Some(k);
            t
        })
        .collect()
}

/// The objective's value of visiting `sequence` (indices into `m`), seconds.
pub fn sequence_cost(m: &TimeMatrix, sequence: &[usize], objective: Objective) -> f64 {
    let a = arrivals(m, sequence);
    match objective {
        Objective::Makespan => a.last().copied().unwrap_or(0.0),
        Objective::SumOfArrivals => a.iter().sum(),
    }
}

/// Solves orders, keeping the Held-Karp tables between calls.
#[derive(Debug, Clone, Default)]
pub struct OrderSolver {
    exact: exact::HeldKarp,
}

impl OrderSolver {
    /// A solver with no tables yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The order over `m`: unreachable victims split off, then Held-Karp when at most
    /// `exact_max_victims` (capped at [`MAX_EXACT_VICTIMS`]) remain, else the heuristic
    /// with at most `max_passes` local-search passes.
    pub fn solve(
        &mut self,
        m: &TimeMatrix,
        objective: Objective,
        exact_max_victims: usize,
        max_passes: u32,
    ) -> VisitOrder {
        let (reachable, unreachable): (Vec<usize>, Vec<usize>) = (0..m.len()).partition(|&i| m.reachable(i));
        let sub = m.reachable_subset(&reachable);
        let (local, method) = match sub.len() {
            0 => (Vec::new(), Method::Trivial),
            1 => (vec![0], Method::Trivial),
            n if n <= exact_max_victims.min(MAX_EXACT_VICTIMS) => (self.exact_order(&sub, objective), Method::Exact),
            _ => (heuristic_order(&sub, objective, max_passes), Method::Heuristic),
        };
        let arrival_s = arrivals(&sub, &local);
        let cost_s = sequence_cost(&sub, &local, objective);
        VisitOrder {
            sequence: local.into_iter().map(|k| reachable[k]).collect(),
            unreachable,
            arrival_s,
            cost_s,
            objective,
            method,
        }
    }

    /// The optimal order over `m` (every leg finite, at most [`MAX_EXACT_VICTIMS`]
    /// victims; more is a caller bug and panics).
    pub fn exact_order(&mut self, m: &TimeMatrix, objective: Objective) -> Vec<usize> {
        self.exact.solve(m, objective)
    }
}
