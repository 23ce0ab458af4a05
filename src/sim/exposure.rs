//! The simulated camera's image formation: what turns ray-traced radiance into what a real
//! sensor delivers — the optics' blur on linear intensity, the response curve, sensor noise
//! and 8-bit quantization — as the camera's [`Sensor`] and [`Response`] say.

use image::{ImageBuffer, Rgb, RgbImage};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::robot::{Response, Sensor};

/// Sub-pixel offsets of the `n × n` rays one pixel integrates, on a regular grid.
pub(super) fn subsamples(n: u32) -> Vec<(f64, f64)> {
    let n = n.max(1);
    let at = |i: u32| (f64::from(i) + 0.5) / f64::from(n) - 0.5;
    (0..n * n).map(|i| (at(i % n), at(i / n))).collect()
}

/// Linear intensity, 0–1 per channel.
pub(super) type Radiance = ImageBuffer<Rgb<f32>, Vec<f32>>;

/// The sensor noise of one image: a seeded stream of standard normals, one per channel value
/// in pixel order (drawn apart from the rays, so it can be drawn while they are cast).
pub(super) fn sensor_noise(seed: u64, values: usize) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..values)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect()
}

/// The 8-bit image a sensor delivers from linear intensity: the optics' blur, the response
/// curve, then noise (σ in grey levels, times `noise`, [`sensor_noise`]) and quantization.
pub(super) fn expose(
    radiance: Radiance,
    sensor: &Sensor,
    response: Response,
    noise: &[f64],
) -> RgbImage {
    let (w, h) = radiance.dimensions();
    let curve = Curve::of(response);
    let row = 3 * w as usize;
    let mut pixels = vec![0u8; radiance.len()];
    // The vertical pass of the blur, the curve, the noise and quantization in one pass.
    let blur = (sensor.blur_px > 0.0).then(|| Blur::new(&radiance, sensor.blur_px as f32));
    pixels
        .par_chunks_mut(row)
        .zip(noise.par_chunks(row))
        .enumerate()
        .for_each(|(y, (out, noise))| {
            let mut linear = vec![0f32; row];
            match &blur {
                Some(b) => b.down(y, &mut linear),
                None => linear.copy_from_slice(&radiance.as_raw()[y * row..][..row]),
            }
            let values = out.iter_mut().zip(&linear).zip(noise);
            match &curve {
                Curve::Table(table) => values.for_each(|((o, &l), n)| {
                    *o = quantize(lookup(table, f64::from(l)) + n * sensor.noise);
                }),
                Curve::Exact(_) => values.for_each(|((o, &l), n)| {
                    *o = quantize(curve.grey(f64::from(l)) + n * sensor.noise);
                }),
            }
        });
    RgbImage::from_raw(w, h, pixels).expect("three channels per pixel")
}

/// `x.round().clamp(0.0, 255.0) as u8` without a call into libm or a branch: the cast
/// truncates towards zero and saturates.
fn quantize(x: f64) -> u8 {
    (x + 0.5) as u8
}

/// Entries of the sRGB table: linear interpolation between them is within 10⁻⁴ grey levels
/// of the curve (h²/8 · max |f''|, largest where the power segment starts), so a rounding
/// changes only for values that close to a half grey level.
const SRGB_TABLE: usize = 1 << 16;

/// The sRGB curve at `SRGB_TABLE + 1` evenly spaced intensities (an array, so that a lookup
/// needs no bounds check).
type Table = [f64; SRGB_TABLE + 1];

/// The response curve on the 0–255 scale: sRGB from a table (the default response, and a
/// `powf` per channel value is a third of an image's exposure), the others exact.
enum Curve {
    Table(&'static Table),
    Exact(Response),
}

impl Curve {
    fn of(response: Response) -> Self {
        static SRGB: std::sync::OnceLock<Box<Table>> = std::sync::OnceLock::new();
        match response {
            Response::Srgb => Self::Table(SRGB.get_or_init(|| {
                let table: Vec<f64> = (0..=SRGB_TABLE)
                    .map(|i| 255.0 * Response::Srgb.encode(i as f64 / SRGB_TABLE as f64))
                    .collect();
                table
                    .into_boxed_slice()
                    .try_into()
                    .expect("an entry per step")
            })),
            other => Self::Exact(other),
        }
    }

