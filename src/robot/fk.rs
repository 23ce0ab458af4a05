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

/// The tip link in the base frame at `q`.
pub fn fk_tip(chain: &Chain, q: &[f64]) -> Iso {
    let mut pose = Iso::identity();
    for (joint, &v) in chain.joints.iter().zip(q) {
        pose *= joint_local(joint, v);
    }
    pose * chain.last_from_tip
}

/// Forward kinematics with cached per-joint transforms, for searches that move one joint at a
/// time: moving joint `i` reuses every transform before it.
#[derive(Clone, Debug)]
pub struct FkCache {
    /// Current joint values.
    pub q: Vec<f64>,
    local: Vec<Iso>,
    frames: Vec<Iso>,
}

impl FkCache {
    /// A cache at `q` (allocates its buffers once).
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
            frames,
        }
    }

    /// Moves the cache to `q` (recomputes from the first joint that changed).
    pub fn reset(&mut self, chain: &Chain, q: &[f64]) {
        let Some(first) = self.q.iter().zip(q).position(|(a, b)| a != b) else {
            return;
        };
        self.q.copy_from_slice(q);
        for (i, (joint, &v)) in chain.joints.iter().zip(q).enumerate().skip(first) {
            self.local[i] = joint_local(joint, v);
            self.frames[i + 1] = self.frames[i] * self.local[i];
        }
    }

    /// The pose of `last_from_x` (a frame fixed to the last joint's child frame) at the cached
    /// state.
    #[inline]
    pub fn pose(&self, last_from_x: &Iso) -> Iso {
        self.frames[self.frames.len() - 1] * last_from_x
    }

    /// The pose of `last_from_x` if joint `i` had value `v`, without changing the cache.
    #[inline]
    pub fn pose_with(&self, chain: &Chain, i: usize, v: f64, last_from_x: &Iso) -> Iso {
        let mut pose = self.frames[i] * joint_local(&chain.joints[i], v);
        for local in &self.local[i + 1..] {
            pose *= local;
        }
        pose * last_from_x
    }

    /// Sets joint `i` to `v` and updates the frames after it.
    #[inline]
    pub fn set(&mut self, chain: &Chain, i: usize, v: f64) {
        self.q[i] = v;
        self.local[i] = joint_local(&chain.joints[i], v);
        for k in i..chain.dof() {
            self.frames[k + 1] = self.frames[k] * self.local[k];
        }
    }

    /// The cached frames (`dof + 1` of them).
    pub fn frames(&self) -> &[Iso] {
        &self.frames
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
