//! Settings of the multistart coordinate search (§III-E).

use super::problem::{ProblemKind, Problems};

/// Search settings in SI units; defaults are the paper's experiment settings (§IV-A).
#[derive(Clone, Debug, PartialEq)]
pub struct SearchSettings {
    /// Number of seeds (the first is the centre itself).
    pub seeds: usize,
    /// Seeds are uniform within this many radians of the centre, per joint.
    pub seed_radius: f64,
    /// Coordinate updates per seed at most.
    pub max_updates: u32,
    /// Initial step, rad.
    pub step_initial: f64,
    /// A seed stops once its step falls below this, rad.
    pub step_min: f64,
    /// Candidates kept, N (eq:candidate_set).
    pub candidates: usize,
    /// Minimum range-normalized joint distance between kept candidates.
    pub distinct_min: f64,
    /// RNG seed.
    pub rng_seed: u64,
    /// Extra seeds drawn uniformly over the whole joint range, after the local ones.
    pub global_seeds: usize,
    /// Beyond the paper: seeds of the wider search run when no seed is feasible (0: never).
    pub escalation_seeds: usize,
    /// Beyond the paper: the goal state's collisions (scene, the target's tube, self-collision;
    /// at the planner's padding) are a hard term, so candidates are collision-free by
    /// construction (issue #14).
    pub collision_aware: bool,
    /// Rounds of escalation at most while no seed is feasible, each with 8× the seeds of the
    /// one before.
    pub escalation_rounds: usize,
    /// Beyond the paper: candidates whose observation constraints hold with a margin at least
    /// the platform's tracking noise can eat are ranked first (issue #14).
    pub prefer_margin: bool,
    /// Beyond the paper: kept candidates differ in camera pose too, not only in joint space.
    pub distinct_views: bool,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            seeds: 48,
            seed_radius: 0.35,
            max_updates: 300,
            step_initial: 0.14,
            step_min: 5e-4,
            candidates: 16,
            distinct_min: 0.02,
            rng_seed: 1,
            global_seeds: 0,
            escalation_seeds: 256,
            collision_aware: true,
            escalation_rounds: 2,
            prefer_margin: true,
            distinct_views: true,
        }
    }
}

impl SearchSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.positive("seeds", self.seeds as f64, "the number of seeds");
        p.non_negative("seed_radius", self.seed_radius, "the seed radius");
        p.positive("max_updates", f64::from(self.max_updates), "max_updates");
        let step_ok = p.positive("step_initial", self.step_initial, "the initial step");
        if p.positive("step_min", self.step_min, "the minimum step")
            && step_ok
            && self.step_min > self.step_initial
        {
            p.push(
                ProblemKind::OutOfRange,
                "step_min",
                "the minimum step is larger than the initial step",
                "step_min ≤ step_initial",
            );
        }
        p.positive(
            "candidates",
            self.candidates as f64,
            "the number of candidates",
        );
        p.non_negative("distinct_min", self.distinct_min, "distinct_min");
        p
    }
}
