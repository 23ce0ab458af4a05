//! A ring's gap: the angular profile of the intensity along the ring (radii 1.6–2.4 gaps),
//! smoothed over the gap's angular width (`2 asin(1/4)` at the ring's mid radius); the gap is
//! the brightest arc. Its confidence is the product of the contrast (the arc's excess over the
//! ring's median, against the paper's excess over the ink) and the margin over the next
//! brightest arc (a second bright arc means a blurred or broken ring).

use super::rectify::Rectified;
use super::rings::Ring;

/// Angles sampled around a ring.
const ANGLES: usize = 360;

/// The gap of one ring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Direction, rad counter-clockwise from the chart's right.
    pub angle: f64,
    /// In [0, 1].
    pub confidence: f64,
    /// The arc's excess over the ring's median, over the paper's excess over the ink.
    pub contrast: f64,
    /// The arc's margin over the next brightest arc, over its excess over the median.
    pub margin: f64,
}

/// The gap of `ring` on `bottom`, the paper's and the ink's levels given; `None` when part of
/// the ring's band is not visible.
pub fn read_gap(bottom: &Rectified, ring: &Ring, (paper, ink): (f32, f32)) -> Option<Gap> {
    let gap = 0.4 * ring.outer_px;
    let mut profile = [0f64; ANGLES];
    for (i, p) in profile.iter_mut().enumerate() {
        let theta = i as f64 * std::f64::consts::TAU / ANGLES as f64;
        let (sin, cos) = theta.sin_cos();
        let mut sum = 0.0;
        for k in 0..5 {
            let r = gap * (1.6 + 0.2 * f64::from(k));
            // Rows grow downward, the chart's up upward.
            sum += f64::from(bottom.at(ring.centre.0 + r * cos, ring.centre.1 - r * sin)?);
        }
        *p = sum / 5.0;
    }
    let window = ((2.0 * 0.25f64.asin()) / std::f64::consts::TAU * ANGLES as f64).round() as usize;
    let half = window / 2;
    let smooth: Vec<f64> = (0..ANGLES)
        .map(|i| {
            (0..=2 * half)
                .map(|k| profile[(i + ANGLES + k - half) % ANGLES])
                .sum::<f64>()
                / (2 * half + 1) as f64
        })
        .collect();
    let best = (0..ANGLES).max_by(|&a, &b| smooth[a].total_cmp(&smooth[b]))?;
    let mut sorted = profile;
    sorted.sort_by(f64::total_cmp);
    let median = sorted[ANGLES / 2];
    // The next brightest arc: at least two gap widths away.
    let apart = |i: usize| {
        let d = (i + ANGLES - best) % ANGLES;
        d.min(ANGLES - d) > 2 * window
    };
    let second = (0..ANGLES)
        .filter(|&i| apart(i))
        .map(|i| smooth[i])
        .fold(median, f64::max);
    let peak = smooth[best];
    let contrast = (peak - median) / f64::from(paper - ink).max(1e-6);
    let margin = (peak - second) / (peak - median).max(1e-9);
    // Sub-bin: the parabola through the peak and its neighbours.
    let (l, r) = (
        smooth[(best + ANGLES - 1) % ANGLES],
        smooth[(best + 1) % ANGLES],
    );
    let curvature = l - 2.0 * peak + r;
    let shift = if curvature < 0.0 {
        (0.5 * (l - r) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let angle = (best as f64 + shift) * std::f64::consts::TAU / ANGLES as f64;
    Some(Gap {
        angle: angle.rem_euclid(std::f64::consts::TAU),
        confidence: ((contrast / 0.5).min(1.0) * margin).clamp(0.0, 1.0),
        contrast,
        margin,
    })
}
