//! The camera view as a function of one joint, for coordinate sweeps.
//!
//! With every other joint fixed, the camera pose is `A_i · Rot_i(q_i) · B_i` where the prefix
//! `A_i` holds the chain up to joint `i`'s origin and the suffix `B_i` the chain after it, down
//! to the camera. Within a sweep over joints 0..n a change of `q_i` leaves every later suffix
//! valid and the prefix advances one joint at a time, so a trial costs two 3×3 products and an
//! angle-addition update of `sin`/`cos` — no trigonometric call and no chain product. Suffixes
//! are rebuilt after a sweep that moved a joint. Angle addition drifts by an ulp or so per
//! accepted move; the search re-evaluates each seed's final state with exact FK.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::trial::Trial;
use crate::graph::{Cost, JointTerms, Objective, Terms, View};
use crate::robot::{Chain, Iso, Joint};

/// `Rot(axis, θ) x` from `sin θ`, `cos θ` (Rodrigues; two multiplications for a z axis).
#[inline]
fn rotate(joint: &Joint, s: f64, c: f64, x: &Vector3<f64>) -> Vector3<f64> {
    if joint.axis_is_z {
        return Vector3::new(c * x.x - s * x.y, s * x.x + c * x.y, x.z);
    }
    let k = joint.axis.into_inner();
    x * c + k.cross(x) * s + k * (k.dot(x) * (1.0 - c))
}

#[inline]
fn rotation(joint: &Joint, s: f64, c: f64) -> Rotation3<f64> {
    if joint.axis_is_z {
        return Rotation3::from_matrix_unchecked(Matrix3::new(
            c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0,
        ));
    }
    Rotation3::from_axis_angle(&joint.axis, s.atan2(c))
}

/// Sweep state for the camera view of a chain.
pub struct CameraSweep<'a> {
    chain: &'a Chain,
    last_from_camera: Iso,
    q: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
    suffix: Vec<Iso>,
    prefix: Iso,
    step: f64,
    step_sin: f64,
    step_cos: f64,
    trial: (usize, f64, f64, f64),
    saved: f64,
    fresh: bool,
    moved: bool,
    joint_terms: Vec<JointTerms>,
    joint_total: JointTerms,
    trial_terms: JointTerms,
}

impl<'a> CameraSweep<'a> {
    /// A sweep state at `q` (allocates its buffers once).
    pub fn new(chain: &'a Chain, q: &[f64], last_from_camera: Iso) -> Self {
        let n = chain.dof();
        Self {
            chain,
            last_from_camera,
            q: q.to_vec(),
            sin: vec![0.0; n],
            cos: vec![1.0; n],
            suffix: vec![Iso::identity(); n],
            prefix: Iso::identity(),
            step: f64::NAN,
            step_sin: 0.0,
            step_cos: 1.0,
            trial: (0, 0.0, 0.0, 1.0),
            saved: 0.0,
            fresh: true,
            moved: true,
            joint_terms: vec![JointTerms::default(); n],
            joint_total: JointTerms::default(),
            trial_terms: JointTerms::default(),
        }
    }

    fn local(&self, k: usize) -> Iso {
        let joint = &self.chain.joints[k];
        let mut out = joint.origin;
        out.rotation *= rotation(joint, self.sin[k], self.cos[k]);
        out
    }
}

impl Trial for CameraSweep<'_> {
    fn q(&self) -> &[f64] {
        &self.q
    }

    fn begin_sweep<O: Objective>(&mut self, graph: &O) {
        let n = self.q.len();
        // Exact per-joint sums once per sweep; trials update them by one joint.
        for k in 0..n {
            self.joint_terms[k] = graph.joint_terms(k, self.q[k]);
        }
        self.joint_total = self
            .joint_terms
            .iter()
            .fold(JointTerms::default(), |acc, &t| acc + t);
        if self.fresh {
            for k in 0..n {
                (self.sin[k], self.cos[k]) = self.q[k].sin_cos();
            }
            self.fresh = false;
        } else if !self.moved {
            // No joint moved in the last sweep: the suffixes are still valid.
            self.prefix = self.chain.joints[0].origin;
            return;
        }
        self.moved = false;
        self.suffix[n - 1] = self.last_from_camera;
        for k in (0..n - 1).rev() {
            self.suffix[k] = self.local(k + 1) * self.suffix[k + 1];
        }
        self.prefix = self.chain.joints[0].origin;
    }

    #[inline]
    fn evaluate<O: Objective>(
        &mut self,
        graph: &O,
        i: usize,
        value: f64,
        step: f64,
        incumbent: &Cost,
    ) -> Option<(Cost, Terms)> {
        if step != self.step {
            self.step = step;
            (self.step_sin, self.step_cos) = step.sin_cos();
        }
        // value = q_i ± step: angle addition from the cached sin/cos.
        let sign = if value >= self.q[i] { 1.0 } else { -1.0 };
        let (s0, c0) = (self.sin[i], self.cos[i]);
        let s = s0 * self.step_cos + sign * c0 * self.step_sin;
        let c = c0 * self.step_cos - sign * s0 * self.step_sin;
        let joint = &self.chain.joints[i];
        let b = &self.suffix[i];
        let a = &self.prefix;
        let position =
            a.rotation * rotate(joint, s, c, &b.translation.vector) + a.translation.vector;
        let axis = a.rotation * rotate(joint, s, c, &b.rotation.matrix().column(2).into_owned());
        let right = a.rotation * rotate(joint, s, c, &b.rotation.matrix().column(0).into_owned());
        self.trial = (i, value, s, c);
        self.saved = self.q[i];
        self.q[i] = value;
        self.trial_terms = graph.joint_terms(i, value);
        let joints = self.joint_total - self.joint_terms[i] + self.trial_terms;
        graph.evaluate_parts(
            &View {
                position,
                axis,
                right,
            },
            joints,
            None,
            Some(incumbent),
        )
    }

    #[inline]
    fn accept(&mut self) {
        let (i, _, s, c) = self.trial;
        self.sin[i] = s;
        self.cos[i] = c;
        self.moved = true;
        self.joint_total = self.joint_total - self.joint_terms[i] + self.trial_terms;
        self.joint_terms[i] = self.trial_terms;
    }

    #[inline]
    fn reject(&mut self) {
        self.q[self.trial.0] = self.saved;
    }

    #[inline]
    fn end_joint(&mut self, i: usize) {
        // A_{i+1} = A_i · Rot_i(q_i) · O_{i+1}.
        if i + 1 < self.q.len() {
            self.prefix.rotation *= rotation(&self.chain.joints[i], self.sin[i], self.cos[i]);
            self.prefix *= self.chain.joints[i + 1].origin;
        }
    }
}
