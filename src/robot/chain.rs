//! The flat kinematic chain: revolute joints in order from the base to the tip, each with its
//! parent index, fixed transforms folded in, and the collision bodies riding on each frame.

use nalgebra::{IsometryMatrix3, Unit, Vector3};

/// A rigid transform with a rotation matrix (fast to compose and to apply to points).
pub type Iso = IsometryMatrix3<f64>;

/// One revolute joint of the chain.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Joint name from the URDF.
    pub name: String,
    /// Index of the previous joint of the chain (`None` for the first).
    pub parent: Option<usize>,
    /// The joint frame in the previous joint's child frame (or the base), at q = 0; fixed
    /// joints between the two are folded in.
    pub origin: Iso,
    /// Rotation axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// True when the axis is +z, which lets FK skip a general axis-angle rotation.
    pub axis_is_z: bool,
    /// Lower limit, rad.
    pub lower: f64,
    /// Upper limit, rad.
    pub upper: f64,
    /// Velocity limit from the URDF, rad/s.
    pub velocity: f64,
    /// The URDF child link of this joint.
    pub child_link: String,
}

impl Joint {
    /// `upper − lower`, the r_i of eq:bound_cost.
    pub fn range(&self) -> f64 {
        self.upper - self.lower
    }
}

/// A primitive collision shape in its body frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Box with half extents.
    Cuboid {
        /// Half edge lengths.
        half: Vector3<f64>,
    },
    /// Capsule along local z: half the distance between cap centres, and the radius.
    Capsule {
        /// Half the segment length.
        half_length: f64,
        /// Radius.
        radius: f64,
    },
    /// Solid cylinder along local z.
    Cylinder {
        /// Half the length.
        half_length: f64,
        /// Radius.
        radius: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

impl Shape {
    /// Radius of a sphere about the shape origin that contains the shape.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Cuboid { half } => half.norm(),
            Shape::Capsule {
                half_length,
                radius,
            } => half_length + radius,
            Shape::Cylinder {
                half_length,
                radius,
            } => half_length.hypot(*radius),
            Shape::Sphere { radius } => *radius,
        }
    }
}

/// A link's collision geometry, attached to one frame of the chain.
#[derive(Clone, Debug)]
pub struct Body {
    /// URDF link name.
    pub link: String,
    /// Frame it rides on: 0 is the base, `i + 1` is the child frame of joint `i`.
    pub frame: usize,
    /// Each shape with its pose in that frame.
    pub shapes: Vec<(Iso, Shape)>,
}

/// The kinematic chain from `base_link` to `tip_link`.
#[derive(Clone, Debug)]
pub struct Chain {
    /// URDF robot name.
    pub name: String,
    /// Root link: the base frame.
    pub base_link: String,
    /// Tip link.
    pub tip_link: String,
    /// Revolute joints, base to tip.
    pub joints: Vec<Joint>,
    /// The tip link in the last joint's child frame (fixed joints after the last revolute one).
    pub last_from_tip: Iso,
    /// Collision bodies of the chain's links and of links fixed to them.
    pub bodies: Vec<Body>,
    /// Every link cylrun placed on the chain, with the frame index it rides on and its pose.
    pub links: Vec<(String, usize, Iso)>,
}

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }

    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The frame index and pose of a link on the chain.
    pub fn link(&self, name: &str) -> Option<(usize, Iso)> {
        self.links
            .iter()
            .find(|(n, _, _)| n == name)
            .map(|(_, frame, pose)| (*frame, *pose))
    }

    /// The first joint whose value in `q` is outside its limits, with the value.
    pub fn first_out_of_limits(&self, q: &[f64]) -> Option<(usize, f64)> {
        self.joints
            .iter()
            .zip(q)
            .enumerate()
            .find(|(_, (j, v))| !(j.lower..=j.upper).contains(*v))
            .map(|(i, (_, v))| (i, *v))
    }

    /// Clamps `q` into the joint limits, in place.
    pub fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = v.clamp(j.lower, j.upper);
        }
    }
}
