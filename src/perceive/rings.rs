//! The end face's two boundaries found in the image itself, the mask only telling where to
//! start (README, "Fit the rim, not the mask"). The lip and the wall's outer edge are
//! concentric coplanar circles of the known outer/inner ratio, so the outer edge's image is,
//! to a fraction of a pixel, the lip's ellipse scaled by that ratio about its centre. Along
//! each ring's normal the image steps where the end face meets what lies beyond it (the inner
//! wall, the bottom, the background, the outer wall: brighter or darker, whichever the light
//! makes it), and the edges of both rings are fitted as one ellipse (moving edges, as
//! model-based trackers do).
//!
//! The pair is converged to from many starts: the first fit and the mask outline's robust
//! ellipse, each grown and shrunk by a few pixels, since a segmenter's mask is eroded or
//! dilated by a few pixels and the first fit may lie on the outer edge or on a ring inside the
//! lip. The pair whose two rings both hold strong edges around most of the rim wins, if the
//! mask's boundary lies within [`MASK_ERROR_PX`] of its lip; the lip is then refitted to the
//! sub-pixel Canny edges on it.

use super::edges::Luminance;
use super::ellipse::{Ellipse, fit_ellipse};
use super::leak::{grown, robust_outline};
use super::lip::bilinear;
use super::pair::scaled;
use super::score::Scorer;

/// Angles sampled about the rings.
const ANGLES: usize = 120;
/// How far along the normal an edge is searched for, px.
const REACH_PX: f64 = 2.0;
/// Step of that search, px.
const STEP_PX: f64 = 0.25;
/// Half the baseline of a step, px (a multiple of [`STEP_PX`]).
const HALF_STEP_PX: f64 = 1.0;
/// The weakest step that is an edge, linear grey levels over 2 × [`HALF_STEP_PX`].
const MIN_STEP: f64 = 6.0;
/// A step this strong counts fully in the support, linear grey levels.
const STRONG_STEP: f64 = 24.0;
/// A located edge this near its ring supports it, px.
const ON_RING_PX: f64 = 0.75;
/// Starting offsets of the first fit's semi-axes, px: it may lie on the outer edge (the wall's
/// width outside the lip) or on a ring inside.
const FIT_STARTS: [f64; 11] = [-7.5, -6.0, -4.5, -3.0, -1.5, 0.0, 1.5, 3.0, 4.5, 6.0, 7.5];
/// Starting offsets of the mask outline's robust ellipse, px: a few pixels of erosion or
/// dilation.
const MASK_STARTS: [f64; 7] = [-4.5, -3.0, -1.5, 0.0, 1.5, 3.0, 4.5];
/// Rounds of locate-and-refit at most.
const ROUNDS: usize = 4;
/// A round that moves the ellipse less than this has converged, px.
const CONVERGED_PX: f64 = 0.05;
/// How far the opening mask's boundary may lie from the lip, median over the boundary, px: a
/// segmenter's mask is eroded or dilated by a few pixels, not by the wall's width and more.
const MASK_ERROR_PX: f64 = 5.0;
/// The fewest Canny edges on the lip that refit it.
const MIN_REFIT_EDGES: usize = 30;

/// The ring pair's lip the image supports best, and that support in [0, 1].
#[derive(Clone, Copy, Debug)]
pub(super) struct RingFit {
    pub(super) lip: Ellipse,
    pub(super) support: f64,
}

/// The outward unit normal of `e` at parametric angle `t`.
fn normal(e: &Ellipse, t: f64) -> (f64, f64) {
    let (gx, gy) = (t.cos() / (e.major / 2.0), t.sin() / (e.minor / 2.0));
    let (ca, sa) = (e.angle.cos(), e.angle.sin());
    let (nx, ny) = (ca * gx - sa * gy, sa * gx + ca * gy);
    let len = nx.hypot(ny).max(1e-12);
    (nx / len, ny / len)
}

/// An edge found along a normal: where, and the size of its step (linear grey levels).
type Edge = ((f64, f64), f64);

