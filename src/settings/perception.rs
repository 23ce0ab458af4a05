//! Perception settings (§III-C): every gate and weight of the front end. Plain numbers and
//! choices, so the DSL takes this type as it is.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::Problems;

/// Perception settings (§III-C): every gate and weight of the front end, with defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "PerceptionSpec")]
pub struct PerceptionSettings {
    /// Radius of the morphological close-then-open that refines the opening mask, px.
    pub mask_cleanup_px: u8,
    /// k_b of eq:rim_band, px; 0 picks max(3, 6 % of the mask's equivalent diameter).
    pub band_px: u8,
    /// Canny low threshold (gradient magnitude, 0–255 scale).
    pub canny_low: f32,
    /// Canny high threshold.
    pub canny_high: f32,
    /// Angular sectors (about the mask centroid) that split band edges into arcs.
    pub arc_sectors: u32,
    /// Points an arc needs to take part in a hypothesis.
    pub arc_min_points: usize,
    /// Distance of an edge point from an ellipse to count as its inlier, px.
    pub inlier_px: f64,
    /// Weight of edge support in the hypothesis score.
    pub w_support: f64,
    /// Weight of angular coverage.
    pub w_coverage: f64,
    /// Weight of mask consistency (IoU with the opening mask).
    pub w_mask: f64,
    /// Weight of the fitting residual.
    pub w_residual: f64,
    /// Weight of the spatial distribution of the inliers.
    pub w_distribution: f64,
    /// Score below which no ellipse is accepted.
    pub min_score: f64,
    /// A perceived target whose estimate's confidence is below this does not drive motion:
    /// the target is `perception_failed` with the reason (a second look below it keeps the
    /// survey's estimate). 0.5 is where `cylrun bench-perception` saw no gross error above.
    pub confidence_min: f64,
    /// An ellipse closer than this to the image border is rejected, px.
    pub border_margin_px: f64,
    /// How the two 3-D hypotheses come from the ellipse: `conic` (default, beyond the paper)
    /// solves the circle's pose exactly from the projected conic; `paper` uses eq:ellipse_geometry
    /// with the bounded centre corrections (k_c, k_max) of eq:center_candidates_2d.
    pub pose: PoseModel,
    /// k_c of eq:center_candidates_2d.
    pub center_kc: f64,
    /// k_max of eq:center_candidates_2d.
    pub center_kmax: f64,
    /// With `pose: paper`, measure the inclination from the viewing ray through the opening
    /// rather than the optical axis (beyond the paper: removes a bias of the ray's angle off the
    /// image centre).
    pub axis_from_viewing_ray: bool,
    /// w_b of S_rgb (body pointing).
    pub w_body: f64,
    /// w_c of S_rgb (centreline).
    pub w_center: f64,
    /// w_a of S_rgb (body axis).
    pub w_axis: f64,
    /// γ_l of eq:side_score.
    pub gamma_line: f64,
    /// γ_t of eq:side_score.
    pub gamma_body: f64,
    /// Q_min of eq:disambiguation: the side score is used above this line-pair quality.
    pub side_quality_min: f64,
    /// Side-line inlier distance, px.
    pub line_inlier_px: f64,
    /// Points a side line needs.
    pub line_min_support: usize,
    /// Largest angle between a side line and the body's dominant direction, deg.
    pub line_axis_max_deg: f64,
    /// Largest angle between the two side lines, deg.
    pub line_parallel_max_deg: f64,
    /// Smallest separation of the side lines, in projected outer diameters.
    pub line_separation_min: f64,
    /// Largest separation of the side lines, in projected outer diameters.
    pub line_separation_max: f64,
    /// Above this ρ = B/A the view is near-frontal: the estimate warns that the axis sign is
    /// unreliable.
    pub near_frontal_ratio: f64,
    /// Beyond the paper: the body mask tells what hides the rim. A tube's opening is always
    /// ringed by its own rim, so where the opening mask borders pixels outside the body mask,
    /// something in front occludes it (or the mask leaks): edges there are not the rim, and
    /// ellipse hypotheses are scored only where the image can show the rim.
    pub occlusion_aware: bool,
    /// Beyond the paper: sub-pixel edge positions, the outermost edge per direction about the
    /// mask centre, and the refit on the inner lip when the outermost edges were the wall's
    /// outer boundary. Off, the rim's ellipse comes from §III-C's steps alone.
    pub edge_refinements: bool,
    /// Beyond the paper, off by default: cut a leak off the opening mask before the rim band
    /// is built (the mask within a pixel of its outline's robust ellipse where over 2 % of
    /// the outline strays from it). It halves the leak benchmark's tail but widens the
    /// combined faults' (README, "Fit the rim, not the mask").
    pub cut_leaks: bool,
    /// Beyond the paper, off by default: the lip and the wall's outer edge fitted as one
    /// (concentric rings of the outer/inner ratio). Where the first fit's ellipse lies on the
    /// outer edge, or partly on it (a dilated mask), the lip moves to the scale at which both
    /// rings hold edges, and the confidence is capped. It shortens the combined faults' tail
    /// but lengthens a few single faults' (README, "Fit the rim, not the mask").
    pub paired_rim: bool,
    /// Beyond the paper: the end face's two boundaries found in the image, the mask only
    /// telling where to start. The lip and the wall's outer edge (concentric rings of the
    /// outer/inner ratio) are fitted as one to the image's edges along their normals, from the
    /// first fit and the mask outline's ellipse grown and shrunk by a few pixels; the pair
    /// with strong edges on both rings around most of the rim replaces the first fit (README,
    /// "Fit the rim, not the mask").
    pub fit_end_face: bool,
    /// Beyond the paper: fit the axis from the bottom circle's image, at a second look and in a
    /// near-frontal view (ρ above `near_frontal_ratio`), where the rim leaves the axis
    /// ill-conditioned; with `bottom_choice`, also the hypothesis of a tilted view.
    pub bottom_axis: bool,
    /// Beyond the paper: at a first look of a tilted view, the circle-pose hypothesis whose
    /// bottom circle matches the image's edges is chosen over the body cues' choice (README,
    /// "The bottom chooses the hypothesis"). Needs `bottom_axis`.
    pub bottom_choice: bool,
    /// Largest tilt of the bottom fit away from the prior axis at a second look, deg.
    pub bottom_search_deg: f64,
    /// Largest tilt of the bottom fit away from the rim's axis in a near-frontal view, deg: the
    /// rim's axis can be 10–13° off there.
    pub bottom_search_frontal_deg: f64,
    /// Largest mean distance of the fitted bottom circle to the edges, px.
    pub bottom_max_chamfer_px: f64,
    /// Smallest fraction of the bottom circle the rim must leave visible.
    pub bottom_min_visible: f64,
    /// How strongly each cue decides what the rim leaves open (the strength bounds the
    /// confidence).
    pub decision: super::DecisionSettings,
    /// The learned segmenter that turns an image into masks (README, "Segmentation from the
    /// RGB image"); model paths relative to the spec. Used when the simulated camera's
    /// `execution.masks` is `segmenter`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segmenter: Option<super::SegmenterSettings>,
}

