//! Finding the optotypes on a rectified bottom: dark pixels (below the midpoint of the paper's
//! and the ink's levels), their 8-connected components, and those shaped like a Landolt C —
//! about as wide as tall, with the ink area of a C of that size (`(4π − 1) g²` for outer
//! diameter `5 g`).

use image::{GrayImage, Luma};
use imageproc::region_labelling::{Connectivity, connected_components};

use super::rectify::Rectified;

/// A C's ink area over its squared gap.
const C_AREA: f64 = 4.0 * std::f64::consts::PI - 1.0;

/// One ring found on the rectified bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring {
    /// Centre (rectified col, row).
    pub centre: (f64, f64),
    /// Outer radius, rectified px.
    pub outer_px: f64,
    /// Whether a not-visible pixel touches it: part of the ring may be hidden.
    pub clipped: bool,
}

/// The paper's and the ink's levels: the 90th and 3rd percentiles of the visible pixels.
pub fn levels(bottom: &Rectified) -> Option<(f32, f32)> {
    let mut seen: Vec<f32> = bottom.intensity.iter().flatten().copied().collect();
    if seen.len() < 16 {
        return None;
    }
    let mut at = |q: f64| {
        let i = ((seen.len() - 1) as f64 * q) as usize;
        *seen.select_nth_unstable_by(i, f32::total_cmp).1
    };
    Some((at(0.90), at(0.03)))
}

/// The C-shaped dark components of `bottom`, largest first; `min_outer_px` is the smallest
/// outer radius looked for.
pub fn find_rings(bottom: &Rectified, (paper, ink): (f32, f32), min_outer_px: f64) -> Vec<Ring> {
    let n = bottom.size as u32;
    let threshold = (paper + ink) / 2.0;
    let dark = GrayImage::from_fn(n, n, |c, r| {
        let v = bottom.intensity[(r * n + c) as usize];
        Luma([u8::from(v.is_some_and(|v| v < threshold)) * 255])
    });
    let labels = connected_components(&dark, Connectivity::Eight, Luma([0u8]));
    let count = labels.pixels().map(|p| p.0[0]).max().unwrap_or(0) as usize;
    // Per label: area, bounding box, whether it touches a hidden pixel.
    let mut stats = vec![(0usize, [u32::MAX, u32::MAX, 0, 0], false); count + 1];
    for (c, r, p) in labels.enumerate_pixels() {
        let l = p.0[0] as usize;
        if l == 0 {
            continue;
        }
        let s = &mut stats[l];
        s.0 += 1;
        s.1 = [s.1[0].min(c), s.1[1].min(r), s.1[2].max(c), s.1[3].max(r)];
        let hidden = |dc: i64, dr: i64| {
            let (cc, rr) = (i64::from(c) + dc, i64::from(r) + dr);
            !(0..i64::from(n)).contains(&cc)
                || !(0..i64::from(n)).contains(&rr)
                || bottom.intensity[(rr * i64::from(n) + cc) as usize].is_none()
        };
        s.2 |= hidden(-1, 0) || hidden(1, 0) || hidden(0, -1) || hidden(0, 1);
    }
    let mut rings: Vec<Ring> = stats
        .iter()
        .skip(1)
        .filter_map(|&(area, [c0, r0, c1, r1], clipped)| {
            let (w, h) = (f64::from(c1 - c0 + 1), f64::from(r1 - r0 + 1));
            let outer = (w + h) / 4.0;
            let gap = 2.0 * outer / 5.0;
            let squareness = (w - h).abs() / w.max(h);
            let fill = area as f64 / (C_AREA * gap * gap);
            (outer >= min_outer_px && squareness < 0.2 && (0.55..1.6).contains(&fill)).then(|| {
                Ring {
                    centre: (f64::from(c0 + c1) / 2.0, f64::from(r0 + r1) / 2.0),
                    outer_px: outer,
                    clipped,
                }
            })
        })
        .collect();
    rings.sort_by(|a, b| b.outer_px.total_cmp(&a.outer_px));
    rings
}
