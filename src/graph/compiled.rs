//! The compiled constraint graph of one target: typed terms evaluated from one FK pass of the
//! camera, hard (priority 0) and soft (priority 1), weighted (§III-E).

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use nalgebra::Vector3;

use super::cost::Cost;
use super::image::ImageTerm;
use super::objective::Objective;
use super::terms::{JointTerms, Terms, View};
use crate::collision::CollisionWorld;
use crate::observe::{AcuityModel, Constraints, Target, VisibilityModel, gaze_error_of};
use crate::robot::{Chain, Intrinsics, Iso};
use crate::settings::{HardWeights, QualityWeights};

/// A scene-clearance requirement at the goal state.
#[derive(Clone)]
pub struct ClearanceTerm {
    /// The world to measure in.
    pub world: Arc<CollisionWorld>,
    /// The smallest allowed distance, m.
    pub min: f64,
}

/// One target's terms, ready to evaluate.
#[derive(Clone)]
pub struct Graph {
    /// The target in the base frame, axis facing away from the camera at compile time.
    pub target: Target,
    /// The observation constraints.
    pub constraints: Constraints,
    /// Hard-cost weights.
    pub hard: HardWeights,
    /// Quality-cost weights.
    pub quality: QualityWeights,
    q_ref: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    range: Vec<f64>,
    inv_range: Vec<f64>,
    cos_axis_max: f64,
    wrist: Vec<bool>,
    last_from_camera: Iso,
    proxy: Vector3<f64>,
    clearance: Option<ClearanceTerm>,
    collision: Option<Arc<CollisionWorld>>,
    image: Option<ImageTerm>,
    acuity: Option<AcuityModel>,
    /// The same graph without the collision term: what a seed descends first.
    coarse: Option<Box<Graph>>,
}

/// What the graph is compiled from.
pub struct GraphInput<'a> {
    /// The chain (limits).
    pub chain: &'a Chain,
    /// The camera in the last joint's child frame.
    pub last_from_camera: Iso,
    /// The target in the base frame (before the camera-side check).
    pub target: Target,
    /// The target's constraints.
    pub constraints: Constraints,
    /// The state motion economy is measured from (the current state).
    pub q_ref: &'a [f64],
    /// Indices of the wrist joints.
    pub wrist_joints: &'a [usize],
    /// Hard-cost weights.
    pub hard: HardWeights,
    /// Quality-cost weights.
    pub quality: QualityWeights,
    /// The scene for the optional clearance term.
    pub world: Option<Arc<CollisionWorld>>,
    /// Whether the goal state's collisions (with `world`) are a hard term (`solver.collision_aware`).
    pub collision_aware: bool,
    /// The camera, for the optional in-image term.
    pub intrinsics: Intrinsics,
}

/// `wrap(x)` to (−π, π]; joint differences are within a few turns, so subtracting turns is
/// faster than a floating-point remainder in the inner loop.
#[inline]
pub fn wrap(mut x: f64) -> f64 {
    if !x.is_finite() {
        return x;
    }
    while x > PI {
        x -= TAU;
    }
    while x <= -PI {
        x += TAU;
    }
    x
}

#[inline]
fn pos(x: f64) -> f64 {
    x.max(0.0)
}

impl Graph {
    /// Compiles a mission target against the mission's robot and weights, measuring motion
    /// from `q_ref` (the current state).
    pub fn for_task(
        mission: &crate::mission::Mission,
        task: &crate::mission::TargetTask,
        target: Target,
        q_ref: &[f64],
        world: Option<Arc<CollisionWorld>>,
    ) -> Self {
        Self::compile(GraphInput {
            chain: &mission.robot.chain,
            last_from_camera: mission.robot.last_from_camera,
            target,
            constraints: task.constraints.clone(),
            q_ref,
            wrist_joints: &mission.wrist_joints,
            hard: mission.weights.hard.clone(),
            quality: mission.weights.quality.clone(),
            world,
            collision_aware: mission.search.collision_aware,
            intrinsics: mission.robot.intrinsics,
        })
    }