/// Samples of a normal's profile: [`REACH_PX`] plus the step's half baseline either side.
const PROFILE: usize = (2.0 * (REACH_PX + HALF_STEP_PX) / STEP_PX) as usize + 1;
/// [`HALF_STEP_PX`] in samples.
const HALF: usize = (HALF_STEP_PX / STEP_PX) as usize;
/// Steps of a profile: one per sample within [`REACH_PX`].
const STEPS: usize = PROFILE - 2 * HALF;

/// The strongest step of either sign within [`REACH_PX`] of `p` along `n`, to a fraction of a
/// sample; `None` below [`MIN_STEP`].
fn edge_along(image: &Luminance, p: (f64, f64), n: (f64, f64)) -> Option<Edge> {
    let start = -(REACH_PX + HALF_STEP_PX);
    let mut profile = [0.0; PROFILE];
    for (i, v) in profile.iter_mut().enumerate() {
        let s = start + i as f64 * STEP_PX;
        *v = bilinear(image, p.0 + s * n.0, p.1 + s * n.1);
    }
    let mut steps = [0.0; STEPS];
    for (i, v) in steps.iter_mut().enumerate() {
        *v = profile[i + 2 * HALF] - profile[i];
    }
    let (best, value) =
        steps.iter().enumerate().fold(
            (0, 0.0_f64),
            |a, (i, &v)| if v.abs() > a.1.abs() { (i, v) } else { a },
        );
    if value.abs() < MIN_STEP {
        return None;
    }
    let offset = match (best.checked_sub(1), steps.get(best + 1)) {
        (Some(before), Some(&plus)) => {
            let (minus, centre) = (steps[before].abs(), value.abs());
            let curvature = minus - 2.0 * centre + plus.abs();
            if curvature < 0.0 {
                (0.5 * (minus - plus.abs()) / curvature).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    let s = -REACH_PX + (best as f64 + offset) * STEP_PX;
    Some(((p.0 + s * n.0, p.1 + s * n.1), value.abs()))
}

/// Per visible angle about the ring pair with lip `e`: the lip's edge and the outer edge's.
fn locate(
    scorer: &Scorer<'_>,
    image: &Luminance,
    e: &Ellipse,
    ratio: f64,
) -> Vec<[Option<Edge>; 2]> {
    let outer = scaled(e, ratio);
    (0..ANGLES)
        .filter_map(|i| {
            let t = std::f64::consts::TAU * i as f64 / ANGLES as f64;
            let (p, q) = (e.point(t), outer.point(t));
            // The body mask ends at the outer edge, and a segmenter's error moves that end by
            // a pixel or three: the lip tells what an occluder hides.
            if scorer.is_hidden(p.0, p.1) {
                return None;
            }
            let n = normal(e, t);
            Some([edge_along(image, p, n), edge_along(image, q, n)])
        })
        .collect()
}

/// How well the image holds the ring pair with lip `e`: per visible angle the weaker of the two
/// rings' steps on them (a fraction of [`STRONG_STEP`], 0 without an edge on the ring),
/// averaged.
fn support(scorer: &Scorer<'_>, image: &Luminance, e: &Ellipse, ratio: f64) -> f64 {
    let found = locate(scorer, image, e, ratio);
    let rings = [e.conic(), scaled(e, ratio).conic()];
    let weight = |edge: Option<Edge>, ring: usize| {
        edge.filter(|((x, y), _)| rings[ring].sampson(*x, *y) < ON_RING_PX)
            .map_or(0.0, |(_, step)| (step / STRONG_STEP).min(1.0))
    };
    let sum: f64 = found
        .iter()
        .map(|&[lip, outer]| weight(lip, 0).min(weight(outer, 1)))
        .sum();
    sum / found.len().max(1) as f64
}

/// The ring pair converged to from lip `e`: edges located along both rings, the outer edge's
/// shrunk onto the lip about the current centre, one ellipse fitted to all of them, repeated.
fn converge(scorer: &Scorer<'_>, image: &Luminance, e: Ellipse, ratio: f64) -> Option<Ellipse> {
    let mut e = e;
    for _ in 0..ROUNDS {
        let found = locate(scorer, image, &e, ratio);
        let (u, v) = (e.u, e.v);
        let points: Vec<(f64, f64)> = found
            .iter()
            .flat_map(|&[lip, outer]| {
                let shrunk = outer.map(|((x, y), _)| (u + (x - u) / ratio, v + (y - v) / ratio));
                lip.map(|l| l.0).into_iter().chain(shrunk)
            })
            .collect();
        if points.len() < ANGLES / 4 {
            return None;
        }
        let next = fit_ellipse(&points)?.0;
        if !(next.major.is_finite() && next.minor > 1.0) {
            return None;
        }
        let moved = (next.u - e.u).hypot(next.v - e.v) + (next.major - e.major).abs();
        e = next;
        if moved < CONVERGED_PX {
            break;
        }
    }
    Some(e)
}

/// The opening mask's boundary pixels the image can show.
fn mask_boundary(scorer: &Scorer<'_>) -> Vec<(f64, f64)> {
    let m = scorer.mask;
    let on = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(m.width())
            && y < i64::from(m.height())
            && m.get_pixel(x as u32, y as u32).0[0] > 0
    };
    m.enumerate_pixels()
        .filter(|&(x, y, p)| {
            let (x, y) = (i64::from(x), i64::from(y));
            p.0[0] > 0 && !(on(x - 1, y) && on(x + 1, y) && on(x, y - 1) && on(x, y + 1))
        })
        .map(|(x, y, _)| (f64::from(x), f64::from(y)))
        .filter(|&(x, y)| !scorer.is_hidden(x, y))
        .collect()
}

/// The median distance of `boundary` outside `e` (negative inside), px; a boundary pixel's
/// centre lies half a pixel inside the mask's edge.
fn mask_offset(e: &Ellipse, boundary: &[(f64, f64)]) -> Option<f64> {
    let (c, s) = (e.angle.cos(), e.angle.sin());
    let mut offsets: Vec<f64> = boundary
        .iter()
        .filter_map(|&(x, y)| {
            let (dx, dy) = (x - e.u, y - e.v);
            let rho =
                ((c * dx + s * dy) / (e.major / 2.0)).hypot((-s * dx + c * dy) / (e.minor / 2.0));
            (rho > 1e-9).then(|| dx.hypot(dy) * (1.0 - 1.0 / rho) + 0.5)
        })
        .collect();
    offsets.sort_by(f64::total_cmp);
    offsets.get(offsets.len() / 2).copied()
}

/// `lip` refitted to the sub-pixel Canny `edges` on it, when at least [`MIN_REFIT_EDGES`] are
/// and the refit stays within a pixel of it; `lip` otherwise.
fn refit(lip: Ellipse, edges: &[(f64, f64)]) -> Ellipse {
    let conic = lip.conic();
    let on: Vec<(f64, f64)> = edges
        .iter()
        .copied()
        .filter(|p| conic.sampson(p.0, p.1) < ON_RING_PX)
        .collect();
    match fit_ellipse(&on) {
        Some((r, _))
            if on.len() >= MIN_REFIT_EDGES
                && (r.major - lip.major).abs() < 1.0
                && (r.minor - lip.minor).abs() < 1.0
                && (r.u - lip.u).hypot(r.v - lip.v) < 1.0 =>
        {
            r
        }
        _ => lip,
    }
}

/// The lip of the ring pair (outer/inner `ratio`) the image supports best among those
/// converged to from `first` and from the mask's outline, refitted to the crop's sub-pixel
/// `edges`; `None` when none is supported better than `first` itself.
pub(super) fn lip_of_rings(
    scorer: &Scorer<'_>,
    image: &Luminance,
    edges: &[(f64, f64)],
    first: &Ellipse,
    ratio: f64,
) -> Option<RingFit> {
    let own = support(scorer, image, first, ratio);
    let boundary = mask_boundary(scorer);
    let outline = robust_outline(scorer.mask, scorer.hidden).map(|o| o.0);
    let starts = FIT_STARTS.iter().map(|&d| grown(first, d)).chain(
        outline
            .iter()
            .flat_map(|o| MASK_STARTS.iter().map(|&d| grown(o, d))),
    );
    let mut best: Option<RingFit> = None;
    for start in starts.filter(|s| s.minor > 2.0) {
        let Some(lip) = converge(scorer, image, start, ratio) else {
            continue;
        };
        if mask_offset(&lip, &boundary).is_none_or(|o| o.abs() > MASK_ERROR_PX) {
            continue;
        }
        let support = support(scorer, image, &lip, ratio);
        if support > own && best.is_none_or(|b| support > b.support) {
            best = Some(RingFit { lip, support });
        }
    }
    best.map(|b| RingFit {
        lip: refit(b.lip, edges),
        ..b
    })
}

#[cfg(test)]
mod tests {
    use image::{GrayImage, Luma};

    use super::super::ellipse::test_shapes::{circle, disk};
    use super::*;
    use crate::settings::PerceptionSettings;

    /// `inside` within radius `r` px of (50.3, 49.6), `outside` beyond, anti-aliased over a pixel.
    fn step(r: f64, radius: f64, inside: f64, outside: f64) -> f64 {
        let w = (r - radius + 0.5).clamp(0.0, 1.0);
        inside + (outside - inside) * w
    }

    /// A tube's end seen head-on: the lip at 20 px, the end face out to 24 px (outer/inner
    /// 1.2), a shading ring on the inner wall at 17 px, and a background brighter than the
    /// end face on the left half (the outer edge steps up there, down on the right).
    fn end_face() -> Luminance {
        Luminance::from_fn(100, 100, |x, y| {
            let (dx, dy) = (f64::from(x) - 50.3, f64::from(y) - 49.6);
            let r = dx.hypot(dy);
            let background = if dx < 0.0 { 240.0 } else { 120.0 };
            let v = if r < 18.5 {
                step(r, 17.0, 50.0, 90.0)
            } else if r < 22.0 {
                step(r, 20.0, 90.0, 200.0)
            } else {
                step(r, 24.0, 200.0, background)
            };
            Luma([v as f32])
        })
    }

    /// The ring fit from a first fit of `first` px with a disk mask of `mask` px.
    fn fitted(first: f64, mask: f64) -> Option<RingFit> {
        let image = end_face();
        let mask = disk((50.3, 49.6), mask);
        let edges = GrayImage::new(100, 100);
        let s = PerceptionSettings::default();
        let scorer = Scorer::plain(&edges, &mask, &s);
        lip_of_rings(&scorer, &image, &[], &circle(first), 1.2)
    }

    fn assert_on_lip(fit: Option<RingFit>) {
        let fit = fit.expect("a ring pair");
        let e = fit.lip;
        assert!((e.major / 2.0 - 20.0).abs() < 0.15, "{e:?}");
        assert!((e.minor / 2.0 - 20.0).abs() < 0.15, "{e:?}");
        assert!((e.u - 50.3).hypot(e.v - 49.6) < 0.1, "{e:?}");
        assert!(fit.support > 0.9, "{}", fit.support);
    }

    #[test]
    fn a_first_fit_on_the_outer_edge_moves_to_the_lip() {
        // A mask dilated by 3 px put the first fit on the wall's outer edge.
        assert_on_lip(fitted(24.0, 23.0));
    }

    #[test]
    fn a_first_fit_on_a_ring_inside_moves_out_to_the_lip() {
        // A mask eroded by 3 px put the first fit on the inner wall's shading.
        assert_on_lip(fitted(17.0, 17.0));
    }

    #[test]
    fn the_mask_bounds_how_far_the_lip_moves() {
        // A mask 10 px inside the lip is no prior for it, nor for the shading ring 7 px inside
        // it: nothing beats the first fit there.
        assert!(fitted(10.0, 10.0).is_none());
    }

    #[test]
    fn a_lip_already_on_its_pair_stays_there() {
        // The first fit a twentieth of a pixel large: whatever wins is the lip.
        let lip = fitted(20.05, 20.0).map_or(circle(20.05), |f| f.lip);
        assert!((lip.major / 2.0 - 20.0).abs() < 0.1, "{lip:?}");
    }
}
