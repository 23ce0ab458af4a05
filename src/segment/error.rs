//! What can go wrong loading or running a segmentation model.

use std::path::PathBuf;

/// A segmentation model that cannot be loaded, does not fit its settings, or fails.
#[derive(Debug, thiserror::Error)]
pub enum SegmentError {
    /// The file is missing or is not an ONNX model tract can run.
    #[error("{path}: cannot load the ONNX model: {reason}")]
    Load {
        /// The model file.
        path: PathBuf,
        /// tract's message.
        reason: String,
    },
    /// The model's input or output is not what the settings say.
    #[error("{path}: the model's {what} is {model}, but the settings say {settings}")]
    Shape {
        /// The model file.
        path: PathBuf,
        /// `input` or `output`.
        what: &'static str,
        /// The shape the model declares (`?` where it is not fixed).
        model: String,
        /// The shape the settings imply.
        settings: String,
    },
    /// The segmenter's settings file is missing, malformed or names settings that cannot work.
    #[error("{path}: {reason}")]
    Settings {
        /// The settings file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The model failed on an image.
    #[error("{path}: the model failed on an image: {reason}")]
    Run {
        /// The model file.
        path: PathBuf,
        /// tract's message.
        reason: String,
    },
}
