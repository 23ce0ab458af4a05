//! Resolving the sign with the body: its centre and dominant direction (eq:body_cues), a
//! centreline term, the side-generator lines with their gates (eq:side_score), and the
//! selection of eq:disambiguation.

use image::GrayImage;
use imageproc::distance_transform::Norm;
use imageproc::morphology::erode;
use serde::{Deserialize, Serialize};

use super::ellipse::Ellipse;
use crate::settings::PerceptionSettings;

/// The body's image centre and dominant longitudinal direction (PCA of the mask pixels).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Body {
    /// p_body^I, px.
    pub center: (f64, f64),
    /// d_b (unit; sign arbitrary).
    pub direction: (f64, f64),
    /// Pixels in the mask.
    pub area: usize,
}

/// The body cues of a binary mask; `None` when it is empty.
pub fn body(mask: &GrayImage) -> Option<Body> {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 127 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let (mx, my) = (sx / n as f64, sy / n as f64);
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 127 {
            let (dx, dy) = (f64::from(x) - mx, f64::from(y) - my);
            cxx += dx * dx;
            cxy += dx * dy;
            cyy += dy * dy;
        }
    }
    // Major eigenvector of [[cxx, cxy], [cxy, cyy]].
    let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    Some(Body {
        center: (mx, my),
        direction: (angle.cos(), angle.sin()),
        area: n,
    })
}

/// Implements eq:body_cues for one hypothesis with centre `p` and image axis `g`:
/// `q_axis = (1 + |gᵀd_b|)/2`, `q_body = (1 + gᵀ(p_body − p)/(‖p_body − p‖ + ε))/2`, and the
/// centreline term `q_center = exp(−(dist / B_e)²)` of the distance from `p` to the line
/// through p_body along d_b.
pub fn body_cues(b: &Body, p: (f64, f64), g: (f64, f64), minor: f64) -> (f64, f64, f64) {
    let q_axis = (1.0 + (g.0 * b.direction.0 + g.1 * b.direction.1).abs()) / 2.0;
    let (dx, dy) = (b.center.0 - p.0, b.center.1 - p.1);
    let norm = dx.hypot(dy) + 1e-9;
    let q_body = (1.0 + (g.0 * dx + g.1 * dy) / norm) / 2.0;
    let distance = (dx * b.direction.1 - dy * b.direction.0).abs();
    let q_center = (-(distance / minor.max(1.0)).powi(2)).exp();
    (q_axis, q_body, q_center)
}

/// A fitted image line: a point, a unit direction, its support and RMS residual.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Line {
    /// A point on the line (the inliers' centroid), px.
    pub point: (f64, f64),
    /// Unit direction.
    pub direction: (f64, f64),
    /// Inliers.
    pub support: usize,
    /// RMS distance of the inliers, px.
    pub residual: f64,
}