    /// Compiles a target: applies the camera-side consistency check at `q_ref` and fixes every
    /// quantity that does not depend on the state.
    pub fn compile(input: GraphInput<'_>) -> Self {
        let chain = input.chain;
        let start = crate::robot::FkCache::new(chain, input.q_ref);
        let camera = start.frames()[chain.dof()] * input.last_from_camera;
        let target = input.target.facing(&camera.translation.vector);
        let proxy = input.constraints.gaze_proxy(&target);
        let collision = input.world.clone().filter(|_| input.collision_aware);
        let clearance = match (input.world, input.constraints.scene_clearance_min_m) {
            (Some(world), Some(min)) => Some(ClearanceTerm { world, min }),
            _ => None,
        };
        let c = &input.constraints;
        let image = (c.visibility_model == VisibilityModel::InImage)
            .then(|| ImageTerm::new(&target, &input.intrinsics, c.image_margin_px));
        let acuity = c.acuity().map(|(gap, pixels)| {
            AcuityModel::new(&target, &input.intrinsics, gap, pixels, c.clearance_m)
        });
        let cos_axis_max = input.constraints.axis_max_rad.cos();
        let mut wrist = vec![false; chain.dof()];
        for &i in input.wrist_joints {
            if let Some(w) = wrist.get_mut(i) {
                *w = true;
            }
        }
        let mut graph = Self {
            target,
            constraints: input.constraints,
            hard: input.hard,
            quality: input.quality,
            q_ref: input.q_ref.to_vec(),
            lower: chain.joints.iter().map(|j| j.lower).collect(),
            upper: chain.joints.iter().map(|j| j.upper).collect(),
            range: chain.joints.iter().map(|j| j.range()).collect(),
            inv_range: chain.joints.iter().map(|j| 1.0 / j.range()).collect(),
            cos_axis_max,
            wrist,
            last_from_camera: input.last_from_camera,
            proxy,
            clearance,
            collision: None,
            image,
            acuity,
            coarse: None,
        };
        if collision.is_some() {
            graph.coarse = Some(Box::new(graph.clone()));
            graph.collision = collision;
        }
        graph
    }

    /// The camera pose at a state whose chain frames are `frames`.
    #[inline]
    pub fn camera(&self, frames: &[Iso]) -> Iso {
        frames[frames.len() - 1] * self.last_from_camera
    }

    /// The state motion economy is measured from.
    pub fn q_ref(&self) -> &[f64] {
        &self.q_ref
    }

    /// The smallest normalized slack of the observation constraints at `terms` (see
    /// [`Constraints::slacks`]): 1 at the centre of `C_obs`, 0 on its boundary. This is what
    /// execution error eats into; joint limits stay hard boxes.
    pub fn min_slack(&self, terms: &Terms) -> f64 {
        let g = crate::observe::ObservationGeometry {
            axis_error: terms.axis_error,
            axial_distance: terms.axial_distance,
            lateral_error: terms.lateral_error,
        };
        self.constraints
            .slacks(&g)
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }

    /// Joint limits and ranges, in chain order.
    pub fn limits(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.lower, &self.upper, &self.range)
    }

    /// The wrist mask of E_wrist.
    pub fn wrist_mask(&self) -> &[bool] {
        &self.wrist
    }

    /// The gaze proxy point p_proxy.
    pub fn proxy(&self) -> &Vector3<f64> {
        &self.proxy
    }

    /// Joint ranges.
    pub fn range(&self) -> &[f64] {
        &self.range
    }

    /// The clearance term, if the mission added one.
    pub fn clearance_term(&self) -> Option<&ClearanceTerm> {
        self.clearance.as_ref()
    }

    /// Whether the goal state's collisions are a hard term.
    pub fn collision_aware(&self) -> bool {
        self.collision.is_some()
    }
}

impl Objective for Graph {
    fn last_from_camera(&self) -> &Iso {
        &self.last_from_camera
    }

    fn needs_frames(&self) -> bool {
        self.clearance.is_some() || self.collision.is_some()
    }

    /// Without the collision term, when there is one: its queries are the dearest of all, so a
    /// seed descends this first and pays for them only if it ends feasible but in collision.
    fn coarse(&self) -> Option<&Self> {
        self.coarse.as_deref()
    }

    /// The per-joint terms (E_bound, E_motion, E_wrist and E_limit contributions) of joint `i`
    /// at value `v`: a coordinate move changes only its own joint's share.
    #[inline]
    fn joint_terms(&self, i: usize, v: f64) -> JointTerms {
        let inv = self.inv_range[i];
        let below = pos(self.lower[i] - v) * inv;
        let above = pos(v - self.upper[i]) * inv;
        let delta = wrap(v - self.q_ref[i]) * inv;
        let motion = delta * delta;
        let margin = (v - self.lower[i]).min(self.upper[i] - v) * inv;
        let short = pos(self.quality.limit_margin - margin);
        JointTerms {
            bound: below * below + above * above,
            motion,
            wrist: if self.wrist[i] { motion } else { 0.0 },
            limit: short * short,
        }
    }

