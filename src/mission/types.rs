//! The compiled mission: every name resolved, every unit SI, every frame the robot base.

use std::path::PathBuf;

use nalgebra::{Unit, Vector3};

use crate::dsl::SourceFile;
use crate::observe::{Chart, Constraints, Target};
use crate::platform::Platform;
use crate::robot::RobotModel;
use crate::settings::{
    BenchSettings, DispatchSettings, ExecutionSettings, PerceptionSettings, PlannerSettings,
    RefineSettings, SearchSettings, Weights,
};

/// What a mission file compiles to: one [`Mission`] per platform it names.
#[derive(Clone, Debug)]
pub struct MissionSet {
    /// Mission name.
    pub name: String,
    /// Description.
    pub description: Option<String>,
    /// The spec file.
    pub spec_path: PathBuf,
    /// SHA-256 of the spec file's bytes, hex.
    pub spec_sha256: String,
    /// Whether the file lists `platforms` (the report then has a section per platform, even
    /// for one).
    pub spans_platforms: bool,
    /// One mission per platform, in the file's order, each with its own targets.
    pub missions: Vec<Mission>,
}

/// A mission ready to run: one platform and its targets.
#[derive(Clone, Debug)]
pub struct Mission {
    /// Mission name.
    pub name: String,
    /// Description.
    pub description: Option<String>,
    /// The spec file.
    pub spec_path: PathBuf,
    /// SHA-256 of the spec file's bytes, hex.
    pub spec_sha256: String,
    /// The spec's source, for errors found later that point into it.
    pub source: SourceFile,
    /// The arm and camera.
    pub robot: RobotModel,
    /// The platform and scene.
    pub platform: Platform,
    /// q0: the start state, in chain order.
    pub start: Vec<f64>,
    /// The survey posture visited before the first target, if any.
    pub survey: Option<Vec<f64>>,
    /// Targets, in inspection order.
    pub targets: Vec<TargetTask>,
    /// The mission-wide observation constraints (for targets made at run time).
    pub defaults: Constraints,
    /// Search settings, validated.
    pub search: SearchSettings,
    /// Refinement settings, validated.
    pub refine: RefineSettings,
    /// Cost weights, validated.
    pub weights: Weights,
    /// Indices of the joints counted in E_wrist.
    pub wrist_joints: Vec<usize>,
    /// Extra seed centres besides the current state.
    pub seed_around: Vec<Vec<f64>>,
    /// Planner settings, validated.
    pub planner: PlannerSettings,
    /// Simulated execution settings, validated, one value per joint.
    pub execution: ExecutionSettings,
    /// Dispatch settings, validated.
    pub dispatch: DispatchSettings,
    /// Perception settings.
    pub perception: PerceptionSettings,
    /// The learned segmenter of `perception.segmenter`, loaded and checked.
    pub segmenter: Option<std::sync::Arc<crate::segment::Segmenter>>,
    /// Benchmark settings, when the spec has them.
    pub bench: Option<BenchSettings>,
}

impl Mission {
    /// Whether any target has the scene-clearance term: its search then needs the collision
    /// world, not only the planner.
    pub fn needs_scene_clearance(&self) -> bool {
        self.targets
            .iter()
            .any(|t| t.constraints.scene_clearance_min_m.is_some())
    }
}

/// The dimensions of a capped tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cavity {
    /// r_in.
    pub inner_radius: f64,
    /// Outer radius.
    pub outer_radius: f64,
    /// L.
    pub length: f64,
}

/// One target with its resolved constraints.
#[derive(Clone, Debug)]
pub struct TargetTask {
    /// Identifier.
    pub id: String,
    /// JSON pointer of the target in the spec, for later errors.
    pub pointer: String,
    /// Dimensions.
    pub cavity: Cavity,
    /// Where the opening is.
    pub source: TargetSource,
    /// The observation constraints (mission defaults with this target's overrides).
    pub constraints: Constraints,
    /// Whether the tube is in the collision scene.
    pub collide: bool,
    /// Simulation only: the true opening and axis in the base frame.
    pub truth: Option<(Vector3<f64>, Unit<Vector3<f64>>)>,
    /// The chart on the bottom: the truth's, else a default seeded by the id. The simulation
    /// draws it; a reading is graded against it when the target has a truth.
    pub chart: Chart,
    /// The chart frame's reference direction, base frame (projected onto the bottom: `up`).
    pub chart_up: Vector3<f64>,
}

/// How the target's opening and axis are known.
#[derive(Clone, Debug)]
pub enum TargetSource {
    /// Given in the spec, transformed into the base frame at compile time.
    Known {
        /// p_o in the base frame.
        opening: Vector3<f64>,
        /// a in the base frame (from the opening into the cavity).
        axis: Unit<Vector3<f64>>,
    },
    /// Perceived from files taken at a posture.
    Files {
        /// Image, body mask, rim mask (resolved paths).
        image: PathBuf,
        /// Body mask.
        body_mask: PathBuf,
        /// Rim mask.
        rim_mask: PathBuf,
        /// The posture's name.
        posture: String,
        /// Its joint values.
        q: Vec<f64>,
    },
    /// Perceived from a capture at a posture.
    Capture {
        /// The posture's name.
        posture: String,
        /// Its joint values.
        q: Vec<f64>,
        /// Capture again from the first view and re-solve against the closer estimate.
        second_look: bool,
        /// Postures (name, joint values) to capture again from when the estimate is not
        /// confident enough, in order.
        retries: Vec<(String, Vec<f64>)>,
        /// Roughly where the opening is, to tell pipes apart in an image the runner segments.
        expected: Option<Expected>,
    },
}

/// Roughly where a captured target's opening is, base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expected {
    /// The opening's centre, m.
    pub opening: Vector3<f64>,
    /// How far off it may be, m.
    pub within: f64,
}

impl TargetTask {
    /// The target in the base frame when its pose is known without perception.
    pub fn known_target(&self) -> Option<Target> {
        match &self.source {
            TargetSource::Known { opening, axis } => Some(self.target_at(*opening, *axis)),
            TargetSource::Files { .. } | TargetSource::Capture { .. } => None,
        }
    }

    /// Roughly where a captured target's opening is, when the spec says.
    pub fn expected(&self) -> Option<Expected> {
        match &self.source {
            TargetSource::Capture { expected, .. } => *expected,
            TargetSource::Known { .. } | TargetSource::Files { .. } => None,
        }
    }

    /// Where the target really is: the truth of a simulation, else a pose given in the spec.
    pub fn true_target(&self) -> Option<Target> {
        self.truth
            .map(|(opening, axis)| self.target_at(opening, axis))
            .or_else(|| self.known_target())
    }

    /// This target's cavity at an opening and axis in the base frame.
    pub fn target_at(&self, opening: Vector3<f64>, axis: Unit<Vector3<f64>>) -> Target {
        Target {
            opening,
            axis,
            length: self.cavity.length,
            inner_radius: self.cavity.inner_radius,
            outer_radius: self.cavity.outer_radius,
        }
    }
}
