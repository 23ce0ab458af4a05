//! The mission file (`specs/*.yaml`): what to inspect, with which robot, under which
//! constraints, with which solver, planner, executor and dispatch settings.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::chart::{ChartSpec, ReadSpec};
use super::common::{ObstacleSpec, PostureRef, RobotSpec};
use super::platform::PlatformSpec;
use super::settings::{BenchSpec, DispatchSpec, ExecutionSpec, PlannerSpec, SolverSpec};
use super::units::{Angle, Length};
use crate::settings::PerceptionSettings;

/// A mission: inspect the bottom of one or more cylindrical cavities with an eye-in-hand camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MissionSpec {
    /// Mission name; names the report directory (`reports/<name>/`).
    pub name: String,
    /// What the mission is for, in a sentence or two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The platform: a name (`tabletop` → `robots/platforms/tabletop.yaml`, searched from the
    /// spec's folder upwards), a path to a platform file relative to the spec, or an inline one.
    /// A mission that spans platforms lists `platforms` instead.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform: Option<PlatformRef>,
    /// A mission that spans platforms: one section per platform, each with its own robot
    /// overrides, survey, scene and targets. The platforms run concurrently, each section's
    /// targets in order; the report has a section per platform. Instead of `platform`,
    /// `robot`, `survey`, `scene` and `targets`; everything else is shared.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub platforms: Vec<PlatformSection>,
    /// Overrides of the platform's robot section (camera mount, intrinsics, postures, start).
    #[serde(default)]
    pub robot: RobotSpec,
    /// Mission-wide observation constraints; each target may override any of them.
    #[serde(default)]
    pub observation: ObservationSpec,
    /// A posture the arm moves to before the first target (where it surveys the fixture, and
    /// where perception sources capture their image); the first target's motion counts from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survey: Option<PostureRef>,
    /// Obstacles added to the platform's scene (the fixture), in the world frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scene: Vec<ObstacleSpec>,
    /// The cavities to inspect, in order; the end state of one is the start state of the next.
    #[serde(default)]
    pub targets: Vec<TargetSpec>,
    /// Viewpoint search and refinement settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Motion planning settings.
    #[serde(default)]
    pub planner: PlannerSpec,
    /// Simulated execution: tracking error of the simulated platform.
    #[serde(default)]
    pub execution: ExecutionSpec,
    /// How plans reach the platform.
    #[serde(default)]
    pub dispatch: DispatchSpec,
    /// Perception settings (every gate and weight of the front end).
    #[serde(default)]
    pub perception: PerceptionSettings,
    /// Settings of `cylrun bench` (a benchmark spec may have no targets: it generates them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bench: Option<BenchSpec>,
}

/// One platform's part of a mission that spans platforms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlatformSection {
    /// The platform, as in a mission's `platform`.
    pub platform: PlatformRef,
    /// Overrides of the platform's robot section.
    #[serde(default)]
    pub robot: RobotSpec,
    /// The posture this platform's arm moves to before its first target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survey: Option<PostureRef>,
    /// Obstacles added to this platform's scene, in its world frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scene: Vec<ObstacleSpec>,
    /// This platform's cavities, in order; ids are unique on the platform (the report names a
    /// target by its platform's section and its id).
    #[serde(default)]
    pub targets: Vec<TargetSpec>,
}

/// Where the platform comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum PlatformRef {
    /// A platform name or a path to a platform file (relative to the spec).
    File(String),
    /// The platform, inline.
    Inline(Box<PlatformSpec>),
}

/// One cavity to inspect.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Identifier, unique in the mission.
    pub id: String,
    /// The cavity's dimensions.
    pub cavity: CavitySpec,
    /// Where the opening is: given in the spec, or estimated from an image.
    pub source: SourceSpec,
    /// Overrides of the mission-wide observation constraints for this target.
    #[serde(default)]
    pub observation: ObservationSpec,
    /// Whether the tube is added to the collision scene (default true).
    #[serde(default = "yes")]
    pub collide: bool,
    /// Simulation only: where the cavity really is. The simulated camera renders it, and the
    /// report verifies the achieved view against it, so perception error shows in the outcome.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthSpec>,
    /// The chart's up, a direction in the platform's world frame: projected onto the bottom
    /// it is the chart frame's `up` (default world +z, or world +x for a cavity whose axis is
    /// within 8° of vertical; README, "The chart frame").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chart_up: Option<[f64; 3]>,
}

fn yes() -> bool {
    true
}

/// A capped tube: a hollow cylinder closed at the far end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CavitySpec {
    /// Inner diameter of the opening (the aperture).
    pub inner_diameter: Length,
    /// Outer diameter of the tube wall.
    pub outer_diameter: Length,
    /// Depth from the opening to the bottom.
    pub length: Length,
}

/// How the target's opening and axis are known.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SourceSpec {
    /// The opening centre and inward axis, given in a named frame.
    Pose(PoseSourceSpec),
    /// Perceived from image and mask files taken at a named posture.
    Perception(PerceptionSourceSpec),
    /// Perceived from an image the platform captures at a named posture (the mission moves
    /// there first; targets sharing a posture share the capture).
    Capture(CaptureSourceSpec),
}

/// Perception from files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PerceptionSourceSpec {
    /// The RGB image (PNG), relative to the spec.
    pub image: std::path::PathBuf,
    /// The body mask (PNG), relative to the spec.
    pub body_mask: std::path::PathBuf,
    /// The opening (rim) mask (PNG), relative to the spec.
    pub rim_mask: std::path::PathBuf,
    /// The posture at which the image was taken.
    pub posture: String,
}

