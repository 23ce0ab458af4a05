//! How one seed's coordinate search evaluates a single-joint trial: the seam between the
//! search loop and the two evaluators (the camera-only sweep, or full FK frames).

use crate::graph::{Cost, Objective, Terms};

/// How a seed evaluates single-joint trials: the camera-only sweep (fast) or full FK frames
/// (when a term needs every link, e.g. scene clearance).
pub trait Trial {
    /// Current joint values (during a trial: with the trial value).
    fn q(&self) -> &[f64];
    /// Called before each sweep over the joints.
    fn begin_sweep<O: Objective>(&mut self, objective: &O);
    /// Evaluates joint `i` at `value = q_i ± step`; `None` when it cannot beat `incumbent`.
    fn evaluate<O: Objective>(
        &mut self,
        objective: &O,
        i: usize,
        value: f64,
        step: f64,
        incumbent: &Cost,
    ) -> Option<(Cost, Terms)>;
    /// Keeps the last trial.
    fn accept(&mut self);
    /// Undoes the last trial.
    fn reject(&mut self);
    /// Called after joint `i` of a sweep is done.
    fn end_joint(&mut self, i: usize);
}
