//! URDF → flat chain, with a clear error for every robot description cylrun cannot use.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Rotation3, Translation3, Unit, Vector3};
use thiserror::Error;
use urdf_rs::{Geometry, JointType, Pose};

use super::chain::{Body, Chain, Iso, Joint, Shape};

/// Why a URDF cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum UrdfError {
    /// The file cannot be read or is not a URDF.
    #[error("cannot read URDF `{path}`: {reason}")]
    Read {
        /// Path tried.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// A link named by the spec is not in the URDF.
    #[error("link `{link}` is not in the URDF (links: {known})")]
    UnknownLink {
        /// The missing link.
        link: String,
        /// The links that exist.
        known: String,
    },
    /// The tip is not below the base.
    #[error("link `{tip}` is not below `{base}` in the URDF tree")]
    NotBelow {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// The chain passes through a joint type cylrun does not search over.
    #[error(
        "joint `{joint}` on the chain is {kind}; cylrun supports revolute and fixed joints on the chain"
    )]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A revolute joint without a usable limit.
    #[error("revolute joint `{joint}` has no usable limits (lower {lower}, upper {upper})")]
    NoLimits {
        /// Joint name.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A zero-length or non-finite joint axis, or a non-finite origin.
    #[error("joint `{joint}` has an invalid {what}")]
    BadJoint {
        /// Joint name.
        joint: String,
        /// What is invalid.
        what: &'static str,
    },
    /// A mesh collision element: cylrun models collision with primitives.
    #[error("link `{link}` has a mesh collision element; use box, cylinder, capsule or sphere")]
    MeshCollision {
        /// Link name.
        link: String,
    },
    /// A chain without revolute joints.
    #[error("the chain from `{base}` to `{tip}` has no revolute joint")]
    NoJoints {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
}

/// The URDF pose as a transform (rpy: fixed axes X, Y, Z, i.e. R = Rz·Ry·Rx).
pub fn iso_from_pose(pose: &Pose) -> Iso {
    let [x, y, z] = pose.xyz.0;
    let [r, p, w] = pose.rpy.0;
    Iso::from_parts(
        Translation3::new(x, y, z),
        Rotation3::from_euler_angles(r, p, w),
    )
}

fn shape_of(link: &str, geometry: &Geometry) -> Result<Shape, UrdfError> {
    Ok(match geometry {
        Geometry::Box { size } => Shape::Cuboid {
            half: Vector3::from(size.0) / 2.0,
        },
        Geometry::Cylinder { radius, length } => Shape::Cylinder {
            half_length: length / 2.0,
            radius: *radius,
        },
        Geometry::Capsule { radius, length } => Shape::Capsule {
            half_length: length / 2.0,
            radius: *radius,
        },
        Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        Geometry::Mesh { .. } => {
            return Err(UrdfError::MeshCollision {
                link: link.to_owned(),
            });
        }
    })
}

/// Loads the chain from `base_link` to `tip_link` of the URDF at `path`.
///
/// # Errors
/// A [`UrdfError`] naming what cannot be used.
pub fn load_chain(path: &Path, base_link: &str, tip_link: &str) -> Result<Chain, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Read {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    chain_from_str(&text, base_link, tip_link).map_err(|e| match e {
        UrdfError::Read { reason, .. } => UrdfError::Read {
            path: path.display().to_string(),
            reason,
        },
        other => other,
    })
}

/// Builds the chain from URDF text.
///
/// # Errors
/// A [`UrdfError`] naming what cannot be used.
pub fn chain_from_str(text: &str, base_link: &str, tip_link: &str) -> Result<Chain, UrdfError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Read {
        path: String::new(),
        reason: e.to_string(),
    })?;
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let known = || {
        let mut names: Vec<&str> = links.keys().copied().collect();
        names.sort_unstable();
        names.join(", ")
    };
    for link in [base_link, tip_link] {
        if !links.contains_key(link) {
            return Err(UrdfError::UnknownLink {
                link: link.to_owned(),
                known: known(),
            });
        }
    }
    let joint_to_child: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();

    // Walk up from the tip to the base.
    let mut path = Vec::new();
    let mut link = tip_link;
    while link != base_link {
        let joint = joint_to_child
            .get(link)
            .ok_or_else(|| UrdfError::NotBelow {
                base: base_link.to_owned(),
                tip: tip_link.to_owned(),
            })?;
        path.push(*joint);
        link = joint.parent.link.as_str();
    }
    path.reverse();

    let mut joints: Vec<Joint> = Vec::new();
    let mut placed: Vec<(String, usize, Iso)> = vec![(base_link.to_owned(), 0, Iso::identity())];
    let mut pending = Iso::identity();
    for j in &path {
        let origin = iso_from_pose(&j.origin);
        if !origin.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(UrdfError::BadJoint {
                joint: j.name.clone(),
                what: "origin",
            });
        }
        match j.joint_type {
            JointType::Fixed => pending *= origin,
            JointType::Revolute => {
                let axis = Vector3::from(j.axis.xyz.0);
                let norm = axis.norm();
                if !norm.is_finite() || norm < 1e-9 {
                    return Err(UrdfError::BadJoint {
                        joint: j.name.clone(),
                        what: "axis",
                    });
                }
                let (lower, upper) = (j.limit.lower, j.limit.upper);
                if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                    return Err(UrdfError::NoLimits {
                        joint: j.name.clone(),
                        lower,
                        upper,
                    });
                }
                let axis = Unit::new_normalize(axis);
                joints.push(Joint {
                    name: j.name.clone(),
                    parent: joints.len().checked_sub(1),
                    origin: pending * origin,
                    axis_is_z: (axis.into_inner() - Vector3::z()).norm() < 1e-12,
                    axis,
                    lower,
                    upper,
                    velocity: j.limit.velocity,
                    child_link: j.child.link.clone(),
                });
                pending = Iso::identity();
            }
            ref other => {
                return Err(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        }
        placed.push((j.child.link.clone(), joints.len(), pending));
    }
    if joints.is_empty() {
        return Err(UrdfError::NoJoints {
            base: base_link.to_owned(),
            tip: tip_link.to_owned(),
        });
    }

    // Links fixed to the chain but off its path (camera, gripper) ride on the same frames.
    let mut i = 0;
    while i < placed.len() {
        let (parent, frame, pose) = placed[i].clone();
        for j in robot.joints.iter().filter(|j| j.parent.link == parent) {
            let already = placed.iter().any(|(n, _, _)| *n == j.child.link);
            if j.joint_type == JointType::Fixed && !already {
                placed.push((j.child.link.clone(), frame, pose * iso_from_pose(&j.origin)));
            }
        }
        i += 1;
    }

    let mut bodies = Vec::new();
    for (name, frame, pose) in &placed {
        let Some(link) = links.get(name.as_str()) else {
            continue;
        };
        let shapes = link
            .collision
            .iter()
            .map(|c| {
                Ok((
                    pose * iso_from_pose(&c.origin),
                    shape_of(name, &c.geometry)?,
                ))
            })
            .collect::<Result<Vec<_>, UrdfError>>()?;
        if !shapes.is_empty() {
            bodies.push(Body {
                link: name.clone(),
                frame: *frame,
                shapes,
            });
        }
    }

    Ok(Chain {
        name: robot.name.clone(),
        base_link: base_link.to_owned(),
        tip_link: tip_link.to_owned(),
        joints,
        last_from_tip: pending,
        bodies,
        links: placed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn urdf(second_joint: &str) -> String {
        format!(
            r#"<robot name="t">
              <link name="base"/><link name="a"/><link name="b"/><link name="off"/>
              <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
                <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
              {second_joint}
              <joint name="j3" type="prismatic"><parent link="a"/><child link="off"/>
                <axis xyz="0 0 1"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
            </robot>"#
        )
    }

    fn revolute(extra: &str) -> String {
        format!(
            r#"<joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
               <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>{extra}</joint>"#
        )
    }

    #[test]
    fn accepts_a_revolute_chain_and_ignores_movable_side_branches() {
        let text = urdf(&revolute(
            r#"<limit lower="-2" upper="2" effort="1" velocity="3"/>"#,
        ));
        let chain = chain_from_str(&text, "base", "b").expect("valid chain");
        assert_eq!(chain.joint_names(), ["j1", "j2"]);
        assert_eq!(chain.joints[1].parent, Some(0));
        assert!(chain.joints[0].axis_is_z && !chain.joints[1].axis_is_z);
        assert!(chain.link("off").is_none());
    }

    #[test]
    fn rejects_a_chain_through_a_prismatic_joint() {
        let text = urdf(&revolute(
            r#"<limit lower="-2" upper="2" effort="1" velocity="3"/>"#,
        ));
        let err = chain_from_str(&text, "base", "off").err();
        assert!(
            matches!(err, Some(UrdfError::UnsupportedJoint { ref joint, ref kind }) if joint == "j3" && kind == "prismatic"),
            "{err:?}"
        );
    }

    #[test]
    fn rejects_a_continuous_joint_on_the_chain() {
        let text = urdf(
            r#"<joint name="j2" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>"#,
        );
        let err = chain_from_str(&text, "base", "b").err();
        assert!(
            matches!(err, Some(UrdfError::UnsupportedJoint { ref kind, .. }) if kind == "continuous"),
            "{err:?}"
        );
    }

    #[test]
    fn rejects_a_revolute_joint_without_limits() {
        let text = urdf(&revolute(""));
        let err = chain_from_str(&text, "base", "b").err();
        assert!(
            matches!(err, Some(UrdfError::NoLimits { ref joint, .. }) if joint == "j2"),
            "{err:?}"
        );
    }

    #[test]
    fn rejects_unknown_links_and_tips_not_below_the_base() {
        let text = urdf(&revolute(
            r#"<limit lower="-2" upper="2" effort="1" velocity="3"/>"#,
        ));
        assert!(matches!(
            chain_from_str(&text, "base", "nope"),
            Err(UrdfError::UnknownLink { .. })
        ));
        assert!(matches!(
            chain_from_str(&text, "b", "a"),
            Err(UrdfError::NotBelow { .. })
        ));
        assert!(matches!(
            chain_from_str("not xml", "base", "b"),
            Err(UrdfError::Read { .. })
        ));
    }

    #[test]
    fn rejects_a_zero_axis_and_mesh_collision() {
        let zero = urdf(&revolute(
            r#"<limit lower="-2" upper="2" effort="1" velocity="3"/>"#,
        ))
        .replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
        assert!(matches!(
            chain_from_str(&zero, "base", "b"),
            Err(UrdfError::BadJoint { what: "axis", .. })
        ));
        let mesh = urdf(&revolute(r#"<limit lower="-2" upper="2" effort="1" velocity="3"/>"#)).replace(
            r#"<link name="b"/>"#,
            r#"<link name="b"><collision><geometry><mesh filename="b.stl"/></geometry></collision></link>"#,
        );
        assert!(matches!(
            chain_from_str(&mesh, "base", "b"),
            Err(UrdfError::MeshCollision { .. })
        ));
    }
}
