//! Keeping the N best *distinct* feasible configurations (eq:candidate_set).
//!
//! Two configurations are distinct when their range-normalized joint distance
//! `sqrt(Σ ((q_i − q'_i) / r_i)²)` is at least `distinct_min` (default 0.02, about 2 % of the
//! joint ranges: seeds that converge to the same local optimum differ by far less).

use super::{Candidate, SearchSettings};
use crate::graph::Objective;

/// `sqrt(Σ ((a_i − b_i) / r_i)²)`.
pub fn normalized_distance(a: &[f64], b: &[f64], range: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(range)
        .map(|((x, y), r)| ((x - y) / r).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Greedy selection from candidates sorted best first: keep one when it is distinct from all
/// kept so far, up to `settings.candidates`.
pub fn distinct<O: Objective>(
    sorted: Vec<Candidate>,
    objective: &O,
    settings: &SearchSettings,
) -> Vec<Candidate> {
    let range = objective.ranges();
    let mut kept: Vec<Candidate> = Vec::new();
    for c in sorted {
        if kept.len() >= settings.candidates {
            break;
        }
        if kept
            .iter()
            .all(|k| normalized_distance(&k.q, &c.q, range) >= settings.distinct_min)
        {
            kept.push(c);
        }
    }
    kept
}
