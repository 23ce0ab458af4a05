//! A rigid transform as the report writes it.

use serde::{Deserialize, Serialize};

use crate::robot::Iso;

/// A rigid transform: translation and unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PoseReport {
    /// Translation, m.
    pub xyz: [f64; 3],
    /// Rotation, `[x, y, z, w]` with w ≥ 0.
    pub quat_xyzw: [f64; 4],
}

impl From<&Iso> for PoseReport {
    fn from(iso: &Iso) -> Self {
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&iso.rotation);
        let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
        let t = iso.translation.vector;
        Self {
            xyz: [t.x, t.y, t.z],
            quat_xyzw: [sign * q.i, sign * q.j, sign * q.k, sign * q.w],
        }
    }
}

impl PoseReport {
    /// Back to a transform.
    pub fn to_iso(&self) -> Iso {
        let [x, y, z, w] = self.quat_xyzw;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        Iso::from_parts(
            nalgebra::Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            q.to_rotation_matrix(),
        )
    }
}
