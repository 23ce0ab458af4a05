//! Edges where the light changes, not where the camera's response curve bends them: the image
//! decoded to linear intensity (one lookup table per image, [`Response::decode_table`]) before
//! Canny and the sub-pixel localization of the rim's edge points.
//!
//! A blurred step encoded by a gamma curve has its steepest grey-level slope moved toward the
//! dark side by 0.2–0.3 px; the rim's edges then move into the dark opening, the ellipse
//! shrinks and the known diameter puts the opening too far away. In linear intensity the
//! blurred step is symmetric again and its gradient peaks on the edge.

use image::{GrayImage, ImageBuffer, Luma, RgbImage};

use super::ellipse::Ellipse;
use crate::robot::Response;

/// Linear intensity, on the grey levels' 0–255 scale.
pub type Luminance = ImageBuffer<Luma<f32>, Vec<f32>>;

/// Rec. 709 luma weights, applied to linear R, G, B.
const LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// The image's linear intensity: each channel decoded through `response`, then weighted.
pub fn luminance(rgb: &RgbImage, response: Response) -> Luminance {
    let table = response.decode_table();
    Luminance::from_fn(rgb.width(), rgb.height(), |x, y| {
        let p = rgb.get_pixel(x, y).0;
        Luma([(0..3).map(|c| LUMA[c] * table[usize::from(p[c])]).sum()])
    })
}

/// The linear intensity rounded to 8 bits, for Canny and the mask-level steps.
pub fn to_gray(image: &Luminance) -> GrayImage {
    GrayImage::from_fn(image.width(), image.height(), |x, y| {
        Luma([image.get_pixel(x, y).0[0].round().clamp(0.0, 255.0) as u8])
    })
}

/// σ of the smoothing before the gradient, px: it averages the sensor noise along the edge.
const SMOOTHING_PX: f32 = 0.7;

/// The peak of three samples `minus, centre, plus` at −1, 0, +1: its offset in (−0.5, 0.5) and,
/// when all are positive, the variance of the Gaussian through them (a parabola through their
/// logarithms — exact for the gradient of a Gaussian-blurred step), else a parabola's peak
/// without a variance; `None` without a maximum.
fn peak(minus: f64, centre: f64, plus: f64) -> Option<(f64, Option<f64>)> {
    let gaussian = minus > 0.0 && centre > 0.0 && plus > 0.0;
    let (a, b, c) = if gaussian {
        (minus.ln(), centre.ln(), plus.ln())
    } else {
        (minus, centre, plus)
    };
    let curvature = a - 2.0 * b + c;
    (curvature < -1e-12).then(|| {
        let offset = (0.5 * (a - c) / curvature).clamp(-0.5, 0.5);
        (offset, gaussian.then(|| -1.0 / curvature))
    })
}

/// Edge points located to sub-pixel accuracy, and how wide their edges are.
#[derive(Clone, Debug, Default)]
pub struct Located {
    /// The points, px.
    pub points: Vec<(f64, f64)>,
    /// The variance the edges are averaged over along themselves, px²: the median variance of
    /// the gradient's profile across them (optics, pixel, the localizer's smoothing), with the
    /// Sobel's central difference across (1/3 px²) swapped for its [1 2 1] smoothing along
    /// (1/2 px²); 0 when none was measured. Curvature shifts an edge by this over 2ρ.
    pub width2_px2: f64,
}

/// The gradient maximum of a blurred curved edge lies toward its centre of curvature, by
/// `w / (2ρ)` for an edge of profile variance `w` and radius of curvature `ρ` (0.03 px on a
/// 28 px rim): the ellipse through such points is too small, and the known diameter then puts
/// the opening too far away. This undoes it to first order: each semi-axis grows by the shift
/// at its ends, where ρ is `b²/a` (major) and `a²/b` (minor).
pub fn unbend(e: &Ellipse, width2_px2: f64) -> Ellipse {
    let (a, b) = (e.major / 2.0, e.minor / 2.0);
    if !(width2_px2 > 0.0 && a > 0.0 && b > 0.0) {
        return *e;
    }
    Ellipse {
        major: 2.0 * (a + width2_px2 * a / (2.0 * b * b)),
        minor: 2.0 * (b + width2_px2 * b / (2.0 * a * a)),
        ..*e
    }
}

