//! The `bench:` section: the viewpoint-strategy benchmark.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::BenchSettings;

use crate::dsl::units::{Angle, Length};

/// The viewpoint-strategy benchmark (`cylrun bench`, the paper's Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BenchSpec {
    /// Target configurations to generate.
    pub configurations: u32,
    /// Seed of the configuration generator (trials derive their seeds from it).
    pub seed: u64,
    /// Depth of the opening along the optical axis of the camera at q0.
    pub depth_min: Length,
    /// Largest depth.
    pub depth_max: Length,
    /// Largest tilt of the inward axis from the viewing ray (uniform in angle, uniform azimuth).
    pub tilt_max: Angle,
    /// The opening projects uniformly into the central part of the image, this fraction of its
    /// width and height.
    pub image_fraction: f64,
    /// The cavity of every configuration.
    pub cavity: CavityDims,
    /// Views sampled per configuration by View Sampling + IK.
    pub view_samples: u32,
    /// Pose IK: random restarts at most.
    pub ik_restarts: u32,
    /// Pose IK: wall-clock budget per pose, s. Off by default: with it, outcomes depend on the
    /// machine's speed; without it the restart count is the only limit and every table is
    /// reproducible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ik_time_budget_s: Option<f64>,
    /// Pose IK: position tolerance, m (the rotation tolerance is this in rad per metre).
    pub ik_tolerance: f64,
    /// Seeds of the feasibility oracle (drawn over the whole joint range).
    pub oracle_seeds: u32,
    /// Global seeds of the `cylrun` row: the proposed method with refinement and this many
    /// extra seeds over the whole joint range.
    pub cylrun_global_seeds: u32,
}

/// A cavity's dimensions (inner and outer diameter, length).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CavityDims {
    /// Inner diameter.
    pub inner_diameter: Length,
    /// Outer diameter.
    pub outer_diameter: Length,
    /// Depth.
    pub length: Length,
}

impl Default for BenchSpec {
    /// The paper's protocol (§IV-A, §IV-B), from [`BenchSettings`].
    fn default() -> Self {
        let b = BenchSettings::default();
        Self {
            configurations: b.configurations,
            seed: b.seed,
            depth_min: Length(b.depth_min),
            depth_max: Length(b.depth_max),
            tilt_max: Angle(b.tilt_max),
            image_fraction: b.image_fraction,
            cavity: CavityDims {
                inner_diameter: Length(b.cavity.inner_diameter),
                outer_diameter: Length(b.cavity.outer_diameter),
                length: Length(b.cavity.length),
            },
            view_samples: b.view_samples,
            ik_restarts: b.ik_restarts,
            ik_time_budget_s: b.ik_time_budget_s,
            ik_tolerance: b.ik_tolerance,
            oracle_seeds: b.oracle_seeds,
            cylrun_global_seeds: b.cylrun_global_seeds,
        }
    }
}
