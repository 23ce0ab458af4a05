//! Why perception gave no estimate.

use serde::{Deserialize, Serialize};

/// Why perception gave no estimate.
#[derive(
    Clone, Debug, PartialEq, thiserror::Error, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(tag = "reason", content = "detail", rename_all = "snake_case")]
pub enum Failure {
    /// The inputs cannot be used.
    #[error("{0}")]
    Input(String),
    /// The opening mask has no pixel.
    #[error("the rim mask is empty")]
    RimMaskEmpty,
    /// No ellipse hypothesis reached the minimum score.
    #[error("no ellipse found in the rim band")]
    NoEllipse,
    /// The ellipse leaves the image: the rim is cut off.
    #[error("the rim ellipse touches the image border")]
    AtBorder,
    /// An estimate was made, but its confidence is below `perception.confidence_min`.
    #[error(
        "confidence {confidence:.2} below perception.confidence_min {min}{}",
        because(warnings)
    )]
    LowConfidence {
        /// The estimate's confidence.
        confidence: f64,
        /// The mission's threshold.
        min: f64,
        /// The estimate's warnings.
        warnings: Vec<String>,
    },
    /// A confident estimate, but not where the target is expected (`source.capture.expected`):
    /// another pipe's opening, or a wrong pose.
    #[error(
        "the estimate puts the opening {:.0} mm from where the target is expected (within {:.0} mm): another pipe, or a wrong pose",
        offset_m * 1e3,
        within_m * 1e3
    )]
    NotWhereExpected {
        /// The estimated opening's distance from the expected one, m.
        offset_m: f64,
        /// The target's tolerance, m.
        within_m: f64,
    },
}

fn because(warnings: &[String]) -> String {
    if warnings.is_empty() {
        String::new()
    } else {
        format!(": {}", warnings.join("; "))
    }
}
