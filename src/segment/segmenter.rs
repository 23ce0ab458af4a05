//! The two stages together: body instances on the whole image, then each one's opening on
//! its region of interest (§III-C: the cylinder body is localized first, then the opening is
//! segmented inside that region).

use std::path::Path;

use image::{GrayImage, RgbImage, imageops};

use super::error::SegmentError;
use super::instances::{Roi, instances};
use super::model::Model;
use crate::settings::SegmenterSettings;

/// One pipe the segmenter found.
pub struct Segmented {
    /// Its body mask (the opening included), full image.
    pub body: GrayImage,
    /// Its opening mask, full image (empty outside the region of interest).
    pub opening: GrayImage,
    /// The region of interest the opening model saw.
    pub roi: Roi,
    /// The body's area, px.
    pub area_px: u32,
}

/// The body and opening models, loaded and checked.
#[derive(Debug)]
pub struct Segmenter {
    body: Model,
    opening: Model,
    min_area_px: u32,
    roi_margin: f64,
}

impl Segmenter {
    /// Loads both models (paths relative to `base`) and checks them against `settings`.
    pub fn load(settings: &SegmenterSettings, base: &Path) -> Result<Self, SegmentError> {
        Ok(Self {
            body: Model::load(&settings.body, base)?,
            opening: Model::load(&settings.opening, base)?,
            min_area_px: settings.min_area_px,
            roi_margin: settings.roi_margin,
        })
    }

    /// Loads the segmenter a settings file describes (YAML or JSON, e.g. the shipped
    /// `models/segmenter.json`; model paths relative to the file), checked.
    pub fn open(file: &Path) -> Result<Self, SegmentError> {
        let failed = |reason: String| SegmentError::Settings {
            path: file.to_owned(),
            reason,
        };
        let text = std::fs::read_to_string(file)
            .map_err(|e| failed(format!("cannot read the segmenter settings: {e}")))?;
        let settings: SegmenterSettings = serde_saphyr::from_str(&text)
            .map_err(|e| failed(format!("invalid segmenter settings: {e}")))?;
        let problems: Vec<String> = (settings.validate().into_vec().into_iter())
            .map(|p| format!("{}: {}", p.field, p.message))
            .collect();
        if !problems.is_empty() {
            return Err(failed(problems.join("; ")));
        }
        Self::load(&settings, file.parent().unwrap_or(Path::new(".")))
    }

    /// Every pipe in `image`: the connected components of each body mask the model gives (of
    /// the one mask of per-pixel logits, in the raster order of their first pixels; of each
    /// YOLOv8-seg instance, the most confident first). Each one's opening is the opening
    /// model's first mask on its region of interest: its class's pixels, or its most
    /// confident instance.
    pub fn segment(&self, image: &RgbImage) -> Result<Vec<Segmented>, SegmentError> {
        let (w, h) = image.dimensions();
        let bodies = self.body.masks(image)?;
        (bodies.iter())
            .flat_map(|body| instances(body, self.min_area_px))
            .map(|instance| {
                let roi = instance.bounds.enlarged(self.roi_margin, w, h);
                let region = imageops::crop_imm(image, roi.x, roi.y, roi.width, roi.height);
                let local = self.opening.masks(&region.to_image())?.into_iter().next();
                let mut opening = GrayImage::new(w, h);
                if let Some(local) = local {
                    imageops::replace(&mut opening, &local, roi.x.into(), roi.y.into());
                }
                Ok(Segmented {
                    body: instance.mask,
                    opening,
                    roi,
                    area_px: instance.area_px,
                })
            })
            .collect()
    }
}

/// The IoU of two masks (nonzero inside); 1 when both are empty.
pub fn mask_iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut both, mut either) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (p, q) = (p[0] > 0, q[0] > 0);
        both += u64::from(p && q);
        either += u64::from(p || q);
    }
    if either == 0 {
        1.0
    } else {
        both as f64 / either as f64
    }
}

/// The pipe with the largest opening: the one an image alone is about when nothing says
/// where its target is, the first of equals (`cylrun perceive` and `cylrun read` without `--pipe`, a mission's
/// only target without `expected`, Table I from the image).
pub fn largest_opening(pipes: &[Segmented]) -> Option<&Segmented> {
    (pipes.iter().enumerate())
        .max_by_key(|(j, p)| (opening_px(p), std::cmp::Reverse(*j)))
        .map(|(_, p)| p)
}

/// A pipe's opening area, px.
fn opening_px(pipe: &Segmented) -> usize {
    pipe.opening.pixels().filter(|v| v[0] > 0).count()
}

/// The pipe whose opening overlaps `opening` most (a known opening: the renderer's, in a
/// simulation or a benchmark), with that IoU; `None` when none overlaps it.
pub fn best_overlap<'a>(
    pipes: &'a [Segmented],
    opening: &GrayImage,
) -> Option<(&'a Segmented, f64)> {
    pipes
        .iter()
        .map(|p| (p, mask_iou(&p.opening, opening)))
        .filter(|(_, iou)| *iou > 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1))
}
