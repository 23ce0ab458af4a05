//! Which of the end face's two boundaries an ellipse is. The lip (the opening's boundary, of the
//! known diameter D) and the wall's outer edge (of D × outer/inner) are concentric coplanar
//! circles; the end face between them is one surface, so the image steps one way at the lip
//! and the other way at the outer edge. A dilated or leaking opening mask puts the rim band on
//! the outer edge; this test moves the ellipse back to the lip.

use super::edges::Luminance;
use super::ellipse::{Ellipse, fit_ellipse};
use super::score::Scorer;

/// Directions sampled about the ellipse.
const DIRECTIONS: u32 = 144;
/// Radial step of the profile, as a fraction of the ellipse's size.
const STEP: f64 = 0.005;
/// Half-width of the window searched for an edge about its expected radius, as a fraction.
const WINDOW: f64 = 0.03;
/// Half the baseline over which a step is measured, px.
const HALF_STEP_PX: f64 = 1.0;
/// The weakest step that counts as the face's boundary: linear grey levels over
/// 2 × [`HALF_STEP_PX`].
const MIN_STEP: f64 = 8.0;
/// A face the opening mask covers this much of is the cavity's inside, not the end face.
const MAX_FACE_IN_MASK: f64 = 0.75;
/// How much stronger the outer-edge pair must be before the ellipse moves inward.
const SWITCH_MARGIN: f64 = 1.5;

pub(super) fn bilinear(image: &Luminance, x: f64, y: f64) -> f64 {
    let (w, h) = (f64::from(image.width()), f64::from(image.height()));
    let (x, y) = (x.clamp(0.0, w - 1.001), y.clamp(0.0, h - 1.001));
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |dx: u32, dy: u32| f64::from(image.get_pixel(x0 as u32 + dx, y0 as u32 + dy).0[0]);
    (1.0 - fy) * ((1.0 - fx) * at(0, 0) + fx * at(1, 0))
        + fy * ((1.0 - fx) * at(0, 1) + fx * at(1, 1))
}

/// One direction's radial profile: the intensity along the ray from the centre of `e` through
/// its point at unit-ellipse angle `t`, at `rho` times that point's distance.
struct Ray<'a> {
    image: &'a Luminance,
    centre: (f64, f64),
    point: (f64, f64),
    /// [`HALF_STEP_PX`] as a fraction of the point's distance from the centre.
    half_step: f64,
}

impl Ray<'_> {
    fn at(&self, rho: f64) -> f64 {
        let (cx, cy) = self.centre;
        bilinear(
            self.image,
            cx + rho * (self.point.0 - cx),
            cy + rho * (self.point.1 - cy),
        )
    }

    /// The strongest outward step of sign `sign` within [`WINDOW`] of radius `rho`.
    fn step_near(&self, rho: f64, sign: f64) -> f64 {
        let n = (WINDOW / STEP).round() as i32;
        (-n..=n)
            .map(|k| {
                let r = rho + f64::from(k) * STEP;
                sign * (self.at(r + self.half_step) - self.at(r - self.half_step))
            })
            .fold(0.0, f64::max)
    }
}

