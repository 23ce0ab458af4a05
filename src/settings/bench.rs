//! Settings of the viewpoint-strategy benchmark (`cylrun bench`, the paper's Table I).

use super::problem::{ProblemKind, Problems};

/// A cavity's dimensions, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchCavity {
    /// Inner diameter.
    pub inner_diameter: f64,
    /// Outer diameter.
    pub outer_diameter: f64,
    /// Depth.
    pub length: f64,
}

/// Benchmark settings in SI units; defaults are the paper's protocol (§IV-A, §IV-B).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchSettings {
    /// Target configurations to generate.
    pub configurations: u32,
    /// Seed of the configuration generator (trials derive their seeds from it).
    pub seed: u64,
    /// Smallest depth of the opening along the optical axis of the camera at q0, m.
    pub depth_min: f64,
    /// Largest depth, m.
    pub depth_max: f64,
    /// Largest tilt of the inward axis from the viewing ray, rad.
    pub tilt_max: f64,
    /// The opening projects uniformly into this central fraction of the image.
    pub image_fraction: f64,
    /// The cavity of every configuration.
    pub cavity: BenchCavity,
    /// Views sampled per configuration by View Sampling + IK.
    pub view_samples: u32,
    /// Pose IK: random restarts at most.
    pub ik_restarts: u32,
    /// Pose IK: wall-clock budget per pose, s (off by default: the restart count is the
    /// reproducible limit).
    pub ik_time_budget_s: Option<f64>,
    /// Pose IK: position tolerance, m.
    pub ik_tolerance: f64,
    /// Seeds of the feasibility oracle.
    pub oracle_seeds: u32,
    /// Global seeds of the `cylrun` row.
    pub cylrun_global_seeds: u32,
}

impl Default for BenchSettings {
    fn default() -> Self {
        Self {
            configurations: 100,
            seed: 1,
            depth_min: 0.40,
            depth_max: 0.70,
            tilt_max: 50f64.to_radians(),
            image_fraction: 0.5,
            cavity: BenchCavity {
                inner_diameter: 0.05,
                outer_diameter: 0.06,
                length: 0.055,
            },
            view_samples: 24,
            ik_restarts: 80,
            ik_time_budget_s: None,
            ik_tolerance: 1e-5,
            oracle_seeds: 2048,
            cylrun_global_seeds: 8,
        }
    }
}

impl BenchSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.positive(
            "configurations",
            f64::from(self.configurations),
            "the number of configurations",
        );
        let lo = p.positive("depth_min", self.depth_min, "the smallest depth");
        if lo && self.depth_max < self.depth_min {
            p.push(
                ProblemKind::OutOfRange,
                "depth_max",
                "depth_max is below depth_min",
                "depth_min ≤ depth_max",
            );
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&self.tilt_max) {
            p.push(
                ProblemKind::OutOfRange,
                "tilt_max",
                "tilt_max is outside [0, π/2)",
                "an angle below 90°",
            );
        }
        if !(self.image_fraction > 0.0 && self.image_fraction <= 1.0) {
            p.push(
                ProblemKind::OutOfRange,
                "image_fraction",
                "image_fraction is outside (0, 1]",
                "a fraction in (0, 1]",
            );
        }
        let c = &self.cavity;
        if p.positive(
            "cavity/inner_diameter",
            c.inner_diameter,
            "the inner diameter",
        ) && p.positive(
            "cavity/outer_diameter",
            c.outer_diameter,
            "the outer diameter",
        ) && c.inner_diameter >= c.outer_diameter
        {
            p.push(
                ProblemKind::DiameterOrder,
                "cavity/inner_diameter",
                "the inner diameter is not smaller than the outer one",
                "inner < outer",
            );
        }
        p.positive("cavity/length", c.length, "the cavity length");
        p.positive("view_samples", f64::from(self.view_samples), "view_samples");
        if let Some(budget) = self.ik_time_budget_s {
            p.positive("ik_time_budget_s", budget, "the IK time budget");
        }
        p.positive("ik_tolerance", self.ik_tolerance, "the IK tolerance");
        p
    }
}