    /// 255 × the encoded grey level of linear intensity `l`.
    fn grey(&self, l: f64) -> f64 {
        match self {
            Self::Exact(response) => 255.0 * response.encode(l),
            Self::Table(table) => lookup(table, l),
        }
    }
}

/// 255 × the encoded grey level of linear intensity `l`, interpolated in `table`.
fn lookup(table: &Table, l: f64) -> f64 {
    let at = l.clamp(0.0, 1.0) * SRGB_TABLE as f64;
    let i = (at as usize).min(SRGB_TABLE - 1);
    let f = at - i as f64;
    let [lo, hi] = [table[i], table[i + 1]];
    lo + f * (hi - lo)
}

/// `imageproc::filter::gaussian_blur_f32`, bit for bit (its kernel, its edge clamping, its
/// order of summation in f32), with the rows in parallel: the horizontal pass up front, the
/// vertical one a row at a time ([`Blur::down`]).
struct Blur {
    kernel: Vec<f32>,
    across: Vec<f32>,
    w: usize,
    h: usize,
}

impl Blur {
    fn new(image: &Radiance, sigma: f32) -> Self {
        let kernel = gaussian_kernel(sigma);
        let (w, h) = (image.width() as usize, image.height() as usize);
        let half = kernel.len() / 2;
        let mut across = vec![0f32; 3 * w * h];
        across
            .par_chunks_mut(3 * w)
            .zip(image.as_raw().par_chunks(3 * w))
            .for_each(|(out, row)| {
                // The interior a tap at a time over the whole row (it vectorizes; each value
                // still sums its taps in order), the clamped ends a value at a time.
                let lo = half.min(w);
                let interior = 3 * lo..3 * w.saturating_sub(half).max(lo);
                for (tap, k) in kernel.iter().enumerate() {
                    let from = &row[3 * tap..];
                    for (o, &r) in out[interior.clone()].iter_mut().zip(from) {
                        *o += r * k;
                    }
                }
                for x in (0..w).filter(|&x| x < half || x + half >= w) {
                    for c in 0..3 {
                        let mut acc = 0f32;
                        for (tap, k) in kernel.iter().enumerate() {
                            acc += row[3 * clamped(x, tap, half, w) + c] * k;
                        }
                        out[3 * x + c] = acc;
                    }
                }
            });
        Self {
            kernel,
            across,
            w,
            h,
        }
    }

    /// Row `y` of the blurred image (`out` starts at zero): a tap at a time over the row, so
    /// each value sums its taps in order.
    fn down(&self, y: usize, out: &mut [f32]) {
        let (row, half) = (3 * self.w, self.kernel.len() / 2);
        for (tap, k) in self.kernel.iter().enumerate() {
            let from = &self.across[row * clamped(y, tap, half, self.h)..][..row];
            for (o, &r) in out.iter_mut().zip(from) {
                *o += r * k;
            }
        }
    }
}

/// The index `i + tap - half`, clamped to `0..n` (the image's edge repeats).
fn clamped(i: usize, tap: usize, half: usize, n: usize) -> usize {
    (i + tap).saturating_sub(half).min(n - 1)
}

/// imageproc's Gaussian kernel: radius ⌈2σ⌉, normalized in f32.
fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let radius = (2.0 * sigma).ceil() as usize;
    let pdf = |x: f32| {
        (sigma * (2.0 * std::f32::consts::PI).sqrt()).recip()
            * (-x.powi(2) / (2.0 * sigma.powi(2))).exp()
    };
    let mut kernel = vec![0.0; 2 * radius + 1];
    for i in 0..=radius {
        kernel[radius + i] = pdf(i as f32);
        kernel[radius - i] = pdf(i as f32);
    }
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    kernel
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exposed(radiance: Radiance, sensor: &Sensor, response: Response, seed: u64) -> RgbImage {
        let noise = sensor_noise(seed, radiance.len());
        expose(radiance, sensor, response, &noise)
    }

