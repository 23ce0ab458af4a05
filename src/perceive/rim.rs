//! The rim: a band around the refined opening mask (eq:rim_band), Canny edges inside it, arcs,
//! arc-supported ellipse hypotheses ranked by edge support, angular coverage, mask
//! consistency, fitting residual and spatial distribution, and the refit of the best inlier set.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{close, dilate, erode, open};

use super::ellipse::{Conic, Ellipse, fit_ellipse};
use crate::spec::PerceptionSpec;

/// The chosen rim ellipse with its score and what it was found from.
#[derive(Clone, Debug)]
pub struct Rim {
    /// The refitted ellipse.
    pub ellipse: Ellipse,
    /// Its score in [0, 1].
    pub score: f64,
    /// Edge points in the band.
    pub band_edges: Vec<(f64, f64)>,
    /// The arcs (indices into `band_edges`).
    pub arcs: Vec<Vec<usize>>,
    /// The inliers the final fit used.
    pub inliers: Vec<(f64, f64)>,
    /// k_b used, px.
    pub band_px: u8,
}

/// Binarizes a mask (nonzero > 127).
pub fn binary(mask: &GrayImage) -> GrayImage {
    GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([if mask.get_pixel(x, y).0[0] > 127 {
            255
        } else {
            0
        }])
    })
}

/// The refined opening mask M̂: close then open, removing holes and thin leaks.
pub fn refine_mask(mask: &GrayImage, radius: u8) -> GrayImage {
    let m = binary(mask);
    if radius == 0 {
        return m;
    }
    open(&close(&m, Norm::LInf, radius), Norm::LInf, radius)
}

/// Implements eq:rim_band: `B = dilate(M̂, k_b) − erode(M̂, k_b)`.
pub fn rim_band(refined: &GrayImage, k: u8) -> GrayImage {
    let d = dilate(refined, Norm::LInf, k);
    let e = erode(refined, Norm::LInf, k);
    GrayImage::from_fn(refined.width(), refined.height(), |x, y| {
        Luma([
            if d.get_pixel(x, y).0[0] > 0 && e.get_pixel(x, y).0[0] == 0 {
                255
            } else {
                0
            },
        ])
    })
}

fn mask_stats(mask: &GrayImage) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 0 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1;
        }
    }
    let n1 = n.max(1) as f64;
    (sx / n1, sy / n1, n)
}

/// Scores a hypothesis against the band's edges and the refined mask.
struct Scorer<'a> {
    edges: &'a GrayImage,
    mask: &'a GrayImage,
    mask_area: usize,
    points: &'a [(f64, f64)],
    s: &'a PerceptionSpec,
}

impl Scorer<'_> {
    fn near_edge(&self, x: f64, y: f64) -> bool {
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

    fn score(&self, e: &Ellipse, conic: &Conic, own: &[(f64, f64)]) -> f64 {
        let samples = 72;
        let support = (0..samples)
            .filter(|&k| {
                let (x, y) = e.point(std::f64::consts::TAU * f64::from(k) / f64::from(samples));
                self.near_edge(x, y)
            })
            .count() as f64
            / f64::from(samples);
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
        let coverage = covered.iter().filter(|c| **c).count() as f64 / bins as f64;
        let n = inliers.len().max(1) as f64;
        let distribution = if inliers.is_empty() {
            0.0
        } else {
            (1.0 - ((mx / n - e.u).hypot(my / n - e.v) / (e.minor / 2.0).max(1.0))).max(0.0)
        };
        let residual = own
            .iter()
            .map(|p| conic.sampson(p.0, p.1).min(10.0).powi(2))
            .sum::<f64>()
            / own.len().max(1) as f64;
        let residual = (-residual.sqrt() / self.s.inlier_px).exp();
        let mask = self.iou(e);
        let s = self.s;
        let total = s.w_support + s.w_coverage + s.w_mask + s.w_residual + s.w_distribution;
        (s.w_support * support
            + s.w_coverage * coverage
            + s.w_mask * mask
            + s.w_residual * residual
            + s.w_distribution * distribution)
            / total.max(1e-12)
    }

    /// IoU of the filled ellipse with the refined mask, on the pixels of their bounding box.
    fn iou(&self, e: &Ellipse) -> f64 {
        let r = e.major / 2.0 + 2.0;
        let (w, h) = (self.mask.width() as f64, self.mask.height() as f64);
        let (x0, x1) = (
            (e.u - r).max(0.0) as u32,
            (e.u + r).min(w - 1.0).max(0.0) as u32,
        );
        let (y0, y1) = (
            (e.v - r).max(0.0) as u32,
            (e.v + r).min(h - 1.0).max(0.0) as u32,
        );
        let (mut inter, mut union, mut boxed) = (0usize, 0usize, 0usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let inside = e.contains(f64::from(x), f64::from(y));
                let masked = self.mask.get_pixel(x, y).0[0] > 0;
                inter += usize::from(inside && masked);
                union += usize::from(inside || masked);
                boxed += usize::from(masked);
            }
        }
        // Mask pixels outside the box count against the union too.
        inter as f64 / (union + self.mask_area - boxed).max(1) as f64
    }
}

