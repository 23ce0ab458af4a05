//! The score of a rim ellipse hypothesis: edge support, angular coverage, mask consistency,
//! fitting residual and spatial distribution, each weighted by a setting; with the occlusion
//! cue, only over directions where the image can show the rim.

use image::GrayImage;

use super::ellipse::{Conic, Ellipse};
use crate::settings::PerceptionSettings;

/// Scores a hypothesis against the band's edges and the refined mask.
pub(super) struct Scorer<'a> {
    pub(super) edges: &'a GrayImage,
    pub(super) mask: &'a GrayImage,
    pub(super) mask_area: usize,
    pub(super) points: &'a [(f64, f64)],
    /// Pixels outside the body mask (occlusion-aware scoring): the image cannot show the rim
    /// there, so they count neither for nor against a hypothesis.
    pub(super) hidden: Option<&'a GrayImage>,
    /// Where the crop the scorer sees lies in the image.
    pub(super) frame: Frame,
    pub(super) s: &'a PerceptionSettings,
}

/// A crop of the image: its origin in the image and the image's size.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    /// The crop: columns `x0..x1`, rows `y0..y1`.
    pub(super) x0: u32,
    pub(super) y0: u32,
    pub(super) x1: u32,
    pub(super) y1: u32,
    /// The image's size.
    pub(super) width: u32,
    pub(super) height: u32,
}

impl Frame {
    /// The crop of `images` around the nonzero pixels of `roi` with a `margin`, or `None` when
    /// `roi` is empty.
    pub(super) fn around(roi: &GrayImage, margin: u32) -> Option<Self> {
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
        for (x, y, p) in roi.enumerate_pixels() {
            if p.0[0] > 127 {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        (x0 <= x1).then(|| Self {
            x0: x0.saturating_sub(margin),
            y0: y0.saturating_sub(margin),
            x1: (x1 + margin + 1).min(roi.width()),
            y1: (y1 + margin + 1).min(roi.height()),
            width: roi.width(),
            height: roi.height(),
        })
    }

    pub(super) fn crop<P: image::Pixel + 'static>(
        &self,
        image: &image::ImageBuffer<P, Vec<P::Subpixel>>,
    ) -> image::ImageBuffer<P, Vec<P::Subpixel>> {
        let (w, h) = (self.x1 - self.x0, self.y1 - self.y0);
        image::imageops::crop_imm(image, self.x0, self.y0, w, h).to_image()
    }
}

/// The terms of a hypothesis's score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Parts {
    /// The fraction of the ellipse the image shows: not outside the body, or outside it where
    /// the opening mask reaches it and an edge lies on it (the body mask missed the end face
    /// there; an occluder hides the opening as well as the rim).
    pub(super) visible: f64,
    /// The fraction of its visible samples next to a band edge.
    pub(super) support: f64,
    /// The fraction of its visible 10° sectors holding an inlier.
    pub(super) coverage: f64,
    /// Its IoU with the refined opening mask.
    pub(super) mask_iou: f64,
    /// RMS Sampson distance of the points it was fitted to, px.
    pub(super) residual_px: f64,
    /// 1 − the inliers' centroid offset from its centre over its minor semi-axis.
    pub(super) distribution: f64,
}

impl Parts {
    /// The score: the weighted mean of the terms, the residual as exp(−r / inlier_px).
    pub(super) fn weighted(&self, s: &PerceptionSettings) -> f64 {
        let residual = (-self.residual_px / s.inlier_px).exp();
        let total = s.w_support + s.w_coverage + s.w_mask + s.w_residual + s.w_distribution;
        (s.w_support * self.support
            + s.w_coverage * self.coverage
            + s.w_mask * self.mask_iou
            + s.w_residual * residual
            + s.w_distribution * self.distribution)
            / total.max(1e-12)
    }
}

/// Fewer known ellipse samples than this fraction: the hypothesis is scored as unsupported.
pub(super) const MIN_KNOWN: f64 = 1.0 / 3.0;

#[cfg(test)]
impl<'a> Scorer<'a> {
    /// A scorer of the whole image `mask` covers, nothing hidden, no band points (for tests).
    pub(super) fn plain(
        edges: &'a GrayImage,
        mask: &'a GrayImage,
        s: &'a PerceptionSettings,
    ) -> Self {
        let (width, height) = mask.dimensions();
        Self {
            edges,
            mask,
            mask_area: 1,
            points: &[],
            hidden: None,
            frame: Frame {
                x0: 0,
                y0: 0,
                x1: width,
                y1: height,
                width,
                height,
            },
            s,
        }
    }
}

