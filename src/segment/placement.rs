//! Where an image's pixels sit in a model's input, stretched over all of it or letterboxed,
//! and the sampling both ways: the input tensor from the image, an output grid (which covers
//! the whole input) at the image's pixels. Bilinear at the pixel centres, no antialiasing, so
//! that any runtime reproduces it (`tools/segmenter_numpy.py` is the same).

use image::RgbImage;
use tract_onnx::prelude::*;

use crate::settings::Resize;

/// Ultralytics' letterbox grey.
const PAD_GREY: f32 = 114.0;

/// Where sample `i` of `n` falls on a grid of `cells` with the pixel centres aligned: the two
/// cells either side and the weight of the second.
pub(super) fn centre_aligned(i: u32, n: u32, cells: usize) -> (usize, usize, f64) {
    let at = ((f64::from(i) + 0.5) * cells as f64 / f64::from(n) - 0.5).max(0.0);
    let lo = (at.floor() as usize).min(cells - 1);
    (lo, (lo + 1).min(cells - 1), (at - lo as f64).min(1.0))
}

/// One axis: `image` pixels scaled onto `content` pixels of the input's `input`, from `pad` on.
#[derive(Clone, Copy, Debug)]
struct Axis {
    image: u32,
    input: u32,
    pad: u32,
    content: u32,
}

impl Axis {
    fn stretched(&self) -> bool {
        self.pad == 0 && self.content == self.input
    }

    /// The image cells input sample `i` reads, `None` in the padding.
    fn input_to_image(&self, i: u32) -> Option<(usize, usize, f64)> {
        (self.pad..self.pad + self.content)
            .contains(&i)
            .then(|| centre_aligned(i - self.pad, self.content, self.image as usize))
    }

    /// Image pixel `i`'s centre in input px.
    fn image_to_input(&self, i: u32) -> f64 {
        f64::from(self.pad) + (f64::from(i) + 0.5) * f64::from(self.content) / f64::from(self.image)
    }

    /// The cells of a grid of `cells` over the whole input that image pixel `i` reads.
    fn image_to_grid(&self, i: u32, cells: usize) -> (usize, usize, f64) {
        if self.stretched() {
            return centre_aligned(i, self.image, cells);
        }
        let at = (self.image_to_input(i) * cells as f64 / f64::from(self.input) - 0.5).max(0.0);
        let lo = (at.floor() as usize).min(cells - 1);
        (lo, (lo + 1).min(cells - 1), (at - lo as f64).min(1.0))
    }
}

/// How a `width × height` image sits in a model's `[height, width]` input.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placement {
    x: Axis,
    y: Axis,
}

impl Placement {
    /// The image's placement: stretched, or letterboxed as Ultralytics' `LetterBox` does (the
    /// scale that fits, the content rounded to whole pixels and centred).
    pub(super) fn new(
        resize: Resize,
        (width, height): (u32, u32),
        [rows, columns]: [u32; 2],
    ) -> Self {
        let axis = |image: u32, input: u32, content: u32| Axis {
            image,
            input,
            pad: ((f64::from(input - content) / 2.0 - 0.1).round() as u32),
            content,
        };
        match resize {
            Resize::Stretch => Self {
                x: axis(width, columns, columns),
                y: axis(height, rows, rows),
            },
            Resize::Letterbox => {
                let scale = (f64::from(columns) / f64::from(width))
                    .min(f64::from(rows) / f64::from(height));
                let fit = |side: u32, input: u32| {
                    ((f64::from(side) * scale).round() as u32).clamp(1, input)
                };
                Self {
                    x: axis(width, columns, fit(width, columns)),
                    y: axis(height, rows, fit(height, rows)),
                }
            }
        }
    }

    /// The input tensor `[1, 3, rows, columns]`: channel `c` is `(value / 255 − mean[c]) /
    /// std[c]`, the padding grey 114.
    pub(super) fn input_tensor(&self, image: &RgbImage, mean: [f32; 3], std: [f32; 3]) -> Tensor {
        let columns: Vec<_> = (0..self.x.input)
            .map(|x| self.x.input_to_image(x))
            .collect();
        let rows: Vec<_> = (0..self.y.input)
            .map(|y| self.y.input_to_image(y))
            .collect();
        let value =
            |x: usize, y: usize, c: usize| f64::from(image.get_pixel(x as u32, y as u32)[c]);
        let shape = (1, 3, self.y.input as usize, self.x.input as usize);
        tract_ndarray::Array4::from_shape_fn(shape, |(_, c, y, x)| {
            let value = match (columns[x], rows[y]) {
                (Some((x0, x1, tx)), Some((y0, y1, ty))) => {
                    let top = value(x0, y0, c) + (value(x1, y0, c) - value(x0, y0, c)) * tx;
                    let bottom = value(x0, y1, c) + (value(x1, y1, c) - value(x0, y1, c)) * tx;
                    (top + (bottom - top) * ty) as f32
                }
                _ => PAD_GREY,
            };
            (value / 255.0 - mean[c]) / std[c]
        })
        .into()
    }

    /// Per image column and per image row, the cells of a `columns × rows` grid over the
    /// whole input they read.
    pub(super) fn grid(&self, columns: usize, rows: usize) -> GridSampling {
        GridSampling {
            x: (0..self.x.image)
                .map(|x| self.x.image_to_grid(x, columns))
                .collect(),
            y: (0..self.y.image)
                .map(|y| self.y.image_to_grid(y, rows))
                .collect(),
        }
    }

    /// Image pixel `(x, y)`'s centre in input px.
    pub(super) fn in_input(&self, x: u32, y: u32) -> (f64, f64) {
        (self.x.image_to_input(x), self.y.image_to_input(y))
    }

    /// The image's size, px.
    pub(super) fn image_size(&self) -> (u32, u32) {
        (self.x.image, self.y.image)
    }
}

/// The grid cells each image column and row reads, and the weight of the second.
pub(super) struct GridSampling {
    pub(super) x: Vec<(usize, usize, f64)>,
    pub(super) y: Vec<(usize, usize, f64)>,
}