/// Moves each edge pixel to the sub-pixel maximum of the linear intensity's gradient
/// magnitude, along the grid axis nearer the gradient, on the image smoothed with σ = 0.7 px:
/// the fit then sees the edge's position, not which of the two pixels of a step Canny kept.
pub fn subpixel(image: &Luminance, points: &[(f64, f64)]) -> Located {
    let smooth = imageproc::filter::gaussian_blur_f32(image, SMOOTHING_PX);
    let (w, h) = (i64::from(image.width()), i64::from(image.height()));
    let at = |x: i64, y: i64| {
        f64::from(
            smooth
                .get_pixel(x.clamp(0, w - 1) as u32, y.clamp(0, h - 1) as u32)
                .0[0],
        )
    };
    // Sobel on the smoothed intensity.
    let gradient = |x: i64, y: i64| {
        let gx = at(x + 1, y - 1) + 2.0 * at(x + 1, y) + at(x + 1, y + 1)
            - at(x - 1, y - 1)
            - 2.0 * at(x - 1, y)
            - at(x - 1, y + 1);
        let gy = at(x - 1, y + 1) + 2.0 * at(x, y + 1) + at(x + 1, y + 1)
            - at(x - 1, y - 1)
            - 2.0 * at(x, y - 1)
            - at(x + 1, y - 1);
        (gx, gy)
    };
    let magnitude = |x: i64, y: i64| {
        let g = gradient(x, y);
        g.0.hypot(g.1)
    };
    let mut widths = Vec::new();
    let points = points
        .iter()
        .map(|&(x, y)| {
            let (px, py) = (x as i64, y as i64);
            let (gx, gy) = gradient(px, py);
            if gx.hypot(gy) < 1e-9 {
                return (x, y);
            }
            // Along the grid axis nearer the gradient (Devernay's sub-pixel Canny): the
            // samples are pixels, not interpolations, whose bias grows toward 45°.
            let step = if gx.abs() >= gy.abs() { (1, 0) } else { (0, 1) };
            let at = |k: i64| magnitude(px + k * step.0, py + k * step.1);
            // Canny keeps some pixels of a slanted edge a pixel off its ridge: climb to the
            // ridge (at most two pixels) before interpolating.
            let mut k = 0;
            for _ in 0..2 {
                let centre = at(k);
                if at(k + 1) > centre {
                    k += 1;
                } else if at(k - 1) > centre {
                    k -= 1;
                } else {
                    break;
                }
            }
            let Some((d, variance)) = peak(at(k - 1), at(k), at(k + 1)) else {
                return (x, y);
            };
            // Across the edge the profile is narrower than along the axis by cos θ.
            if let Some(v) = variance {
                let cos = gx.abs().max(gy.abs()) / gx.hypot(gy);
                widths.push(v * cos * cos);
            }
            let t = k as f64 + d;
            (x + t * step.0 as f64, y + t * step.1 as f64)
        })
        .collect();
    widths.sort_by(f64::total_cmp);
    Located {
        points,
        width2_px2: widths
            .get(widths.len() / 2)
            .map_or(0.0, |w| w - 1.0 / 3.0 + 1.0 / 2.0),
    }
}

#[cfg(test)]
mod tests {
    use image::Rgb;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;
    use rand_distr::{Distribution, StandardNormal};

    use super::*;
    use crate::settings::PerceptionSettings;

