//! The body mask's instances and their regions of interest.

use image::{GrayImage, Luma};
use imageproc::region_labelling::{Connectivity, connected_components};
use serde::Serialize;

/// A rectangle of the image, px.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Roi {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl Roi {
    /// The rectangle enlarged by `margin` of its size on every side, clipped to a
    /// `width × height` image.
    pub(super) fn enlarged(self, margin: f64, width: u32, height: u32) -> Self {
        let grow = |at: u32, size: u32, limit: u32| {
            let pad = (margin * f64::from(size)).round() as u32;
            let lo = at.saturating_sub(pad);
            (lo, (at + size + pad).min(limit) - lo)
        };
        let (x, w) = grow(self.x, self.width, width);
        let (y, h) = grow(self.y, self.height, height);
        Self {
            x,
            y,
            width: w,
            height: h,
        }
    }
}

/// One instance: its own mask, its box and its area, px.
pub(super) struct Instance {
    pub(super) mask: GrayImage,
    pub(super) bounds: Roi,
    pub(super) area_px: u32,
}

/// The connected components (8-connected) of `mask` with at least `min_area` pixels, in the
/// order of their labels (the raster order of their first pixels).
pub(super) fn instances(mask: &GrayImage, min_area: u32) -> Vec<Instance> {
    let labels = connected_components(mask, Connectivity::Eight, Luma([0u8]));
    let count = labels.pixels().map(|p| p[0]).max().unwrap_or(0) as usize;
    // Per label: area and box (x0, y0, x1, y1), inclusive.
    let mut found = vec![(0u32, [u32::MAX, u32::MAX, 0, 0]); count + 1];
    for (x, y, p) in labels.enumerate_pixels() {
        let (area, [x0, y0, x1, y1]) = &mut found[p[0] as usize];
        *area += 1;
        (*x0, *y0, *x1, *y1) = ((*x0).min(x), (*y0).min(y), (*x1).max(x), (*y1).max(y));
    }
    (1..=count)
        .filter(|&label| found[label].0 >= min_area)
        .map(|label| {
            let (area_px, [x0, y0, x1, y1]) = found[label];
            let mask = GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
                Luma([if labels.get_pixel(x, y)[0] == label as u32 {
                    255
                } else {
                    0
                }])
            });
            let bounds = Roi {
                x: x0,
                y: y0,
                width: x1 - x0 + 1,
                height: y1 - y0 + 1,
            };
            Instance {
                mask,
                bounds,
                area_px,
            }
        })
        .collect()
}