impl Scorer<'_> {
    /// Whether crop pixel `(x, y)` is outside the body (the crop holds the whole body).
    pub(super) fn is_hidden(&self, x: f64, y: f64) -> bool {
        self.hidden.is_some_and(|h| {
            let (px, py) = (x.round(), y.round());
            let inside =
                px >= 0.0 && py >= 0.0 && px < f64::from(h.width()) && py < f64::from(h.height());
            !inside || h.get_pixel(px as u32, py as u32).0[0] > 0
        })
    }

    /// Whether crop pixel `(x, y)` is inside the refined opening mask.
    pub(super) fn in_mask(&self, x: f64, y: f64) -> bool {
        let (px, py) = (x.round(), y.round());
        px >= 0.0
            && py >= 0.0
            && px < f64::from(self.mask.width())
            && py < f64::from(self.mask.height())
            && self.mask.get_pixel(px as u32, py as u32).0[0] > 0
    }

    /// Whether the refined opening mask holds crop pixel `(x, y)` or one of its 8 neighbours.
    fn touches_mask(&self, x: f64, y: f64) -> bool {
        (-1..=1).any(|dy| (-1..=1).any(|dx| self.in_mask(x + f64::from(dx), y + f64::from(dy))))
    }

    pub(super) fn near_edge(&self, x: f64, y: f64) -> bool {
        let (w, h) = (self.edges.width() as i64, self.edges.height() as i64);
        let (cx, cy) = (x.round() as i64, y.round() as i64);
        let r = self.s.inlier_px.ceil() as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                let (px, py) = (cx + dx, cy + dy);
                if px >= 0
                    && py >= 0
                    && px < w
                    && py < h
                    && self.edges.get_pixel(px as u32, py as u32).0[0] > 0
                {
                    return true;
                }
            }
        }
        false
    }

    pub(super) fn score(&self, e: &Ellipse, conic: &Conic, own: &[(f64, f64)]) -> f64 {
        self.parts(e, conic, own)
            .map_or(0.0, |p| p.weighted(self.s))
    }

    /// The score's terms, `None` when too little of the ellipse can be seen.
    pub(super) fn parts(&self, e: &Ellipse, conic: &Conic, own: &[(f64, f64)]) -> Option<Parts> {
        let samples = 72;
        let mut known: Vec<(f64, f64)> = Vec::with_capacity(samples as usize);
        let mut hidden: Vec<(f64, f64)> = Vec::new();
        for k in 0..samples {
            let (x, y) = e.point(std::f64::consts::TAU * f64::from(k) / f64::from(samples));
            if self.is_hidden(x, y) {
                hidden.push((x, y));
            } else {
                known.push((x, y));
            }
        }
        let known_fraction = known.len() as f64 / f64::from(samples);
        let traced = hidden
            .iter()
            .filter(|&&(x, y)| self.touches_mask(x, y) && self.near_edge(x, y))
            .count();
        if known_fraction < MIN_KNOWN {
            return None;
        }
        let support = known.iter().filter(|&&(x, y)| self.near_edge(x, y)).count() as f64
            / known.len() as f64;
        let inliers: Vec<&(f64, f64)> = self
            .points
            .iter()
            .filter(|p| conic.sampson(p.0, p.1) < self.s.inlier_px)
            .collect();
        let bins = 36usize;
        let mut covered = vec![false; bins];
        let (mut mx, mut my) = (0.0, 0.0);
        for p in &inliers {
            let t = e.parameter(p.0, p.1).rem_euclid(std::f64::consts::TAU);
            covered[((t / std::f64::consts::TAU) * bins as f64) as usize % bins] = true;
            mx += p.0;
            my += p.1;
        }
        // Coverage of the bins the image can show.
        let visible = (0..bins)
            .filter(|&b| {
                let (x, y) = e.point(std::f64::consts::TAU * (b as f64 + 0.5) / bins as f64);
                !self.is_hidden(x, y)
            })
            .count()
            .max(1);
        let coverage = (covered.iter().filter(|c| **c).count() as f64 / visible as f64).min(1.0);
        let n = inliers.len().max(1) as f64;
        let distribution = if inliers.is_empty() {
            0.0
        } else {
            (1.0 - ((mx / n - e.u).hypot(my / n - e.v) / (e.minor / 2.0).max(1.0))).max(0.0)
        };
        let residual_px = (own
            .iter()
            .map(|p| conic.sampson(p.0, p.1).min(10.0).powi(2))
            .sum::<f64>()
            / own.len().max(1) as f64)
            .sqrt();
        Some(Parts {
            visible: (known.len() + traced) as f64 / f64::from(samples),
            support,
            coverage,
            mask_iou: self.iou(e),
            residual_px,
            distribution,
        })
    }

    /// IoU of the filled ellipse with the refined mask, on the pixels of their bounding box.
    pub(super) fn iou(&self, e: &Ellipse) -> f64 {
        let r = e.major / 2.0 + 2.0;
        // The box, clamped to the image (not the crop: outside it the mask is empty).
        let f = self.frame;
        let (left, top) = (-f64::from(f.x0), -f64::from(f.y0));
        let (right, bottom) = (
            f64::from(f.width - f.x0) - 1.0,
            f64::from(f.height - f.y0) - 1.0,
        );
        let (x0, x1) = (
            (e.u - r).max(left).floor() as i64,
            (e.u + r).min(right).max(left).floor() as i64,
        );
        let (y0, y1) = (
            (e.v - r).max(top).floor() as i64,
            (e.v + r).min(bottom).max(top).floor() as i64,
        );
        let (w, h) = (i64::from(self.mask.width()), i64::from(self.mask.height()));
        let (mut inter, mut union, mut boxed) = (0usize, 0usize, 0usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if self.is_hidden(x as f64, y as f64) {
                    continue;
                }
                let inside = e.contains(x as f64, y as f64);
                let masked = (0..w).contains(&x)
                    && (0..h).contains(&y)
                    && self.mask.get_pixel(x as u32, y as u32).0[0] > 0;
                inter += usize::from(inside && masked);
                union += usize::from(inside || masked);
                boxed += usize::from(masked);
            }
        }
        // Mask pixels outside the box count against the union too.
        inter as f64 / (union + self.mask_area - boxed).max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use image::{GrayImage, Luma};

    use super::*;

    /// A disc of radius 20 px at (40, 40): its mask, its rim's edge pixels, and what lies
    /// outside the body — everything right of x = 45.
    fn disc() -> (GrayImage, GrayImage, GrayImage) {
        let r = |x: u32, y: u32| (f64::from(x) - 40.0).hypot(f64::from(y) - 40.0);
        let mask = GrayImage::from_fn(80, 80, |x, y| Luma([if r(x, y) <= 20.0 { 255 } else { 0 }]));
        let edges = GrayImage::from_fn(80, 80, |x, y| {
            Luma([if (r(x, y) - 20.0).abs() < 0.8 { 255 } else { 0 }])
        });
        let hidden = GrayImage::from_fn(80, 80, |x, _| Luma([if x > 45 { 255 } else { 0 }]));
        (mask, edges, hidden)
    }

    #[test]
    fn a_rim_outside_the_body_mask_is_seen_where_the_opening_and_an_edge_reach_it() {
        let s = PerceptionSettings::default();
        let (mask, edges, hidden) = disc();
        let e = Ellipse {
            u: 40.0,
            v: 40.0,
            major: 40.0,
            minor: 40.0,
            angle: 0.0,
        };
        let visible = |mask: &GrayImage, edges: &GrayImage| {
            let scorer = Scorer {
                hidden: Some(&hidden),
                ..Scorer::plain(edges, mask, &s)
            };
            scorer.parts(&e, &e.conic(), &[]).expect("parts").visible
        };
        // The body mask missed the end face: the opening and the rim's edges are all there.
        assert!(visible(&mask, &edges) > 0.99);
        // An occluder: the opening mask ends where the body does, the rim is hidden.
        let occluded = GrayImage::from_fn(80, 80, |x, y| {
            Luma([if x > 45 { 0 } else { mask.get_pixel(x, y).0[0] }])
        });
        let hidden_part = visible(&occluded, &edges);
        assert!((0.5..0.75).contains(&hidden_part), "{hidden_part}");
        // No edge on the rim: the body mask is all there is to go by.
        let blank = GrayImage::new(80, 80);
        assert!((visible(&mask, &blank) - hidden_part).abs() < 0.03);
    }
}
