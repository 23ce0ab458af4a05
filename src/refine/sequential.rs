//! Sequential refinement of candidates: SOCP steps accepted only when the true nonlinear cost
//! improves, the trust region halved otherwise.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{StepStatus, step};
use crate::graph::{Cost, Graph, Objective, Terms};
use crate::robot::Chain;
use crate::search::{Candidate, normalized_distance};
use crate::settings::{RefineMode, RefineSettings};

/// How a candidate's refinement went (recorded as it is in the report's candidates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Refinement {
    /// Cost before.
    pub before: Cost,
    /// Cost after (never lexicographically worse).
    pub after: Cost,
    /// Smallest normalized observation slack before.
    pub min_slack_before: f64,
    /// Smallest normalized observation slack after.
    pub min_slack_after: f64,
    /// SOCP solves made.
    pub solves: u32,
    /// Steps accepted.
    pub accepted: u32,
    /// Status of the last solve.
    pub last_status: StepStatus,
    /// Wall time, seconds.
    #[serde(default)]
    pub elapsed_s: f64,
}

/// A candidate after refinement, with its record (`None` when it was not refined).
#[derive(Clone, Debug, PartialEq)]
pub struct Refined {
    /// The (possibly moved) candidate.
    pub candidate: Candidate,
    /// What refinement did.
    pub refinement: Option<Refinement>,
}

fn improves(mode: RefineMode, new: (&Cost, f64), old: (&Cost, f64)) -> bool {
    match mode {
        RefineMode::Quality => new.0.better_than(old.0),
        RefineMode::Robust => {
            new.0.hard < old.0.hard || (new.0.hard == old.0.hard && new.1 > old.1 + 1e-12)
        }
    }
}

/// Refines one candidate.
pub fn refine(
    graph: &Graph,
    chain: &Chain,
    candidate: &Candidate,
    settings: &RefineSettings,
) -> Refined {
    let started = Instant::now();
    let mut q = candidate.q.clone();
    let (mut cost, mut terms): (Cost, Terms) = (candidate.cost, candidate.terms);
    let before = (cost, graph.min_slack(&terms));
    let mut slack = before.1;
    let mut trust = settings.trust_region;
    let (mut solves, mut accepted) = (0, 0);
    let mut last_status = StepStatus::Solved;
    while solves < settings.max_iterations && trust > 1e-5 {
        solves += 1;
        let (status, delta) = step(graph, chain, &q, trust, settings.mode);
        last_status = status;
        if status != StepStatus::Solved {
            trust /= 2.0;
            continue;
        }
        let mut next: Vec<f64> = q.iter().zip(&delta).map(|(a, d)| a + d).collect();
        chain.clamp(&mut next);
        let (c, t) = graph.evaluate_state(chain, &next);
        let s = graph.min_slack(&t);
        if improves(settings.mode, (&c, s), (&cost, slack)) {
            // Stop once a step gains less than a millionth: the next solve would not pay.
            let gain = match settings.mode {
                RefineMode::Quality => (cost.quality - c.quality) / cost.quality.abs().max(1e-9),
                RefineMode::Robust => s - slack,
            };
            (q, cost, terms, slack) = (next, c, t, s);
            accepted += 1;
            if cost.hard == 0.0 && gain < 1e-6 {
                break;
            }
        } else {
            trust /= 2.0;
        }
    }
    Refined {
        candidate: Candidate {
            q,
            cost,
            terms,
            seed: candidate.seed,
            kept: candidate.kept,
        },
        refinement: Some(Refinement {
            before: before.0,
            after: cost,
            min_slack_before: before.1,
            min_slack_after: slack,
            solves,
            accepted,
            last_status,
            elapsed_s: started.elapsed().as_secs_f64(),
        }),
    }
}

/// Orders candidates by what the refinement optimized: `(J_hard, J_quality)` in quality mode,
/// `(J_hard, −min slack)` in robust mode (so an unrefined, less robust candidate never goes
/// first). Stable: ties keep the search's order.
fn rank(graph: &Graph, mode: RefineMode, refined: &mut [Refined]) {
    match mode {
        RefineMode::Quality => refined.sort_by(|a, b| a.candidate.cost.lex_cmp(&b.candidate.cost)),
        RefineMode::Robust => refined.sort_by(|a, b| {
            let slack = |r: &Refined| graph.min_slack(&r.candidate.terms);
            let (a_cost, b_cost) = (&a.candidate.cost, &b.candidate.cost);
            a_cost
                .hard
                .total_cmp(&b_cost.hard)
                .then(slack(b).total_cmp(&slack(a)))
        }),
    }
}

/// Refines the best `settings.candidates` candidates (in parallel, deterministically), keeps
/// the others as they are, re-ranks all ([`rank`]), and drops any that refinement moved
/// onto a better-ranked one (closer than `distinct_min`, as in the search). With refinement
/// disabled the candidates pass through unchanged.
pub fn refine_all(
    graph: &Graph,
    chain: &Chain,
    candidates: &[Candidate],
    settings: &RefineSettings,
    distinct_min: f64,
) -> Vec<Refined> {
    let count = if settings.enabled {
        settings.candidates
    } else {
        0
    };
    let mut refined: Vec<Refined> = candidates
        .par_iter()
        .enumerate()
        .map(|(rank, c)| {
            if rank < count {
                refine(graph, chain, c, settings)
            } else {
                Refined {
                    candidate: c.clone(),
                    refinement: None,
                }
            }
        })
        .collect();
    rank(graph, settings.mode, &mut refined);
    let (_, _, range) = graph.limits();
    let mut kept: Vec<Refined> = Vec::with_capacity(refined.len());
    for r in refined {
        if kept
            .iter()
            .all(|k| normalized_distance(&k.candidate.q, &r.candidate.q, range) >= distinct_min)
        {
            kept.push(r);
        }
    }
    kept
}