/// Moves each edge pixel to the sub-pixel maximum of the gradient magnitude along the gradient
/// (a parabola through three samples), on the image smoothed with σ = 1 px: the fit then sees
/// the edge's position, not which of the two pixels of a step Canny kept.
fn subpixel(gray: &GrayImage, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let smooth = imageproc::filter::gaussian_blur_f32(gray, 1.0);
    let gx = imageproc::gradients::horizontal_sobel(&smooth);
    let gy = imageproc::gradients::vertical_sobel(&smooth);
    let (w, h) = (gray.width() as i64, gray.height() as i64);
    let magnitude = |x: i64, y: i64| {
        let (x, y) = (x.clamp(0, w - 1) as u32, y.clamp(0, h - 1) as u32);
        f64::from(gx.get_pixel(x, y).0[0]).hypot(f64::from(gy.get_pixel(x, y).0[0]))
    };
    let bilinear = |x: f64, y: f64| {
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        (1.0 - fy) * ((1.0 - fx) * magnitude(x0, y0) + fx * magnitude(x0 + 1, y0))
            + fy * ((1.0 - fx) * magnitude(x0, y0 + 1) + fx * magnitude(x0 + 1, y0 + 1))
    };
    points
        .iter()
        .map(|&(x, y)| {
            let (px, py) = (x as u32, y as u32);
            let g = (
                f64::from(gx.get_pixel(px, py).0[0]),
                f64::from(gy.get_pixel(px, py).0[0]),
            );
            let norm = g.0.hypot(g.1);
            if norm < 1e-9 {
                return (x, y);
            }
            let n = (g.0 / norm, g.1 / norm);
            let (m0, minus, plus) = (
                magnitude(x as i64, y as i64),
                bilinear(x - n.0, y - n.1),
                bilinear(x + n.0, y + n.1),
            );
            let curvature = minus - 2.0 * m0 + plus;
            if curvature >= -1e-9 {
                return (x, y);
            }
            let delta = (0.5 * (minus - plus) / curvature).clamp(-0.5, 0.5);
            (x + delta * n.0, y + delta * n.1)
        })
        .collect()
}

/// Keeps, per direction about the mask centre, the outermost edge point: everything seen through
/// the aperture lies inside the lip's image, so edges inside it (the inner wall's shading, the
/// bottom's boundary) are not the rim. About one direction per pixel of circumference.
fn outermost(points: &[(f64, f64)], centre: (f64, f64), diameter: f64) -> Vec<(f64, f64)> {
    let bins = (std::f64::consts::PI * diameter).clamp(64.0, 1440.0) as usize;
    let mut best: Vec<Option<(f64, (f64, f64))>> = vec![None; bins];
    for &(x, y) in points {
        let (dx, dy) = (x - centre.0, y - centre.1);
        let t = dy.atan2(dx).rem_euclid(std::f64::consts::TAU);
        let bin = (t / std::f64::consts::TAU * bins as f64) as usize % bins;
        let r = dx.hypot(dy);
        if best[bin].is_none_or(|b| r > b.0) {
            best[bin] = Some((r, (x, y)));
        }
    }
    best.into_iter().flatten().map(|(_, p)| p).collect()
}

/// The outermost edges may be the rim's outer boundary (a dilated mask moves the band out to
/// it): when the ellipse shrunk by the wall's outer/inner ratio also has edges and fits the
/// mask better, the lip is that inner ellipse.
fn lip_inside(
    scorer: &Scorer<'_>,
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
    let samples = 72;
    let supported = (0..samples)
        .filter(|&k| {
            let (x, y) = inner.point(std::f64::consts::TAU * f64::from(k) / f64::from(samples));
            scorer.near_edge(x, y)
        })
        .count();
    if 2 * supported < samples as usize || scorer.iou(&inner) <= scorer.iou(&e) {
        return (e, score);
    }
    let conic = inner.conic();
    let near: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| conic.sampson(p.0, p.1) < scorer.s.inlier_px)
        .collect();
    match fit_ellipse(&near) {
        Some((refit, refit_conic)) => {
            let refit_score = scorer.score(&refit, &refit_conic, &near);
            (refit, refit_score)
        }
        None => (e, score),
    }
}

