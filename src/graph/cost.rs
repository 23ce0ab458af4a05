//! The lexicographic cost `(J_hard, J_quality)`: hard feasibility first, quality second.

use std::cmp::Ordering;

use serde::{Deserialize, Serialize};

/// `(J_hard, J_quality)` of one state. Non-finite values are stored as `+∞` so that a broken
/// evaluation never outranks a real one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Cost {
    /// J_hard (eq:hard_cost); zero exactly when every hard constraint holds.
    pub hard: f64,
    /// J_quality (eq:quality_cost).
    pub quality: f64,
}

impl Cost {
    /// A cost, with NaN mapped to `+∞`.
    pub fn new(hard: f64, quality: f64) -> Self {
        let sane = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        Self {
            hard: sane(hard),
            quality: sane(quality),
        }
    }

    /// Whether every hard constraint holds.
    pub fn feasible(&self) -> bool {
        self.hard == 0.0
    }

    /// The lexicographic order: a smaller hard cost wins whatever the quality; equal hard
    /// costs are ordered by quality.
    pub fn lex_cmp(&self, other: &Cost) -> Ordering {
        self.hard
            .total_cmp(&other.hard)
            .then(self.quality.total_cmp(&other.quality))
    }

    /// Strictly better in the lexicographic order.
    pub fn better_than(&self, other: &Cost) -> bool {
        self.lex_cmp(other) == Ordering::Less
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// No soft improvement outranks a hard violation.
        #[test]
        fn lexicographic_order_puts_feasibility_first(
            violation in 1e-12f64..10.0,
            good in 0.0f64..1e6,
            bad in 0.0f64..1e6,
        ) {
            let feasible = Cost::new(0.0, bad + 1e6);
            let infeasible = Cost::new(violation, good);
            prop_assert!(feasible.better_than(&infeasible));
            prop_assert!(!infeasible.better_than(&feasible));
        }

        #[test]
        fn equal_hard_costs_compare_by_quality(hard in 0.0f64..10.0, a in 0.0f64..1e3, b in 0.0f64..1e3) {
            let (x, y) = (Cost::new(hard, a), Cost::new(hard, b));
            prop_assert_eq!(x.lex_cmp(&y), a.total_cmp(&b));
        }
    }

    #[test]
    fn nan_never_wins() {
        let broken = Cost::new(f64::NAN, 0.0);
        assert!(Cost::new(1e9, 1e9).better_than(&broken));
        assert!(!broken.feasible());
    }
}
