//! The ordering section of the UGV config.

use glide_params::{Validate, Validator};
use serde::{Deserialize, Serialize};

/// What "total time" means when choosing the visiting order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Time until the last victim is reached (the paper's "total time").
    #[default]
    Makespan,
    /// Sum of every victim's arrival time: favours reaching many victims early, i.e. the
    /// time victims spend waiting.
    SumOfArrivals,
}

/// Victim ordering settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OrderingConfig {
    /// What the order minimises.
    pub objective: Objective,
    /// Largest number of reachable victims ordered exactly (Held-Karp, O(2^n n^2) time and
    /// O(2^n n) memory); more use nearest neighbour + 2-opt / or-opt. At most 16.
    pub exact_max_victims: usize,
    /// A victim–victim travel time that changes by more than this counts as a map change
    /// that alters the matrix, and a new order replaces the current one only when it is
    /// better by more than this (hysteresis against dithering), seconds.
    pub matrix_tolerance_s: f64,
    /// A victim whose position moves by more than this (the mapper refines positions) counts
    /// as a changed victim set, metres.
    pub victim_moved_m: f64,
    /// Most improvement passes of the heuristic's local search.
    pub max_local_search_passes: u32,
    /// Shortest interval between two recomputations a map change triggers, seconds: a
    /// triggering change inside it waits until it has passed. Victim changes recompute at
    /// once.
    pub min_recompute_s: f64,
}

impl Default for OrderingConfig {
    fn default() -> Self {
        Self {
            objective: Objective::Makespan,
            exact_max_victims: 12,
            matrix_tolerance_s: 2.0,
            victim_moved_m: 1.0,
            max_local_search_passes: 50,
            min_recompute_s: 2.0,
        }
    }
}

impl Validate for OrderingConfig {
    fn validate(&self, v: &mut Validator) {
        v.check(
            "exact_max_victims",
            self.exact_max_victims <= crate::solve::MAX_EXACT_VICTIMS,
            format!(
                "{} is out of range: expected 0 ..= {} (Held-Karp memory grows as 2^n)",
                self.exact_max_victims,
                crate::solve::MAX_EXACT_VICTIMS
            ),
        );
        v.range("matrix_tolerance_s", self.matrix_tolerance_s, 0.0, 600.0);
        v.range("victim_moved_m", self.victim_moved_m, 0.0, 100.0);
        v.check("max_local_search_passes", self.max_local_search_passes >= 1, "expected at least 1 pass");
        v.range("min_recompute_s", self.min_recompute_s, 0.0, 600.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(c: &OrderingConfig) -> Vec<(String, String)> {
        let mut v = Validator::new();
        c.validate(&mut v);
        v.into_problems()
    }

    #[test]
    fn defaults_are_valid_and_parse_from_toml() {
        assert!(problems(&OrderingConfig::default()).is_empty());
        let c: OrderingConfig = toml::from_str("objective = \"sum_of_arrivals\"\nexact_max_victims = 10").unwrap();
        assert_eq!(c.objective, Objective::SumOfArrivals);
        assert_eq!(c.exact_max_victims, 10);
        assert_eq!(c.matrix_tolerance_s, OrderingConfig::default().matrix_tolerance_s);
        assert!(toml::from_str::<OrderingConfig>("exact_max = 3").is_err());
    }

    #[test]
    fn out_of_range_values_are_reported() {
        let c = OrderingConfig {
            exact_max_victims: 20,
            matrix_tolerance_s: f64::NAN,
            min_recompute_s: 601.0,
            ..Default::default()
        };
        let keys: Vec<String> = problems(&c).into_iter().map(|p| p.0).collect();
        assert_eq!(keys, vec!["exact_max_victims", "matrix_tolerance_s", "min_recompute_s"]);
        assert_eq!(problems(&OrderingConfig { min_recompute_s: -0.1, ..Default::default() }).len(), 1);
        assert!(problems(&OrderingConfig { min_recompute_s: 0.0, ..Default::default() }).is_empty());
    }
}
