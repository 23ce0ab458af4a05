//! The `solver:` section: multistart coordinate search (§III-E) and Clarabel refinement.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::{RefineMode, RefineSettings, SearchSettings, Weights};

use crate::dsl::common::PostureRef;
use crate::dsl::units::Angle;

/// Multistart coordinate search (§III-E) and Clarabel refinement settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSpec {
    /// Number of seeds; the first is q0 itself.
    pub seeds: u32,
    /// Seeds are drawn uniformly within this distance of q0, per joint.
    pub seed_radius: Angle,
    /// Extra seed centres (posture names or joint vectors): the seeds are split evenly between
    /// the current state (the paper's only centre) and these, each centre's first seed being the
    /// centre itself. Motion economy still counts from the current state.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub seed_around: Vec<PostureRef>,
    /// Extra seeds drawn uniformly over the whole joint range (0 in the paper): they find views
    /// that need a large reconfiguration from q0.
    pub global_seeds: u32,
    /// Beyond the paper: when no seed reaches feasibility, search again with this many more
    /// seeds over the whole joint range before reporting `no_feasible_view` (0: never). Costs
    /// time only on targets the first search cannot solve.
    pub escalation_seeds: u32,
    /// Rounds of escalation at most while no seed is feasible: the first adds
    /// `escalation_seeds`, each next one 8× the seeds of the one before (1: one round).
    pub escalation_rounds: u32,
    /// Beyond the paper: the goal state's collisions (robot vs scene, vs the target's own tube,
    /// self-collision with the matrix applied; at the planner's padding) are a hard term, the
    /// summed penetration depth, so candidates are collision-free by construction (false: the
    /// paper's collision-blind search, collisions left to the planner).
    pub collision_aware: bool,
    /// Beyond the paper: rank first the candidates whose observation constraints hold with a
    /// margin at least what the platform's tracking noise (`execution.noise_std`, 3σ) can eat.
    pub prefer_margin: bool,
    /// Beyond the paper: kept candidates must differ in camera pose too (5 mm or 5°), not only
    /// in joint space (`distinct_min`): two wrist flips of one view are one view.
    pub distinct_views: bool,
    /// Largest number of coordinate updates (one joint tried at `q ± Δ e_i`) per seed.
    pub max_updates: u32,
    /// Initial step Δ.
    pub step_initial: Angle,
    /// Δ is halved after an unsuccessful sweep; a seed stops once Δ falls below this.
    pub step_min: Angle,
    /// N: the number of distinct feasible configurations kept (eq:candidate_set).
    pub candidates: u32,
    /// Two configurations are distinct when their range-normalized joint distance
    /// `sqrt(Σ ((q_i − q'_i) / r_i)²)` is at least this.
    pub distinct_min: f64,
    /// Joints counted in E_wrist (default: the last three of the chain).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wrist_joints: Vec<String>,
    /// Seed of the random number generator; the same seed gives the same candidates.
    pub rng_seed: u64,
    /// Cost weights.
    pub weights: Weights,
    /// Refinement of each candidate by a sequential second-order cone program.
    pub refine: RefineSpec,
}

impl Default for SolverSpec {
    /// The paper's experiment settings (§IV-A), from [`SearchSettings`].
    fn default() -> Self {
        let s = SearchSettings::default();
        Self {
            seeds: s.seeds as u32,
            seed_radius: Angle(s.seed_radius),
            seed_around: Vec::new(),
            global_seeds: s.global_seeds as u32,
            escalation_seeds: s.escalation_seeds as u32,
            collision_aware: s.collision_aware,
            escalation_rounds: s.escalation_rounds as u32,
            prefer_margin: s.prefer_margin,
            distinct_views: s.distinct_views,
            max_updates: s.max_updates,
            step_initial: Angle(s.step_initial),
            step_min: Angle(s.step_min),
            candidates: s.candidates as u32,
            distinct_min: s.distinct_min,
            wrist_joints: Vec::new(),
            rng_seed: s.rng_seed,
            weights: Weights::default(),
            refine: RefineSpec::default(),
        }
    }
}

/// Sequential SOCP refinement with Clarabel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RefineSpec {
    /// Refine candidates at all.
    pub enabled: bool,
    /// What refinement optimizes.
    pub mode: RefineMode,
    /// Largest number of SOCP iterations per candidate.
    pub max_iterations: u32,
    /// Trust region: largest change of any joint in one iteration.
    pub trust_region: Angle,
    /// How many of the best candidates are refined (the planner rarely needs more).
    pub candidates: u32,
}

impl Default for RefineSpec {
    fn default() -> Self {
        let r = RefineSettings::default();
        Self {
            enabled: r.enabled,
            mode: r.mode,
            max_iterations: r.max_iterations,
            trust_region: Angle(r.trust_region),
            candidates: r.candidates as u32,
        }
    }
}
