//! Margin for execution (issue #14): a view chosen at the edge of C_obs fails once the arm's
//! tracking error moves the camera. The error each joint may carry is taken as 3σ of the
//! platform's noise plus its bias (`execution`); its effect on the smallest normalized slack of
//! the observation constraints is linearized joint by joint and summed in quadrature.
//! Candidates whose slack covers it rank first, the others keep their order behind them.

use crate::graph::Graph;
use crate::graph::Objective;
use crate::observe::observation_geometry;
use crate::refine::{Refined, refine};
use crate::robot::{Chain, fk_tip};
use crate::settings::{ExecutionSettings, RefineMode, RefineSettings};

/// The per-joint error to plan for: `3σ + |bias|`, rad (a one-value list applies to all).
pub fn tracking_error(e: &ExecutionSettings) -> Vec<f64> {
    let at = |v: &[f64], j: usize| v.get(j).or(v.first()).copied().unwrap_or(0.0).abs();
    let n = e.noise_std.len().max(e.bias.len());
    (0..n)
        .map(|j| 3.0 * at(&e.noise_std, j) + at(&e.bias, j))
        .collect()
}

/// The smallest normalized observation slack of the camera at `q` (1 at the centre of C_obs,
/// 0 on its boundary; [`crate::observe::Constraints::slacks`]).
fn min_slack_at(graph: &Graph, chain: &Chain, q: &[f64]) -> f64 {
    let camera = fk_tip(chain, q) * chain.last_from_tip.inverse() * graph.last_from_camera();
    let g = observation_geometry(&camera, &graph.target);
    graph
        .constraints
        .slacks(&g)
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// How much of the smallest normalized slack the tracking error `error` (per joint, rad) can
/// eat at `q`: `sqrt(Σ_i drop_i²)`, `drop_i` the larger loss of slack with joint `i` moved by
/// `±error_i` (a one-value list applies to every joint).
pub fn slack_at_risk(graph: &Graph, chain: &Chain, q: &[f64], error: &[f64]) -> f64 {
    let base = min_slack_at(graph, chain, q);
    let mut moved = q.to_vec();
    let mut sum = 0.0;
    for i in 0..q.len() {
        let e = error.get(i).or(error.first()).copied().unwrap_or(0.0);
        if e <= 0.0 {
            continue;
        }
        let mut drop: f64 = 0.0;
        for sign in [1.0, -1.0] {
            moved[i] = q[i] + sign * e;
            drop = drop.max(base - min_slack_at(graph, chain, &moved));
        }
        moved[i] = q[i];
        sum += drop * drop;
    }
    sum.sqrt()
}

/// Candidates robust refinement is tried on when none has the margin.
const ROBUSTIFY: usize = 1;

/// Stable partition: candidates whose `min_slack` covers their `at_risk` first. When none
/// does, the best [`ROBUSTIFY`] are refined in robust mode (the smallest slack maximized,
/// collisions still a hard term) and kept so if that widened their slack.
pub fn prefer_margin(
    graph: &Graph,
    chain: &Chain,
    refine_settings: &RefineSettings,
    error: &[f64],
    list: &mut Vec<Refined>,
    at_risk: &mut Vec<f64>,
) {
    let slack = |r: &Refined| graph.min_slack(&r.candidate.terms);
    if !list
        .iter()
        .zip(at_risk.iter())
        .any(|(r, risk)| slack(r) >= *risk)
    {
        let robust = RefineSettings {
            enabled: true,
            mode: RefineMode::Robust,
            ..refine_settings.clone()
        };
        for i in 0..list.len().min(ROBUSTIFY) {
            let wider = refine(graph, chain, &list[i].candidate, &robust);
            if wider.candidate.cost.feasible() && slack(&wider) > slack(&list[i]) {
                at_risk[i] = slack_at_risk(graph, chain, &wider.candidate.q, error);
                list[i] = wider;
            }
        }
    }
    let covered: Vec<bool> = list
        .iter()
        .zip(at_risk.iter())
        .map(|(r, risk)| graph.min_slack(&r.candidate.terms) >= *risk)
        .collect();
    let mut order: Vec<usize> = (0..list.len()).collect();
    order.sort_by_key(|&i| !covered[i]);
    let mut taken: Vec<Option<Refined>> = list.drain(..).map(Some).collect();
    let risks = at_risk.clone();
    at_risk.clear();
    for i in order {
        if let Some(r) = taken[i].take() {
            list.push(r);
            at_risk.push(risks[i]);
        }
    }
}
