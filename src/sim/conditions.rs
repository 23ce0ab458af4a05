//! What a lab's light and lens add to the plain renderer's image (issue #38: reading where a
//! person would read): the rim's shadow, dark tubes, vignetting.

use serde::{Deserialize, Serialize};

use super::exposure::Radiance;

/// What a lab's light and lens do that the plain renderer leaves out: the rim's shadow, dark
/// tubes, vignetting (issue #38: reading where a person would read). The default is none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Conditions {
    /// The room light reaches a point inside a tube only through its opening: the rim casts
    /// its shadow on the inner wall and the bottom, lit then only in part.
    pub rim_shadow: bool,
    /// How much darker the tube's walls and rim are than the usual light grey PVC, in [0, 1)
    /// (0.7: a dark grey tube); the chart keeps its paper and ink.
    pub darker_tube: f64,
    /// The irradiance falloff toward the image corners, in [0, 1): a pixel at normalised
    /// radius ρ (1 at a corner) gets 1 − v ρ² of the light.
    pub vignetting: f64,
}

/// Multiplies the radiance by 1 − v ρ², ρ the distance from the image centre over the
/// half-diagonal (nothing for v = 0).
pub(super) fn vignette(radiance: &mut Radiance, v: f64) {
    if v <= 0.0 {
        return;
    }
    let (w, h) = radiance.dimensions();
    let (cx, cy) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
    let corner = cx * cx + cy * cy;
    for (x, y, p) in radiance.enumerate_pixels_mut() {
        let (dx, dy) = (f64::from(x) + 0.5 - cx, f64::from(y) + 0.5 - cy);
        let gain = (1.0 - v * (dx * dx + dy * dy) / corner) as f32;
        p.0.iter_mut().for_each(|c| *c *= gain);
    }
}
