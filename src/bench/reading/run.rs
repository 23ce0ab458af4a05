//! Runs the reading benchmark: every view rendered, its bottom read through the true cavity
//! and camera pose (the reading alone, not perception), every optotype graded against the
//! chart, with the acuity model's prediction beside it.

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::views::{ReadingView, reading_views};
use crate::bench::{BenchError, Split};
use crate::read::{ReadStatus, grade, read_bottom};
use crate::robot::{Intrinsics, Iso};

/// Camera pixels across a gap that the acuity model calls enough to read it.
pub const READABLE_PX: f64 = crate::observe::READ_PIXELS;

/// One optotype of one view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReadingRecord {
    /// The view's index.
    pub view: usize,
    /// The gap, m.
    pub gap_m: f64,
    /// The acuity model: camera pixels across the gap (worst direction on the bottom).
    pub pixels_per_gap: f64,
    /// The acuity model: the whole ring visible through the aperture and in the image.
    pub visible: bool,
    /// What the reading made of it.
    pub status: ReadStatus,
    /// The reading's confidence, when a ring was found.
    pub confidence: Option<f64>,
}

impl ReadingRecord {
    /// The acuity model's prediction: readable.
    pub fn predicted(&self) -> bool {
        self.visible && self.pixels_per_gap >= READABLE_PX
    }
}

/// A finished run.
pub struct ReadingBench {
    /// The views.
    pub views: Vec<ReadingView>,
    /// One record per optotype.
    pub records: Vec<ReadingRecord>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Rendering and reading time per view, s (median).
    pub per_view_s: f64,
}

/// Which views a reading bench renders.
#[derive(Clone, Debug, Default)]
pub struct ReadingSet {
    /// How many.
    pub n: usize,
    /// Their seed.
    pub seed: u64,
    /// The split they are drawn from, if any.
    pub split: Option<Split>,
    /// Under a lab's hard conditions (`ReadingView::harden`).
    pub hard: bool,
    /// Write each rendered view here as `view_NNNN.png`.
    pub images: Option<std::path::PathBuf>,
}

/// Renders and reads the views of `set` on `jobs` threads; `tick` after each view.
///
/// # Errors
/// [`BenchError::Threads`] when the thread pool cannot start.
pub fn run_reading_bench(
    set: &ReadingSet,
    k: &Intrinsics,
    jobs: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<ReadingBench, BenchError> {
    let started = Instant::now();
    let mut views = reading_views(set.n, set.seed, set.split);
    views.iter_mut().for_each(|v| v.hard = set.hard);
    let one = |view: &ReadingView| {
        let t0 = Instant::now();
        let rgb = view.render(k);
        if let Some(dir) = &set.images {
            let path = dir.join(format!("view_{:04}.png", view.index));
            if let Err(e) = std::fs::create_dir_all(dir)
                .map_err(image::ImageError::IoError)
                .and_then(|()| rgb.save(&path))
            {
                tracing::warn!("cannot write {}: {e}", path.display());
            }
        }
        let (_, up) = view.geometry();
        let chart = view.chart();
        let records = match read_bottom(&rgb, k, &Iso::identity(), &view.target(), &up) {
            Ok(reading) => grade(&reading, &chart)
                .optotypes
                .into_iter()
                .map(|o| ReadingRecord {
                    view: view.index,
                    gap_m: o.gap_m,
                    pixels_per_gap: o.pixels_per_gap,
                    visible: o.visible,
                    status: o.status,
                    confidence: o.confidence,
                })
                .collect(),
            // Nothing of the bottom in view: every optotype not found, none predicted.
            Err(_) => chart
                .optotypes
                .iter()
                .map(|o| ReadingRecord {
                    view: view.index,
                    gap_m: o.gap,
                    pixels_per_gap: 0.0,
                    visible: false,
                    status: ReadStatus::NotFound,
                    confidence: None,
                })
                .collect(),
        };
        tick();
        (records, t0.elapsed().as_secs_f64())
    };
    let done: Vec<(Vec<ReadingRecord>, f64)> =
        crate::bench::pool(jobs)?.install(|| views.par_iter().map(one).collect());
    let mut times: Vec<f64> = done.iter().map(|(_, t)| *t).collect();
    times.sort_by(f64::total_cmp);
    Ok(ReadingBench {
        per_view_s: times.get(times.len() / 2).copied().unwrap_or(0.0),
        records: done.into_iter().flat_map(|(r, _)| r).collect(),
        views,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
