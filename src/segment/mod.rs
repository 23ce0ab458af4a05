//! The learned segmentation front end (§III-C's semantic stage): an RGB image in, each pipe's
//! body and opening masks out. A body model runs on the whole image; its mask splits into
//! instances (connected components above a minimum area); an opening model runs on each
//! instance's region of interest, resized to its input, and its mask is mapped back. Both are
//! ONNX models run in pure Rust by `tract`: per-pixel class logits (U-Net, DeepLab, SegFormer
//! exports) or Ultralytics YOLOv8-seg's instances, the image stretched or letterboxed.

mod error;
mod instances;
mod model;
mod placement;
mod probability;
mod segmenter;
mod yolo;

pub use error::SegmentError;
pub use instances::Roi;
pub use model::Model;
pub use segmenter::{Segmented, Segmenter, best_overlap, largest_opening, mask_iou};
