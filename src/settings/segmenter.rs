//! Segmenter settings (§III-C's semantic stage, learned): the body model run on the whole
//! image, the opening model run on each body's region of interest, and how their outputs are
//! read. `crate::segment` checks the models' input and output shapes against them.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::{ProblemKind, Problems};

/// The two-stage segmenter: body instances on the whole image, then each one's opening.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SegmenterSettings {
    /// The model that finds the pipes' bodies in the whole image.
    pub body: ModelSettings,
    /// The model that finds the opening in one body's region of interest.
    pub opening: ModelSettings,
    /// A body instance (a connected component of the body mask) smaller than this is
    /// dropped, px of the image.
    #[serde(default = "default_min_area_px")]
    pub min_area_px: u32,
    /// A body's region of interest is its box enlarged by this fraction of the box's size on
    /// every side (clipped to the image).
    #[serde(default = "default_roi_margin")]
    pub roi_margin: f64,
}

fn default_min_area_px() -> u32 {
    200
}

fn default_roi_margin() -> f64 {
    0.15
}

/// One ONNX model and how to feed it and read it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelSettings {
    /// The `.onnx` file (relative paths are relative to the spec's directory).
    pub path: PathBuf,
    /// The model's input, `[height, width]` px: the image or region is resized to it. The
    /// input tensor is `[1, 3, height, width]`, RGB. Default: the size the model declares.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<[u32; 2]>,
    /// Per-channel mean on the 0–1 scale: the model sees `(value / 255 − mean) / std`.
    #[serde(default = "default_mean")]
    pub mean: [f32; 3],
    /// Per-channel standard deviation on the 0–1 scale.
    #[serde(default = "default_std")]
    pub std: [f32; 3],
    /// How the image is fitted to the input (default: stretched over all of it).
    #[serde(default, skip_serializing_if = "Resize::is_stretch")]
    pub resize: Resize,
    /// A pixel belongs to the class when its probability is above this.
    #[serde(default = "default_threshold")]
    pub threshold: f32,
    /// The layout of the model's output (default: the logits of two classes, background and
    /// the wanted one, as `tools/train_segmenter.py` exports).
    #[serde(default)]
    pub output: OutputLayout,
}

fn default_mean() -> [f32; 3] {
    [0.0; 3]
}

fn default_std() -> [f32; 3] {
    [1.0; 3]
}

fn default_threshold() -> f32 {
    0.5
}

/// How an image is fitted to a model's input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Resize {
    /// Resized to the input's size, whatever its aspect ratio.
    #[default]
    Stretch,
    /// Scaled to fit inside the input with its aspect ratio kept, centred, and the rest filled
    /// with grey 114 (Ultralytics' `LetterBox`, what YOLO models are trained with).
    Letterbox,
}

impl Resize {
    /// Whether this is the default (left out of written settings).
    pub fn is_stretch(&self) -> bool {
        *self == Self::Stretch
    }
}

/// The layout of a segmentation model's output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "format", rename_all = "snake_case", deny_unknown_fields)]
pub enum OutputLayout {
    /// Per-pixel class logits `[1, classes, h, w]`, what U-Net, DeepLab and SegFormer exports
    /// give: the softmax over the classes (the logistic function when there is one class) is
    /// the probability of `class`. `h × w` may be smaller than the input (it is resized up).
    Logits {
        /// The number of classes, C.
        classes: u32,
        /// The index of the class wanted (the body, or the opening).
        class: u32,
    },
    /// Ultralytics YOLOv8-seg's instance output, what most robotics teams train with: output 0
    /// is `[1, 4 + classes + M, N]` (per candidate: box centre and size in input px, the
    /// classes' scores, M mask coefficients), or `[1, N, 4 + classes + M]` with the candidates
    /// first, output 1 the prototypes `[1, M, h, w]`. Each
    /// candidate whose best class is `class` with a score of at least `score_min` is kept,
    /// overlapping ones suppressed (non-maximum suppression), and each kept one's mask is the
    /// logistic function of its coefficients times the prototypes, cropped to its box.
    Yolov8Seg {
        /// The number of classes the model was trained on.
        classes: u32,
        /// The index of the class wanted.
        class: u32,
        /// The lowest score kept (Ultralytics' `conf`).
        #[serde(default = "default_score_min")]
        score_min: f32,
        /// A candidate whose box overlaps a better one's by more than this IoU is suppressed
        /// (Ultralytics' `iou`).
        #[serde(default = "default_nms_iou")]
        nms_iou: f32,
    },
}

fn default_score_min() -> f32 {
    0.25
}

fn default_nms_iou() -> f32 {
    0.7
}

impl OutputLayout {
    /// The number of classes and the index of the class wanted.
    pub fn class(&self) -> (u32, u32) {
        match *self {
            Self::Logits { classes, class } | Self::Yolov8Seg { classes, class, .. } => {
                (classes, class)
            }
        }
    }
}

impl Default for OutputLayout {
    fn default() -> Self {
        Self::Logits {
            classes: 2,
            class: 1,
        }
    }
}

impl SegmenterSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut out = Problems::default();
        out.nested("body", self.body.validate());
        out.nested("opening", self.opening.validate());
        if !(self.roi_margin.is_finite() && (0.0..=2.0).contains(&self.roi_margin)) {
            out.push(
                ProblemKind::OutOfRange,
                "roi_margin",
                format!("segmenter roi_margin {} is not in [0, 2]", self.roi_margin),
                "a fraction of the box in [0, 2]",
            );
        }
        out
    }
}

impl ModelSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut out = Problems::default();
        for (i, side) in self.input.iter().flatten().enumerate() {
            if *side == 0 {
                out.push(
                    ProblemKind::NonPositive,
                    format!("input/{i}"),
                    "a model input side of 0 px",
                    "a positive size, px",
                );
            }
        }
        for (i, (mean, std)) in self.mean.iter().zip(&self.std).enumerate() {
            out.finite(format!("mean/{i}"), f64::from(*mean), "a channel mean");
            out.positive(format!("std/{i}"), f64::from(*std), "a channel std");
        }
        if !(self.threshold > 0.0 && self.threshold < 1.0) {
            out.push(
                ProblemKind::OutOfRange,
                "threshold",
                format!("probability threshold {} is not in (0, 1)", self.threshold),
                "a probability in (0, 1)",
            );
        }
        let (classes, class) = self.output.class();
        if class >= classes {
            out.push(
                ProblemKind::OutOfRange,
                "output/class",
                format!("class {class} of a model with {classes} classes"),
                format!("a class index below {classes}"),
            );
        }
        if let OutputLayout::Yolov8Seg {
            score_min, nms_iou, ..
        } = self.output
        {
            for (field, value) in [("output/score_min", score_min), ("output/nms_iou", nms_iou)] {
                if !(value > 0.0 && value <= 1.0) {
                    out.push(
                        ProblemKind::OutOfRange,
                        field,
                        format!("{value} is not in (0, 1]"),
                        "a fraction in (0, 1]",
                    );
                }
            }
        }
        out
    }
}
