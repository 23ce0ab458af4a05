//! The rim: a band around the refined opening mask (eq:rim_band), Canny edges inside it, arcs,
//! arc-supported ellipse hypotheses ranked by edge support, angular coverage, mask
//! consistency, fitting residual and spatial distribution, and the refit of the best inlier set.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{close, dilate, erode, open};

use super::ellipse::{Conic, Ellipse, fit_ellipse};
use crate::settings::PerceptionSettings;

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

/// The mask with its holes filled: background regions that do not reach the image border.
/// An opening's or a tube's image has none, so a hole is a segmenter's miss.
pub fn fill_holes(mask: &GrayImage) -> GrayImage {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let set = |i: usize| mask.as_raw()[i] > 0;
    // Flood the background from the border (4-connected); what it does not reach is a hole.
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w)
        .flat_map(|x| [x, (h - 1) * w + x])
        .chain((0..h).flat_map(|y| [y * w, y * w + w - 1]))
        .filter(|&i| !set(i))
        .collect();
    while let Some(i) = stack.pop() {
        if outside[i] {
            continue;
        }
        outside[i] = true;
        let (x, y) = (i % w, i / w);
        let neighbours = [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ];
        stack.extend(
            neighbours
                .into_iter()
                .flatten()
                .filter(|&n| !outside[n] && !set(n)),
        );
    }
    GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([if outside[y as usize * w + x as usize] {
            0
        } else {
            255
        }])
    })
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
    /// Pixels outside the body mask (occlusion-aware scoring): the image cannot show the rim
    /// there, so they count neither for nor against a hypothesis.
    hidden: Option<&'a GrayImage>,
    /// Where the crop the scorer sees lies in the image.
    frame: Frame,
    s: &'a PerceptionSettings,
}

/// A crop of the image: its origin in the image and the image's size.
#[derive(Clone, Copy, Debug)]
struct Frame {
    /// The crop: columns `x0..x1`, rows `y0..y1`.
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
    /// The image's size.
    width: u32,
    height: u32,
}

