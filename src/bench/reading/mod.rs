//! `cylrun bench-reading`: the chart at the bottom read on rendered views over standoff, axis
//! error, lateral offset and roll, each with a random chart of three Landolt C's; per gap size
//! and per camera pixels across the gap, how often it is read correctly, how often a
//! confident reading is wrong, and the acuity model's prediction against the outcome.

mod run;
mod table;
mod views;

pub use run::{READABLE_PX, ReadingBench, ReadingRecord, ReadingSet, run_reading_bench};
pub use table::{ReadingRow, by_gap, by_pixels, by_prediction, reading_html, reading_markdown};
pub use views::{ReadingView, reading_views};
