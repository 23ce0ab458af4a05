//! What a real segmenter and scene do to the inputs: masks eroded or dilated by a few pixels,
//! a leak into the background, holes, a partial occlusion, a specular highlight on the rim —
//! one at a time, and the segmenter's three faults at once (`combined`).

use image::{GrayImage, Luma, Rgb};
use imageproc::distance_transform::Norm;
use imageproc::drawing::draw_filled_circle_mut;
use imageproc::morphology::{dilate, erode};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::perceive::Inputs;

/// One degradation of a view's inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Degradation {
    /// The renderer's masks as they are.
    Clean,
    /// Both masks eroded by 2 px.
    Eroded,
    /// Both masks dilated by 2 px.
    Dilated,
    /// The opening mask leaks across the rim into the background.
    Leak,
    /// Holes in both masks.
    Holes,
    /// Something in front hides a side of the tube (image and masks).
    Occluded,
    /// A saturated highlight on the rim (image only).
    Specular,
    /// What a learned segmenter does, all on the same view: both masks eroded or dilated by
    /// 1–3 px, a leak blob of 6–11 px semi-axes where the opening meets the rim, 3–6 holes,
    /// and on a quarter of the views an occluder.
    Combined,
    /// The body mask mirrored through the opening's centre: it reaches the other way from the
    /// rim, over the backdrop (not in [`Degradation::ALL`]: asked for by name).
    FlippedBody,
}

impl Degradation {
    /// Every degradation, in table order.
    pub const ALL: [Self; 8] = [
        Self::Clean,
        Self::Eroded,
        Self::Dilated,
        Self::Leak,
        Self::Holes,
        Self::Occluded,
        Self::Specular,
        Self::Combined,
    ];

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clean => "clean",
            Self::Eroded => "eroded 2 px",
            Self::Dilated => "dilated 2 px",
            Self::Leak => "leak",
            Self::Holes => "holes",
            Self::Occluded => "occluded",
            Self::Specular => "specular",
            Self::Combined => "combined",
            Self::FlippedBody => "flipped body",
        }
    }
}

fn on(mask: &GrayImage, x: i64, y: i64) -> bool {
    x >= 0
        && y >= 0
        && x < i64::from(mask.width())
        && y < i64::from(mask.height())
        && mask.get_pixel(x as u32, y as u32).0[0] > 127
}

/// The centroid, equivalent radius and boundary pixels of a mask.
fn outline(mask: &GrayImage) -> ((f64, f64), f64, Vec<(i64, i64)>) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let mut boundary = Vec::new();
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 127 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1;
            let (x, y) = (i64::from(x), i64::from(y));
            if !(on(mask, x - 1, y)
                && on(mask, x + 1, y)
                && on(mask, x, y - 1)
                && on(mask, x, y + 1))
            {
                boundary.push((x, y));
            }
        }
    }
    let n1 = n.max(1) as f64;
    (
        (sx / n1, sy / n1),
        (n as f64 / std::f64::consts::PI).sqrt(),
        boundary,
    )
}

fn disc(mask: &mut GrayImage, centre: (i64, i64), radius: i64, value: u8) {
    draw_filled_circle_mut(
        mask,
        (centre.0 as i32, centre.1 as i32),
        radius as i32,
        Luma([value]),
    );
}