impl Frame {
    /// The crop of `images` around the nonzero pixels of `roi` with a `margin`, or `None` when
    /// `roi` is empty.
    fn around(roi: &GrayImage, margin: u32) -> Option<Self> {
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

    fn crop(&self, image: &GrayImage) -> GrayImage {
        let (w, h) = (self.x1 - self.x0, self.y1 - self.y0);
        image::imageops::crop_imm(image, self.x0, self.y0, w, h).to_image()
    }
}

/// Fewer known ellipse samples than this fraction: the hypothesis is scored as unsupported.
const MIN_KNOWN: f64 = 1.0 / 3.0;

impl Scorer<'_> {
    /// Whether crop pixel `(x, y)` is outside the body (the crop holds the whole body).
    fn is_hidden(&self, x: f64, y: f64) -> bool {
        self.hidden.is_some_and(|h| {
            let (px, py) = (x.round(), y.round());
            let inside =
                px >= 0.0 && py >= 0.0 && px < f64::from(h.width()) && py < f64::from(h.height());
            !inside || h.get_pixel(px as u32, py as u32).0[0] > 0
        })
    }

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
        let known: Vec<(f64, f64)> = (0..samples)
            .map(|k| e.point(std::f64::consts::TAU * f64::from(k) / f64::from(samples)))
            .filter(|&(x, y)| !self.is_hidden(x, y))
            .collect();
        let known_fraction = known.len() as f64 / f64::from(samples);
        if known_fraction < MIN_KNOWN {
            return 0.0;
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
/// Directions that contain a point of `hidden` (and their neighbours) give nothing.
fn outermost(
    points: &[(f64, f64)],
    centre: (f64, f64),
    diameter: f64,
    hidden: &[(f64, f64)],
) -> Vec<(f64, f64)> {
    let bins = (std::f64::consts::PI * diameter).clamp(64.0, 1440.0) as usize;
    let bin_of = |(x, y): (f64, f64)| {
        let t = (y - centre.1)
            .atan2(x - centre.0)
            .rem_euclid(std::f64::consts::TAU);
        (t / std::f64::consts::TAU * bins as f64) as usize % bins
    };
    let mut blocked = vec![false; bins];
    for &p in hidden {
        let b = bin_of(p);
        for k in [bins - 1, 0, 1] {
            blocked[(b + k) % bins] = true;
        }
    }
    let mut best: Vec<Option<(f64, (f64, f64))>> = vec![None; bins];
    for &(x, y) in points {
        let bin = bin_of((x, y));
        let r = (x - centre.0).hypot(y - centre.1);
        if !blocked[bin] && best[bin].is_none_or(|b| r > b.0) {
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

/// Context kept around the tube's masks, px: the band (≤ 12 px), the mask cleanup, and the
/// smoothing of the edge detector.
const CROP_MARGIN_PX: u32 = 24;

/// Finds the rim ellipse in `gray` with the opening mask `mask` and the body mask `body`
/// (`outer_over_inner`: the wall's outer/inner diameter ratio; 1 when unknown). Works on the
/// crop around the tube.
pub fn find_rim(
    gray: &GrayImage,
    mask: &GrayImage,
    body: &GrayImage,
    s: &PerceptionSettings,
    outer_over_inner: f64,
) -> Option<Rim> {
    let union = GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([mask.get_pixel(x, y).0[0].max(body.get_pixel(x, y).0[0])])
    });
    let frame = Frame::around(&union, CROP_MARGIN_PX)?;
    let mut rim = find_rim_in(
        &frame.crop(gray),
        &frame.crop(mask),
        &frame.crop(body),
        frame,
        s,
        outer_over_inner,
    )?;
    let (dx, dy) = (f64::from(frame.x0), f64::from(frame.y0));
    rim.ellipse.u += dx;
    rim.ellipse.v += dy;
    for p in rim.band_edges.iter_mut().chain(rim.inliers.iter_mut()) {
        *p = (p.0 + dx, p.1 + dy);
    }
    Some(rim)
}

fn find_rim_in(
    gray: &GrayImage,
    mask: &GrayImage,
    body: &GrayImage,
    frame: Frame,
    s: &PerceptionSettings,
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
    let mut all_points = subpixel(gray, &points);
    // Occlusion-aware: edges next to pixels outside the body are an occluder's (or a leak's),
    // and a direction in which the opening mask itself ends at such pixels has its rim hidden.
    let hidden = s.occlusion_aware.then(|| {
        let b = fill_holes(&refine_mask(body, s.mask_cleanup_px));
        GrayImage::from_fn(b.width(), b.height(), |x, y| {
            Luma([255 - b.get_pixel(x, y).0[0]])
        })
    });
    let mut skip = Vec::new();
    if let Some(hidden) = &hidden {
        all_points.retain(|&(x, y)| hidden.get_pixel(x as u32, y as u32).0[0] == 0);
        let touching = dilate(hidden, Norm::LInf, 1);
        let filled = fill_holes(&refined);
        let inner = erode(&filled, Norm::LInf, 1);
        let cut: Vec<(f64, f64)> = filled
            .enumerate_pixels()
            .filter(|&(x, y, p)| {
                p.0[0] > 0 && inner.get_pixel(x, y).0[0] == 0 && touching.get_pixel(x, y).0[0] > 0
            })
            .map(|(x, y, _)| (f64::from(x), f64::from(y)))
            .collect();
        skip = cut;
    }
    let mut points = outermost(&all_points, (cx, cy), diameter, &skip);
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
        hidden: hidden.as_ref(),
        frame,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(size: u32, hole: bool) -> GrayImage {
        GrayImage::from_fn(size, size, |x, y| {
            let r = (f64::from(x) - 20.0).hypot(f64::from(y) - 20.0);
            Luma([if r < 12.0 && (!hole || r > 4.0) {
                255
            } else {
                0
            }])
        })
    }

    #[test]
    fn holes_are_filled_and_the_outside_is_kept() {
        let filled = fill_holes(&ring(40, true));
        assert_eq!(filled, fill_holes(&ring(40, false)));
        assert_eq!(filled, binary(&ring(40, false)));
        assert_eq!(filled.get_pixel(0, 0).0[0], 0);
        assert_eq!(filled.get_pixel(20, 20).0[0], 255);
    }

    #[test]
    fn a_hidden_direction_gives_no_outermost_point() {
        let points = [(10.0, 0.0), (5.0, 0.0), (0.0, 10.0), (0.0, 4.0)];
        let all = outermost(&points, (0.0, 0.0), 20.0, &[]);
        assert_eq!(all.len(), 2);
        assert!(all.contains(&(10.0, 0.0)) && all.contains(&(0.0, 10.0)));
        let hidden = outermost(&points, (0.0, 0.0), 20.0, &[(8.0, 0.0)]);
        assert_eq!(hidden, vec![(0.0, 10.0)]);
    }
}
