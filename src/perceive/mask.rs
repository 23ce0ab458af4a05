//! Mask operations shared by the rim and the body cues: binarization, morphological cleanup,
//! hole filling, the rim band (eq:rim_band), and a mask's centroid and size.

use image::{GrayImage, Luma};
use imageproc::distance_transform::Norm;
use imageproc::morphology::{close, dilate, erode, open};

/// Binarizes a mask (nonzero > 127).
pub fn binary(mask: &GrayImage) -> GrayImage {
    GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([if mask.get_pixel(x, y).0[0] > 127 {
            255
        } else {
            0
        }])
    })
}

/// The refined opening mask M̂: close then open, removing holes and thin leaks.
pub fn refine_mask(mask: &GrayImage, radius: u8) -> GrayImage {
    let m = binary(mask);
    if radius == 0 {
        return m;
    }
    open(&close(&m, Norm::LInf, radius), Norm::LInf, radius)
}

/// The mask with its holes filled: background regions that do not reach the image border.
/// An opening's or a tube's image has none, so a hole is a segmenter's miss.
pub fn fill_holes(mask: &GrayImage) -> GrayImage {
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let set = |i: usize| mask.as_raw()[i] > 0;
    // Flood the background from the border (4-connected); what it does not reach is a hole.
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w)
        .flat_map(|x| [x, (h - 1) * w + x])
        .chain((0..h).flat_map(|y| [y * w, y * w + w - 1]))
        .filter(|&i| !set(i))
        .collect();
    while let Some(i) = stack.pop() {
        if outside[i] {
            continue;
        }
        outside[i] = true;
        let (x, y) = (i % w, i / w);
        let neighbours = [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ];
        stack.extend(
            neighbours
                .into_iter()
                .flatten()
                .filter(|&n| !outside[n] && !set(n)),
        );
    }
    GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([if outside[y as usize * w + x as usize] {
            0
        } else {
            255
        }])
    })
}

/// Implements eq:rim_band: `B = dilate(M̂, k_b) − erode(M̂, k_b)`.
pub fn rim_band(refined: &GrayImage, k: u8) -> GrayImage {
    let d = dilate(refined, Norm::LInf, k);
    let e = erode(refined, Norm::LInf, k);
    GrayImage::from_fn(refined.width(), refined.height(), |x, y| {
        Luma([
            if d.get_pixel(x, y).0[0] > 0 && e.get_pixel(x, y).0[0] == 0 {
                255
            } else {
                0
            },
        ])
    })
}

pub(super) fn mask_stats(mask: &GrayImage) -> (f64, f64, usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (x, y, p) in mask.enumerate_pixels() {
        if p.0[0] > 0 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1;
        }
    }
    let n1 = n.max(1) as f64;
    (sx / n1, sy / n1, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(size: u32, hole: bool) -> GrayImage {
        GrayImage::from_fn(size, size, |x, y| {
            let r = (f64::from(x) - 20.0).hypot(f64::from(y) - 20.0);
            Luma([if r < 12.0 && (!hole || r > 4.0) {
                255
            } else {
                0
            }])
        })
    }

    #[test]
    fn holes_are_filled_and_the_outside_is_kept() {
        let filled = fill_holes(&ring(40, true));
        assert_eq!(filled, fill_holes(&ring(40, false)));
        assert_eq!(filled, binary(&ring(40, false)));
        assert_eq!(filled.get_pixel(0, 0).0[0], 0);
        assert_eq!(filled.get_pixel(20, 20).0[0], 255);
    }
}