    #[test]
    fn the_srgb_table_is_the_curve_within_a_fraction_of_a_grey_level() {
        let table = Curve::of(Response::Srgb);
        let worst = (0..=200_000)
            .map(|i| {
                let l = f64::from(i) / 200_000.0;
                (table.grey(l) - 255.0 * Response::Srgb.encode(l)).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{worst} grey levels");
        assert_eq!(quantize(-3.0), 0);
        assert_eq!(quantize(254.6), 255);
        assert_eq!(quantize(300.0), 255);
        assert_eq!(quantize(17.49), 17);
        assert_eq!(quantize(17.5), 18);
    }

    #[test]
    fn the_parallel_blur_is_imageprocs_bit_for_bit() {
        let image = Radiance::from_fn(37, 23, |x, y| {
            let v = ((x * 7919 + y * 104_729) % 1000) as f32 / 1000.0;
            Rgb([v, 1.0 - v, (v * 3.0) % 1.0])
        });
        for sigma in [0.6, 1.0, 2.5] {
            let b = Blur::new(&image, sigma);
            let mut ours = Vec::new();
            for y in 0..image.height() as usize {
                let mut row = vec![0f32; 3 * image.width() as usize];
                b.down(y, &mut row);
                ours.extend(row);
            }
            let theirs = imageproc::filter::gaussian_blur_f32(&image, sigma);
            assert_eq!(&ours, theirs.as_raw(), "σ = {sigma}");
        }
    }

    /// A vertical step from linear intensity 0.05 to 0.6 at x = 20, 40 × 8 px.
    fn step() -> Radiance {
        Radiance::from_fn(40, 8, |x, _| Rgb([if x < 20 { 0.05 } else { 0.6 }; 3]))
    }

    fn quiet() -> Sensor {
        Sensor {
            blur_px: 0.0,
            noise: 0.0,
            ..Sensor::default()
        }
    }

    #[test]
    fn the_grey_levels_are_the_response_curve_of_the_intensity() {
        let ramp = Radiance::from_fn(256, 1, |x, _| Rgb([x as f32 / 255.0; 3]));
        for response in [Response::Srgb, Response::Linear, Response::Gamma(2.2)] {
            let image = exposed(ramp.clone(), &quiet(), response, 1);
            for (x, _, p) in image.enumerate_pixels() {
                let expected = (255.0 * response.encode(f64::from(x) / 255.0)).round();
                assert_eq!(f64::from(p.0[0]), expected, "{response:?} at {x}");
            }
        }
        let srgb = exposed(ramp, &quiet(), Response::Srgb, 1);
        assert!(srgb.get_pixel(50, 0).0[0] > 120, "sRGB lifts the mid-tones");
    }

    #[test]
    fn the_optics_blur_a_step_before_the_response_curve() {
        let steepest = |image: &RgbImage| {
            (0..39)
                .map(|x| image.get_pixel(x, 4).0[0].abs_diff(image.get_pixel(x + 1, 4).0[0]))
                .max()
                .unwrap_or(0)
        };
        let sharp = exposed(step(), &quiet(), Response::Linear, 1);
        let blurred = Sensor {
            blur_px: 1.5,
            ..quiet()
        };
        let soft = exposed(step(), &blurred, Response::Linear, 1);
        assert_eq!(steepest(&sharp), 140);
        assert!(steepest(&soft) < 60, "{}", steepest(&soft));
        // Blurred in linear light: the middle of the ramp is the mean of the two intensities.
        let mid = exposed(step(), &blurred, Response::Srgb, 1);
        let halfway = 255.0 * Response::Srgb.encode(0.325);
        let between =
            (f64::from(mid.get_pixel(19, 4).0[0]) + f64::from(mid.get_pixel(20, 4).0[0])) / 2.0;
        assert!((between - halfway).abs() < 12.0, "{between} vs {halfway}");
    }

    #[test]
    fn the_noise_is_seeded_and_has_its_sigma() {
        let noisy = Sensor {
            blur_px: 0.0,
            noise: 3.0,
            ..Sensor::default()
        };
        let flat = Radiance::from_fn(64, 64, |_, _| Rgb([0.4; 3]));
        let a = exposed(flat.clone(), &noisy, Response::Linear, 5);
        assert_eq!(a, exposed(flat.clone(), &noisy, Response::Linear, 5));
        assert_ne!(a, exposed(flat, &noisy, Response::Linear, 6));
        let values: Vec<f64> = a.pixels().map(|p| f64::from(p.0[1])).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!(
            (mean - 102.0).abs() < 0.5 && (sd - 3.0).abs() < 0.3,
            "{mean} ± {sd}"
        );
    }

    #[test]
    fn a_pixel_integrates_a_regular_grid_of_rays() {
        assert_eq!(
            subsamples(2),
            vec![(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)]
        );
        let three = subsamples(3);
        assert_eq!(three.len(), 9);
        assert!(three.contains(&(0.0, 0.0)));
    }
}
