//! `cylrun solve`: the viewpoint stage alone — ranked candidates per target, with costs,
//! constraint values, margins and timings.

use std::path::Path;

use serde::Serialize;

use super::{Exit, Failure};
use crate::mission::{Mission, load_mission};
use crate::pipeline::{Solved, solve_mission};
use crate::report::CandidateReport;
use crate::search::SearchStats;

/// One target's result as printed.
#[derive(Serialize)]
struct TargetReport {
    id: String,
    outcome: &'static str,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    violated: Vec<String>,
    start_joints_rad: Vec<f64>,
    candidates: Vec<CandidateReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    best_infeasible: Option<CandidateReport>,
    search: SearchStats,
    search_ms: f64,
    refine_ms: f64,
}

/// Runs the viewpoint stage for every target (or one), each from the previous target's best
/// candidate, as the mission would if every inspection reached it.
pub fn run(spec: &Path, only: Option<&str>, json: bool) -> Result<Exit, Failure> {
    let mission = load_mission(spec).map_err(Failure::spec)?;
    if let Some(id) = only
        && !mission.targets.iter().any(|t| t.id == id)
    {
        let ids: Vec<&str> = mission.targets.iter().map(|t| t.id.as_str()).collect();
        return Err(Failure::Input(format!(
            "no target `{id}` in {} (targets: {})",
            spec.display(),
            ids.join(", ")
        )));
    }
    let mission = match only {
        Some(id) => Mission {
            targets: mission.targets.into_iter().filter(|t| t.id == id).collect(),
            ..mission
        },
        None => mission,
    };
    let solutions = solve_mission(&mission).map_err(|e| Failure::Input(e.to_string()))?;
    let mut all_feasible = true;
    let reports: Vec<TargetReport> = solutions
        .iter()
        .map(|solution| {
            let (outcome, violated, best_infeasible) = match &solution.outcome {
                Solved::Candidates(_) => ("feasible", Vec::new(), None),
                Solved::NoFeasibleView { best, violated } => {
                    all_feasible = false;
                    (
                        "no_feasible_view",
                        violated.clone(),
                        Some(solution.report(0, best, None)),
                    )
                }
            };
            TargetReport {
                id: solution.target_id.clone(),
                outcome,
                violated,
                start_joints_rad: solution.graph.q_ref().to_vec(),
                candidates: solution.candidate_reports(),
                best_infeasible,
                search: solution.stats.clone(),
                search_ms: solution.search_s * 1e3,
                refine_ms: solution.refine_s * 1e3,
            }
        })
        .collect();
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&reports).unwrap_or_default()
        );
    } else {
        for r in &reports {
            print_table(r);
        }
    }
    if all_feasible {
        Ok(Exit::Success)
    } else {
        Ok(Exit::TargetFailed)
    }
}

fn term(c: &CandidateReport, name: &str) -> f64 {
    c.terms
        .iter()
        .find(|t| t.name == name)
        .map_or(f64::NAN, |t| t.value)
}

fn print_table(r: &TargetReport) {
    println!(
        "{}: {} — search {:.2} ms ({} evaluations, {}/{} seeds feasible), refine {:.2} ms",
        r.id,
        r.outcome,
        r.search_ms,
        r.search.evaluations,
        r.search.feasible_seeds,
        r.search.seeds,
        r.refine_ms
    );
    if !r.violated.is_empty() {
        println!("  violated: {}", r.violated.join(", "));
    }
    if let Some(e) = &r.search.escalation {
        println!(
            "  escalated ({}): {} round(s), +{} global seeds in the last",
            e.reason.name(),
            e.rounds,
            e.extra_global_seeds
        );
    }
    let rows: Vec<&CandidateReport> = r
        .candidates
        .iter()
        .chain(r.best_infeasible.as_ref())
        .collect();
    println!(
        "  {:>4} {:>9} {:>9} {:>9} {:>7} {:>7} {:>8} {:>6} {:>6}  joints (rad)",
        "rank", "J_hard", "J_qual", "before", "axis°", "lat mm", "d mm", "gaze°", "slack"
    );
    for c in rows {
        let before = c
            .refinement
            .as_ref()
            .map_or("-".to_owned(), |x| format!("{:.4}", x.before.quality));
        let joints: Vec<String> = c.joints_rad.iter().map(|v| format!("{v:+.3}")).collect();
        println!(
            "  {:>4} {:>9.3e} {:>9.4} {:>9} {:>7.2} {:>7.2} {:>8.1} {:>6.2} {:>6.3}  [{}]",
            if c.rank == 0 {
                "best".to_owned()
            } else {
                c.rank.to_string()
            },
            c.hard_cost,
            c.quality_cost,
            before,
            term(c, "axis_error").to_degrees(),
            term(c, "lateral_error") * 1e3,
            term(c, "axial_distance") * 1e3,
            term(c, "gaze").to_degrees(),
            c.min_slack,
            joints.join(", ")
        );
    }
}
