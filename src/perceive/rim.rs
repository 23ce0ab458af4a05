//! The rim: a band around the refined opening mask (eq:rim_band), Canny edges inside it, arcs,
//! arc-supported ellipse hypotheses ranked by edge support, angular coverage, mask
//! consistency, fitting residual and spatial distribution, and the refit of the best inlier set.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{dilate, erode};

use super::edges::{Luminance, subpixel, to_gray, unbend};
use super::ellipse::{Conic, Ellipse, fit_ellipse};
use super::evidence::Evidence;
use super::leak::cut_leak;
use super::lip::lip_of;
use super::mask::{fill_holes, mask_stats, refine_mask, rim_band};
use super::pair::lip_of_pair;
use super::rings::lip_of_rings;
use super::score::{Frame, Scorer};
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
    /// Fewer than [`MIN_RIM_EDGES`] edge points were found in the band (a blurred image), and
    /// the opening mask's boundary stood in for the rim's edges.
    pub from_mask_boundary: bool,
    /// What the ellipse rests on.
    pub evidence: Evidence,
}

/// Edge points the rim needs before the mask boundary stands in for them.
pub const MIN_RIM_EDGES: usize = 6;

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

/// Context kept around the tube's masks, px: the band (≤ 12 px), the mask cleanup, and the
/// smoothing of the edge detector.
const CROP_MARGIN_PX: u32 = 24;

/// Finds the rim ellipse in the linear intensity `image` with the opening mask `mask` and the
/// body mask `body`
/// (`outer_over_inner`: the wall's outer/inner diameter ratio; 1 when unknown). Works on the
/// crop around the tube.
pub fn find_rim(
    image: &Luminance,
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
        &frame.crop(image),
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
    image: &Luminance,
    mask: &GrayImage,
    body: &GrayImage,
    frame: Frame,
    s: &PerceptionSettings,
    outer_over_inner: f64,
) -> Option<Rim> {
    // An opening seen through its aperture is one filled region: holes in its mask are the
    // segmenter's, and their boundaries would put the bottom's edges in the band.
    let observed = fill_holes(&refine_mask(mask, s.mask_cleanup_px));
    // Occlusion-aware: edges next to pixels outside the body are an occluder's (or a leak's),
    // and a direction in which the opening mask itself ends at such pixels has its rim hidden.
    let hidden = s.occlusion_aware.then(|| {
        let b = fill_holes(&refine_mask(body, s.mask_cleanup_px));
        GrayImage::from_fn(b.width(), b.height(), |x, y| {
            Luma([255 - b.get_pixel(x, y).0[0]])
        })
    });
    // A leak: the search follows the mask's own ellipse where the mask strays from it.
    let cut = s
        .cut_leaks
        .then(|| cut_leak(&observed, hidden.as_ref()))
        .flatten();
    let refined = cut.as_ref().unwrap_or(&observed);
    let (cx, cy, area) = mask_stats(refined);
    if area == 0 {
        return None;
    }
    let diameter = 2.0 * (area as f64 / std::f64::consts::PI).sqrt();
    let band_px = if s.band_px > 0 {
        s.band_px
    } else {
        (0.06 * diameter).round().clamp(3.0, 12.0) as u8
    };
    let band = rim_band(refined, band_px);
    let gray = to_gray(image);
    let canny = imageproc::edges::canny(&gray, s.canny_low, s.canny_high.max(s.canny_low));
    let mut edges = GrayImage::new(gray.width(), gray.height());
    let mut points: Vec<(f64, f64)> = Vec::new();
    for (x, y, p) in canny.enumerate_pixels() {
        if p.0[0] > 0 && band.get_pixel(x, y).0[0] > 0 {
            edges.put_pixel(x, y, Luma([255]));
            points.push((f64::from(x), f64::from(y)));
        }
    }
    let (mut all_points, width2_px2) = if s.edge_refinements {
        let located = subpixel(image, &points);
        (located.points, located.width2_px2)
    } else {
        (points, 0.0)
    };
    let mut skip = Vec::new();
    if let Some(hidden) = &hidden {
        all_points.retain(|&(x, y)| hidden.get_pixel(x as u32, y as u32).0[0] == 0);
        let touching = dilate(hidden, Norm::LInf, 1);
        let filled = fill_holes(refined);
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
    let mut points = if s.edge_refinements {
        outermost(&all_points, (cx, cy), diameter, &skip)
    } else {
        all_points.clone()
    };
    // Without edges (a blurred image) the band's mask boundary still carries the rim.
    let from_mask_boundary = points.len() < MIN_RIM_EDGES;
    if from_mask_boundary {
        let e = erode(refined, Norm::LInf, 1);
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
        mask: refined,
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
    let mut moved_to_pair = false;
    let (ellipse, score) = if s.edge_refinements {
        let (e, score) = lip_of(
            &scorer,
            image,
            &all_points,
            ellipse,
            score,
            outer_over_inner,
        );
        let e = if from_mask_boundary {
            e
        } else {
            // Seen head-on, the bottom's and the inner wall's rings are concentric with the lip
            // too, and the pair is ambiguous.
            let e = if s.paired_rim && outer_over_inner > 1.0 && e.ratio() < s.near_frontal_ratio {
                let located = crop_edges(&scorer, image, &canny);
                let (lip, moved) = lip_of_pair(&scorer, &located, &e, outer_over_inner);
                moved_to_pair = moved;
                lip
            } else {
                e
            };
            let e = if s.fit_end_face && outer_over_inner > 1.0 {
                let located = crop_edges(&scorer, image, &canny);
                lip_of_rings(&scorer, image, &located, &e, outer_over_inner).map_or(e, |r| r.lip)
            } else {
                e
            };
            unbend(&e, width2_px2)
        };
        (e, score)
    } else {
        (ellipse, score)
    };
    let on_ellipse: Vec<(f64, f64)> = {
        let conic = ellipse.conic();
        all_points
            .iter()
            .copied()
            .filter(|p| conic.sampson(p.0, p.1) < s.inlier_px)
            .collect()
    };
    // The evidence is against the mask as the segmenter gave it, leak and all.
    let observed_scorer = Scorer {
        mask: &observed,
        mask_area: mask_stats(&observed).2,
        ..scorer
    };
    let evidence = Evidence {
        moved_to_pair,
        ..Evidence::gather(
            &observed_scorer,
            image,
            &ellipse,
            &on_ellipse,
            outer_over_inner,
        )
    };
    Some(Rim {
        evidence,
        ellipse,
        score,
        band_edges: points,
        arcs,
        inliers,
        band_px,
        from_mask_boundary,
    })
}

/// Every Canny edge of the crop the image can show (not only the band's), to sub-pixel
/// accuracy: the lip and the wall's outer edge wherever the mask is.
fn crop_edges(scorer: &Scorer<'_>, image: &Luminance, canny: &GrayImage) -> Vec<(f64, f64)> {
    let pixels: Vec<(f64, f64)> = canny
        .enumerate_pixels()
        .filter(|&(x, y, p)| p.0[0] > 0 && !scorer.is_hidden(f64::from(x), f64::from(y)))
        .map(|(x, y, _)| (f64::from(x), f64::from(y)))
        .collect();
    subpixel(image, &pixels).points
}

#[cfg(test)]
mod tests {
    use super::*;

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
