//! The ceiling (issue #14): per method, the configurations it solves that the collision-aware
//! oracle does not (there should be none) and those the oracle solves that it does not (the
//! gap); and for every configuration no method solves, why, in one word, from the closest
//! state found.

use std::collections::BTreeSet;
use std::fmt::Write;

use serde::{Deserialize, Serialize};

use super::run::InvalidConfiguration;
use super::strategies::Strategy;
use super::trial::{Stage, TrialRecord};

/// One method against the oracle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// The method.
    pub strategy: Strategy,
    /// Configurations it solves and the oracle does not.
    pub beyond_oracle: Vec<String>,
    /// Configurations the oracle solves and it does not.
    pub missed: Vec<String>,
}

/// A configuration no method solves, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unsolved {
    /// Configuration id.
    pub id: String,
    /// `out_of_reach`, `axis`, `lateral`, `standoff`, `visibility` or `collision`.
    pub why: &'static str,
    /// The record the reason comes from (the oracle's when it ran).
    pub from: Strategy,
}

fn solved(records: &[TrialRecord], s: Strategy) -> BTreeSet<&str> {
    records
        .iter()
        .filter(|r| r.strategy == s && r.stage == Stage::Success)
        .map(|r| r.configuration.as_str())
        .collect()
}

/// Every method but the oracle against the oracle (empty when the oracle did not run).
pub fn gaps(records: &[TrialRecord], strategies: &[Strategy]) -> Vec<Gap> {
    if !strategies.contains(&Strategy::Oracle) {
        return Vec::new();
    }
    let oracle = solved(records, Strategy::Oracle);
    strategies
        .iter()
        .filter(|&&s| s != Strategy::Oracle)
        .map(|&s| {
            let mine = solved(records, s);
            Gap {
                strategy: s,
                beyond_oracle: mine.difference(&oracle).map(|s| (*s).to_owned()).collect(),
                missed: oracle.difference(&mine).map(|s| (*s).to_owned()).collect(),
            }
        })
        .collect()
}

/// One word for why a trial failed, from its stage and what its closest state violates.
pub fn why(record: &TrialRecord) -> &'static str {
    let has = |name: &str| record.violated.iter().any(|v| v == name);
    match record.stage {
        Stage::AllInCollision | Stage::NoPath => "collision",
        Stage::ExecutionRefused => "out_of_reach",
        _ if has("joint_bounds") => "out_of_reach",
        _ if has("axis_error") && has("lateral_error") && has("axial_distance") => "out_of_reach",
        _ if has("collision") || has("scene_clearance") || has("excluded") => "collision",
        _ if has("axis_error") || has("axis") => "axis",
        _ if has("lateral_error") || has("lateral") => "lateral",
        _ if has("axial_distance") || has("standoff") => "standoff",
        _ => "visibility",
    }
}

/// The configurations no method solves, with the reason from the oracle's trial (or, without
/// the oracle, cylrun's, or the first method's).
pub fn unsolved(records: &[TrialRecord], strategies: &[Strategy]) -> Vec<Unsolved> {
    let any: BTreeSet<&str> = strategies
        .iter()
        .flat_map(|&s| solved(records, s))
        .collect();
    let from = [Strategy::Oracle, Strategy::Cylrun]
        .into_iter()
        .find(|s| strategies.contains(s))
        .or_else(|| strategies.first().copied());
    let Some(from) = from else {
        return Vec::new();
    };
    records
        .iter()
        .filter(|r| r.strategy == from && !any.contains(r.configuration.as_str()))
        .map(|r| Unsolved {
            id: r.configuration.clone(),
            why: why(r),
            from,
        })
        .collect()
}

/// The ceiling section of `bench.md`.
pub fn markdown(
    gaps: &[Gap],
    unsolved: &[Unsolved],
    invalid: &[InvalidConfiguration],
    rejected_draws: usize,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nPhysically valid configurations only: {rejected_draws} generated draws were rejected (the tube or its wall through an obstacle, or through the arm at q0) and drawn again."
    );
    if !invalid.is_empty() {
        let _ = writeln!(
            out,
            "\nNot run, `invalid_configuration` ({}):\n",
            invalid.len()
        );
        for i in invalid {
            let _ = writeln!(out, "- {}: {}", i.id, i.reason);
        }
    }
    if !gaps.is_empty() {
        let _ = writeln!(out, "\nAgainst the collision-aware oracle:\n");
        let _ = writeln!(
            out,
            "| Method | solved, oracle not | oracle solved, method not |"
        );
        let _ = writeln!(out, "|---|---|---|");
        let list = |v: &[String]| {
            if v.is_empty() {
                "none".to_owned()
            } else {
                format!("{} ({})", v.len(), v.join(", "))
            }
        };
        for g in gaps {
            let _ = writeln!(
                out,
                "| {} | {} | {} |",
                g.strategy.label(),
                list(&g.beyond_oracle),
                list(&g.missed)
            );
        }
    }
    if !unsolved.is_empty() {
        let words: Vec<String> = unsolved
            .iter()
            .map(|u| format!("{} {}", u.id, u.why))
            .collect();
        let _ = writeln!(
            out,
            "\nNo method solves {} configurations (why, from the closest state of {}): {}.",
            unsolved.len(),
            unsolved[0].from.label(),
            words.join(", ")
        );
    }
    out
}