/// Applies `d` to `inputs` with randomness from `seed`. The opening mask must not be empty.
pub fn degrade(inputs: &mut Inputs, d: Degradation, seed: u64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xdeca_f000);
    let (centre, radius, boundary) = outline(&inputs.opening);
    if boundary.is_empty() {
        return;
    }
    let pick = boundary[rng.random_range(0..boundary.len())];
    match d {
        Degradation::Clean => {}
        Degradation::Eroded => {
            inputs.opening = erode(&inputs.opening, Norm::L2, 2);
            inputs.body = erode(&inputs.body, Norm::L2, 2);
        }
        Degradation::Dilated => {
            inputs.opening = dilate(&inputs.opening, Norm::L2, 2);
            inputs.body = dilate(&inputs.body, Norm::L2, 2);
        }
        Degradation::Leak => {
            // A blob a quarter of the opening's radius, centred on the rim, half outside.
            let r = (0.25 * radius).round().max(3.0) as i64;
            let (dx, dy) = (pick.0 as f64 - centre.0, pick.1 as f64 - centre.1);
            let n = dx.hypot(dy).max(1e-9);
            let at = (
                pick.0 + (dx / n * r as f64 * 0.5) as i64,
                pick.1 + (dy / n * r as f64 * 0.5) as i64,
            );
            disc(&mut inputs.opening, at, r, 255);
        }
        Degradation::Holes => holes(inputs, &mut rng, 5),
        Degradation::Occluded => occlude(inputs, &mut rng, centre, radius),
        Degradation::Specular => {
            // A saturated spot on the rim annulus, just outside the opening.
            let (dx, dy) = (pick.0 as f64 - centre.0, pick.1 as f64 - centre.1);
            let n = dx.hypot(dy).max(1e-9);
            let r = (0.12 * radius).round().max(2.0) as i64;
            let at = (
                pick.0 + (dx / n * (r + 1) as f64) as i64,
                pick.1 + (dy / n * (r + 1) as f64) as i64,
            );
            draw_filled_circle_mut(
                &mut inputs.rgb,
                (at.0 as i32, at.1 as i32),
                r as i32,
                Rgb([255, 255, 255]),
            );
        }
        Degradation::Combined => combined(inputs, &mut rng),
        Degradation::FlippedBody => inputs.body = flip_body(&inputs.body, &inputs.opening),
    }
}

/// `body` mirrored through the centroid of `opening` (pixels mirrored off the image are lost):
/// the body reaches the other way from the rim, and the body cues point the wrong way.
pub fn flip_body(body: &GrayImage, opening: &GrayImage) -> GrayImage {
    let ((cx, cy), _, boundary) = outline(opening);
    if boundary.is_empty() {
        return body.clone();
    }
    let (w, h) = body.dimensions();
    GrayImage::from_fn(w, h, |x, y| {
        let (mx, my) = (
            (2.0 * cx - f64::from(x)).round() as i64,
            (2.0 * cy - f64::from(y)).round() as i64,
        );
        Luma([if on(body, mx, my) { 255 } else { 0 }])
    })
}

/// `count` holes of radius 2–3 px in both masks, inside the opening.
fn holes(inputs: &mut Inputs, rng: &mut Xoshiro256PlusPlus, count: usize) {
    let inside: Vec<(u32, u32)> = inputs
        .opening
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 127)
        .map(|(x, y, _)| (x, y))
        .collect();
    if inside.is_empty() {
        return;
    }
    for _ in 0..count {
        let (x, y) = inside[rng.random_range(0..inside.len())];
        let r = rng.random_range(2..=3);
        disc(&mut inputs.opening, (i64::from(x), i64::from(y)), r, 0);
        disc(&mut inputs.body, (i64::from(x), i64::from(y)), r, 0);
    }
}

/// A dark bar in front, its edge 0.3–0.6 radii from the centre: up to a fifth of the rim.
fn occlude(inputs: &mut Inputs, rng: &mut Xoshiro256PlusPlus, centre: (f64, f64), radius: f64) {
    let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let (ux, uy) = (angle.cos(), angle.sin());
    let edge = rng.random_range(0.3..=0.6) * radius;
    let shade = rng.random_range(30..=70u8);
    for (x, y, p) in inputs.rgb.enumerate_pixels_mut() {
        let s = (f64::from(x) - centre.0) * ux + (f64::from(y) - centre.1) * uy;
        if s > edge {
            *p = Rgb([shade, shade, shade.saturating_add(8)]);
            inputs.opening.put_pixel(x, y, Luma([0]));
            inputs.body.put_pixel(x, y, Luma([0]));
        }
    }
}