/// The model from the rim ellipse to the opening's pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PoseModel {
    /// The exact pose of a circle from its projected conic.
    #[default]
    Conic,
    /// eq:ellipse_geometry, eq:center_candidates_2d, eq:center_candidates_3d, eq:axis_candidates.
    Paper,
}

impl PerceptionSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut out = Problems::default();
        let mut need =
            |ok: bool, field: &'static str, what: &str| out.require(ok, "perception", field, what);
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        need(
            non_negative(f64::from(self.canny_low)),
            "canny_low",
            "a threshold must be finite and not negative",
        );
        need(
            f64::from(self.canny_high).is_finite() && self.canny_high >= self.canny_low,
            "canny_high",
            "canny_high must be at least canny_low",
        );
        need(self.arc_sectors >= 1, "arc_sectors", "at least one sector");
        need(
            self.arc_min_points >= 5,
            "arc_min_points",
            "an ellipse needs at least 5 points",
        );
        need(positive(self.inlier_px), "inlier_px", "a positive distance");
        for (field, v) in [
            ("w_support", self.w_support),
            ("w_coverage", self.w_coverage),
            ("w_mask", self.w_mask),
            ("w_residual", self.w_residual),
            ("w_distribution", self.w_distribution),
            ("center_kc", self.center_kc),
            ("center_kmax", self.center_kmax),
            ("w_body", self.w_body),
            ("w_center", self.w_center),
            ("w_axis", self.w_axis),
            ("gamma_line", self.gamma_line),
            ("gamma_body", self.gamma_body),
            ("border_margin_px", self.border_margin_px),
        ] {
            need(non_negative(v), field, "must be finite and not negative");
        }
        need(
            (0.0..=1.0).contains(&self.min_score),
            "min_score",
            "a score in [0, 1]",
        );
        need(
            (0.0..=1.0).contains(&self.confidence_min),
            "confidence_min",
            "a confidence in [0, 1]",
        );
        need(
            positive(self.line_inlier_px),
            "line_inlier_px",
            "a positive distance",
        );
        need(
            (0.0..=90.0).contains(&self.line_axis_max_deg),
            "line_axis_max_deg",
            "an angle in [0, 90] degrees",
        );
        need(
            (0.0..=90.0).contains(&self.line_parallel_max_deg),
            "line_parallel_max_deg",
            "an angle in [0, 90] degrees",
        );
        need(
            non_negative(self.line_separation_min),
            "line_separation_min",
            "must not be negative",
        );
        need(
            self.line_separation_max.is_finite()
                && self.line_separation_max >= self.line_separation_min,
            "line_separation_max",
            "line_separation_max must be at least line_separation_min",
        );
        need(
            self.bottom_search_deg.is_finite() && (0.5..=30.0).contains(&self.bottom_search_deg),
            "bottom_search_deg",
            "an angle in [0.5, 30] degrees",
        );
        need(
            self.bottom_search_frontal_deg.is_finite()
                && (0.5..=30.0).contains(&self.bottom_search_frontal_deg),
            "bottom_search_frontal_deg",
            "an angle in [0.5, 30] degrees",
        );
        need(
            positive(self.bottom_max_chamfer_px),
            "bottom_max_chamfer_px",
            "a positive distance",
        );
        need(
            self.bottom_min_visible > 0.0 && self.bottom_min_visible <= 1.0,
            "bottom_min_visible",
            "a fraction in (0, 1]",
        );
        need(
            self.near_frontal_ratio > 0.0 && self.near_frontal_ratio <= 1.0,
            "near_frontal_ratio",
            "a ratio in (0, 1]",
        );
        out.nested("decision", self.decision.validate());
        if let Some(segmenter) = &self.segmenter {
            out.nested("segmenter", segmenter.validate());
        }
        out
    }
}

