//! The viewpoint strategies of the paper's comparison (§IV-B). They differ only in how they
//! produce ranked goal states; planning, execution and verification are shared.

use std::f64::consts::TAU;
use std::str::FromStr;
use std::sync::Arc;

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::collision::CollisionWorld;
use crate::graph::{Cost, JointTerms, Objective, Terms, View};
use crate::ik::{IkSettings, solve_pose};
use crate::mission::{Mission, TargetTask};
use crate::observe::{Constraints, Target, orthonormal_pair};
use crate::pipeline::{Solved, solve_excluding, solve_target};
use crate::robot::{Chain, Iso};
use crate::search::{SearchOutcome, search};
use crate::verify::nominal_view;

/// A viewpoint strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// One Cartesian camera pose (the nominal view), then pose IK.
    FixedPoseIk,
    /// Cartesian views sampled in the observation region, IK for each, best first.
    ViewSamplingIk,
    /// Multistart coordinate search on a single-view pose objective.
    MultiStartCd,
    /// The paper's method without refinement.
    Proposed,
    /// The paper's method with Clarabel refinement.
    ProposedRefined,
    /// cylrun's defaults: refinement, a few seeds over the whole joint range, and a wider
    /// search when the first finds no feasible view (`solver.escalation_seeds`).
    Cylrun,
    /// The collision-aware oracle: cylrun's objective with thousands of seeds over the whole
    /// joint range, every distinct feasible collision-free state kept and tried in turn through
    /// planning, execution and verification until one verifies.
    Oracle,
}

impl Strategy {
    /// Every strategy, in table order.
    pub const ALL: [Strategy; 7] = [
        Strategy::FixedPoseIk,
        Strategy::ViewSamplingIk,
        Strategy::MultiStartCd,
        Strategy::Proposed,
        Strategy::ProposedRefined,
        Strategy::Cylrun,
        Strategy::Oracle,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::FixedPoseIk => "fixed_pose_ik",
            Self::ViewSamplingIk => "view_sampling_ik",
            Self::MultiStartCd => "multistart_cd",
            Self::Proposed => "proposed",
            Self::ProposedRefined => "proposed_refined",
            Self::Cylrun => "cylrun",
            Self::Oracle => "oracle",
        }
    }

    /// The row label of Table I.
    pub fn label(self) -> &'static str {
        match self {
            Self::FixedPoseIk => "Fixed Pose + IK",
            Self::ViewSamplingIk => "View Sampling + IK",
            Self::MultiStartCd => "Multi-Start CD",
            Self::Proposed => "Proposed",
            Self::ProposedRefined => "Proposed + SOCP refinement",
            Self::Cylrun => "cylrun: + SOCP, global seeds, escalation",
            Self::Oracle => "Collision-aware oracle",
        }
    }
}

/// A strategy name that is not one of [`Strategy::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown strategy `{name}` (strategies: {})", Strategy::ALL.map(Strategy::name).join(", "))]
pub struct UnknownStrategy {
    /// The name given.
    pub name: String,
}

impl FromStr for Strategy {
    type Err = UnknownStrategy;
    fn from_str(s: &str) -> Result<Self, UnknownStrategy> {
        Strategy::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| UnknownStrategy { name: s.to_owned() })
    }
}

/// What the shared trial needs from a strategy: goal states, best first.
#[derive(Default)]
pub struct Proposal {
    /// Ranked goal states.
    pub goals: Vec<Vec<f64>>,
    /// With no goal: the hard terms the closest state found violates (search-based rows).
    pub violated: Vec<String>,
}

/// Settings shared by the strategies of one benchmark.
pub struct Context<'a> {
    /// The mission (robot, solver settings, constraints).
    pub mission: &'a Mission,
    /// q0.
    pub q0: &'a [f64],
    /// IK settings of the baselines.
    pub ik: IkSettings,
    /// Views per configuration of View Sampling + IK.
    pub view_samples: u32,
    /// Seeds of the oracle.
    pub oracle_seeds: u32,
    /// Extra global seeds of the `cylrun` row.
    pub cylrun_global_seeds: u32,
    /// The base-from-world transform (the nominal view's upright image).
    pub base_from_world: Iso,
}

/// The camera pose IK must reach for a camera at `camera` (as the camera frame's goal).
fn ik_for_camera(
    ctx: &Context<'_>,
    camera: &Iso,
    rng: &mut Xoshiro256PlusPlus,
) -> Option<Vec<f64>> {
    let robot = &ctx.mission.robot;
    let result = solve_pose(
        &robot.chain,
        &robot.last_from_camera,
        camera,
        ctx.q0,
        &ctx.ik,
        rng,
    );
    result.converged.then_some(result.q)
}

