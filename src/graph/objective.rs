//! What the multistart search minimizes: the constraint graph, or (for a baseline) any other
//! objective evaluated from the camera view and per-joint terms, compared lexicographically.

use super::cost::Cost;
use super::terms::{JointTerms, Terms, View};
use crate::robot::{Chain, FkCache, Iso};

/// An objective over joint states.
pub trait Objective: Sync {
    /// The camera in the last joint's child frame.
    fn last_from_camera(&self) -> &Iso;

    /// Whether evaluation needs every chain frame (e.g. a collision term), not just the view.
    fn needs_frames(&self) -> bool;

    /// The per-joint terms of joint `i` at value `v`.
    fn joint_terms(&self, i: usize, v: f64) -> JointTerms;

    /// Evaluation from the camera view and the summed per-joint terms; `None` when the state
    /// cannot beat `incumbent`.
    fn evaluate_parts(
        &self,
        view: &View,
        joints: JointTerms,
        frames: Option<&[Iso]>,
        incumbent: Option<&Cost>,
    ) -> Option<(Cost, Terms)>;

    /// A cheaper objective a seed descends first, when this one has a term too dear for every
    /// trial (the goal state's collisions): a seed that ends feasible under it but not under
    /// `self` goes on under `self`. `None`: descend `self` from the start.
    fn coarse(&self) -> Option<&Self> {
        None
    }

    /// Names of the hard terms a state violates.
    fn violated(&self, terms: &Terms) -> Vec<String>;

    /// Joint ranges, for distinctness.
    fn ranges(&self) -> &[f64];

    /// The per-joint terms summed over the chain.
    fn joint_sums(&self, q: &[f64]) -> JointTerms {
        q.iter()
            .enumerate()
            .fold(JointTerms::default(), |acc, (i, &v)| {
                acc + self.joint_terms(i, v)
            })
    }

    /// Evaluation at `q` with its chain frames.
    fn evaluate_against(
        &self,
        q: &[f64],
        frames: &[Iso],
        incumbent: Option<&Cost>,
    ) -> Option<(Cost, Terms)> {
        let camera = frames[frames.len() - 1] * self.last_from_camera();
        let view = View::of(&camera);
        self.evaluate_parts(&view, self.joint_sums(q), Some(frames), incumbent)
    }

    /// Evaluates a single state, computing its FK (outside the inner loop: allocates).
    fn evaluate_state(&self, chain: &Chain, q: &[f64]) -> (Cost, Terms) {
        let cache = FkCache::new(chain, q);
        self.evaluate_against(q, cache.frames(), None)
            .unwrap_or((Cost::new(f64::INFINITY, f64::INFINITY), Terms::unknown()))
    }
}
