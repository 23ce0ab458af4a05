//! One seed's derivative-free coordinate direct search (Kolda et al. 2003): try `q ± Δ e_i`
//! for each joint in turn, move on the first lexicographic improvement, halve Δ after a sweep
//! without one, stop when Δ < Δ_min or the update budget is spent. One *coordinate update* is
//! one joint tried in both directions (at most two evaluations); the direction that last
//! succeeded for a joint is tried first.

use super::SearchSettings;
use super::sweep::CameraSweep;
use super::trial::Trial;
use crate::graph::{Cost, Objective, Terms};
use crate::robot::{Chain, FkCache};

/// The end state of one seed with its counters.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedRun {
    /// Final joint values.
    pub q: Vec<f64>,
    /// Final cost.
    pub cost: Cost,
    /// Final terms.
    pub terms: Terms,
    /// Coordinate updates spent.
    pub updates: u32,
    /// Cost evaluations made.
    pub evaluations: u32,
}

/// Full FK frames per trial.
struct FramesTrial<'a> {
    chain: &'a Chain,
    fk: FkCache,
}

impl Trial for FramesTrial<'_> {
    fn q(&self) -> &[f64] {
        self.fk.q()
    }
    fn begin_sweep<O: Objective>(&mut self, _objective: &O) {}
    fn evaluate<O: Objective>(
        &mut self,
        objective: &O,
        i: usize,
        value: f64,
        _step: f64,
        incumbent: &Cost,
    ) -> Option<(Cost, Terms)> {
        let (q, frames) = self.fk.try_joint(self.chain, i, value);
        objective.evaluate_against(q, frames, Some(incumbent))
    }
    fn accept(&mut self) {
        self.fk.accept();
    }
    fn reject(&mut self) {
        self.fk.reject();
    }
    fn end_joint(&mut self, _i: usize) {}
}

/// Runs the coordinate search from `start`. Allocates once per seed, never per evaluation.
pub fn coordinate_search<O: Objective>(
    graph: &O,
    chain: &Chain,
    start: &[f64],
    s: &SearchSettings,
) -> SeedRun {
    let (cost, _) = graph.evaluate_state(chain, start);
    if graph.needs_frames() {
        let state = FramesTrial {
            chain,
            fk: FkCache::new(chain, start),
        };
        run(graph, chain, state, cost, s)
    } else {
        run(
            graph,
            chain,
            CameraSweep::new(chain, start, *graph.last_from_camera()),
            cost,
            s,
        )
    }
}

fn run<O: Objective>(
    graph: &O,
    chain: &Chain,
    mut state: impl Trial,
    mut cost: Cost,
    s: &SearchSettings,
) -> SeedRun {
    let n = state.q().len();
    // Poll first in the direction that last succeeded for each joint (a GSS polling order).
    let mut first = vec![1.0; n];
    let mut step = s.step_initial;
    let (mut updates, mut evaluations) = (0u32, 1u32);
    'search: while step >= s.step_min {
        let mut improved = false;
        state.begin_sweep(graph);
        for (i, first) in first.iter_mut().enumerate() {
            if updates >= s.max_updates {
                break 'search;
            }
            updates += 1;
            let base = state.q()[i];
            for direction in [*first, -*first] {
                let trial = state.evaluate(graph, i, base + direction * step, step, &cost);
                evaluations += 1;
                match trial {
                    Some((c, _)) if c.better_than(&cost) => {
                        state.accept();
                        cost = c;
                        *first = direction;
                        improved = true;
                        break;
                    }
                    _ => state.reject(),
                }
            }
            state.end_joint(i);
        }
        if !improved {
            step *= 0.5;
        }
    }
    // The reported cost comes from exact FK, whatever shortcuts the trials took.
    let q = state.q().to_vec();
    let (cost, terms) = graph.evaluate_state(chain, &q);
    SeedRun {
        q,
        cost,
        terms,
        updates,
        evaluations,
    }
}
