//! What the chosen rim ellipse rests on — the image's edges around it, the opening mask, the
//! end face the wall's known geometry puts outside the lip — and the warnings it raises. The
//! estimate's confidence is computed from it (see `front_end`).

use serde::{Deserialize, Serialize};

use super::edges::Luminance;
use super::ellipse::Ellipse;
use super::lip::face_steps;
use super::score::Scorer;

/// The evidence for the chosen rim ellipse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Evidence {
    /// The fraction of the rim the image can show (the rest lies outside the body mask: an
    /// occluder or the image's edge).
    pub visible: f64,
    /// The fraction of the visible rim next to an edge of the rim band.
    pub edge_support: f64,
    /// The fraction of the visible rim's 10° sectors holding an edge point on the ellipse.
    pub coverage: f64,
    /// RMS Sampson distance of the edge points the ellipse was fitted to, px.
    pub residual_px: f64,
    /// IoU of the ellipse with the (refined, filled) opening mask.
    pub mask_iou: f64,
    /// The fraction of the opening mask's area beyond the ellipse (a leak or a dilated mask).
    pub mask_outside: f64,
    /// The wall's end face outside the lip: the weaker of the image's two steps at the lip and
    /// at the lip × outer/inner (the second of either sign: the backdrop may be brighter than
    /// the face), median over the visible directions, linear grey levels (0 when the wall
    /// ratio is unknown).
    pub face_step: f64,
    /// The same for a face just inside the ellipse (were it the outer edge).
    pub inner_face_step: f64,
    /// Whether the wall's outer/inner ratio was known, so the end face could be checked.
    pub wall_known: bool,
    /// Fewer than `MIN_RIM_EDGES` edge points were found, and the opening mask's boundary
    /// stood in for the rim's edges: the confidence is halved.
    pub from_mask_boundary: bool,
    /// The first fit lay on the wall's outer edge, or partly on it, and the lip was moved to
    /// where both the lip's ring and the outer edge's hold edges (`perception.paired_rim`):
    /// the confidence is at most [`MOVED_TO_PAIR_CONFIDENCE`].
    #[serde(default)]
    pub moved_to_pair: bool,
    /// How safely the circle-pose hypothesis was chosen: 1 when the two agree (within 5° and
    /// 5 mm), else a ramp of their relative score margin through ½ at 0.3.
    pub hypothesis_choice: f64,
}

/// A [`Evidence::mask_iou`] below this: the mask and the image's edges disagree.
pub const MASK_DISAGREES_IOU: f64 = 0.8;
/// A [`Evidence::mask_outside`] above this: the mask leaks beyond the rim.
pub const LEAK_FRACTION: f64 = 0.08;
/// The highest confidence of an estimate whose lip the paired rim moved: the mask and the first
/// fit disagreed with the image, and on the benchmark's near-frontal views such a move was
/// sometimes wrong while every other term looked sound.
pub const MOVED_TO_PAIR_CONFIDENCE: f64 = 0.4;
/// A [`Evidence::visible`] or [`Evidence::coverage`] below this: only part of the rim is seen.
pub const PARTIAL_RIM: f64 = 0.6;

/// A ramp from 0 at `lo` to 1 at `hi` (either way round).
fn ramp(x: f64, lo: f64, hi: f64) -> f64 {
    ((x - lo) / (hi - lo)).clamp(0.0, 1.0)
}

impl Evidence {
    /// The confidence: the weakest of the terms, each a ramp crossing ½ at the value below
    /// which gross errors (centre > 20 mm or axis > 10°) appeared on `cylrun
    /// bench-perception`'s clean, single-fault and combined-fault views (README, "How far to
    /// trust an estimate"): the fit's residual, the mask's agreement, the end face (the image
    /// steps across one outside the ellipse, or the opening mask coincides with the ellipse: a
    /// segmenter's mask is not 20 % too large), the visible and edge-covered parts of the rim,
    /// and the hypothesis choice; halved when the mask boundary stood in for the edges. The
    /// mask's ramp crosses ½ at an IoU of 0.6: since the end-face fit takes the rim from the
    /// image, a mask a few pixels off is warned of but barely raises the gross rate (README,
    /// "Recalibrated for the end-face fit").
    pub fn confidence(&self) -> f64 {
        self.rim_confidence().min(self.hypothesis_choice)
    }

