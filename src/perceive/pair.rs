//! The lip and the wall's outer edge fitted as one: two concentric coplanar circles of the
//! known outer/inner ratio, so in the image the outer edge is the lip's ellipse scaled by that
//! ratio about its centre. A dilated mask puts both in the rim band, and the ellipse through
//! the outermost edges then lies partly on one and partly on the other. Here the lip's scale is
//! chosen where the image has edges on both rings around most of the rim, and the lip is
//! refitted to its ring's edges.

use super::ellipse::{Ellipse, fit_ellipse};
use super::score::Scorer;

/// Angular bins about the ellipse.
const BINS: usize = 72;
/// An edge point this near a ring is on it, px.
const ON_RING_PX: f64 = 0.8;
/// The lip itself must have edges in this fraction of its visible bins.
const MIN_LIP_COVERAGE: f64 = 0.35;
/// How much more of both rings a scale must cover than the first fit's (a fraction of the
/// bins; below it a shading ring inside a clean lip could win).
const MARGIN: f64 = 0.2;
/// How far the opening mask (hence the first fit) may be off beyond the wall's width, px.
const MASK_ERROR_PX: f64 = 3.0;
/// Step of the scale search, px of the semi-major axis.
const STEP_PX: f64 = 0.25;

/// Where a point lies relative to an ellipse: its normalized radius (1 on the ellipse), its
/// distance from the centre, px, and its angular bin.
fn place(e: &Ellipse, p: (f64, f64)) -> (f64, f64, usize) {
    let (c, s) = (e.angle.cos(), e.angle.sin());
    let (dx, dy) = (p.0 - e.u, p.1 - e.v);
    let (x, y) = (
        (c * dx + s * dy) / (e.major / 2.0),
        (-s * dx + c * dy) / (e.minor / 2.0),
    );
    let rho = x.hypot(y);
    let t = y.atan2(x).rem_euclid(std::f64::consts::TAU);
    let bin = ((t / std::f64::consts::TAU) * BINS as f64) as usize % BINS;
    (rho, dx.hypot(dy), bin)
}

/// `e` scaled by `k` about its centre.
pub(super) fn scaled(e: &Ellipse, k: f64) -> Ellipse {
    Ellipse {
        major: e.major * k,
        minor: e.minor * k,
        ..*e
    }
}

/// The fraction of the visible bins of `e` scaled by `k` holding an edge point on it.
fn coverage(scorer: &Scorer<'_>, e: &Ellipse, placed: &[(f64, f64, usize)], k: f64) -> f64 {
    let mut covered = [false; BINS];
    for &(rho, distance, bin) in placed {
        if rho > 0.0 && ((rho - k) * distance / rho).abs() < ON_RING_PX {
            covered[bin] = true;
        }
    }
    let ring = scaled(e, k);
    let (mut visible, mut on) = (0usize, 0usize);
    for (bin, hit) in covered.iter().enumerate() {
        let (x, y) = ring.point(std::f64::consts::TAU * (bin as f64 + 0.5) / BINS as f64);
        if !scorer.is_hidden(x, y) {
            visible += 1;
            on += usize::from(*hit);
        }
    }
    on as f64 / visible.max(1) as f64
}

/// The lip of the ring pair nearest `e`, within the wall's width and [`MASK_ERROR_PX`] of its
/// size: the scale at which the lip's ring and the outer edge's (× `ratio`) both hold edges in
/// the most bins (the lip's in at least [`MIN_LIP_COVERAGE`]), refitted to the lip ring's edge
/// `points`, and whether it moved; `e` when no scale beats its own by [`MARGIN`].
pub(super) fn lip_of_pair(
    scorer: &Scorer<'_>,
    points: &[(f64, f64)],
    e: &Ellipse,
    ratio: f64,
) -> (Ellipse, bool) {
    // Where something hides part of the rim, its own edges can line up with either ring.
    let hidden = (0..BINS).any(|b| {
        let (x, y) = e.point(std::f64::consts::TAU * (b as f64 + 0.5) / BINS as f64);
        scorer.is_hidden(x, y)
    });
    if hidden {
        return (*e, false);
    }
    let placed: Vec<(f64, f64, usize)> = points.iter().map(|&p| place(e, p)).collect();
    let cov = |k: f64| coverage(scorer, e, &placed, k);
    let both = |k: f64| cov(k).min(cov(k * ratio));
    let a = e.major / 2.0;
    let reach = (ratio - 1.0) * a + MASK_ERROR_PX;
    let steps = (reach / STEP_PX).round() as i32;
    let Some((k, best)) = (-steps..=steps)
        .map(|i| 1.0 + f64::from(i) * STEP_PX / a)
        .filter(|&k| cov(k) >= MIN_LIP_COVERAGE)
        .map(|k| (k, both(k)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
    else {
        return (*e, false);
    };
    if best < both(1.0) + MARGIN {
        return (*e, false);
    }
    let on_lip: Vec<(f64, f64)> = points
        .iter()
        .zip(&placed)
        .filter(|(_, (rho, distance, _))| {
            *rho > 0.0 && ((rho - k) * distance / rho).abs() < ON_RING_PX
        })
        .map(|(&p, _)| p)
        .collect();
    let lip = scaled(e, k);
    let lip = match fit_ellipse(&on_lip) {
        Some((refit, _))
            if (refit.u - lip.u).hypot(refit.v - lip.v) < 2.0
                && (refit.major - lip.major).abs() < 3.0
                && (refit.minor - lip.minor).abs() < 3.0 =>
        {
            refit
        }
        _ => lip,
    };
    (lip, true)
}

#[cfg(test)]
mod tests {
    use image::GrayImage;

    use super::*;
    use crate::settings::PerceptionSettings;

    fn circle(radius: f64) -> Ellipse {
        Ellipse {
            u: 50.0,
            v: 50.0,
            major: 2.0 * radius,
            minor: 1.6 * radius,
            angle: 0.3,
        }
    }

    /// Edge points every 2° on the ellipses of `radii`.
    fn rings(radii: &[f64]) -> Vec<(f64, f64)> {
        radii
            .iter()
            .flat_map(|&r| {
                (0..180).map(move |k| circle(r).point(f64::from(k) * std::f64::consts::PI / 90.0))
            })
            .collect()
    }

    fn lip(points: &[(f64, f64)], from: f64) -> (Ellipse, bool) {
        let (edges, mask) = (GrayImage::new(100, 100), GrayImage::new(100, 100));
        let s = PerceptionSettings::default();
        let scorer = Scorer::plain(&edges, &mask, &s);
        lip_of_pair(&scorer, points, &circle(from), 1.2)
    }

    #[test]
    fn a_fit_on_the_outer_edge_moves_to_the_lip_and_a_fit_on_the_lip_stays() {
        let points = rings(&[20.0, 24.0]);
        let (moved, was_moved) = lip(&points, 24.0);
        assert!(was_moved);
        assert!((moved.major - 40.0).abs() < 0.2, "{moved:?}");
        assert!((moved.minor - 32.0).abs() < 0.2, "{moved:?}");
        assert_eq!(lip(&points, 20.0), (circle(20.0), false));
        // Partly on each ring (the ellipse through a dilated mask's outermost edges).
        let (between, _) = lip(&points, 22.5);
        assert!((between.major - 40.0).abs() < 0.2, "{between:?}");
        // Without an outer edge in the image, nothing pairs.
        assert_eq!(lip(&rings(&[24.0]), 24.0), (circle(24.0), false));
    }
}
