//! The confidence interval the benchmarks give a success rate.

/// The Wilson score interval at 95 % (z = 1.96) of `k` successes in `n` trials, as
/// fractions; `[0, 1]` without trials. Unlike the normal approximation it stays inside
/// [0, 1] and is not empty at 0 or n successes.
pub fn wilson_95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n, z2) = (k as f64, n as f64, 1.96f64 * 1.96);
    let centre = (k + z2 / 2.0) / (n + z2);
    let half = 1.96 / (n + z2) * (k * (n - k) / n + z2 / 4.0).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_intervals_match_worked_values() {
        // Worked by hand from Wilson's formula: 85/100 → [0.767, 0.907], 0/10 → [0, 0.278].
        let [lo, hi] = wilson_95(85, 100);
        assert!(
            (lo - 0.7672).abs() < 5e-4 && (hi - 0.9069).abs() < 5e-4,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson_95(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-4, "{hi}");
        assert_eq!(wilson_95(0, 0), [0.0, 1.0]);
    }
}