    /// [`Evidence::confidence`] without the hypothesis choice: for an axis that comes from
    /// elsewhere (the bottom circle at a second look).
    pub fn rim_confidence(&self) -> f64 {
        let terms = [
            ramp(self.residual_px, 0.55, 0.25),
            ramp(self.mask_iou, 0.5, 0.7),
            if self.wall_known {
                ramp(self.face_step, 0.0, 10.0).max(ramp(self.mask_iou, 0.93, 0.97))
            } else {
                1.0
            },
            ramp(self.visible, 0.5, 1.0),
            ramp(self.coverage, 0.1, 0.5),
        ];
        let mut weakest = terms.into_iter().fold(1.0, f64::min);
        if self.moved_to_pair {
            weakest = weakest.min(MOVED_TO_PAIR_CONFIDENCE);
        }
        if self.from_mask_boundary {
            0.5 * weakest
        } else {
            weakest
        }
    }

    /// The evidence for `e` (crop coordinates, fitted to `own`), its wall's outer/inner ratio
    /// `outer_over_inner`.
    pub(super) fn gather(
        scorer: &Scorer<'_>,
        image: &Luminance,
        e: &Ellipse,
        own: &[(f64, f64)],
        outer_over_inner: f64,
    ) -> Self {
        let conic = e.conic();
        let parts = scorer.parts(e, &conic, own);
        let (face_step, inner_face_step) = if outer_over_inner > 1.0 {
            face_steps(scorer, image, e, outer_over_inner)
        } else {
            (0.0, 0.0)
        };
        let grown = Ellipse {
            major: e.major + 4.0,
            minor: e.minor + 4.0,
            ..*e
        };
        let beyond = scorer
            .mask
            .enumerate_pixels()
            .filter(|&(x, y, p)| p.0[0] > 0 && !grown.contains(f64::from(x), f64::from(y)))
            .count();
        Self {
            visible: parts.map_or(0.0, |p| p.visible),
            edge_support: parts.map_or(0.0, |p| p.support),
            coverage: parts.map_or(0.0, |p| p.coverage),
            residual_px: parts.map_or(f64::INFINITY, |p| p.residual_px),
            mask_iou: parts.map_or(0.0, |p| p.mask_iou),
            mask_outside: beyond as f64 / scorer.mask_area.max(1) as f64,
            face_step,
            inner_face_step,
            wall_known: outer_over_inner > 1.0,
            from_mask_boundary: false,
            moved_to_pair: false,
            hypothesis_choice: 1.0,
        }
    }

