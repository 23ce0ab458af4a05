//! Capture messages: the runner asks the platform for an eye-in-hand image at its current
//! state; the answer carries the image, each target's body and rim masks (from the platform's
//! segmenter), the joint state it was taken at and the intrinsics. PNGs travel base64-encoded.

use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use image::{GrayImage, ImageFormat, RgbImage};
use serde::{Deserialize, Serialize};

use super::messages::PROTOCOL_VERSION;
use crate::robot::Intrinsics;

/// A request for an image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaptureRequest {
    /// Protocol version (1).
    pub protocol: u32,
    /// Identifies the request.
    pub request_id: String,
}

/// How a capture went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CaptureStatus {
    /// An image came back.
    Captured,
    /// The platform has no camera (or no segmenter).
    Unavailable,
    /// A plan is executing; capture after it ends.
    Busy,
}

/// One target's masks, as PNG bytes in base64.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CaptureMask {
    /// Target id.
    pub target_id: String,
    /// Body mask PNG, base64.
    pub body_png: String,
    /// Rim (opening) mask PNG, base64.
    pub rim_png: String,
}

/// The answer to a capture request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaptureResult {
    /// Protocol version (1).
    pub protocol: u32,
    /// The request answered.
    pub request_id: String,
    /// How it went.
    pub status: CaptureStatus,
    /// Why, when not captured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The measured joint state the image was taken at, rad.
    pub joints_rad: Vec<f64>,
    /// Seconds since the Unix epoch.
    pub stamp_unix_s: f64,
    /// Intrinsics of the image.
    pub intrinsics: Option<Intrinsics>,
    /// The RGB image PNG, base64.
    #[serde(default)]
    pub image_png: String,
    /// Masks per target.
    #[serde(default)]
    pub masks: Vec<CaptureMask>,
}

/// What a driver's camera returns: the image, masks per target, the state.
pub struct Capture {
    /// Image.
    pub rgb: RgbImage,
    /// Per target: id, body mask, rim mask.
    pub masks: Vec<(String, GrayImage, GrayImage)>,
    /// Joint state at capture.
    pub joints: Vec<f64>,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
}

fn encode_rgb(img: &RgbImage) -> String {
    let mut bytes = std::io::Cursor::new(Vec::new());
    if img.write_to(&mut bytes, ImageFormat::Png).is_err() {
        return String::new();
    }
    STANDARD.encode(bytes.into_inner())
}

fn encode_gray(img: &GrayImage) -> String {
    let mut bytes = std::io::Cursor::new(Vec::new());
    if img.write_to(&mut bytes, ImageFormat::Png).is_err() {
        return String::new();
    }
    STANDARD.encode(bytes.into_inner())
}

/// A capture reply whose images cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// An image field is not base64.
    #[error("{what}: not base64: {reason}")]
    Base64 {
        /// Which image.
        what: &'static str,
        /// The decoder's message.
        reason: String,
    },
    /// An image is not a PNG.
    #[error("{what}: {reason}")]
    Png {
        /// Which image.
        what: &'static str,
        /// The decoder's message.
        reason: String,
    },
    /// The capture has no masks for a target.
    #[error("the capture has no masks for `{target_id}`")]
    NoMasks {
        /// The target.
        target_id: String,
    },
}

impl CaptureResult {
    /// The message for a capture.
    pub fn captured(request_id: &str, c: &Capture) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            request_id: request_id.to_owned(),
            status: CaptureStatus::Captured,
            message: None,
            joints_rad: c.joints.clone(),
            stamp_unix_s: super::messages::now_unix_s(),
            intrinsics: Some(c.intrinsics),
            image_png: encode_rgb(&c.rgb),
            masks: c
                .masks
                .iter()
                .map(|(id, body, rim)| CaptureMask {
                    target_id: id.clone(),
                    body_png: encode_gray(body),
                    rim_png: encode_gray(rim),
                })
                .collect(),
        }
    }

    /// A non-capture answer.
    pub fn refused(
        request_id: &str,
        status: CaptureStatus,
        message: String,
        joints: Vec<f64>,
    ) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            request_id: request_id.to_owned(),
            status,
            message: Some(message),
            joints_rad: joints,
            stamp_unix_s: super::messages::now_unix_s(),
            intrinsics: None,
            image_png: String::new(),
            masks: Vec::new(),
        }
    }

    /// The image's PNG bytes as they came (checked on arrival; not decoded here).
    ///
    /// # Errors
    /// [`DecodeError::Base64`] when the field is not base64.
    pub fn image_png_bytes(&self) -> Result<Vec<u8>, DecodeError> {
        STANDARD
            .decode(&self.image_png)
            .map_err(|e| DecodeError::Base64 {
                what: "image",
                reason: e.to_string(),
            })
    }

    /// Decodes the image.
    ///
    /// # Errors
    /// [`DecodeError`] when it is not a base64 PNG.
    pub fn image(&self) -> Result<RgbImage, DecodeError> {
        let bytes = self.image_png_bytes()?;
        image::load_from_memory_with_format(&bytes, ImageFormat::Png)
            .map(|i| i.to_rgb8())
            .map_err(|e| DecodeError::Png {
                what: "image",
                reason: e.to_string(),
            })
    }

    /// Adds masks for `target_id` (found on the runner's side, when the platform sent the
    /// image alone).
    pub fn add_masks(&mut self, target_id: &str, body: &GrayImage, rim: &GrayImage) {
        self.masks.push(CaptureMask {
            target_id: target_id.to_owned(),
            body_png: encode_gray(body),
            rim_png: encode_gray(rim),
        });
    }

    /// Decodes the image and the masks of `target_id`.
    ///
    /// # Errors
    /// [`DecodeError`] when a PNG is missing or cannot be decoded.
    pub fn decode(&self, target_id: &str) -> Result<(RgbImage, GrayImage, GrayImage), DecodeError> {
        let png = |b64: &str, what: &'static str| -> Result<image::DynamicImage, DecodeError> {
            let bytes = STANDARD.decode(b64).map_err(|e| DecodeError::Base64 {
                what,
                reason: e.to_string(),
            })?;
            image::load_from_memory_with_format(&bytes, ImageFormat::Png).map_err(|e| {
                DecodeError::Png {
                    what,
                    reason: e.to_string(),
                }
            })
        };
        let mask = self
            .masks
            .iter()
            .find(|m| m.target_id == target_id)
            .ok_or_else(|| DecodeError::NoMasks {
                target_id: target_id.to_owned(),
            })?;
        Ok((
            png(&self.image_png, "image")?.to_rgb8(),
            png(&mask.body_png, "body mask")?.to_luma8(),
            png(&mask.rim_png, "rim mask")?.to_luma8(),
        ))
    }
}
