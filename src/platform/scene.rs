//! Scene obstacles in the robot base frame, as the planner checks them and the report lists them.

use serde::{Deserialize, Serialize};

use crate::robot::Iso;

/// An obstacle's shape (the README's report contract, "The report": `box` with full `size_m`, `cylinder` and
/// `capsule` with `radius_m` and `length_m` along local z, `sphere`, `tube` = hollow cylinder
/// closed at the far end with its opening at the local origin and its axis along local +z).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Geometry {
    /// A box centred at the origin.
    Box {
        /// Full edge lengths.
        size_m: [f64; 3],
    },
    /// A solid cylinder centred at the origin, along z.
    Cylinder {
        /// Radius.
        radius_m: f64,
        /// Length along z.
        length_m: f64,
    },
    /// A capsule centred at the origin, along z (`length_m` between cap centres).
    Capsule {
        /// Radius.
        radius_m: f64,
        /// Distance between the cap centres.
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius_m: f64,
    },
    /// A capped tube: opening at the origin, bottom at `z = length_m`.
    Tube {
        /// Inner radius.
        inner_radius_m: f64,
        /// Outer radius.
        outer_radius_m: f64,
        /// Depth of the cavity.
        length_m: f64,
    },
}

/// A named obstacle placed in the base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Name, unique in the scene.
    pub name: String,
    /// Pose of the shape in the robot base frame.
    pub base_from_shape: Iso,
    /// The shape.
    pub geometry: Geometry,
}