/// A view with the camera at `position` looking along `axis`, rolled by `roll` about it from
/// the nominal convention.
fn view_pose(position: Vector3<f64>, axis: Vector3<f64>, roll: f64, nominal: &Iso) -> Iso {
    let z = axis.normalize();
    let reference = nominal.rotation * Vector3::y();
    let mut y = reference - z * z.dot(&reference);
    if y.norm() < 1e-6 {
        y = orthonormal_pair(&z).1;
    }
    let y = y.normalize();
    let x = y.cross(&z);
    let base = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let rolled = base * Rotation3::from_axis_angle(&Vector3::z_axis(), roll);
    Iso::from_parts(position.into(), rolled)
}

/// Views sampled inside the observation region with a margin: the nominal view first, then
/// random standoff, lateral offset (≤ half the bound), tilt (≤ half the bound) and roll,
/// ordered by closeness to the nominal view.
fn sample_views(
    target: &Target,
    c: &Constraints,
    n: u32,
    nominal: &Iso,
    rng: &mut Xoshiro256PlusPlus,
) -> Vec<Iso> {
    let a = target.axis.into_inner();
    let (u, v) = orthonormal_pair(&a);
    let mut views = vec![(0.0, *nominal)];
    for _ in 1..n {
        let d = rng.random_range(c.standoff_min_m..=c.standoff_max_m);
        let rho = rng.random_range(0.0..=0.5 * c.lateral_max_m);
        let phi = rng.random_range(0.0..TAU);
        let tilt = rng.random_range(0.0..=0.5 * c.axis_max_rad);
        let psi = rng.random_range(0.0..TAU);
        let roll = rng.random_range(0.0..TAU);
        let position = target.opening - a * d + (u * phi.cos() + v * phi.sin()) * rho;
        let axis = a * tilt.cos() + (u * psi.cos() + v * psi.sin()) * tilt.sin();
        let score = (d - c.standoff_desired_m).abs() / (c.standoff_max_m - c.standoff_min_m)
            + rho / c.lateral_max_m
            + tilt / c.axis_max_rad;
        views.push((score, view_pose(position, axis, roll, nominal)));
    }
    views.sort_by(|x, y| x.0.total_cmp(&y.0));
    views.into_iter().map(|(_, p)| p).collect()
}

/// A conventional single-view objective: squared position and rotation error to the nominal
/// camera pose (1 cm weighs as much as 0.1 rad), plus the joint-bound penalty. It has no hard
/// tier: `J_hard` is always zero, so nothing puts the observation region first.
pub struct SingleView {
    nominal: Iso,
    last_from_camera: Iso,
    lower: Vec<f64>,
    upper: Vec<f64>,
    range: Vec<f64>,
    bound_weight: f64,
}

impl SingleView {
    /// The objective for a nominal camera pose.
    pub fn new(chain: &Chain, last_from_camera: Iso, nominal: Iso, bound_weight: f64) -> Self {
        Self {
            nominal,
            last_from_camera,
            lower: chain.joints.iter().map(|j| j.lower).collect(),
            upper: chain.joints.iter().map(|j| j.upper).collect(),
            range: chain.joints.iter().map(|j| j.range()).collect(),
            bound_weight,
        }
    }
}

impl Objective for SingleView {
    fn last_from_camera(&self) -> &Iso {
        &self.last_from_camera
    }

    fn needs_frames(&self) -> bool {
        false
    }

    fn joint_terms(&self, i: usize, v: f64) -> JointTerms {
        let below = (self.lower[i] - v).max(0.0) / self.range[i];
        let above = (v - self.upper[i]).max(0.0) / self.range[i];
        JointTerms {
            bound: below * below + above * above,
            ..JointTerms::default()
        }
    }

    fn evaluate_parts(
        &self,
        view: &View,
        joints: JointTerms,
        _frames: Option<&[Iso]>,
        incumbent: Option<&Cost>,
    ) -> Option<(Cost, Terms)> {
        let r = self.nominal.rotation.matrix();
        let y = view.axis.cross(&view.right);
        let trace =
            r.column(0).dot(&view.right) + r.column(1).dot(&y) + r.column(2).dot(&view.axis);
        let angle = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        let position = (view.position - self.nominal.translation.vector).norm();
        let quality =
            (position / 0.01).powi(2) + (angle / 0.1).powi(2) + self.bound_weight * joints.bound;
        if incumbent.is_some_and(|best| quality >= best.quality) {
            return None;
        }
        let terms = Terms {
            axis_error: r.column(2).dot(&view.axis).clamp(-1.0, 1.0).acos(),
            lateral_error: position,
            axial_distance: f64::NAN,
            gaze_error: angle,
            bound: joints.bound,
            motion: 0.0,
            wrist: 0.0,
            limit: 0.0,
            clearance: None,
            collision: None,
            bottom_depth: None,
            gap_pixels: None,
            acuity_ring: None,
            image_outside: None,
        };
        Some((Cost::new(0.0, quality), terms))
    }

