//! Shortcut smoothing: replace a stretch of the path by a straight edge when that edge is free.

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;

use super::edge::Checker;

/// Tries `attempts` random shortcuts (seeded); keeps every free one.
pub fn shortcut(
    mut path: Vec<Vec<f64>>,
    checker: &mut Checker<'_>,
    rng: &mut Xoshiro256PlusPlus,
    attempts: u32,
) -> Vec<Vec<f64>> {
    for _ in 0..attempts {
        if path.len() < 3 {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if checker.edge_free(&path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    path
}