impl Default for PerceptionSettings {
    fn default() -> Self {
        Self {
            mask_cleanup_px: 1,
            band_px: 0,
            canny_low: 10.0,
            canny_high: 30.0,
            arc_sectors: 8,
            arc_min_points: 12,
            inlier_px: 1.5,
            w_support: 0.3,
            w_coverage: 0.25,
            w_mask: 0.25,
            w_residual: 0.1,
            w_distribution: 0.1,
            min_score: 0.35,
            confidence_min: 0.5,
            border_margin_px: 2.0,
            pose: PoseModel::Conic,
            center_kc: 0.1,
            center_kmax: 0.1,
            axis_from_viewing_ray: false,
            w_body: 0.6,
            w_center: 0.2,
            w_axis: 0.2,
            gamma_line: 0.7,
            gamma_body: 0.3,
            side_quality_min: 0.5,
            line_inlier_px: 1.5,
            line_min_support: 25,
            line_axis_max_deg: 25.0,
            line_parallel_max_deg: 12.0,
            line_separation_min: 0.6,
            line_separation_max: 1.8,
            near_frontal_ratio: 0.97,
            occlusion_aware: true,
            edge_refinements: true,
            cut_leaks: false,
            paired_rim: false,
            fit_end_face: true,
            bottom_axis: true,
            bottom_choice: true,
            bottom_search_deg: 8.0,
            bottom_search_frontal_deg: 15.0,
            bottom_max_chamfer_px: 1.0,
            bottom_min_visible: 0.3,
            decision: super::DecisionSettings::default(),
            segmenter: None,
        }
    }
}
