//! Forward kinematics and the geometric Jacobian over the flat chain, allocation-free.
//!
//! Frames are indexed as in [`Chain`]: `frames[0]` is the base, `frames[i + 1]` the child frame
//! of joint `i`, all expressed in the base frame. Callers own the buffers; nothing here allocates.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

use super::chain::{Chain, Iso, Joint};

/// The joint's transform at value `q`: its origin followed by the rotation about its axis.
#[inline]
pub fn joint_local(joint: &Joint, q: f64) -> Iso {
    let rotation = if joint.axis_is_z {
        let (s, c) = q.sin_cos();
        Rotation3::from_matrix_unchecked(Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0))
    } else {
        Rotation3::from_axis_angle(&joint.axis, q)
    };
    let mut out = joint.origin;
    out.rotation *= rotation;
    out
}

/// Writes every frame of the chain at `q` into `frames` (length `dof + 1`).
pub fn fk_frames(chain: &Chain, q: &[f64], frames: &mut [Iso]) {
    frames[0] = Iso::identity();
    for (i, joint) in chain.joints.iter().enumerate() {
        frames[i + 1] = frames[i] * joint_local(joint, q[i]);
    }
}

/// The tip link in the base frame at `q`, one value per joint (the search's own vectors; a
/// vector from outside goes through [`fk_tip_checked`](super::fk_tip_checked)).
pub fn fk_tip(chain: &Chain, q: &[f64]) -> Iso {
    debug_assert_eq!(q.len(), chain.dof(), "one joint value per joint");
    let mut pose = Iso::identity();
    for (joint, &v) in chain.joints.iter().zip(q) {
        pose *= joint_local(joint, v);
    }
    pose * chain.last_from_tip
}

/// Forward kinematics with cached per-joint transforms, for searches that move one joint at a
/// time: trying joint `i` reuses every transform before it, and a rejected trial costs nothing
/// to undo. Buffers are allocated once, in [`FkCache::new`].
#[derive(Clone, Debug)]
pub struct FkCache {
    q: Vec<f64>,
    local: Vec<Iso>,
    frames: Vec<Iso>,
    trial: Vec<Iso>,
    trial_local: Iso,
    trial_joint: usize,
    saved: f64,
}

impl FkCache {
    /// A cache at `q`.
    pub fn new(chain: &Chain, q: &[f64]) -> Self {
        let local: Vec<Iso> = chain
            .joints
            .iter()
            .zip(q)
            .map(|(j, &v)| joint_local(j, v))
            .collect();
        let mut frames = vec![Iso::identity(); chain.dof() + 1];
        for i in 0..chain.dof() {
            frames[i + 1] = frames[i] * local[i];
        }
        Self {
            q: q.to_vec(),
            local,
            trial: frames.clone(),
            frames,
            trial_local: Iso::identity(),
            trial_joint: 0,
            saved: q.first().copied().unwrap_or(0.0),
        }
    }

    /// The current joint values (during a trial: with the trial value).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// The frames at the current state (`dof + 1` of them).
    pub fn frames(&self) -> &[Iso] {
        &self.frames
    }

    /// Tries joint `i` at value `v`: returns the joint values and frames of the trial state.
    /// Follow with [`FkCache::accept`] or [`FkCache::reject`].
    #[inline]
    pub fn try_joint(&mut self, chain: &Chain, i: usize, v: f64) -> (&[f64], &[Iso]) {
        self.trial_joint = i;
        self.saved = self.q[i];
        self.q[i] = v;
        self.trial_local = joint_local(&chain.joints[i], v);
        self.trial[..=i].copy_from_slice(&self.frames[..=i]);
        self.trial[i + 1] = self.trial[i] * self.trial_local;
        for k in i + 1..self.local.len() {
            self.trial[k + 1] = self.trial[k] * self.local[k];
        }
        (&self.q, &self.trial)
    }

    /// Makes the last trial the current state.
    #[inline]
    pub fn accept(&mut self) {
        self.local[self.trial_joint] = self.trial_local;
        std::mem::swap(&mut self.frames, &mut self.trial);
    }

    /// Discards the last trial.
    #[inline]
    pub fn reject(&mut self) {
        self.q[self.trial_joint] = self.saved;
    }
}

/// The geometric Jacobian of a point fixed to the last frame, with base-aligned axes
/// (Pinocchio's `LOCAL_WORLD_ALIGNED`): column `i` is `[ω_i × (p − o_i); ω_i]`, rows
/// `[vx, vy, vz, wx, wy, wz]`. `frames` are the chain's frames at the state; `point` is in base.
pub fn jacobian(chain: &Chain, frames: &[Iso], point: &Vector3<f64>, columns: &mut [Vector6<f64>]) {
    for (i, joint) in chain.joints.iter().enumerate() {
        // The joint frame before its rotation has the same axis direction and origin as after.
        let after = frames[i + 1];
        let omega = after.rotation * joint.axis.into_inner();
        let origin = after.translation.vector;
        let v = omega.cross(&(point - origin));
        columns[i] = Vector6::new(v.x, v.y, v.z, omega.x, omega.y, omega.z);
    }
}
