//! The views of `cylrun bench-reading`: one tube with a random chart in front of a backdrop,
//! the camera at a standoff, axis error, lateral offset and roll drawn from a seed.

use nalgebra::{Rotation3, Translation3, Unit, Vector3};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::bench::{Split, backdrop_and_light};
use crate::observe::{Chart, Target, orthonormal_pair};
use crate::robot::{Intrinsics, Iso};
use crate::sim::{Conditions, RenderBox, RenderScene, RenderTube};

use super::super::perception::CAVITY;

/// One benchmark view; the camera sits at the origin looking along +z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReadingView {
    /// Index in the run.
    pub index: usize,
    /// The camera's distance in front of the opening along the axis, m.
    pub standoff_m: f64,
    /// Angle between the optical axis and the cavity's axis, rad.
    pub axis_error_rad: f64,
    /// The camera's distance from the cavity's centreline, m.
    pub lateral_m: f64,
    /// The chart's up about the axis, rad (the camera's roll against the chart).
    pub roll_rad: f64,
    /// Per optotype: gap (m) and direction (rad), left to right in a row.
    pub chart: Vec<(f64, f64)>,
    /// Seed of the rendering noise, the light and the directions.
    pub seed: u64,
    /// The split it belongs to (its backdrop and light), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<Split>,
    /// A lab's hard conditions (`ReadingView::harden`) rather than the plain renderer's.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub hard: bool,
}

/// `n` views from `seed` (of `split`'s stream, if any): standoff 0.08–0.38 m (the paper's bounds), axis error 0–25°,
/// lateral offset 0–8 mm, any roll; three C's of gaps log-uniform in 0.3–4 mm, in a row that
/// fits the bottom, each in one of the eight directions.
pub fn reading_views(n: usize, seed: u64, split: Option<Split>) -> Vec<ReadingView> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(split.map_or(seed, |s| s.seed(seed)));
    let radius = CAVITY.0;
    (0..n)
        .map(|index| {
            let mut gaps: Vec<f64> = (0..3)
                .map(|_| (rng.random_range(0.3e-3f64.ln()..=4e-3f64.ln())).exp())
                .collect();
            gaps.sort_by(|a, b| b.total_cmp(a));
            // Shrink the row until it fits the bottom.
            while Chart::placed(
                &gaps.iter().map(|g| (*g, 0.0, None)).collect::<Vec<_>>(),
                false,
            )
            .misfit(radius)
            .is_some()
            {
                gaps.iter_mut().for_each(|g| *g *= 0.9);
            }
            let chart = gaps
                .iter()
                .map(|g| {
                    (
                        *g,
                        f64::from(rng.random_range(0..8_u8)) * std::f64::consts::FRAC_PI_4,
                    )
                })
                .collect();
            ReadingView {
                index,
                standoff_m: rng.random_range(0.08..=0.38),
                axis_error_rad: rng.random_range(0.0..=25f64.to_radians()),
                lateral_m: rng.random_range(0.0..=0.008),
                roll_rad: rng.random_range(0.0..std::f64::consts::TAU),
                chart,
                seed: rng.random(),
                split,
                hard: false,
            }
        })
        .collect()
}

impl ReadingView {
    /// The chart drawn.
    pub fn chart(&self) -> Chart {
        let items: Vec<_> = self.chart.iter().map(|&(g, a)| (g, a, None)).collect();
        Chart::placed(&items, false)
    }

    /// The tube's frame in the camera frame (opening at the origin, axis along +z) and the
    /// chart's up in the camera frame.
    pub fn geometry(&self) -> (Iso, Vector3<f64>) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
        let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
        let (e1, e2) = orthonormal_pair(&Vector3::z());
        let across = e1 * azimuth.cos() + e2 * azimuth.sin();
        let axis = Vector3::z() * self.axis_error_rad.cos() + across * self.axis_error_rad.sin();
        let (u1, u2) = orthonormal_pair(&axis);
        let side = rng.random_range(0.0..std::f64::consts::TAU);
        let offset = (u1 * side.cos() + u2 * side.sin()) * self.lateral_m;
        let opening = axis * self.standoff_m + offset;
        let rotation =
            Rotation3::rotation_between(&Vector3::z(), &axis).unwrap_or_else(Rotation3::identity);
        let up = u1 * self.roll_rad.cos() + u2 * self.roll_rad.sin();
        (Iso::from_parts(Translation3::from(opening), rotation), up)
    }

    /// The cavity in the camera frame.
    pub fn target(&self) -> Target {
        let (frame, _) = self.geometry();
        let (inner, outer, length) = CAVITY;
        Target {
            opening: frame.translation.vector,
            axis: Unit::new_normalize(frame.rotation * Vector3::z()),
            length,
            inner_radius: inner,
            outer_radius: outer,
        }
    }

    /// The scene: the tube and its chart, a backdrop, a room light from the seed and the
    /// camera's headlight.
    pub fn scene(&self) -> RenderScene {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed ^ 0x9e37_79b9_7f4a_7c15);
        let (frame, up) = self.geometry();
        let (inner, outer, length) = CAVITY;
        let local = |v: Vector3<f64>| frame.rotation.inverse() * v;
        let axis = frame.rotation * Vector3::z();
        let tube = RenderTube {
            id: "pipe".to_owned(),
            base_from_tube: frame,
            inner,
            outer,
            length,
            chart: self.chart(),
            chart_axes: [local(axis.cross(&up)), local(up)],
        };
        let (colour, light_x) = backdrop_and_light(self.split, &mut rng);
        let mut scene = RenderScene {
            tubes: vec![tube],
            boxes: vec![RenderBox {
                base_from_box: Iso::translation(0.0, 0.0, self.standoff_m + 0.2),
                half: Vector3::new(2.0, 2.0, 0.01),
                colour,
            }],
            light: Vector3::new(light_x, -0.8, rng.random_range(0.0..=0.4)),
            headlight: 0.5,
            seed: self.seed,
            every_ray: false,
            conditions: Default::default(),
        };
        if self.hard {
            self.harden(&mut scene, &mut rng);
        }
        scene
    }

    /// A lab's hard conditions: the room light 1 m away at 5–35° off the cavity's axis on the
    /// camera's side (so the rim's shadow covers from a tenth to all of the bottom), a weaker
    /// headlight (0.15–0.6), a light grey, grey or dark grey tube, and vignetting up to 0.5.
    fn harden(&self, scene: &mut RenderScene, rng: &mut Xoshiro256PlusPlus) {
        let (frame, _) = self.geometry();
        let axis = frame.rotation * Vector3::z();
        let (e1, e2) = orthonormal_pair(&axis);
        let (off, azimuth) = (
            rng.random_range(5f64.to_radians()..=35f64.to_radians()),
            rng.random_range(0.0..std::f64::consts::TAU),
        );
        let across = e1 * azimuth.cos() + e2 * azimuth.sin();
        let to_light = -axis * off.cos() + across * off.sin();
        scene.light = frame.translation.vector + to_light;
        scene.headlight = rng.random_range(0.15..=0.6);
        scene.conditions = Conditions {
            rim_shadow: true,
            darker_tube: [0.0, 0.5, 0.75][rng.random_range(0..3usize)],
            vignetting: rng.random_range(0.0..=0.5),
        };
    }

    /// Renders the view through camera `k`.
    pub fn render(&self, k: &Intrinsics) -> image::RgbImage {
        self.scene().render(&Iso::identity(), k).rgb
    }
}
