//! `cylrun bench-perception`: what the paper did not measure — the RGB front end's error
//! against ground truth. Rendered views (depth 0.40–0.70 m, tilt 0–50°, any azimuth and image
//! position) with the mask degradations a real segmenter produces; per method (a naive
//! baseline, the paper's §III-C, cylrun's), the centre and axis errors, the sign accuracy, the
//! failures and the runtime, by tilt and by degradation. Every view draws from its own seed,
//! so results do not depend on the number of threads.

mod robustness;
mod run;
mod segmentation;
mod table;
mod views;

pub use crate::sim::{Degradation, degrade};
pub use robustness::{Bin, Tail, gross, reliability, tails};
pub use run::{
    Method, PerceptionBench, PerceptionRun, Record, evaluate, paper_settings, run_perception_bench,
};
pub use segmentation::{SegmentRecord, segmentation_markdown};
pub use table::{HEADLINE_TILT_DEG, Row, camera_line, headline, markdown, rows};
pub use views::{CAVITY, View, views};
