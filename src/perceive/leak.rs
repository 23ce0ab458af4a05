//! A leak in the opening mask, cut off before the rim band is built. A learned segmenter's
//! opening mask often spills over the rim in one place; the band around it then leaves the lip
//! there and holds the end face, the outer edge or the background. The mask's outline is an
//! ellipse except along the leak, so a robust fit of the outline (RANSAC: the leak is an
//! outlier arc) finds the ellipse, and the mask is kept only within a pixel of it.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use imageproc::morphology::erode;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::ellipse::{Ellipse, fit_ellipse};

/// Samples of the outline's RANSAC (seeded: the same mask gives the same outline).
const SAMPLES: usize = 200;
/// An outline pixel this near a sampled ellipse supports it, px.
const INLIER_PX: f64 = 1.2;
/// An outline pixel this far from the consensus ellipse strays from it, px.
const STRAY_PX: f64 = 1.5;
/// The mask leaks when more of its visible outline than this strays.
pub const LEAK_OUTLINE_FRACTION: f64 = 0.02;

/// The boundary pixels of `mask` not next to a `hidden` pixel (an occluder's boundary is not
/// the opening's).
fn outline(mask: &GrayImage, hidden: Option<&GrayImage>) -> Vec<(f64, f64)> {
    let inner = erode(mask, Norm::LInf, 1);
    let near_hidden = |x: u32, y: u32| {
        hidden.is_some_and(|h| {
            (x.saturating_sub(1)..=(x + 1).min(h.width() - 1)).any(|hx| {
                (y.saturating_sub(1)..=(y + 1).min(h.height() - 1))
                    .any(|hy| h.get_pixel(hx, hy).0[0] > 0)
            })
        })
    };
    mask.enumerate_pixels()
        .filter(|&(x, y, p)| p.0[0] > 0 && inner.get_pixel(x, y).0[0] == 0 && !near_hidden(x, y))
        .map(|(x, y, _)| (f64::from(x), f64::from(y)))
        .collect()
}

/// The outline's ellipse, robust to a leak: RANSAC over six outline pixels at a time, the
/// largest consensus refitted; with the fraction of the outline that strays from it.
pub fn robust_outline(mask: &GrayImage, hidden: Option<&GrayImage>) -> Option<(Ellipse, f64)> {
    let points = outline(mask, hidden);
    if points.len() < 12 {
        return None;
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed);
    let mut best: Option<Vec<(f64, f64)>> = None;
    for _ in 0..SAMPLES {
        let sample: Vec<(f64, f64)> = (0..6)
            .map(|_| points[rng.random_range(0..points.len())])
            .collect();
        let Some((_, conic)) = fit_ellipse(&sample) else {
            continue;
        };
        let inliers: Vec<(f64, f64)> = points
            .iter()
            .copied()
            .filter(|p| conic.sampson(p.0, p.1) < INLIER_PX)
            .collect();
        if best.as_ref().is_none_or(|b| inliers.len() > b.len()) {
            best = Some(inliers);
        }
    }
    let (e, conic) = fit_ellipse(&best?)?;
    let strays = points
        .iter()
        .filter(|p| conic.sampson(p.0, p.1) > STRAY_PX)
        .count();
    Some((e, strays as f64 / points.len() as f64))
}

/// `e` with both semi-axes grown by `by` px.
pub(super) fn grown(e: &Ellipse, by: f64) -> Ellipse {
    Ellipse {
        major: e.major + 2.0 * by,
        minor: e.minor + 2.0 * by,
        ..*e
    }
}

/// `mask` with its leak cut off: when more than [`LEAK_OUTLINE_FRACTION`] of its visible
/// outline strays from the outline's robust ellipse, the mask within a pixel of that ellipse
/// (its pixels inside the ellipse grown by 1 px, and the visible pixels inside it shrunk by
/// 1 px); `None` when it does not leak.
pub fn cut_leak(mask: &GrayImage, hidden: Option<&GrayImage>) -> Option<GrayImage> {
    let (e, strays) = robust_outline(mask, hidden)?;
    if strays <= LEAK_OUTLINE_FRACTION || e.minor < 4.0 {
        return None;
    }
    let (outer, inner) = (grown(&e, 1.0), grown(&e, -1.0));
    Some(GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        let (px, py) = (f64::from(x), f64::from(y));
        let visible = hidden.is_none_or(|h| h.get_pixel(x, y).0[0] == 0);
        let kept = mask.get_pixel(x, y).0[0] > 0 && outer.contains(px, py);
        Luma([if kept || (visible && inner.contains(px, py)) {
            255
        } else {
            0
        }])
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A disk of radius 20 px at (40, 40), with a leak: a disk of radius `leak` on its rim.
    fn leaking(leak: f64) -> GrayImage {
        GrayImage::from_fn(80, 80, |x, y| {
            let (px, py) = (f64::from(x), f64::from(y));
            let inside = (px - 40.0).hypot(py - 40.0) <= 20.0;
            let leaked = (px - 60.0).hypot(py - 40.0) <= leak;
            Luma([if inside || leaked { 255 } else { 0 }])
        })
    }

    #[test]
    fn a_leak_is_cut_off_and_a_clean_mask_is_left_alone() {
        assert!(cut_leak(&leaking(0.0), None).is_none());
        let cut = cut_leak(&leaking(8.0), None).expect("the leak is found");
        // The leak's far side is gone, the disk is kept.
        assert_eq!(cut.get_pixel(66, 40).0[0], 0);
        assert_eq!(cut.get_pixel(40, 40).0[0], 255);
        assert_eq!(cut.get_pixel(58, 40).0[0], 255);
        let (e, _) = robust_outline(&leaking(8.0), None).expect("an outline");
        assert!(
            (e.u - 40.0).abs() < 0.5 && (e.v - 40.0).abs() < 0.5,
            "{e:?}"
        );
        assert!(
            (e.major - 40.0).abs() < 1.5 && (e.minor - 40.0).abs() < 1.5,
            "{e:?}"
        );
    }

    #[test]
    fn an_outline_along_the_hidden_part_is_not_the_openings() {
        // The disk's right half is hidden: the leak there is no evidence of anything.
        let hidden = GrayImage::from_fn(80, 80, |x, _| Luma([if x >= 52 { 255 } else { 0 }]));
        assert!(cut_leak(&leaking(8.0), Some(&hidden)).is_none());
    }
}
