//! One ONNX segmentation model, loaded and checked against its settings, and run on an image
//! to the probability of its class at every pixel.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use image::{GrayImage, RgbImage};
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;
use tract_onnx::tract_hir::internal::DimLike;

use super::error::SegmentError;
use crate::settings::{ModelSettings, OutputLayout};

/// The probability of a model's class on the grid of its output, row by row.
pub struct Probability {
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl Probability {
    /// The pixels of a `width × height` image whose probability is above `threshold`: the
    /// grid is sampled bilinearly, its pixel centres aligned with the image's.
    pub fn mask(&self, width: u32, height: u32, threshold: f32) -> GrayImage {
        let p = |x: usize, y: usize| self.values[y * self.width + x];
        GrayImage::from_fn(width, height, |x, y| {
            let (x0, x1, tx) = centre_aligned(x, width, self.width);
            let (y0, y1, ty) = centre_aligned(y, height, self.height);
            let (tx, ty) = (tx as f32, ty as f32);
            let top = p(x0, y0) + (p(x1, y0) - p(x0, y0)) * tx;
            let bottom = p(x0, y1) + (p(x1, y1) - p(x0, y1)) * tx;
            image::Luma([if top + (bottom - top) * ty > threshold {
                255
            } else {
                0
            }])
        })
    }
}

/// Where sample `i` of `n` falls on a grid of `cells` with the pixel centres aligned: the two
/// cells either side and the weight of the second (`tools/segmenter_numpy.py` is the same).
fn centre_aligned(i: u32, n: u32, cells: usize) -> (usize, usize, f64) {
    let at = ((f64::from(i) + 0.5) * cells as f64 / f64::from(n) - 0.5).max(0.0);
    let lo = (at.floor() as usize).min(cells - 1);
    (lo, (lo + 1).min(cells - 1), (at - lo as f64).min(1.0))
}

/// `image` resized to `width × height` by bilinear sampling at the pixel centres (no
/// antialiasing, so that any runtime reproduces it exactly) and normalized: channel `c` is
/// `(value / 255 − mean[c]) / std[c]`, in the model's `[1, 3, height, width]` layout.
fn input_tensor(
    image: &RgbImage,
    [height, width]: [u32; 2],
    mean: [f32; 3],
    std: [f32; 3],
) -> Tensor {
    let (w, h) = image.dimensions();
    let columns: Vec<_> = (0..width)
        .map(|x| centre_aligned(x, width, w as usize))
        .collect();
    let rows: Vec<_> = (0..height)
        .map(|y| centre_aligned(y, height, h as usize))
        .collect();
    let value = |x: usize, y: usize, c: usize| f64::from(image.get_pixel(x as u32, y as u32)[c]);
    tract_ndarray::Array4::from_shape_fn((1, 3, height as usize, width as usize), |(_, c, y, x)| {
        let ((x0, x1, tx), (y0, y1, ty)) = (columns[x], rows[y]);
        let top = value(x0, y0, c) + (value(x1, y0, c) - value(x0, y0, c)) * tx;
        let bottom = value(x0, y1, c) + (value(x1, y1, c) - value(x0, y1, c)) * tx;
        let value = (top + (bottom - top) * ty) as f32;
        (value / 255.0 - mean[c]) / std[c]
    })
    .into()
}

/// A loaded model and its settings.
pub struct Model {
    path: PathBuf,
    settings: ModelSettings,
    /// `[height, width]`: the settings' or the model's.
    input: [u32; 2],
    plan: Arc<TypedRunnableModel>,
}

/// A shape for people: `1×3×64×64`, `?` where a dimension is not fixed.
fn shape(dims: &[Option<usize>]) -> String {
    let dim = |d: &Option<usize>| d.map_or("?".to_string(), |d| d.to_string());
    dims.iter().map(dim).collect::<Vec<_>>().join("×")
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("path", &self.path)
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl Model {
    /// Loads `settings.path` (relative to `base`) and checks that its input is
    /// `[1, 3, height, width]` (the size the model declares when the settings give none) and
    /// its output `[1, classes, h, w]`: a mismatch is an error
    /// naming both shapes.
    pub fn load(settings: &ModelSettings, base: &Path) -> Result<Self, SegmentError> {
        let path = base.join(&settings.path);
        let load = |e: TractError| SegmentError::Load {
            path: path.clone(),
            reason: format!("{e:#}"),
        };
        let mismatch = |what, model: String, settings: String| SegmentError::Shape {
            path: path.clone(),
            what,
            model,
            settings,
        };
        let model = tract_onnx::onnx().model_for_path(&path).map_err(load)?;
        let declared: Vec<Option<usize>> = (model.input_fact(0).map_err(load)?.shape.dims())
            .map(|d| d.concretize().and_then(|d| d.to_usize().ok()))
            .collect();
        let [h, w] = match (settings.input, &declared[..]) {
            (Some(input), _) => input.map(|side| side as usize),
            (None, [_, _, Some(h), Some(w)]) => [*h, *w],
            (None, _) => {
                let fixed = "1×3×H×W with H and W fixed (or give `input`)".to_owned();
                return Err(mismatch("input", shape(&declared), fixed));
            }
        };
        let want = [1, 3, h, w];
        let fits = declared.len() == 4
            && declared
                .iter()
                .zip(want)
                .all(|(d, w)| d.is_none_or(|d| d == w));
        if !fits {
            return Err(mismatch("input", shape(&declared), shape(&want.map(Some))));
        }
        let typed = (model.with_input_fact(0, f32::fact(want).into()))
            .and_then(|m| m.into_optimized())
            .map_err(load)?;
        let produced: Vec<Option<usize>> = (typed.output_fact(0).map_err(load)?.shape.iter())
            .map(|d| d.to_usize().ok())
            .collect();
        let OutputLayout::Logits { classes, .. } = settings.output;
        let fits = produced.len() == 4
            && produced[0] == Some(1)
            && produced[1] == Some(classes as usize)
            && produced[2..].iter().all(|d| d.is_some_and(|d| d > 0));
        if !fits {
            let logits = format!("1×{classes}×h×w (the logits of {classes} classes)");
            return Err(mismatch("output", shape(&produced), logits));
        }
        Ok(Self {
            plan: typed.into_runnable().map_err(load)?,
            path,
            input: [h as u32, w as u32],
            settings: settings.clone(),
        })
    }

    /// The model's settings.
    pub fn settings(&self) -> &ModelSettings {
        &self.settings
    }

    /// The probability of the model's class over `image`, resized to the model's input and
    /// normalized as the settings say: the softmax of the logits over the classes, the
    /// logistic function of the one logit when there is one class.
    pub fn probability(&self, image: &RgbImage) -> Result<Probability, SegmentError> {
        let run = |e: TractError| SegmentError::Run {
            path: self.path.clone(),
            reason: format!("{e:#}"),
        };
        let input = input_tensor(image, self.input, self.settings.mean, self.settings.std);
        let outputs = self.plan.run(tvec!(input.into())).map_err(run)?;
        let logits = outputs[0].to_plain_array_view::<f32>().map_err(run)?;
        let OutputLayout::Logits { classes, class } = self.settings.output;
        let (height, width) = (logits.shape()[2], logits.shape()[3]);
        let values = (0..height * width)
            .map(|i| {
                let at = |c: usize| logits[[0, c, i / width, i % width]];
                let own = at(class as usize);
                let others: f32 = (0..classes as usize).map(|c| (at(c) - own).exp()).sum();
                if classes == 1 {
                    1.0 / (1.0 + (-own).exp())
                } else {
                    1.0 / others
                }
            })
            .collect();
        Ok(Probability {
            width,
            height,
            values,
        })
    }
}
