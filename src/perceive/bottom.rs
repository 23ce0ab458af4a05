//! Beyond the paper: the axis from the cavity's bottom in a close view. Looking nearly along
//! the axis, the rim ellipse is nearly a circle and leaves the tilt ill-conditioned
//! (dτ = dρ / sin τ). The bottom circle, though, lies a depth L along the axis: a view a
//! small angle φ off the axis sees it shifted by about f L tan φ / Z pixels against the rim.
//! Given the opening centre C (well conditioned in such a view) and a prior axis, the axis is
//! found by chamfer matching: the projected bottom circle of each axis hypothesis, where the
//! rim leaves it visible, against the distance transform of the edges inside the opening.

use image::{GrayImage, Luma};
use imageproc::distance_transform::{Norm, euclidean_squared_distance_transform};
use imageproc::morphology::erode;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::ellipse::Ellipse;
use super::mask::refine_mask;
use crate::robot::Intrinsics;
use crate::settings::PerceptionSettings;

/// The bottom circle that best explains the edges inside the opening.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BottomFit {
    /// The axis it implies, camera frame (into the cavity).
    pub axis_camera: [f64; 3],
    /// Image of the bottom centre, px.
    pub centre_px: (f64, f64),
    /// Mean distance of the visible circle samples to the nearest edge (capped), px.
    pub chamfer_px: f64,
    /// Fraction of the bottom circle the rim leaves visible.
    pub visible_fraction: f64,
    /// Angle between the prior axis and the fitted one, rad.
    pub correction_rad: f64,
}

/// Samples of the bottom circle.
const SAMPLES: usize = 96;
/// Distances beyond this count as this, px (edges of the label or of shading are outliers).
const CAP_PX: f64 = 3.0;

/// The edges inside the opening, away from the rim, as a squared distance map: what bottom
/// circles are matched against (one per image, however many priors are tried).
pub(super) struct BottomEdges {
    distances: Vec<f64>,
    width: usize,
    height: usize,
    /// Where the images' top-left pixel lies in the camera image (a crop's offset), px.
    origin: (f64, f64),
}

impl BottomEdges {
    /// The Canny edges of `gray` inside `opening` eroded by 3 px; both images a crop of the
    /// camera image whose top-left pixel is at `origin`.
    pub(super) fn new(
        gray: &GrayImage,
        opening: &GrayImage,
        origin: (u32, u32),
        s: &PerceptionSettings,
    ) -> Self {
        let inside = erode(&refine_mask(opening, s.mask_cleanup_px), Norm::LInf, 3);
        let canny = imageproc::edges::canny(gray, s.canny_low, s.canny_high.max(s.canny_low));
        let edges = GrayImage::from_fn(gray.width(), gray.height(), |x, y| {
            let on = canny.get_pixel(x, y).0[0] > 0 && inside.get_pixel(x, y).0[0] > 0;
            Luma([if on { 255 } else { 0 }])
        });
        Self {
            distances: euclidean_squared_distance_transform(&edges)
                .pixels()
                .map(|p| p.0[0])
                .collect(),
            width: gray.width() as usize,
            height: gray.height() as usize,
            origin: (f64::from(origin.0), f64::from(origin.1)),
        }
    }
}

/// One axis hypothesis and how well its bottom circle matches.
struct Match {
    axis: Vector3<f64>,
    chamfer: f64,
    visible: f64,
    centre: (f64, f64),
}

struct Matcher<'a> {
    distances: &'a [f64],
    width: usize,
    height: usize,
    /// The distance map's top-left pixel in the camera image, px.
    origin: (f64, f64),
    k: &'a Intrinsics,
    /// The rim ellipse shrunk by a margin: bottom samples inside it are visible.
    aperture: Ellipse,
    centre: Vector3<f64>,
    radius: f64,
    length: f64,
}