    /// What to keep in mind: mask/edge disagreement, a suspected leak, a partial rim, no end
    /// face where the wall puts one.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        if self.mask_iou < MASK_DISAGREES_IOU {
            warnings.push(format!(
                "the opening mask and the rim's edges disagree (IoU {:.2} < {MASK_DISAGREES_IOU})",
                self.mask_iou
            ));
        }
        if self.mask_outside > LEAK_FRACTION {
            warnings.push(format!(
                "leak suspected: {:.0} % of the opening mask lies beyond the rim",
                100.0 * self.mask_outside
            ));
        }
        if self.moved_to_pair {
            warnings.push(format!(
                "the first rim fit lay on the wall's outer edge: the lip was moved to where both rings have edges (confidence at most {MOVED_TO_PAIR_CONFIDENCE})"
            ));
        }
        if self.visible < PARTIAL_RIM || self.coverage < PARTIAL_RIM {
            warnings.push(format!(
                "partial rim: {:.0} % of it visible, edges on {:.0} % of that",
                100.0 * self.visible,
                100.0 * self.coverage
            ));
        }
        warnings
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rim seen whole and sharp, the mask agreeing, the end face outside it.
    fn sound() -> Evidence {
        Evidence {
            visible: 1.0,
            edge_support: 1.0,
            coverage: 1.0,
            residual_px: 0.1,
            mask_iou: 0.95,
            mask_outside: 0.0,
            face_step: 40.0,
            inner_face_step: 0.0,
            wall_known: true,
            from_mask_boundary: false,
            moved_to_pair: false,
            hypothesis_choice: 1.0,
        }
    }

    #[test]
    fn the_confidence_is_the_weakest_term_and_each_term_can_sink_it() {
        assert_eq!(sound().confidence(), 1.0);
        assert!(sound().warnings().is_empty());
        let weak: [(&str, Evidence); 7] = [
            (
                "residual",
                Evidence {
                    residual_px: 0.45,
                    ..sound()
                },
            ),
            (
                "mask",
                Evidence {
                    mask_iou: 0.55,
                    ..sound()
                },
            ),
            (
                "face",
                Evidence {
                    face_step: 2.0,
                    mask_iou: 0.9,
                    ..sound()
                },
            ),
            (
                "visible",
                Evidence {
                    visible: 0.7,
                    ..sound()
                },
            ),
            (
                "coverage",
                Evidence {
                    coverage: 0.25,
                    ..sound()
                },
            ),
            (
                "choice",
                Evidence {
                    hypothesis_choice: 0.3,
                    ..sound()
                },
            ),
            (
                "mask boundary",
                Evidence {
                    from_mask_boundary: true,
                    face_step: 4.0,
                    ..sound()
                },
            ),
        ];
        for (what, e) in weak {
            assert!(e.confidence() < 0.5, "{what}: {}", e.confidence());
        }
        // A mask 1–3 px off the ellipse (IoU 0.75) is warned of, but the rim is the image's,
        // and that alone does not sink the estimate.
        let off = Evidence {
            mask_iou: 0.75,
            ..sound()
        };
        assert!(off.confidence() > 0.5);
        assert!(off.warnings().iter().any(|w| w.contains("disagree")));
        // A mask that coincides with the ellipse vouches for the lip without a visible face.
        let flush = Evidence {
            face_step: 0.0,
            mask_iou: 0.98,
            ..sound()
        };
        assert_eq!(flush.confidence(), 1.0);
        // An unknown wall cannot be checked, so it does not count against the estimate.
        let unknown = Evidence {
            face_step: 0.0,
            mask_iou: 0.9,
            wall_known: false,
            ..sound()
        };
        assert_eq!(unknown.confidence(), 1.0);
        // The hypothesis choice does not matter when the axis comes from elsewhere.
        let choice = Evidence {
            hypothesis_choice: 0.0,
            ..sound()
        };
        assert_eq!(choice.rim_confidence(), 1.0);
    }

    #[test]
    fn warnings_name_what_is_wrong() {
        let moved = Evidence {
            moved_to_pair: true,
            ..sound()
        };
        assert_eq!(moved.confidence(), MOVED_TO_PAIR_CONFIDENCE);
        assert!(moved.warnings().iter().any(|w| w.contains("outer edge")));
        let leak = Evidence {
            mask_outside: 0.2,
            ..sound()
        };
        assert!(leak.warnings().iter().any(|w| w.contains("leak")));
        let partial = Evidence {
            visible: 0.5,
            ..sound()
        };
        assert!(partial.warnings().iter().any(|w| w.contains("partial rim")));
        let disagree = Evidence {
            mask_iou: 0.7,
            ..sound()
        };
        assert!(disagree.warnings().iter().any(|w| w.contains("disagree")));
    }
}
