//! Debug overlays of `cylrun perceive --debug DIR`: the rim band, its edges by arc, the chosen
//! ellipse, both hypotheses' centres and axes.

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_cross_mut, draw_line_segment_mut};

use super::mask::{refine_mask, rim_band};
use super::rim::Rim;
use super::{Estimate, Inputs};
use crate::settings::PerceptionSettings;

const ARC_COLOURS: [[u8; 3]; 6] = [
    [255, 200, 0],
    [0, 200, 255],
    [255, 0, 200],
    [120, 255, 0],
    [255, 120, 0],
    [160, 120, 255],
];

/// The band tinted blue over the image, edges coloured by arc.
pub fn band_overlay(inputs: &Inputs, rim: &Rim, s: &PerceptionSettings) -> RgbImage {
    let band = rim_band(
        &refine_mask(&inputs.opening, s.mask_cleanup_px),
        rim.band_px,
    );
    let mut out = inputs.rgb.clone();
    for (x, y, p) in out.enumerate_pixels_mut() {
        if band.get_pixel(x, y).0[0] > 0 {
            p.0 = [p.0[0] / 2, p.0[1] / 2, (p.0[2] / 2).saturating_add(120)];
        }
    }
    for (k, arc) in rim.arcs.iter().enumerate() {
        for &i in arc {
            let (x, y) = rim.band_edges[i];
            out.put_pixel(x as u32, y as u32, Rgb(ARC_COLOURS[k % ARC_COLOURS.len()]));
        }
    }
    out
}

/// The chosen ellipse (green) and the hypotheses: centre crosses and axis arrows, the chosen
/// one red, the other grey.
pub fn estimate_overlay(inputs: &Inputs, e: &Estimate) -> RgbImage {
    let mut out = inputs.rgb.clone();
    let el = &e.ellipse;
    let center = (el.u as f32, el.v as f32);
    // imageproc draws axis-aligned ellipses; draw the rotated one as a polyline.
    let steps = 120;
    for k in 0..steps {
        let (a, b) = (
            el.point(std::f64::consts::TAU * f64::from(k) / f64::from(steps)),
            el.point(std::f64::consts::TAU * f64::from(k + 1) / f64::from(steps)),
        );
        draw_line_segment_mut(
            &mut out,
            (a.0 as f32, a.1 as f32),
            (b.0 as f32, b.1 as f32),
            Rgb([0, 255, 0]),
        );
    }
    draw_cross_mut(&mut out, Rgb([0, 255, 0]), center.0 as i32, center.1 as i32);
    for (i, h) in e.hypotheses.iter().enumerate() {
        let colour = if i == e.chosen {
            Rgb([255, 40, 40])
        } else {
            Rgb([160, 160, 160])
        };
        let (u, v) = h.pose.center_px;
        draw_cross_mut(&mut out, colour, u as i32, v as i32);
        let length = (el.major * 0.8) as f32;
        let tip = (
            u as f32 + h.image_axis.0 as f32 * length,
            v as f32 + h.image_axis.1 as f32 * length,
        );
        draw_line_segment_mut(&mut out, (u as f32, v as f32), tip, colour);
    }
    out
}
