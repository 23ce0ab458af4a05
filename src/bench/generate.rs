//! The benchmark's target configurations: the paper's protocol made precise, seeded.
//!
//! With the arm at its start posture q0, the camera pose `ᴮT_C(q0)` defines the frame: each
//! opening projects to a pixel drawn uniformly in the central `image_fraction` of the image,
//! at a depth (along the optical axis) drawn uniformly in `[depth_min, depth_max]`; its
//! inward axis is the viewing ray tilted by an angle drawn uniformly in `[0, tilt_max]` toward
//! an azimuth drawn uniformly in `[0, 2π)`.

use nalgebra::{Point3, Unit, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::error::BenchError;
use crate::observe::orthonormal_pair;
use crate::robot::{Intrinsics, Iso};
use crate::settings::BenchSettings;

/// One target configuration, in the robot base frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    /// Identifier (`c000`, …).
    pub id: String,
    /// p_o in the base frame, m.
    pub opening_m: [f64; 3],
    /// a in the base frame (into the cavity).
    pub axis: [f64; 3],
    /// Depth along the q0 optical axis, m (`None` for configurations from a file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth_m: Option<f64>,
    /// Tilt of the axis from the viewing ray, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt_rad: Option<f64>,
}

impl Configuration {
    /// The axis as a unit vector.
    pub fn unit_axis(&self) -> Unit<Vector3<f64>> {
        Unit::new_normalize(Vector3::from(self.axis))
    }
}

/// Generated configurations and how many draws were rejected as physically invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct Generated {
    /// The configurations, `c000` on.
    pub configurations: Vec<Configuration>,
    /// Draws rejected by the validity test (a tube through the table, …).
    pub rejected: usize,
}

/// Generates the configurations of `spec` seen from the camera pose `camera` at q0, drawing
/// again whenever `valid` rejects a draw (issue #14: no tube through the table). Gives up after
/// 100 draws per configuration, returning fewer.
pub fn generate(
    spec: &BenchSettings,
    camera: &Iso,
    intrinsics: &Intrinsics,
    valid: &mut dyn FnMut(&Configuration) -> bool,
) -> Generated {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    let (w, h) = (f64::from(intrinsics.width), f64::from(intrinsics.height));
    let f = spec.image_fraction;
    let wanted = spec.configurations as usize;
    let mut configurations = Vec::with_capacity(wanted);
    let mut rejected = 0;
    while configurations.len() < wanted && rejected < 100 * wanted.max(1) {
        let u = intrinsics.cx + rng.random_range(-0.5..=0.5) * f * w;
        let v = intrinsics.cy + rng.random_range(-0.5..=0.5) * f * h;
        let depth = rng.random_range(spec.depth_min..=spec.depth_max);
        let tilt = rng.random_range(0.0..=spec.tilt_max);
        let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
        let ray = intrinsics.ray(u, v);
        let direction = ray.normalize();
        let (e1, e2) = orthonormal_pair(&direction);
        let axis = direction * tilt.cos() + (e1 * azimuth.cos() + e2 * azimuth.sin()) * tilt.sin();
        let opening = camera.transform_point(&Point3::from(ray * depth)).coords;
        let axis = camera.rotation * axis;
        let config = Configuration {
            id: format!("c{:03}", configurations.len()),
            opening_m: opening.into(),
            axis: axis.into(),
            depth_m: Some(depth),
            tilt_rad: Some(tilt),
        };
        if valid(&config) {
            configurations.push(config);
        } else {
            rejected += 1;
        }
    }
    Generated {
        configurations,
        rejected,
    }
}

/// A targets file: `{"q0": [...], "targets": [{"id", "opening_m", "axis", "frame"}]}` (JSON or
/// YAML), so anyone can run their own set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetsFile {
    /// The start posture, rad.
    pub q0: Vec<f64>,
    /// The configurations.
    pub targets: Vec<FileTarget>,
}

/// One target of a targets file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileTarget {
    /// Identifier.
    pub id: String,
    /// Opening centre, m.
    pub opening_m: [f64; 3],
    /// Inward axis.
    pub axis: [f64; 3],
    /// `base` (default) or `world`.
    #[serde(default = "base_frame")]
    pub frame: String,
}

impl TargetsFile {
    /// The targets file of configurations in the base frame, from q0: replays a run.
    pub fn of(q0: &[f64], configurations: &[Configuration]) -> Self {
        Self {
            q0: q0.to_vec(),
            targets: configurations
                .iter()
                .map(|c| FileTarget {
                    id: c.id.clone(),
                    opening_m: c.opening_m,
                    axis: c.axis,
                    frame: base_frame(),
                })
                .collect(),
        }
    }
}

fn base_frame() -> String {
    "base".to_owned()
}

/// Reads a targets file into configurations in the base frame.
///
/// # Errors
/// [`BenchError`] naming the file and what is wrong.
pub fn read_targets(
    path: &std::path::Path,
    base_from_world: &Iso,
    dof: usize,
) -> Result<(Vec<f64>, Vec<Configuration>), BenchError> {
    let bad = |reason: String| BenchError::BadTargets {
        path: path.to_owned(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| BenchError::ReadTargets {
        path: path.to_owned(),
        reason: e.to_string(),
    })?;
    let file: TargetsFile = serde_saphyr::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if file.q0.len() != dof || file.q0.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!("q0 needs {dof} finite joint values")));
    }
    let mut out = Vec::new();
    for t in file.targets {
        let axis = Vector3::from(t.axis);
        if !axis.norm().is_finite()
            || axis.norm() < 1e-9
            || t.opening_m.iter().any(|v| !v.is_finite())
        {
            return Err(bad(format!(
                "target `{}` needs a finite opening and a non-zero axis",
                t.id
            )));
        }
        let (opening, axis) = match t.frame.as_str() {
            "base" => (Vector3::from(t.opening_m), axis),
            "world" => (
                base_from_world
                    .transform_point(&Point3::from(t.opening_m))
                    .coords,
                base_from_world.rotation * axis,
            ),
            other => {
                return Err(bad(format!(
                    "target `{}`: unknown frame `{other}` (base or world)",
                    t.id
                )));
            }
        };
        out.push(Configuration {
            id: t.id,
            opening_m: opening.into(),
            axis: axis.normalize().into(),
            depth_m: None,
            tilt_rad: None,
        });
    }
    Ok((file.q0, out))
}