    fn violated(&self, _terms: &Terms) -> Vec<String> {
        Vec::new()
    }

    fn ranges(&self) -> &[f64] {
        &self.range
    }
}

/// The goal states a strategy proposes for `task` (with `target` its geometry and `world` the
/// trial's collision world, its tube included), best first.
pub fn propose(
    strategy: Strategy,
    ctx: &Context<'_>,
    task: &TargetTask,
    target: &Target,
    world: &Arc<CollisionWorld>,
    seed: u64,
) -> Proposal {
    let mission = ctx.mission;
    let chain = &mission.robot.chain;
    let c = &task.constraints;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let nominal = nominal_view(target, c.standoff_desired_m, &ctx.base_from_world);
    let goals = match strategy {
        Strategy::FixedPoseIk => ik_for_camera(ctx, &nominal, &mut rng).into_iter().collect(),
        Strategy::ViewSamplingIk => {
            let views = sample_views(target, c, ctx.view_samples, &nominal, &mut rng);
            views
                .iter()
                .filter_map(|v| ik_for_camera(ctx, v, &mut rng))
                .take(mission.search.candidates)
                .collect()
        }
        Strategy::MultiStartCd => {
            let objective = SingleView::new(
                chain,
                mission.robot.last_from_camera,
                nominal,
                mission.weights.hard.bounds,
            );
            match search(&objective, chain, &[ctx.q0.to_vec()], &mission.search).outcome {
                SearchOutcome::Feasible(list) => list
                    .into_iter()
                    .filter(|c| chain.first_out_of_limits(&c.q).is_none())
                    .map(|c| c.q)
                    .collect(),
                SearchOutcome::NoFeasibleView { .. } => Vec::new(),
            }
        }
        Strategy::Proposed | Strategy::ProposedRefined | Strategy::Cylrun | Strategy::Oracle => {
            let m = method_mission(strategy, ctx);
            // The paper's rows are collision-blind, as the paper is: collisions are the planner's.
            let world =
                matches!(strategy, Strategy::Cylrun | Strategy::Oracle).then(|| world.clone());
            return proposal(solve_target(&m, task, target.clone(), ctx.q0, world).outcome);
        }
    };
    Proposal {
        goals,
        violated: Vec::new(),
    }
}

/// cylrun's search again after every goal in `failed` failed planning: the escalation seeds at
/// once, the failed goals excluded (issue #14).
pub fn propose_again(
    ctx: &Context<'_>,
    task: &TargetTask,
    target: &Target,
    world: &Arc<CollisionWorld>,
    failed: &[Vec<f64>],
) -> Vec<Vec<f64>> {
    let m = method_mission(Strategy::Cylrun, ctx);
    let solved = solve_excluding(
        &m,
        task,
        target.clone(),
        ctx.q0,
        Some(world.clone()),
        failed,
    );
    proposal(solved.outcome).goals
}

/// The mission the search-based rows run: the paper's method (collision-blind, one search, no
/// margin preference, distinct in joint space only), with refinement from `ProposedRefined`
/// on; cylrun's defaults with its extra global seeds; the oracle's many global seeds and every
/// distinct candidate kept.
fn method_mission(strategy: Strategy, ctx: &Context<'_>) -> Mission {
    let mut m = ctx.mission.clone();
    m.refine.enabled = strategy != Strategy::Proposed;
    m.seed_around.clear();
    let s = &mut m.search;
    match strategy {
        Strategy::Cylrun => s.global_seeds = s.global_seeds.max(ctx.cylrun_global_seeds as usize),
        Strategy::Oracle => {
            s.global_seeds = ctx.oracle_seeds as usize;
            s.candidates = ORACLE_CANDIDATES;
            s.escalation_seeds = 0;
        }
        _ => {
            s.escalation_seeds = 0; // the paper's method searches once
            s.collision_aware = false;
            s.prefer_margin = false;
            s.distinct_views = false;
        }
    }
    m
}

/// Distinct candidates the oracle keeps at most (each is planned, executed and verified in
/// turn until one verifies).
const ORACLE_CANDIDATES: usize = 256;

fn proposal(solved: Solved) -> Proposal {
    match solved {
        Solved::Candidates(list) => Proposal {
            goals: list.into_iter().map(|r| r.candidate.q).collect(),
            violated: Vec::new(),
        },
        Solved::NoFeasibleView { violated, .. } => Proposal {
            goals: Vec::new(),
            violated,
        },
    }
}