fn fit_line(points: &[(f64, f64)]) -> Option<Line> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.0 - mx, p.1 - my);
        cxx += dx * dx;
        cxy += dx * dy;
        cyy += dy * dy;
    }
    let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let d = (angle.cos(), angle.sin());
    let residual = (points
        .iter()
        .map(|p| ((p.0 - mx) * d.1 - (p.1 - my) * d.0).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Some(Line {
        point: (mx, my),
        direction: d,
        support: points.len(),
        residual,
    })
}

/// The best line by a deterministic RANSAC over point pairs (every `step`-th pair).
fn ransac_line(points: &[(f64, f64)], tol: f64) -> Option<(Line, Vec<usize>)> {
    if points.len() < 2 {
        return None;
    }
    let step = (points.len() / 40).max(1);
    let mut best: Option<Vec<usize>> = None;
    for i in (0..points.len()).step_by(step) {
        for j in (i + 1..points.len()).step_by(step) {
            let (a, b) = (points[i], points[j]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let n = dx.hypot(dy);
            if n < 5.0 {
                continue;
            }
            let inliers: Vec<usize> = (0..points.len())
                .filter(|&k| {
                    (((points[k].0 - a.0) * dy - (points[k].1 - a.1) * dx) / n).abs() < tol
                })
                .collect();
            if best.as_ref().is_none_or(|b| inliers.len() > b.len()) {
                best = Some(inliers);
            }
        }
    }
    let inliers = best?;
    let pts: Vec<(f64, f64)> = inliers.iter().map(|&k| points[k]).collect();
    fit_line(&pts).map(|l| (l, inliers))
}

/// The two side-generator lines of the body silhouette, their oriented common direction
/// (pointing away from the rim) and their quality Q_side ∈ [0, 1] from the gates on
/// residual, support, axis alignment, parallelism and separation; `None` when a gate fails.
pub fn side_lines(
    body_mask: &GrayImage,
    rim: &Ellipse,
    b: &Body,
    outer_over_inner: f64,
    s: &PerceptionSettings,
) -> Option<((f64, f64), f64, [Line; 2])> {
    // Silhouette boundary pixels away from the rim.
    let inner = erode(body_mask, Norm::LInf, 1);
    let near_rim = |x: f64, y: f64| {
        let grown = Ellipse {
            major: rim.major * outer_over_inner + 6.0,
            minor: rim.minor * outer_over_inner + 6.0,
            ..*rim
        };
        grown.contains(x, y)
    };
    let mut points = Vec::new();
    for (x, y, p) in body_mask.enumerate_pixels() {
        if p.0[0] > 127 && inner.get_pixel(x, y).0[0] <= 127 {
            let (fx, fy) = (f64::from(x), f64::from(y));
            if !near_rim(fx, fy) {
                points.push((fx, fy));
            }
        }
    }
    let (first, used) = ransac_line(&points, s.line_inlier_px)?;
    let rest: Vec<(f64, f64)> = points
        .iter()
        .enumerate()
        .filter(|(k, _)| !used.contains(k))
        .map(|(_, p)| *p)
        .collect();
    let (second, _) = ransac_line(&rest, s.line_inlier_px)?;
    let angle = |a: (f64, f64), c: (f64, f64)| {
        (a.0 * c.0 + a.1 * c.1)
            .abs()
            .clamp(0.0, 1.0)
            .acos()
            .to_degrees()
    };
    let outer = rim.major * outer_over_inner;
    let separation = {
        let (dx, dy) = (
            second.point.0 - first.point.0,
            second.point.1 - first.point.1,
        );
        (dx * first.direction.1 - dy * first.direction.0).abs() / outer.max(1.0)
    };
    let gates = [
        first.support.min(second.support) >= s.line_min_support,
        first.residual.max(second.residual) <= s.line_inlier_px,
        angle(first.direction, b.direction).max(angle(second.direction, b.direction))
            <= s.line_axis_max_deg,
        angle(first.direction, second.direction) <= s.line_parallel_max_deg,
        (s.line_separation_min..=s.line_separation_max).contains(&separation),
    ];
    if gates.iter().any(|g| !g) {
        return None;
    }
    // Oriented from the rim toward the far end of the lines.
    let mut d = (
        first.direction.0 + second.direction.0,
        first.direction.1 + second.direction.1,
    );
    if first.direction.0 * second.direction.0 + first.direction.1 * second.direction.1 < 0.0 {
        d = (
            first.direction.0 - second.direction.0,
            first.direction.1 - second.direction.1,
        );
    }
    let n = d.0.hypot(d.1).max(1e-12);
    let mut d = (d.0 / n, d.1 / n);
    let mid = (
        (first.point.0 + second.point.0) / 2.0,
        (first.point.1 + second.point.1) / 2.0,
    );
    if (mid.0 - rim.u) * d.0 + (mid.1 - rim.v) * d.1 < 0.0 {
        d = (-d.0, -d.1);
    }
    let support =
        (first.support.min(second.support) as f64 / (3.0 * s.line_min_support as f64)).min(1.0);
    let straightness = 1.0 - first.residual.max(second.residual) / s.line_inlier_px;
    let parallel = 1.0 - angle(first.direction, second.direction) / s.line_parallel_max_deg;
    let quality = (support + straightness + parallel) / 3.0;
    Some((d, quality, [first, second]))
}

/// How much of the body mask's outline the image bears out: the fraction of its boundary
/// pixels, away from the rim's end face (the rim's ellipse × `outer_over_inner`, grown by
/// [`END_FACE_MARGIN_PX`]) and from the image's border, within [`EDGE_NEAR_PX`] of an edge of
/// `gray` (Canny, the rim's thresholds). A mask the segmenter painted where no tube is, or one
/// mirrored, has its outline on the plain backdrop. `None` when fewer than
/// [`MIN_OUTLINE_PX`] such pixels remain (the body hardly reaches past the end face).
pub fn outline_support(
    gray: &GrayImage,
    body_mask: &GrayImage,
    rim: &Ellipse,
    outer_over_inner: f64,
    s: &PerceptionSettings,
) -> Option<f64> {
    let (w, h) = body_mask.dimensions();
    let face = Ellipse {
        major: rim.major * outer_over_inner + 2.0 * END_FACE_MARGIN_PX,
        minor: rim.minor * outer_over_inner + 2.0 * END_FACE_MARGIN_PX,
        ..*rim
    };
    let on = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(w)
            && y < i64::from(h)
            && body_mask.get_pixel(x as u32, y as u32).0[0] > 127
    };
    let border = i64::from(EDGE_NEAR_PX) + 1;
    let outline: Vec<(u32, u32)> = body_mask
        .enumerate_pixels()
        .filter(|&(x, y, p)| {
            let (xi, yi) = (i64::from(x), i64::from(y));
            p.0[0] > 127
                && xi >= border
                && yi >= border
                && xi < i64::from(w) - border
                && yi < i64::from(h) - border
                && [(1, 0), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(dx, dy)| !on(xi + dx, yi + dy))
                && !face.contains(f64::from(x), f64::from(y))
        })
        .map(|(x, y, _)| (x, y))
        .collect();
    if outline.len() < MIN_OUTLINE_PX {
        return None;
    }
    let reach = EDGE_NEAR_PX + 2;
    let (x0, y0) = outline
        .iter()
        .fold((u32::MAX, u32::MAX), |a, p| (a.0.min(p.0), a.1.min(p.1)));
    let (x1, y1) = outline
        .iter()
        .fold((0, 0), |a, p| (a.0.max(p.0), a.1.max(p.1)));
    let (x0, y0) = (x0.saturating_sub(reach), y0.saturating_sub(reach));
    let (x1, y1) = ((x1 + reach + 1).min(w), (y1 + reach + 1).min(h));
    let crop = image::imageops::crop_imm(gray, x0, y0, x1 - x0, y1 - y0).to_image();
    let edges = imageproc::edges::canny(&crop, s.canny_low, s.canny_high.max(s.canny_low));
    let near = i64::from(EDGE_NEAR_PX);
    let supported = outline
        .iter()
        .filter(|&&(x, y)| {
            let (cx, cy) = (i64::from(x - x0), i64::from(y - y0));
            (-near..=near).any(|dy| {
                (-near..=near).any(|dx| {
                    let (px, py) = (cx + dx, cy + dy);
                    px >= 0
                        && py >= 0
                        && px < i64::from(edges.width())
                        && py < i64::from(edges.height())
                        && edges.get_pixel(px as u32, py as u32).0[0] > 0
                })
            })
        })
        .count();
    Some(supported as f64 / outline.len() as f64)
}

/// How far outside the end face's outer edge the outline is looked at, px.
const END_FACE_MARGIN_PX: f64 = 3.0;
/// How near an edge an outline pixel must be to count as borne out, px.
const EDGE_NEAR_PX: u32 = 2;
/// Fewer outline pixels than this past the end face: no verdict.
const MIN_OUTLINE_PX: usize = 20;
