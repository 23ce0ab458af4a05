//! Table I and what the paper left out: per strategy the mean errors and visibility over
//! executed trials, success over all trials, the stage-wise failure breakdown, and runtime
//! distributions per stage.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::interval::wilson_95;
use super::strategies::Strategy;
use super::trial::{Stage, TrialRecord};

/// Median, 90th percentile and maximum, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Median, ms.
    pub median: f64,
    /// 90th percentile (nearest rank), ms.
    pub p90: f64,
    /// Maximum, ms.
    pub max: f64,
}

impl Spread {
    /// The spread of values in seconds, reported in milliseconds.
    pub fn of_seconds(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.map(|s| s * 1e3).collect();
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        let median = if v.len() % 2 == 1 {
            v[v.len() / 2]
        } else {
            (v[v.len() / 2 - 1] + v[v.len() / 2]) / 2.0
        };
        Self {
            median,
            p90: rank(0.9),
            max: v[v.len() - 1],
        }
    }
}

/// One strategy's row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Strategy.
    pub strategy: Strategy,
    /// Row label.
    pub label: String,
    /// Configurations tried.
    pub trials: usize,
    /// Trials with an executed camera pose.
    pub executed: usize,
    /// Verified successes.
    pub successes: usize,
    /// The Wilson score 95 % interval of the success rate, %.
    pub success_ci_pct: [f64; 2],
    /// Mean position error against the nominal view over executed trials, mm.
    pub position_error_mm: Option<f64>,
    /// Mean angular error against the nominal view, deg.
    pub angular_error_deg: Option<f64>,
    /// Mean bottom visibility over executed trials, %.
    pub visibility_pct: Option<f64>,
    /// Trials per stage reached.
    pub stages: BTreeMap<String, usize>,
    /// Time to propose goals (search + refinement, or IK).
    pub viewpoint_ms: Spread,
    /// Planning time.
    pub plan_ms: Spread,
    /// Whole-trial time.
    pub total_ms: Spread,
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

/// Aggregates records into one row per strategy, in `strategies` order.
pub fn aggregate(records: &[TrialRecord], strategies: &[Strategy]) -> Vec<Row> {
    strategies
        .iter()
        .map(|&s| {
            let mine: Vec<&TrialRecord> = records.iter().filter(|r| r.strategy == s).collect();
            let executed: Vec<&&TrialRecord> =
                mine.iter().filter(|r| r.visibility.is_some()).collect();
            let mut stages = BTreeMap::new();
            for stage in Stage::ALL {
                stages.insert(
                    stage.name().to_owned(),
                    mine.iter().filter(|r| r.stage == stage).count(),
                );
            }
            Row {
                strategy: s,
                label: s.label().to_owned(),
                trials: mine.len(),
                executed: executed.len(),
                successes: mine.iter().filter(|r| r.stage == Stage::Success).count(),
                success_ci_pct: wilson_95(
                    mine.iter().filter(|r| r.stage == Stage::Success).count(),
                    mine.len(),
                )
                .map(|p| p * 100.0),
                position_error_mm: mean(
                    executed
                        .iter()
                        .filter_map(|r| r.position_error_m)
                        .map(|v| v * 1e3),
                ),
                angular_error_deg: mean(
                    executed
                        .iter()
                        .filter_map(|r| r.angular_error_rad)
                        .map(f64::to_degrees),
                ),
                visibility_pct: mean(
                    executed
                        .iter()
                        .filter_map(|r| r.visibility)
                        .map(|v| v * 100.0),
                ),
                stages,
                viewpoint_ms: Spread::of_seconds(mine.iter().map(|r| r.viewpoint_s)),
                plan_ms: Spread::of_seconds(mine.iter().map(|r| r.plan_s)),
                total_ms: Spread::of_seconds(mine.iter().map(|r| r.total_s)),
            }
        })
        .collect()
}

