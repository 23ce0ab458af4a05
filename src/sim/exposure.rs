//! The simulated camera's image formation: what turns ray-traced radiance into what a real
//! sensor delivers — the optics' blur on linear intensity, the response curve, sensor noise
//! and 8-bit quantization — as the camera's [`Sensor`] and [`Response`] say.

use image::{ImageBuffer, Rgb, RgbImage};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};

use crate::robot::{Response, Sensor};

/// Sub-pixel offsets of the `n × n` rays one pixel integrates, on a regular grid.
pub(super) fn subsamples(n: u32) -> Vec<(f64, f64)> {
    let n = n.max(1);
    let at = |i: u32| (f64::from(i) + 0.5) / f64::from(n) - 0.5;
    (0..n * n).map(|i| (at(i % n), at(i / n))).collect()
}

/// Linear intensity, 0–1 per channel.
pub(super) type Radiance = ImageBuffer<Rgb<f32>, Vec<f32>>;

/// The 8-bit image a sensor delivers from linear intensity: the optics' blur, the response
/// curve, then noise (σ in grey levels, seeded) and quantization.
pub(super) fn expose(
    radiance: Radiance,
    sensor: &Sensor,
    response: Response,
    seed: u64,
) -> RgbImage {
    let radiance = if sensor.blur_px > 0.0 {
        imageproc::filter::gaussian_blur_f32(&radiance, sensor.blur_px as f32)
    } else {
        radiance
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut rgb = RgbImage::new(radiance.width(), radiance.height());
    for (out, linear) in rgb.pixels_mut().zip(radiance.pixels()) {
        *out = Rgb(linear.0.map(|l| {
            let n: f64 = StandardNormal.sample(&mut rng);
            (255.0 * response.encode(f64::from(l)) + n * sensor.noise)
                .round()
                .clamp(0.0, 255.0) as u8
        }));
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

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
            let image = expose(ramp.clone(), &quiet(), response, 1);
            for (x, _, p) in image.enumerate_pixels() {
                let expected = (255.0 * response.encode(f64::from(x) / 255.0)).round();
                assert_eq!(f64::from(p.0[0]), expected, "{response:?} at {x}");
            }
        }
        let srgb = expose(ramp, &quiet(), Response::Srgb, 1);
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
        let sharp = expose(step(), &quiet(), Response::Linear, 1);
        let blurred = Sensor {
            blur_px: 1.5,
            ..quiet()
        };
        let soft = expose(step(), &blurred, Response::Linear, 1);
        assert_eq!(steepest(&sharp), 140);
        assert!(steepest(&soft) < 60, "{}", steepest(&soft));
        // Blurred in linear light: the middle of the ramp is the mean of the two intensities.
        let mid = expose(step(), &blurred, Response::Srgb, 1);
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
        let a = expose(flat.clone(), &noisy, Response::Linear, 5);
        assert_eq!(a, expose(flat.clone(), &noisy, Response::Linear, 5));
        assert_ne!(a, expose(flat, &noisy, Response::Linear, 6));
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