impl Matcher<'_> {
    fn distance(&self, u: f64, v: f64) -> f64 {
        let (x, y) = ((u - self.origin.0).round(), (v - self.origin.1).round());
        if x < 0.0 || y < 0.0 || x >= self.width as f64 || y >= self.height as f64 {
            return CAP_PX;
        }
        self.distances[y as usize * self.width + x as usize]
            .sqrt()
            .min(CAP_PX)
    }

    /// Mean capped distance and visible fraction of the bottom circle of axis `a`.
    fn score(&self, a: &Vector3<f64>) -> (f64, f64, (f64, f64)) {
        let bottom = self.centre + a * self.length;
        let (u, v) = crate::observe::orthonormal_pair(a);
        let (mut sum, mut visible) = (0.0, 0usize);
        for i in 0..SAMPLES {
            let t = std::f64::consts::TAU * i as f64 / SAMPLES as f64;
            let p = bottom + (u * t.cos() + v * t.sin()) * self.radius;
            let Some((x, y)) = self.k.project(&p) else {
                continue;
            };
            if self.aperture.contains(x, y) {
                sum += self.distance(x, y);
                visible += 1;
            }
        }
        let centre = self.k.project(&bottom).unwrap_or((f64::NAN, f64::NAN));
        let fraction = visible as f64 / SAMPLES as f64;
        (
            if visible == 0 {
                CAP_PX
            } else {
                sum / visible as f64
            },
            fraction,
            centre,
        )
    }

    /// The best axis on a grid of `steps` × `steps` tilts of `step` rad about `prior`.
    fn search(
        &self,
        prior: &Vector3<f64>,
        steps: i32,
        step: f64,
        min_visible: f64,
    ) -> Option<Match> {
        let (e1, e2) = crate::observe::orthonormal_pair(prior);
        let mut best: Option<Match> = None;
        for i in -steps..=steps {
            for j in -steps..=steps {
                let axis =
                    (prior + e1 * (f64::from(i) * step).tan() + e2 * (f64::from(j) * step).tan())
                        .normalize();
                let (chamfer, visible, centre) = self.score(&axis);
                if visible >= min_visible && best.as_ref().is_none_or(|b| chamfer < b.chamfer) {
                    best = Some(Match {
                        axis,
                        chamfer,
                        visible,
                        centre,
                    });
                }
            }
        }
        best
    }
}

/// What the bottom fit starts from: the rim's ellipse and the cavity it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BottomPrior {
    /// The rim ellipse found in the image.
    pub rim: Ellipse,
    /// The opening centre, camera frame, m.
    pub centre: Vector3<f64>,
    /// The prior axis, camera frame, into the cavity.
    pub axis: Vector3<f64>,
    /// r_in, m.
    pub radius: f64,
    /// L, m.
    pub length: f64,
    /// How far from `axis` the fit searches, deg.
    pub search_deg: f64,
}

/// Fits the axis from the bottom circle, starting from `prior`. `None` when too little of the
/// bottom is visible or no circle matches the edges.
pub fn axis_from_bottom(
    gray: &GrayImage,
    opening: &GrayImage,
    prior: &BottomPrior,
    k: &Intrinsics,
    s: &PerceptionSettings,
) -> Option<BottomFit> {
    let edges = BottomEdges::new(gray, opening, (0, 0), s);
    best_bottom(&edges, prior, k, s).filter(|fit| fit.chamfer_px <= s.bottom_max_chamfer_px)
}

/// The best bottom circle from `prior` against `edges`, however poorly it matches: `None` only
/// when too little of it is visible.
pub(super) fn best_bottom(
    edges: &BottomEdges,
    prior: &BottomPrior,
    k: &Intrinsics,
    s: &PerceptionSettings,
) -> Option<BottomFit> {
    let BottomPrior {
        rim,
        centre: c,
        axis: prior,
        radius,
        length,
        search_deg,
    } = prior;
    let (radius, length) = (*radius, *length);
    let margin = 3.0;
    if rim.minor <= 4.0 * margin {
        return None;
    }
    let matcher = Matcher {
        distances: &edges.distances,
        width: edges.width,
        height: edges.height,
        origin: edges.origin,
        k,
        aperture: Ellipse {
            major: rim.major - 2.0 * margin,
            minor: rim.minor - 2.0 * margin,
            ..*rim
        },
        centre: *c,
        radius,
        length,
    };
    let prior = prior.normalize();
    let coarse = 0.5f64.to_radians();
    let steps = (search_deg.to_radians() / coarse).ceil() as i32;
    let coarse_match = matcher.search(&prior, steps, coarse, s.bottom_min_visible)?;
    let best = matcher.search(&coarse_match.axis, 10, coarse / 10.0, s.bottom_min_visible)?;
    Some(BottomFit {
        axis_camera: best.axis.into(),
        centre_px: best.centre,
        chamfer_px: best.chamfer,
        visible_fraction: best.visible,
        correction_rad: best.axis.angle(&prior),
    })
}