/// Finds the rim ellipse in `gray` with the opening mask `mask` (`outer_over_inner`: the wall's
/// outer/inner diameter ratio; 1 when unknown).
pub fn find_rim(
    gray: &GrayImage,
    mask: &GrayImage,
    s: &PerceptionSpec,
    outer_over_inner: f64,
) -> Option<Rim> {
    let refined = refine_mask(mask, s.mask_cleanup_px);
    let (cx, cy, area) = mask_stats(&refined);
    if area == 0 {
        return None;
    }
    let diameter = 2.0 * (area as f64 / std::f64::consts::PI).sqrt();
    let band_px = if s.band_px > 0 {
        s.band_px
    } else {
        (0.06 * diameter).round().clamp(3.0, 12.0) as u8
    };
    let band = rim_band(&refined, band_px);
    let canny = imageproc::edges::canny(gray, s.canny_low, s.canny_high.max(s.canny_low));
    let mut edges = GrayImage::new(gray.width(), gray.height());
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (x, y, p) in canny.enumerate_pixels() {
        if p.0[0] > 0 && band.get_pixel(x, y).0[0] > 0 {
            edges.put_pixel(x, y, Luma([255]));
            points.push((f64::from(x), f64::from(y)));
        }
    }
    let all_points = subpixel(gray, &points);
    let mut points = outermost(&all_points, (cx, cy), diameter);
    // Without edges (a blurred image) the band's mask boundary still carries the rim.
    if points.len() < 6 {
        let e = erode(&refined, Norm::LInf, 1);
        for (x, y, p) in refined.enumerate_pixels() {
            if p.0[0] > 0 && e.get_pixel(x, y).0[0] == 0 {
                edges.put_pixel(x, y, Luma([255]));
                points.push((f64::from(x), f64::from(y)));
            }
        }
    }
    // Arcs: band edge points grouped by angular sector about the mask centroid.
    let sectors = s.arc_sectors.max(1) as usize;
    let mut arcs: Vec<Vec<usize>> = vec![Vec::new(); sectors];
    for (i, p) in points.iter().enumerate() {
        let t = (p.1 - cy).atan2(p.0 - cx).rem_euclid(std::f64::consts::TAU);
        arcs[((t / std::f64::consts::TAU) * sectors as f64) as usize % sectors].push(i);
    }
    arcs.retain(|a| a.len() >= s.arc_min_points);
    if arcs.is_empty() {
        return None;
    }
    let scorer = Scorer {
        edges: &edges,
        mask: &refined,
        mask_area: area,
        points: &points,
        s,
    };
    // Hypotheses: all arcs, all but one, all but two (a specular blob or a mask leak spoils an
    // arc or two, rarely more).
    let n = arcs.len();
    let mut subsets: Vec<Vec<usize>> = vec![(0..n).collect()];
    for i in 0..n {
        subsets.push((0..n).filter(|&k| k != i).collect());
        for j in i + 1..n {
            if n > 4 {
                subsets.push((0..n).filter(|&k| k != i && k != j).collect());
            }
        }
    }
    let mut best: Option<(f64, Ellipse, Conic)> = None;
    for subset in subsets {
        let own: Vec<(f64, f64)> = subset
            .iter()
            .flat_map(|&a| arcs[a].iter().map(|&i| points[i]))
            .collect();
        let Some((e, conic)) = fit_ellipse(&own) else {
            continue;
        };
        if !(e.major.is_finite() && e.major < 4.0 * diameter && e.minor > 0.2 * diameter) {
            continue;
        }
        let score = scorer.score(&e, &conic, &own);
        if best.as_ref().is_none_or(|b| score > b.0) {
            best = Some((score, e, conic));
        }
    }
    let (score, e, conic) = best?;
    // Refit on every band edge point the best hypothesis explains.
    let inliers: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| conic.sampson(p.0, p.1) < s.inlier_px)
        .collect();
    let (ellipse, score) = match fit_ellipse(&inliers) {
        Some((refit, refit_conic)) => {
            let refit_score = scorer.score(&refit, &refit_conic, &inliers);
            if refit_score >= score {
                (refit, refit_score)
            } else {
                (e, score)
            }
        }
        None => (e, score),
    };
    let (ellipse, score) = lip_inside(&scorer, &all_points, ellipse, score, outer_over_inner);
    Some(Rim {
        ellipse,
        score,
        band_edges: points,
        arcs,
        inliers,
        band_px,
    })
}
