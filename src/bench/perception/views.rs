//! The views of `cylrun bench-perception`: one tube in front of a backdrop, at a depth, tilt
//! off the viewing ray, azimuth and image position drawn from a seed, rendered with its masks.

use nalgebra::{Rotation3, Translation3, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::bench::{Split, backdrop_and_light};
use crate::observe::{Chart, orthonormal_pair};
use crate::robot::{Intrinsics, Iso};
use crate::sim::Degradation;
use crate::sim::{GroundTruth, RenderBox, RenderScene, RenderTube, Rendered};

/// The ASTM pipe: inner and outer radius, depth, m.
pub const CAVITY: (f64, f64, f64) = (0.025, 0.03, 0.055);

/// One benchmark view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct View {
    /// Index in the run.
    pub index: usize,
    /// Depth of the opening along the optical axis, m.
    pub depth_m: f64,
    /// Angle between the axis and the viewing ray, rad.
    pub tilt_rad: f64,
    /// Direction of the tilt about the viewing ray, rad.
    pub azimuth_rad: f64,
    /// Where the opening is in the image, px.
    pub pixel: (f64, f64),
    /// What is done to the masks (and image).
    pub degradation: Degradation,
    /// Seed of the rendering noise and of the degradation.
    pub seed: u64,
    /// The split it belongs to (its backdrop and light), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
}

/// `n` views from `seed` (of `split`'s stream, if any): depth 0.40–0.70 m, tilt 0–50°, any
/// azimuth, the opening in the central 60 % of the image; the `degradations` cycle so each
/// covers every tilt (every one when empty).
pub fn views(
    n: usize,
    seed: u64,
    split: Option<Split>,
    k: &Intrinsics,
    degradations: &[Degradation],
) -> Vec<View> {
    let cycle = if degradations.is_empty() {
        &Degradation::ALL[..]
    } else {
        degradations
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(split.map_or(seed, |s| s.seed(seed)));
    (0..n)
        .map(|index| View {
            index,
            depth_m: rng.random_range(0.40..=0.70),
            tilt_rad: rng.random_range(0.0..=50f64.to_radians()),
            azimuth_rad: rng.random_range(0.0..std::f64::consts::TAU),
            pixel: (
                rng.random_range(0.2..=0.8) * f64::from(k.width),
                rng.random_range(0.2..=0.8) * f64::from(k.height),
            ),
            degradation: cycle[index % cycle.len()],
            seed: rng.random(),
            split,
        })
        .collect()
}

impl View {
    /// The tube's frame in the camera frame: opening at the origin, axis along +z.
    pub fn camera_from_tube(&self, k: &Intrinsics) -> Iso {
        let opening = k.ray(self.pixel.0, self.pixel.1) * self.depth_m;
        let ray = opening.normalize();
        let (e1, e2) = orthonormal_pair(&ray);
        let across = e1 * self.azimuth_rad.cos() + e2 * self.azimuth_rad.sin();
        let axis = ray * self.tilt_rad.cos() + across * self.tilt_rad.sin();
        let rotation =
            Rotation3::rotation_between(&Vector3::z(), &axis).unwrap_or_else(Rotation3::identity);
        Iso::from_parts(Translation3::from(opening), rotation)
    }

    /// Renders the view: the camera at the origin, a grey backdrop behind the tube, a room
    /// light drawn from the seed and the camera's headlight, exposed as `k` says (its sensor
    /// and response curve).
    pub fn render(&self, k: &Intrinsics) -> (Rendered, GroundTruth) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let (inner, outer, length) = CAVITY;
        let tube = RenderTube {
            id: "pipe".to_owned(),
            base_from_tube: self.camera_from_tube(k),
            inner,
            outer,
            length,
            // One large C (the chart does not matter to perception, only its contrast).
            chart: Chart::single(5.8e-3, rng.random_range(0.0..std::f64::consts::TAU)),
            chart_axes: [Vector3::x(), Vector3::y()],
        };
        let (colour, light_x) = backdrop_and_light(self.split, &mut rng);
        let backdrop = RenderBox {
            base_from_box: Iso::translation(0.0, 0.0, self.depth_m + 0.12),
            half: Vector3::new(2.0, 2.0, 0.01),
            colour,
        };
        let scene = RenderScene {
            tubes: vec![tube],
            boxes: vec![backdrop],
            light: Vector3::new(light_x, -0.8, rng.random_range(0.0..=0.4)),
            headlight: 0.5,
            seed: self.seed,
            every_ray: false,
            conditions: Default::default(),
        };
        let rendered = scene.render(&Iso::identity(), k);
        let truth = rendered.truth[0].clone();
        (rendered, truth)
    }
}
