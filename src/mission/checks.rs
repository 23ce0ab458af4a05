//! Semantic checks of spec values, each failure a distinct error at the offending node.

use nalgebra::{Quaternion, Rotation3, Translation3, UnitQuaternion};

use crate::dsl::{Anchor, Angle, ErrorKind, PoseSpec, SourceFile, SpecError};
use crate::robot::{Chain, Iso};
use crate::settings::{ProblemKind, Problems};

/// Collects errors about one file.
pub struct Checker<'a> {
    /// The file errors point into.
    pub file: &'a SourceFile,
    /// Where errors go.
    pub errors: &'a mut Vec<SpecError>,
}

impl Checker<'_> {
    /// Records an error at a node's value.
    pub fn error(
        &mut self,
        kind: ErrorKind,
        pointer: &str,
        message: impl Into<String>,
        expected: impl Into<String>,
    ) {
        self.errors.push(SpecError::at(
            kind,
            self.file,
            pointer,
            Anchor::Value,
            message,
            expected,
        ));
    }

    /// Records an error with a hint.
    pub fn error_with_help(
        &mut self,
        kind: ErrorKind,
        pointer: &str,
        message: impl Into<String>,
        expected: impl Into<String>,
        help: impl Into<String>,
    ) {
        self.errors.push(
            SpecError::at(kind, self.file, pointer, Anchor::Value, message, expected)
                .with_help(help),
        );
    }

    /// `value > 0` (finite).
    pub fn positive(&mut self, pointer: &str, value: f64, what: &str) -> bool {
        let mut p = Problems::default();
        let ok = p.positive(pointer, value, what);
        self.problems("", p);
        ok
    }

    /// `value ≥ 0` (finite).
    pub fn non_negative(&mut self, pointer: &str, value: f64, what: &str) -> bool {
        let mut p = Problems::default();
        let ok = p.non_negative(pointer, value, what);
        self.problems("", p);
        ok
    }

    /// `value` finite (non-finite YAML scalars are caught at load; this guards computed ones).
    pub fn finite(&mut self, pointer: &str, value: f64, what: &str) -> bool {
        let mut p = Problems::default();
        let ok = p.finite(pointer, value, what);
        self.problems("", p);
        ok
    }

    /// Records settings problems found below the node at `section` (a JSON pointer).
    pub fn problems(&mut self, section: &str, problems: Problems) {
        for p in problems.into_vec() {
            let kind = match p.kind {
                ProblemKind::NonPositive => ErrorKind::NonPositive,
                ProblemKind::NonFinite => ErrorKind::NonFinite,
                ProblemKind::OutOfRange => ErrorKind::OutOfRange,
                ProblemKind::DiameterOrder => ErrorKind::DiameterOrder,
            };
            let pointer = if section.is_empty() {
                p.field
            } else {
                format!("{section}/{}", p.field)
            };
            self.error(kind, &pointer, p.message, p.expected);
        }
    }

    /// A rigid transform from a pose spec.
    pub fn pose(&mut self, pointer: &str, spec: &PoseSpec) -> Iso {
        let [x, y, z] = spec.xyz.map(|v| v.si());
        let translation = Translation3::new(x, y, z);
        let rotation = match (&spec.rpy, &spec.quat_xyzw) {
            (Some(_), Some(_)) => {
                self.error(
                    ErrorKind::Schema,
                    &format!("{pointer}/quat_xyzw"),
                    "`rpy` and `quat_xyzw` both given",
                    "one rotation",
                );
                Rotation3::identity()
            }
            (Some(rpy), None) => {
                let [r, p, w] = rpy.map(Angle::si);
                Rotation3::from_euler_angles(r, p, w)
            }
            (None, Some([qx, qy, qz, qw])) => {
                let q = Quaternion::new(*qw, *qx, *qy, *qz);
                if q.norm() < 1e-9 || !q.norm().is_finite() {
                    self.error(
                        ErrorKind::ZeroAxis,
                        &format!("{pointer}/quat_xyzw"),
                        "the quaternion has zero length",
                        "a non-zero quaternion [x, y, z, w]",
                    );
                    Rotation3::identity()
                } else {
                    UnitQuaternion::from_quaternion(q).to_rotation_matrix()
                }
            }
            (None, None) => Rotation3::identity(),
        };
        Iso::from_parts(translation, rotation)
    }

    /// A joint vector: one value per joint, each inside the joint's limits.
    pub fn joints(&mut self, pointer: &str, values: &[Angle], chain: &Chain) -> Option<Vec<f64>> {
        if values.len() != chain.dof() {
            self.error_with_help(
                ErrorKind::JointCount,
                pointer,
                format!(
                    "{} joint values given; the chain has {} joints",
                    values.len(),
                    chain.dof()
                ),
                format!("{} values", chain.dof()),
                format!("joints in order: {}", chain.joint_names().join(", ")),
            );
            return None;
        }
        let q: Vec<f64> = values.iter().map(|v| v.si()).collect();
        let mut ok = true;
        for (i, (joint, &v)) in chain.joints.iter().zip(&q).enumerate() {
            if !(joint.lower..=joint.upper).contains(&v) {
                ok = false;
                self.error(
                    ErrorKind::JointLimit,
                    &format!("{pointer}/{i}"),
                    format!(
                        "{} = {v:.4} rad is outside its limits [{}, {}] rad",
                        joint.name, joint.lower, joint.upper
                    ),
                    format!("a value in [{}, {}]", joint.lower, joint.upper),
                );
            }
        }
        ok.then_some(q)
    }
}