/// Successes and trials of `strategy` per bin of `value` (bins given by their upper edges).
pub fn success_by_bin(
    records: &[TrialRecord],
    strategy: Strategy,
    value: impl Fn(&TrialRecord) -> Option<f64>,
    edges: &[f64],
) -> Vec<(usize, usize)> {
    let mut bins = vec![(0usize, 0usize); edges.len()];
    for r in records.iter().filter(|r| r.strategy == strategy) {
        let Some(x) = value(r) else { continue };
        let i = edges
            .iter()
            .position(|e| x <= *e + 1e-12)
            .unwrap_or(edges.len() - 1);
        bins[i].1 += 1;
        if r.stage == Stage::Success {
            bins[i].0 += 1;
        }
    }
    bins
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(
        strategy: Strategy,
        stage: Stage,
        executed: Option<(f64, f64, f64)>,
        total_s: f64,
    ) -> TrialRecord {
        TrialRecord {
            strategy,
            configuration: "c".to_owned(),
            depth_m: Some(0.5),
            tilt_rad: Some(0.2),
            stage,
            candidates: 1,
            executed_rank: executed.map(|_| 1),
            position_error_m: executed.map(|e| e.0),
            angular_error_rad: executed.map(|e| e.1),
            visibility: executed.map(|e| e.2),
            axis_error_rad: None,
            lateral_error_m: None,
            axial_distance_m: None,
            achieved_joints_rad: None,
            target_base: None,
            violated: Vec::new(),
            escalated: false,
            survey: None,
            viewpoint_s: total_s / 2.0,
            plan_s: 0.0,
            execute_s: 0.0,
            verify_s: 0.0,
            total_s,
        }
    }

    #[test]
    fn a_hand_computed_mini_table() {
        let p = Strategy::Proposed;
        let records = vec![
            trial(p, Stage::Success, Some((0.010, 0.1, 1.0)), 0.002),
            trial(p, Stage::VerificationFailed, Some((0.030, 0.3, 0.5)), 0.004),
            trial(p, Stage::NoFeasibleView, None, 0.001),
            trial(Strategy::FixedPoseIk, Stage::AllInCollision, None, 0.003),
        ];
        let rows = aggregate(&records, &[p, Strategy::FixedPoseIk]);
        let r = &rows[0];
        assert_eq!((r.trials, r.executed, r.successes), (3, 2, 1));
        // Means over the two executed trials only.
        assert!((r.position_error_mm.unwrap_or(0.0) - 20.0).abs() < 1e-9);
        assert!((r.angular_error_deg.unwrap_or(0.0) - 0.2f64.to_degrees()).abs() < 1e-9);
        assert!((r.visibility_pct.unwrap_or(0.0) - 75.0).abs() < 1e-9);
        assert_eq!(r.stages["verification_failed"], 1);
        assert_eq!(r.stages["no_feasible_view"], 1);
        // Total times 1, 2, 4 ms: median 2, p90 4, max 4.
        assert_eq!(
            r.total_ms,
            Spread {
                median: 2.0,
                p90: 4.0,
                max: 4.0
            }
        );
        let f = &rows[1];
        assert_eq!((f.trials, f.executed, f.successes), (1, 0, 0));
        assert_eq!(f.visibility_pct, None);
        assert_eq!(f.stages["all_in_collision"], 1);
    }

    #[test]
    fn success_is_binned_by_upper_edges() {
        let p = Strategy::Proposed;
        let mut a = trial(p, Stage::Success, Some((0.0, 0.0, 1.0)), 0.0);
        a.depth_m = Some(0.45);
        let mut b = trial(p, Stage::NoPath, None, 0.0);
        b.depth_m = Some(0.65);
        let bins = success_by_bin(&[a, b], p, |r| r.depth_m, &[0.5, 0.6, 0.7]);
        assert_eq!(bins, vec![(1, 1), (0, 0), (0, 1)]);
    }
}