/// The segmenter's faults at once (see [`Degradation::Combined`]).
fn combined(inputs: &mut Inputs, rng: &mut Xoshiro256PlusPlus) {
    let k = rng.random_range(1..=3u8);
    if rng.random_bool(0.5) {
        inputs.opening = erode(&inputs.opening, Norm::L2, k);
        inputs.body = erode(&inputs.body, Norm::L2, k);
    } else {
        inputs.opening = dilate(&inputs.opening, Norm::L2, k);
        inputs.body = dilate(&inputs.body, Norm::L2, k);
    }
    let (centre, radius, boundary) = outline(&inputs.opening);
    if boundary.is_empty() {
        return;
    }
    // The leak: an ellipse centred on the opening's boundary, half of it over the rim.
    let at = boundary[rng.random_range(0..boundary.len())];
    let (a, b): (f64, f64) = (rng.random_range(6.0..=11.0), rng.random_range(6.0..=11.0));
    let turn: f64 = rng.random_range(0.0..std::f64::consts::PI);
    let (c, s) = (turn.cos(), turn.sin());
    let reach = a.max(b).ceil() as i64;
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let (u, v) = (
                dx as f64 * c + dy as f64 * s,
                -(dx as f64) * s + dy as f64 * c,
            );
            let (x, y) = (at.0 + dx, at.1 + dy);
            if (u / a).powi(2) + (v / b).powi(2) <= 1.0
                && x >= 0
                && y >= 0
                && x < i64::from(inputs.opening.width())
                && y < i64::from(inputs.opening.height())
            {
                inputs.opening.put_pixel(x as u32, y as u32, Luma([255]));
            }
        }
    }
    let count = rng.random_range(3..=6);
    holes(inputs, rng, count);
    if rng.random_bool(0.25) {
        occlude(inputs, rng, centre, radius);
    }
}

#[cfg(test)]
mod tests {
    use image::{GrayImage, Luma, RgbImage};

    use super::*;

    fn disk_inputs() -> Inputs {
        let disk = |r: f64| {
            GrayImage::from_fn(160, 160, |x, y| {
                let inside = (f64::from(x) - 80.0).hypot(f64::from(y) - 80.0) <= r;
                Luma([if inside { 255 } else { 0 }])
            })
        };
        Inputs {
            rgb: RgbImage::new(160, 160),
            body: disk(36.0),
            opening: disk(30.0),
        }
    }

    #[test]
    fn the_combined_faults_are_seeded_and_all_on_the_same_view() {
        let clean = disk_inputs();
        let mut a = disk_inputs();
        degrade(&mut a, Degradation::Combined, 3);
        let mut b = disk_inputs();
        degrade(&mut b, Degradation::Combined, 3);
        assert_eq!(a.opening, b.opening, "the same seed, the same faults");
        let mut c = disk_inputs();
        degrade(&mut c, Degradation::Combined, 4);
        assert_ne!(a.opening, c.opening, "another seed, other faults");
        for inputs in [&a, &c] {
            let changed = clean
                .opening
                .pixels()
                .zip(inputs.opening.pixels())
                .filter(|(p, q)| p != q)
                .count();
            // Morphology by 1–3 px alone changes 190–570 pixels of a 30 px disk's boundary;
            // the leak and the holes add their own.
            assert!(changed > 150, "{changed} pixels changed");
            // Holes well inside, where no morphology of 3 px reaches.
            let holes = inputs
                .opening
                .enumerate_pixels()
                .filter(|(x, y, p)| {
                    p.0[0] == 0 && (f64::from(*x) - 80.0).hypot(f64::from(*y) - 80.0) < 22.0
                })
                .count();
            assert!(holes > 0, "no holes");
        }
    }
}