    /// Φ, the standard normal CDF (Abramowitz–Stegun 7.1.26 for erf: |error| < 1.5e-7).
    fn phi(x: f64) -> f64 {
        let z = x.abs() / std::f64::consts::SQRT_2;
        let t = 1.0 / (1.0 + 0.327_591_1 * z);
        let poly = t
            * (0.254_829_592
                + t * (-0.284_496_736
                    + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        let erf = 1.0 - poly * (-z * z).exp();
        0.5 * (1.0 + erf.copysign(x))
    }

    /// Side of the synthetic images, px.
    const SIDE: u32 = 120;

    /// Linear intensity of an edge: `dark` on the side where `side(x, y) < 0` (or beyond, when
    /// `dark_outside`), `bright` on the other, integrated over each pixel by 8 × 8 rays;
    /// `blur` σ as a profile across the edge (exact for a straight one).
    fn edge_intensity(side: impl Fn(f64, f64) -> f64, blur: f64, dark_outside: bool) -> Vec<f64> {
        let (dark, bright) = (0.06, 0.7);
        (0..SIDE * SIDE)
            .map(|i| {
                let (x, y) = (f64::from(i % SIDE), f64::from(i / SIDE));
                let sum: f64 = (0..64)
                    .map(|k| {
                        let u = x + (f64::from(k % 8) + 0.5) / 8.0 - 0.5;
                        let v = y + (f64::from(k / 8) + 0.5) / 8.0 - 0.5;
                        let d = if dark_outside {
                            -side(u, v)
                        } else {
                            side(u, v)
                        };
                        if blur > 0.0 {
                            dark + (bright - dark) * phi(d / blur)
                        } else if d < 0.0 {
                            dark
                        } else {
                            bright
                        }
                    })
                    .sum();
                sum / 64.0
            })
            .collect()
    }

    /// A 2-D Gaussian blur of σ `blur` (kernel to 4σ): what optics do to a curved edge.
    fn blur_2d(image: &[f64], blur: f64) -> Vec<f64> {
        let r = (4.0 * blur).ceil() as i64;
        let kernel: Vec<f64> = (-r..=r)
            .map(|k| (-(k * k) as f64 / (2.0 * blur * blur)).exp())
            .collect();
        let total: f64 = kernel.iter().sum();
        let n = i64::from(SIDE);
        let pass = |img: &[f64], horizontal: bool| -> Vec<f64> {
            (0..n * n)
                .map(|i| {
                    let (x, y) = (i % n, i / n);
                    (-r..=r)
                        .map(|k| {
                            let (xx, yy) = if horizontal {
                                ((x + k).clamp(0, n - 1), y)
                            } else {
                                (x, (y + k).clamp(0, n - 1))
                            };
                            kernel[(k + r) as usize] * img[(yy * n + xx) as usize]
                        })
                        .sum::<f64>()
                        / total
                })
                .collect()
        };
        pass(&pass(image, true), false)
    }

    /// What a camera delivers of linear intensity: encoded by `response`, noise σ `noise`
    /// grey levels, 8 bits.
    fn camera_image(intensity: &[f64], response: Response, noise: f64) -> RgbImage {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        RgbImage::from_fn(SIDE, SIDE, |x, y| {
            let n: f64 = StandardNormal.sample(&mut rng);
            let l = intensity[(y * SIDE + x) as usize];
            let v = (255.0 * response.encode(l) + noise * n).round();
            Rgb([v.clamp(0.0, 255.0) as u8; 3])
        })
    }

    /// A disk of radius `r` about `(60.3, 59.8)`, dark or bright, blurred in 2-D.
    fn disk_image(r: f64, blur: f64, dark_disk: bool, response: Response) -> RgbImage {
        let side = |u: f64, v: f64| (u - 60.3).hypot(v - 59.8) - r;
        let sharp = edge_intensity(side, 0.0, !dark_disk);
        camera_image(&blur_2d(&sharp, blur), response, 3.0)
    }

    /// The located edge points of an image, decoded through `response`, at least 10 px from
    /// its border.
    fn located(rgb: &RgbImage, response: Response) -> Vec<(f64, f64)> {
        locate(rgb, response).points
    }

    fn locate(rgb: &RgbImage, response: Response) -> Located {
        let s = PerceptionSettings::default();
        let lum = luminance(rgb, response);
        let canny = imageproc::edges::canny(&to_gray(&lum), s.canny_low, s.canny_high);
        let points: Vec<(f64, f64)> = canny
            .enumerate_pixels()
            .filter(|(x, y, p)| p.0[0] > 0 && (10..110).contains(x) && (10..110).contains(y))
            .map(|(x, y, _)| (f64::from(x), f64::from(y)))
            .collect();
        subpixel(&lum, &points)
    }

    fn mean(values: impl Iterator<Item = f64>) -> (f64, usize) {
        let (sum, n) = values.fold((0.0, 0), |(s, n), v| (s + v, n + 1));
        (sum / n.max(1) as f64, n)
    }

    /// The mean signed distance of the located points from a straight edge through
    /// `(60 + offset, 60)` at `angle` from the image's y axis, for blur σ 0.3–1.5 px.
    fn straight_edge_bias(response: Response, noise: f64, dark_outside: bool) {
        for blur in [0.3, 0.6, 0.85, 1.0, 1.5] {
            for (angle, offset) in [
                (0.0, 0.0),
                (0.0, 0.25),
                (0.0, 0.5),
                (0.3, 0.4),
                (0.785, 0.15),
            ] {
                let (nx, ny) = (f64::cos(angle), -f64::sin(angle));
                let side = |u: f64, v: f64| (u - 60.0 - offset) * nx + (v - 60.0) * ny;
                let rgb = camera_image(&edge_intensity(side, blur, dark_outside), response, noise);
                let (bias, n) = mean(located(&rgb, response).into_iter().map(|(u, v)| side(u, v)));
                assert!(n > 60, "blur {blur}, angle {angle}: {n} edge points");
                assert!(
                    bias.abs() <= 0.05,
                    "blur {blur} px, angle {angle}, offset {offset}: the edge is located {bias:+.3} px off"
                );
            }
        }
    }

    #[test]
    fn a_straight_edge_is_located_within_5_hundredths_of_a_pixel_through_gamma() {
        straight_edge_bias(Response::Gamma(2.2), 3.0, false);
    }

    #[test]
    fn a_straight_edge_of_the_other_polarity_is_located_within_5_hundredths_of_a_pixel() {
        straight_edge_bias(Response::Gamma(2.2), 3.0, true);
    }

    #[test]
    fn a_straight_edge_is_located_within_5_hundredths_of_a_pixel_through_srgb_and_linear() {
        straight_edge_bias(Response::Srgb, 2.0, false);
        straight_edge_bias(Response::Linear, 2.0, true);
    }

    /// The mean radius of the located points of a disk of radius `r` px about `(60.3, 59.8)`,
    /// rendered through `response` and decoded through `decode`, and that radius unbent by the
    /// edges' measured width (what the rim's ellipse gets).
    fn disk_radius(
        r: f64,
        blur: f64,
        dark_disk: bool,
        response: Response,
        decode: Response,
    ) -> (f64, f64) {
        let (cx, cy) = (60.3, 59.8);
        let side = |u: f64, v: f64| (u - cx).hypot(v - cy) - r;
        let rgb = disk_image(r, blur, dark_disk, response);
        let all = locate(&rgb, decode);
        let points: Vec<(f64, f64)> = all
            .points
            .into_iter()
            .filter(|&(u, v)| side(u, v).abs() < 3.0)
            .collect();
        assert!(points.len() > 100, "{} rim points", points.len());
        let located = mean(points.iter().map(|&(u, v)| (u - cx).hypot(v - cy))).0;
        let circle = Ellipse {
            u: cx,
            v: cy,
            major: 2.0 * located,
            minor: 2.0 * located,
            angle: 0.0,
        };
        (located, unbend(&circle, all.width2_px2).major / 2.0)
    }

    #[test]
    fn a_dark_opening_in_a_bright_rim_and_the_reverse_keep_their_size_through_gamma() {
        // Blurred in 2-D, a curved edge's gradient peaks inside it (by w/2ρ); unbent, the
        // rim is where it is, for blur σ 0.3–1.5 px and both polarities.
        let gamma = Response::Gamma(2.2);
        let (mut bent, mut straight) = (0.0, 0.0);
        for r in [20.0, 28.0, 40.0] {
            for blur in [0.3, 0.6, 0.85, 1.0, 1.5] {
                for dark_disk in [true, false] {
                    let (located, unbent) = disk_radius(r, blur, dark_disk, gamma, gamma);
                    assert!(
                        (unbent - r).abs() <= 0.05,
                        "r {r}, blur {blur}, dark disk {dark_disk}: radius {located:.3} px, unbent {unbent:.3}"
                    );
                    bent += (located - r).abs();
                    straight += (unbent - r).abs();
                }
            }
        }
        assert!(
            straight < bent / 3.0,
            "unbending: {bent:.3} → {straight:.3} px in all"
        );
    }

    #[test]
    fn without_decoding_the_dark_opening_shrinks() {
        // The fault this module exists for: located on the encoded grey levels, the rim of a
        // dark opening moves inward by a fifth of a pixel or more.
        let gamma = Response::Gamma(2.2);
        for blur in [0.6, 0.85] {
            let (_, r) = disk_radius(28.0, blur, true, gamma, Response::Linear);
            assert!(28.0 - r > 0.15, "blur {blur}: radius {r:.3} px");
        }
    }

    #[test]
    fn the_peak_of_a_sampled_gaussian_is_exact() {
        for centre in [-0.4, -0.1, 0.0, 0.27, 0.45] {
            let g = |x: f64| (-(x - centre) * (x - centre) / 2.0).exp();
            let (p, variance) = peak(g(-1.0), g(0.0), g(1.0)).expect("a maximum");
            assert!((p - centre).abs() < 1e-12, "{p} vs {centre}");
            assert!((variance.expect("a Gaussian") - 1.0).abs() < 1e-12);
        }
        assert_eq!(peak(1.0, 1.0, 1.0), None, "a flat run has no peak");
    }
}