/// The strength of an end face spanning radii `inner..outer` (fractions of the ellipse) along
/// `rays`: per ray the weaker of its two opposite steps, the median over the rays, in the
/// stronger polarity.
fn face_strength(rays: &[Ray<'_>], inner: f64, outer: f64) -> f64 {
    face(rays, inner, outer, false)
}

/// Like [`face_strength`], but the outer boundary may step either way: a backdrop brighter
/// than the end face steps the same way as the lip (dark cavity, grey face, white wall), and
/// the face is still there. What an ellipse on the outer edge lacks is the second boundary
/// at all (beyond it, ×r, lies the backdrop), whichever its sign. The evidence's measure; the
/// lip test keeps the opposite steps, which tell the two boundaries apart.
fn face_boundaries(rays: &[Ray<'_>], inner: f64, outer: f64) -> f64 {
    face(rays, inner, outer, true)
}

/// Per ray the weaker of the steps at `inner` and at `outer` (the latter opposite, or of
/// `either` sign), the median over the rays, in the stronger polarity at `inner`.
fn face(rays: &[Ray<'_>], inner: f64, outer: f64, either: bool) -> f64 {
    [1.0, -1.0]
        .into_iter()
        .map(|sign| {
            let mut per_ray: Vec<f64> = rays
                .iter()
                .map(|r| {
                    let opposite = r.step_near(outer, -sign);
                    let beyond = if either {
                        opposite.max(r.step_near(outer, sign))
                    } else {
                        opposite
                    };
                    r.step_near(inner, sign).min(beyond)
                })
                .collect();
            per_ray.sort_by(f64::total_cmp);
            per_ray.get(per_ray.len() / 2).copied().unwrap_or(0.0)
        })
        .fold(0.0, f64::max)
}

/// The fraction of the annulus `inner..outer` (fractions of the ellipse) along `rays` that the
/// opening mask covers.
fn in_mask(scorer: &Scorer<'_>, rays: &[Ray<'_>], inner: f64, outer: f64) -> f64 {
    let (mut inside, mut all) = (0usize, 0usize);
    for ray in rays {
        let (cx, cy) = ray.centre;
        for k in 0..8 {
            let rho = inner + (outer - inner) * (f64::from(k) + 0.5) / 8.0;
            all += 1;
            inside += usize::from(
                scorer.in_mask(cx + rho * (ray.point.0 - cx), cy + rho * (ray.point.1 - cy)),
            );
        }
    }
    inside as f64 / all.max(1) as f64
}

/// The rays from the centre of `e` through its visible points, `None` when fewer than
/// [`MIN_KNOWN`](super::score::MIN_KNOWN) of them are visible.
fn rays<'a>(scorer: &Scorer<'_>, image: &'a Luminance, e: &Ellipse) -> Option<Vec<Ray<'a>>> {
    let rays: Vec<Ray<'a>> = (0..DIRECTIONS)
        .map(|k| e.point(std::f64::consts::TAU * f64::from(k) / f64::from(DIRECTIONS)))
        .filter(|&(x, y)| !scorer.is_hidden(x, y))
        .map(|point| Ray {
            image,
            centre: (e.u, e.v),
            point,
            half_step: HALF_STEP_PX / (point.0 - e.u).hypot(point.1 - e.v).max(1.0),
        })
        .collect();
    ((rays.len() as f64) >= f64::from(DIRECTIONS) * super::score::MIN_KNOWN).then_some(rays)
}

/// The steps across the end face `e` would bound as the lip (radii 1..r) and as the outer
/// edge (1/r..1), linear grey levels (see [`face_boundaries`]); zeros when too little is
/// visible.
pub(super) fn face_steps(
    scorer: &Scorer<'_>,
    image: &Luminance,
    e: &Ellipse,
    ratio: f64,
) -> (f64, f64) {
    rays(scorer, image, e).map_or((0.0, 0.0), |rays| {
        (
            face_boundaries(&rays, 1.0, ratio),
            face_boundaries(&rays, 1.0 / ratio, 1.0),
        )
    })
}

/// Whether `e` is the wall's outer edge rather than the lip: the face it bounds from outside
/// (radii 1/r..1) steps clearly more than the face it would bound from inside (1..r), and the
/// opening mask does not cover that face.
fn is_outer_edge(scorer: &Scorer<'_>, image: &Luminance, e: &Ellipse, ratio: f64) -> bool {
    let Some(rays) = rays(scorer, image, e) else {
        return false;
    };
    let as_lip = face_strength(&rays, 1.0, ratio);
    let as_outer = face_strength(&rays, 1.0 / ratio, 1.0);
    as_outer > SWITCH_MARGIN * as_lip
        && as_outer > MIN_STEP
        && in_mask(scorer, &rays, 1.0 / ratio, 1.0) < MAX_FACE_IN_MASK
}

/// The lip: `e` itself, or — when `e` is the wall's outer edge — the ellipse fitted to the edge
/// `points` along `e` shrunk by the wall's outer/inner ratio (that shrunk ellipse when they
/// are too few). Two tests find the outer edge: the shrunk ellipse has edges and fits the
/// opening mask better, or the image steps across an end face inside `e` (not one inside the
/// mask) clearly more than across one outside it. `image` is the crop's linear intensity.
pub(super) fn lip_of(
    scorer: &Scorer<'_>,
    image: &Luminance,
    points: &[(f64, f64)],
    e: Ellipse,
    score: f64,
    outer_over_inner: f64,
) -> (Ellipse, f64) {
    if outer_over_inner <= 1.0 {
        return (e, score);
    }
    let inner = Ellipse {
        major: e.major / outer_over_inner,
        minor: e.minor / outer_over_inner,
        ..e
    };
    let conic = inner.conic();
    let near: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| conic.sampson(p.0, p.1) < scorer.s.inlier_px)
        .collect();
    if fits_mask_better(scorer, &inner, &e) {
        if let Some((refit, refit_conic)) = fit_ellipse(&near) {
            return (refit, scorer.score(&refit, &refit_conic, &near));
        }
        return (e, score);
    }
    if !is_outer_edge(scorer, image, &e, outer_over_inner) {
        return (e, score);
    }
    match fit_ellipse(&near) {
        Some((refit, refit_conic))
            if (refit.major / inner.major - 1.0).abs() < 0.1
                && (refit.u - inner.u).hypot(refit.v - inner.v) < 0.1 * inner.major =>
        {
            (refit, scorer.score(&refit, &refit_conic, &near))
        }
        _ => (inner, scorer.score(&inner, &conic, &near)),
    }
}

/// Whether the ellipse `inner` inside `e` has edges around at least half of it and fits the
/// opening mask better than `e` (a dilated mask moves the band out to the outer edge).
fn fits_mask_better(scorer: &Scorer<'_>, inner: &Ellipse, e: &Ellipse) -> bool {
    let samples = 72;
    let supported = (0..samples)
        .filter(|&k| {
            let (x, y) = inner.point(std::f64::consts::TAU * f64::from(k) / f64::from(samples));
            scorer.near_edge(x, y)
        })
        .count();
    2 * supported >= samples as usize && scorer.iou(inner) > scorer.iou(e)
}

#[cfg(test)]
mod tests {
    use image::{GrayImage, Luma};

    use super::super::ellipse::test_shapes::{circle, disk};
    use super::*;
    use crate::settings::PerceptionSettings;

    /// A tube's end seen head-on: a dark cavity inside radius 20 px, the bright end face out to
    /// 24 px (outer/inner 1.2), a mid-grey background.
    fn end_face() -> Luminance {
        end_face_on(140.0)
    }

    /// [`end_face`] against a background of grey level `background`.
    fn end_face_on(background: f32) -> Luminance {
        Luminance::from_fn(100, 100, |x, y| {
            let r = (f64::from(x) - 50.0).hypot(f64::from(y) - 50.0);
            Luma([if r < 20.0 {
                60.0
            } else if r < 24.0 {
                220.0
            } else {
                background
            }])
        })
    }

    /// The rays of [`face_strength`] about the circle of radius `radius` in `image`.
    fn rays_about(image: &Luminance, radius: f64) -> Vec<Ray<'_>> {
        (0..DIRECTIONS)
            .map(|k| circle(radius).point(std::f64::consts::TAU * f64::from(k) / 144.0))
            .map(|point| Ray {
                image,
                centre: (50.0, 50.0),
                point,
                half_step: HALF_STEP_PX / radius,
            })
            .collect()
    }

    /// Whether `e` is judged the outer edge with the opening mask a disk of `mask_radius`.
    fn judged_outer(e: &Ellipse, mask_radius: f64) -> bool {
        let image = end_face();
        let mask = disk((50.0, 50.0), mask_radius);
        let edges = GrayImage::new(100, 100);
        let s = PerceptionSettings::default();
        let scorer = Scorer::plain(&edges, &mask, &s);
        is_outer_edge(&scorer, &image, e, 1.2)
    }

    #[test]
    fn the_outer_edge_is_told_from_the_lip_by_the_face_between_them() {
        // The lip, its mask right: not the outer edge.
        assert!(!judged_outer(&circle(20.0), 20.0));
        // The outer edge under a mask dilated by 2 px: the face inside it gives it away.
        assert!(judged_outer(&circle(24.0), 22.0));
        // The face under the mask is the cavity's inside as far as the mask knows: no switch.
        assert!(!judged_outer(&circle(24.0), 24.5));
    }

    #[test]
    fn face_steps_measure_both_boundaries_of_the_face() {
        let image = end_face();
        let rays = rays_about(&image, 20.0);
        // The weaker step is the face against the background: 220 − 140.
        let lip = face_strength(&rays, 1.0, 1.2);
        assert!((lip - 80.0).abs() < 1.0, "{lip}");
        assert!((face_boundaries(&rays, 1.0, 1.2) - lip).abs() < 1e-9);
        // Inside the lip the cavity is uniform: no face there.
        assert!(face_strength(&rays, 1.0 / 1.2, 1.0) < 1.0);
    }

    #[test]
    fn a_face_darker_than_the_backdrop_is_still_a_face_to_the_evidence() {
        // Cavity 60, face 220, backdrop 255: both boundaries step up.
        let image = end_face_on(255.0);
        let rays = rays_about(&image, 20.0);
        assert!(face_strength(&rays, 1.0, 1.2) < 1.0);
        let face = face_boundaries(&rays, 1.0, 1.2);
        assert!((face - 35.0).abs() < 1.0, "{face}");
        // An ellipse on the outer edge has no second boundary beyond it, either way.
        let outer = rays_about(&image, 24.0);
        assert!(face_boundaries(&outer, 1.0, 1.2) < 1.0);
    }
}
