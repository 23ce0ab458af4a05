//! Which visible fraction of the cavity bottom decides an inspection's success.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which visible fraction of the bottom decides success (and, with `in_image`, a hard term of
/// the search).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum VisibilityModel {
    /// The paper's: bottom points whose ray to the camera clears the rim (eq:aperture_test),
    /// wherever they fall in the image.
    #[default]
    Aperture,
    /// Beyond the paper: bottom points that pass the aperture test *and* project inside the
    /// image by the margin; the search then keeps the whole bottom circle in the image.
    InImage,
}

impl VisibilityModel {
    /// The name the spec uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Aperture => "aperture",
            Self::InImage => "in_image",
        }
    }
}
