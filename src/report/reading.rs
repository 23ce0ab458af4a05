//! The reading of a target's bottom in the report, and what `observation.read` makes of it.

use serde::{Deserialize, Serialize};

use crate::read::{ChartGrade, OptotypeReading, ReadStatus};

/// What the chart at the bottom read, from the image at the executed view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReadingRecord {
    /// The capture read (relative to the report folder; empty when the run writes none).
    pub image: String,
    /// The rectified bottom (PNG, chart frame: up at the top; not visible: black).
    pub rectified: String,
    /// Metres per pixel of `rectified`.
    pub metres_per_px: f64,
    /// The joint state the capture was taken at, rad (its camera pose rectified it).
    pub joints_rad: Vec<f64>,
    /// Per optotype found, largest first.
    pub optotypes: Vec<OptotypeReading>,
    /// With a truth: the chart's optotypes graded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<ChartGrade>,
    /// Why the bottom could not be read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Time to decode, rectify and read, s.
    pub read_s: f64,
}

impl ReadingRecord {
    /// Why the ring of gap `gap` (m) does not count as read: not confident, or (with a truth)
    /// not correct; `None` when it is read.
    pub fn unmet(&self, gap: f64) -> Option<String> {
        let mm = gap * 1e3;
        if let Some(error) = &self.error {
            return Some(format!("the bottom was not read: {error}"));
        }
        if let Some(truth) = &self.truth {
            let Some(o) = truth
                .optotypes
                .iter()
                .min_by(|a, b| (a.gap_m - gap).abs().total_cmp(&(b.gap_m - gap).abs()))
            else {
                return Some("the chart has no optotypes".to_owned());
            };
            return match o.status {
                ReadStatus::Correct => None,
                ReadStatus::Wrong => Some(format!(
                    "the {mm} mm ring read {:?}, but its gap opens {:?}",
                    o.read, o.direction
                )),
                ReadStatus::Unreadable => Some(format!(
                    "the {mm} mm ring is unreadable (confidence {:.2}, {:.1} px per gap)",
                    o.confidence.unwrap_or(0.0),
                    o.pixels_per_gap
                )),
                ReadStatus::NotFound => Some(format!(
                    "no {mm} mm ring was found ({:.1} px per gap)",
                    o.pixels_per_gap
                )),
            };
        }
        let read = self
            .optotypes
            .iter()
            .any(|o| o.readable && (o.gap_m / gap - 1.0).abs() < 0.25);
        (!read).then(|| format!("no ring of about {mm} mm gap was read with confidence"))
    }

    /// The summary's words, e.g. `read 3 mm ↑ 2 mm ← (1 mm unreadable)`: with a truth, the
    /// chart's optotypes (✗ after a wrong one); else the optotypes found.
    pub fn summary(&self) -> String {
        if let Some(error) = &self.error {
            return format!("not read: {error}");
        }
        let mm = |g: f64| format!("{} mm", (g * 1e4).round() / 10.0);
        let mut read = Vec::new();
        let mut not = Vec::new();
        if let Some(truth) = &self.truth {
            for o in &truth.optotypes {
                match (o.status, o.read) {
                    (ReadStatus::Correct, Some(d)) => {
                        read.push(format!("{} {}", mm(o.gap_m), d.arrow()))
                    }
                    (ReadStatus::Wrong, Some(d)) => {
                        read.push(format!("{} {}✗", mm(o.gap_m), d.arrow()))
                    }
                    (ReadStatus::Unreadable, _) => not.push(format!("{} unreadable", mm(o.gap_m))),
                    _ => not.push(format!("{} not found", mm(o.gap_m))),
                }
            }
        } else {
            for o in &self.optotypes {
                if o.readable {
                    read.push(format!("{} {}", mm(o.gap_m), o.direction.arrow()));
                } else {
                    not.push(format!("{} unreadable", mm(o.gap_m)));
                }
            }
        }
        let mut words = format!("read {}", read.join(" "));
        if read.is_empty() {
            words = "read nothing".to_owned();
        }
        if !not.is_empty() {
            words.push_str(&format!(" ({})", not.join(", ")));
        }
        words
    }
}