    /// Evaluation from the camera view and the summed per-joint terms.
    #[inline]
    fn evaluate_parts(
        &self,
        view: &View,
        joints: JointTerms,
        frames: Option<&[Iso]>,
        incumbent: Option<&Cost>,
    ) -> Option<(Cost, Terms)> {
        let (p, z) = (&view.position, &view.axis);
        let c = &self.constraints;
        let a = self.target.axis.into_inner();
        let offset = p - self.target.opening;
        let axial_distance = -offset.dot(&a);
        let lateral_error = (offset + a * axial_distance).norm();
        let cos_axis = z.dot(&a).clamp(-1.0, 1.0);
        // acos only when it matters: a violated axis bound, or a surviving quality evaluation.
        let mut axis_error = f64::NAN;
        let mut axis = || {
            if axis_error.is_nan() {
                axis_error = cos_axis.acos();
            }
            axis_error
        };
        let JointTerms {
            bound,
            motion,
            wrist,
            limit,
        } = joints;
        let acuity = self.acuity.as_ref().map(|m| m.at(p, &view.right, z));
        let h = &self.hard;
        let axis_v = if cos_axis >= self.cos_axis_max {
            0.0
        } else {
            pos(axis() - c.axis_max_rad)
        };
        let lateral_v = pos(lateral_error - c.lateral_max_m);
        let near_v = pos(c.standoff_min_m - axial_distance);
        let far_v = pos(axial_distance - c.standoff_max_m);
        let mut hard = h.axis * axis_v * axis_v
            + h.lateral * lateral_v * lateral_v
            + h.standoff * (near_v * near_v + far_v * far_v)
            + h.bounds * bound;
        if let (Some(a), Some(model)) = (&acuity, &self.acuity) {
            let (closer, ring) = a.violation(model.pixels);
            hard += h.acuity * (closer * closer + ring * ring);
        }
        let image_outside = self.image.as_ref().map(|term| term.outside(view));
        if let Some(v) = image_outside {
            hard += h.in_image * v * v;
        }
        // Collision queries are the dearest term and only add to J_hard: skip them for a state
        // that already loses.
        if incumbent.is_some_and(|best| hard > best.hard) {
            return None;
        }
        let clearance = self
            .clearance
            .as_ref()
            .map(|term| frames.map_or(0.0, |frames| term.world.clearance_at(frames, term.min)));
        if let (Some(d), Some(term)) = (clearance, &self.clearance) {
            let v = pos(term.min - d);
            hard += h.clearance * v * v;
        }
        // Quality terms are non-negative: a partial sum at or above the incumbent's quality
        // (at equal hard cost) already loses, so the expensive terms come last.
        let loses = |hard: f64, partial: f64| {
            incumbent.is_some_and(|best| {
                hard > best.hard || (hard == best.hard && partial >= best.quality)
            })
        };
        if incumbent.is_some_and(|best| hard > best.hard) {
            return None;
        }

        let w = &self.quality;
        let standoff = axial_distance - c.standoff_desired_m;
        let mut quality = w.motion * motion
            + w.wrist * wrist
            + w.limit * limit
            + w.lateral * lateral_error * lateral_error
            + w.standoff * standoff * standoff;
        if loses(hard, quality) {
            return None;
        }
        let axis_error = axis();
        quality += w.axis * axis_error * axis_error;
        if loses(hard, quality) {
            return None;
        }
        let gaze = gaze_error_of(p, z, &self.proxy);
        quality += w.gaze * gaze * gaze;
        // The collision term only adds to J_hard, and its queries are the dearest of all: last,
        // for a state that can still win (issue #14: collision-free candidates by construction).
        if loses(hard, quality) {
            return None;
        }
        let collision = self
            .collision
            .as_ref()
            .map(|world| frames.map_or(0.0, |frames| world.penetration_at(frames)));
        if let Some(depth) = collision {
            hard += h.collision * depth * depth;
            if loses(hard, quality) {
                return None;
            }
        }
        let terms = Terms {
            axis_error,
            lateral_error,
            axial_distance,
            gaze_error: gaze,
            bound,
            motion,
            wrist,
            limit,
            clearance,
            collision,
            bottom_depth: acuity.map(|a| a.depth),
            gap_pixels: acuity.map(|a| a.pixels),
            acuity_ring: acuity.map(|a| a.ring_outside_m),
            image_outside,
        };
        Some((Cost::new(hard, quality), terms))
    }

    fn violated(&self, terms: &Terms) -> Vec<String> {
        self.violated_terms(terms)
    }

    fn ranges(&self) -> &[f64] {
        &self.range
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_maps_into_the_half_open_interval() {
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap(-PI) - PI).abs() < 1e-12);
        assert!((wrap(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap(-TAU + 0.25) - 0.25).abs() < 1e-12);
    }
}
