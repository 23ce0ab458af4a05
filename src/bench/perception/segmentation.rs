//! `bench-perception --masks segmenter`: each view's masks come from the learned segmenter
//! instead of the renderer. The pipe it found that overlaps the true opening most is the one
//! perceived; its masks are scored against the rendered ones (IoU per class), and the
//! segmenter's time per image is kept.

use std::time::Instant;

use image::GrayImage;
use serde::{Deserialize, Serialize};

use crate::perceive::Inputs;
use crate::segment::{SegmentError, Segmenter, best_overlap, mask_iou};

/// The segmenter on one view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentRecord {
    /// The view's index.
    pub view: usize,
    /// Pipes the segmenter found.
    pub pipes: usize,
    /// IoU of the perceived pipe's body mask with the rendered one (0 when none was found).
    pub body_iou: f64,
    /// IoU of its opening mask with the rendered one.
    pub opening_iou: f64,
    /// Wall time of both stages, s.
    pub runtime_s: f64,
}

/// Replaces `inputs`' rendered masks by the segmenter's (empty masks when it finds no pipe
/// over the opening) and scores them against the rendered ones.
pub(super) fn segment_view(
    view: usize,
    inputs: &mut Inputs,
    segmenter: &Segmenter,
) -> Result<SegmentRecord, SegmentError> {
    let started = Instant::now();
    let pipes = segmenter.segment(&inputs.rgb)?;
    let runtime_s = started.elapsed().as_secs_f64();
    let (body, opening) = best_overlap(&pipes, &inputs.opening).map_or_else(
        || {
            let (w, h) = inputs.rgb.dimensions();
            (GrayImage::new(w, h), GrayImage::new(w, h))
        },
        |(p, _)| (p.body.clone(), p.opening.clone()),
    );
    let record = SegmentRecord {
        view,
        pipes: pipes.len(),
        body_iou: mask_iou(&body, &inputs.body),
        opening_iou: mask_iou(&opening, &inputs.opening),
        runtime_s,
    };
    (inputs.body, inputs.opening) = (body, opening);
    Ok(record)
}

/// The segmentation section of `bench_perception.md`.
pub fn segmentation_markdown(records: &[SegmentRecord], settings: &str) -> String {
    let quantile = |mut v: Vec<f64>, q: f64| {
        v.sort_by(f64::total_cmp);
        v.get(((v.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let of = |f: fn(&SegmentRecord) -> f64| records.iter().map(f).collect::<Vec<_>>();
    let missed = records.iter().filter(|r| r.opening_iou == 0.0).count();
    format!(
        "\nMasks from the segmenter (`{settings}`), not the renderer, on {} views: the opening found on {} ({missed} missed).\n\n\
         | | median | p10 | p90 |\n|---|---:|---:|---:|\n\
         | body IoU | {:.3} | {:.3} | {:.3} |\n\
         | opening IoU | {:.3} | {:.3} | {:.3} |\n\
         | both stages, ms per image (while the views render alongside) | {:.1} | {:.1} | {:.1} |\n",
        records.len(),
        records.len() - missed,
        quantile(of(|r| r.body_iou), 0.5),
        quantile(of(|r| r.body_iou), 0.1),
        quantile(of(|r| r.body_iou), 0.9),
        quantile(of(|r| r.opening_iou), 0.5),
        quantile(of(|r| r.opening_iou), 0.1),
        quantile(of(|r| r.opening_iou), 0.9),
        1e3 * quantile(of(|r| r.runtime_s), 0.5),
        1e3 * quantile(of(|r| r.runtime_s), 0.1),
        1e3 * quantile(of(|r| r.runtime_s), 0.9),
    )
}