/// A live capture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaptureSourceSpec {
    /// The posture to capture from.
    pub posture: String,
    /// Coarse to fine (beyond the paper): at the first view, capture again and perceive the
    /// opening from close, then re-solve and move again if the closer estimate needs it.
    #[serde(default = "yes")]
    pub second_look: bool,
    /// Where to capture again when the estimate is below `perception.confidence_min` or
    /// perception fails: postures tried in order until an estimate is confident enough; the
    /// most confident one is kept.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub retry_postures: Vec<String>,
    /// Roughly where the opening is (a fixture drawing, a tape measure): when the platform's
    /// capture gives the image alone, as a real camera does, the runner segments it with
    /// `perception.segmenter` and takes the pipe whose opening is nearest this point in the
    /// image.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected: Option<ExpectedSpec>,
}

/// Roughly where a captured target's opening is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExpectedSpec {
    /// The frame `opening` is expressed in (`world` or `base`).
    pub frame: FrameKind,
    /// The opening's centre, roughly.
    pub opening: [Length; 3],
    /// How far off it may be: a pipe whose opening is farther from it (at its depth in the
    /// image) is not this target's, and an estimate farther from it is not acted on.
    #[serde(default = "default_within")]
    pub within: Length,
}

fn default_within() -> Length {
    Length(0.04)
}

/// Where a cavity really is (simulation), and what its bottom shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TruthSpec {
    /// The frame `opening` and `axis` are expressed in.
    pub frame: FrameKind,
    /// For `frame: camera`: the posture at which the camera frame is taken.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<String>,
    /// Centre of the opening.
    pub opening: [Length; 3],
    /// Axis of the cavity, pointing from the opening into the cavity (normalized at load).
    pub axis: [f64; 3],
    /// The chart on the bottom; without it the simulation draws a seeded default chart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chart: Option<ChartSpec>,
}

impl TruthSpec {
    /// The pose part.
    pub fn pose(&self) -> PoseSourceSpec {
        PoseSourceSpec {
            frame: self.frame,
            posture: self.posture.clone(),
            opening: self.opening,
            axis: self.axis,
        }
    }
}

/// An opening given in the spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseSourceSpec {
    /// The frame `opening` and `axis` are expressed in.
    pub frame: FrameKind,
    /// For `frame: camera`: the posture at which the camera frame is taken.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub posture: Option<String>,
    /// Centre of the opening.
    pub opening: [Length; 3],
    /// Axis of the cavity, pointing from the opening into the cavity (normalized at load).
    pub axis: [f64; 3],
}

/// A named frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FrameKind {
    /// The platform's world frame.
    World,
    /// The robot base frame (`robot.base_link`).
    Base,
    /// The camera optical frame at a named posture.
    Camera,
}

/// Observation constraints (eq:observation_constraints) and visibility settings; every field is
/// optional and falls back to the mission-wide value, then to the paper's value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObservationSpec {
    /// θ_max: largest angle between the optical axis and the cavity axis (default 0.15 rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_max: Option<Angle>,
    /// e_lat,max: largest distance of the camera centre from the cavity centreline (default 5 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_max: Option<Length>,
    /// Axial standoff of the camera in front of the opening.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standoff: Option<StandoffSpec>,
    /// r_clear: margin kept from the rim when testing rays through the aperture (default 2 mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rim_clearance: Option<Length>,
    /// V_min: smallest visible fraction of the bottom for success, in [0, 1] (default 0.85).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility_min: Option<f64>,
    /// The soft gaze preference (eq:gaze_error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gaze: Option<GazeSpec>,
    /// Number of bottom samples for the sampled visibility (default 256).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility_samples: Option<u32>,
    /// Optional hard term: smallest distance from the robot to any scene obstacle at the goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_min: Option<Length>,
    /// Optional hard term: the bottom must be close enough to resolve a Landolt-C gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acuity: Option<AcuitySpec>,
    /// Optional: success also requires the bottom's chart to be read down to this gap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub read: Option<ReadSpec>,
    /// Which V decides success: `aperture` (default, the paper's: rays clear the rim) or
    /// `in_image` (those rays' bottom points must also project inside the image, by
    /// `image_margin`; the search then keeps the whole bottom circle in the image).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility_model: Option<crate::settings::VisibilityModel>,
    /// With `in_image`: margin inside the image border, px (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_margin_px: Option<f64>,
}

/// Axial standoff bounds `d_min ≤ d_axial ≤ d_max` and the preferred standoff.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StandoffSpec {
    /// d_min (default 0.08 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<Length>,
    /// d_desired (default 0.20 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub desired: Option<Length>,
    /// d_max (default 0.38 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<Length>,
}

/// The virtual boresight point `p_proxy = p_o + (α L + d_proxy) a` (eq:gaze_error).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GazeSpec {
    /// α: fraction of the cavity length (default 1: the bottom centre).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// d_proxy: extra offset along the axis (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<Length>,
}

/// The acuity bound: a gap of size `gap` on the bottom must span at least `pixels` pixels,
/// which bounds the camera-to-bottom distance by `f · gap / pixels`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AcuitySpec {
    /// The smallest gap that must be resolved (RoboCup Landolt-C: about 1.8 mm).
    pub gap: Length,
    /// Pixels the gap must span.
    pub pixels: f64,
}
