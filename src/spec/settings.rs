//! Solver, planner, execution and dispatch settings of a mission. Every field has a documented
//! default; the solver's are the paper's experiment settings (§IV-A).

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::common::PostureRef;
use super::units::{Angle, Length};

/// Multistart coordinate search (§III-E) and Clarabel refinement settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSpec {
    /// Number of seeds; the first is q0 itself.
    pub seeds: u32,
    /// Seeds are drawn uniformly within this distance of q0, per joint.
    pub seed_radius: Angle,
    /// Extra seed centres (posture names or joint vectors): the seeds are split evenly between
    /// the current state (the paper's only centre) and these, each centre's first seed being the
    /// centre itself. Motion economy still counts from the current state.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub seed_around: Vec<PostureRef>,
    /// Extra seeds drawn uniformly over the whole joint range (0 in the paper): they find views
    /// that need a large reconfiguration from q0.
    pub global_seeds: u32,
    /// Beyond the paper: when no seed reaches feasibility, search again with this many more
    /// seeds over the whole joint range before reporting `no_feasible_view` (0: never). Costs
    /// time only on targets the first search cannot solve.
    pub escalation_seeds: u32,
    /// Largest number of coordinate updates (one joint tried at `q ± Δ e_i`) per seed.
    pub max_updates: u32,
    /// Initial step Δ.
    pub step_initial: Angle,
    /// Δ is halved after an unsuccessful sweep; a seed stops once Δ falls below this.
    pub step_min: Angle,
    /// N: the number of distinct feasible configurations kept (eq:candidate_set).
    pub candidates: u32,
    /// Two configurations are distinct when their range-normalized joint distance
    /// `sqrt(Σ ((q_i − q'_i) / r_i)²)` is at least this.
    pub distinct_min: f64,
    /// Joints counted in E_wrist (default: the last three of the chain).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wrist_joints: Vec<String>,
    /// Seed of the random number generator; the same seed gives the same candidates.
    pub rng_seed: u64,
    /// Cost weights.
    pub weights: WeightsSpec,
    /// Refinement of each candidate by a sequential second-order cone program.
    pub refine: RefineSpec,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            seeds: 48,
            seed_radius: Angle(0.35),
            seed_around: Vec::new(),
            global_seeds: 0,
            escalation_seeds: 256,
            max_updates: 300,
            step_initial: Angle(0.14),
            step_min: Angle(5e-4),
            candidates: 16,
            distinct_min: 0.02,
            wrist_joints: Vec::new(),
            rng_seed: 1,
            weights: WeightsSpec::default(),
            refine: RefineSpec::default(),
        }
    }
}

/// Weights of the hard cost (eq:hard_cost) and the quality cost (eq:quality_cost).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WeightsSpec {
    /// Hard-cost weights (priority 0).
    pub hard: HardWeightsSpec,
    /// Quality-cost weights (priority 1).
    pub quality: QualityWeightsSpec,
}

/// Weights of eq:hard_cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct HardWeightsSpec {
    /// w_a^h on `[e_axis − θ_max]_+²`, 1/rad².
    pub axis: f64,
    /// w_l^h on `[e_lat − e_lat,max]_+²`, 1/m².
    pub lateral: f64,
    /// w_s^h on the standoff violations, 1/m².
    pub standoff: f64,
    /// w_b^h on E_bound (eq:bound_cost).
    pub bounds: f64,
    /// Weight of the optional clearance term `[c_min − c]_+²`, 1/m².
    pub clearance: f64,
    /// Weight of the optional acuity term `[Z_b − Z_max]_+²`, 1/m².
    pub acuity: f64,
}

impl Default for HardWeightsSpec {
    fn default() -> Self {
        Self {
            axis: 1.0,
            lateral: 25.0,
            standoff: 25.0,
            bounds: 10.0,
            clearance: 25.0,
            acuity: 25.0,
        }
    }
}

/// Weights of eq:quality_cost and the margin m̄₀ of eq:limit_margin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct QualityWeightsSpec {
    /// w_m on E_motion.
    pub motion: f64,
    /// w_w on E_wrist.
    pub wrist: f64,
    /// w_j on E_limit.
    pub limit: f64,
    /// m̄₀: normalized joint-limit margin below which E_limit grows.
    pub limit_margin: f64,
    /// w_a^q on e_axis², 1/rad².
    pub axis: f64,
    /// w_l^q on e_lat², 1/m².
    pub lateral: f64,
    /// w_s^q on (d_axial − d_desired)², 1/m².
    pub standoff: f64,
    /// w_g on e_gaze², 1/rad².
    pub gaze: f64,
}

impl Default for QualityWeightsSpec {
    fn default() -> Self {
        Self {
            motion: 1.0,
            wrist: 0.5,
            limit: 1.0,
            limit_margin: 0.1,
            axis: 10.0,
            lateral: 4000.0,
            standoff: 10.0,
            gaze: 10.0,
        }
    }
}

/// Sequential SOCP refinement with Clarabel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RefineSpec {
    /// Refine candidates at all.
    pub enabled: bool,
    /// What refinement optimizes.
    pub mode: RefineMode,
    /// Largest number of SOCP iterations per candidate.
    pub max_iterations: u32,
    /// Trust region: largest change of any joint in one iteration.
    pub trust_region: Angle,
    /// How many of the best candidates are refined (the planner rarely needs more).
    pub candidates: u32,
}

impl Default for RefineSpec {
    fn default() -> Self {
        Self {
            enabled: true,
            mode: RefineMode::Quality,
            max_iterations: 3,
            trust_region: Angle(0.1),
            candidates: 4,
        }
    }
}

/// The refinement objective.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RefineMode {
    /// Minimize the quadratic model of J_quality inside the linearized C_obs.
    #[default]
    Quality,
    /// Maximize the smallest normalized slack of the hard constraints.
    Robust,
}

/// Collision checking and motion planning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSpec {
    /// Padding added around every robot shape.
    pub padding: Length,
    /// Edge checks step so that no point of the robot moves more than this between checks.
    pub resolution: Length,
    /// Largest joint-space step of one RRT-Connect extension.
    pub step: Angle,
    /// Largest number of RRT-Connect iterations per candidate.
    pub max_iterations: u32,
    /// Wall-clock budget per candidate, in seconds: a safety net (the iteration budget is the
    /// reproducible limit; a plan that hits this is reported as a timeout).
    pub time_budget_s: f64,
    /// Shortcut attempts when smoothing a path.
    pub shortcut_attempts: u32,
    /// Seed of the planner's random number generator.
    pub rng_seed: u64,
    /// Time between samples of the timed trajectory, in seconds.
    pub sample_period_s: f64,
}

impl Default for PlannerSpec {
    fn default() -> Self {
        Self {
            padding: Length(0.005),
            resolution: Length(0.005),
            step: Angle(0.3),
            max_iterations: 4000,
            time_budget_s: 10.0,
            shortcut_attempts: 100,
            rng_seed: 1,
            sample_period_s: 0.05,
        }
    }
}

/// The simulated platform's tracking error: measured = commanded + bias + N(0, σ²) per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ExecutionSpec {
    /// σ of the Gaussian tracking error, per joint or one for all.
    pub noise_std: Vec<Angle>,
    /// Constant bias per joint (or one for all).
    pub bias: Vec<Angle>,
    /// Seed of the noise generator.
    pub rng_seed: u64,
    /// Playback speed of the simulated platform: 1 is real time, 0 replays instantly.
    pub realtime_factor: f64,
}

impl Default for ExecutionSpec {
    fn default() -> Self {
        Self {
            noise_std: vec![Angle(0.001)],
            bias: vec![Angle(0.0)],
            rng_seed: 1,
            realtime_factor: 0.0,
        }
    }
}

/// The viewpoint-strategy benchmark (`cylrun bench`, the paper's Table I).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BenchSpec {
    /// Target configurations to generate.
    pub configurations: u32,
    /// Seed of the configuration generator (trials derive their seeds from it).
    pub seed: u64,
    /// Depth of the opening along the optical axis of the camera at q0.
    pub depth_min: Length,
    /// Largest depth.
    pub depth_max: Length,
    /// Largest tilt of the inward axis from the viewing ray (uniform in angle, uniform azimuth).
    pub tilt_max: Angle,
    /// The opening projects uniformly into the central part of the image, this fraction of its
    /// width and height.
    pub image_fraction: f64,
    /// The cavity of every configuration.
    pub cavity: CavityDims,
    /// Views sampled per configuration by View Sampling + IK.
    pub view_samples: u32,
    /// Pose IK: random restarts at most.
    pub ik_restarts: u32,
    /// Pose IK: wall-clock budget per pose, s (a safety net; restarts are the reproducible limit).
    pub ik_time_budget_s: f64,
    /// Pose IK: position tolerance, m (the rotation tolerance is this in rad per metre).
    pub ik_tolerance: f64,
    /// Seeds of the feasibility oracle (drawn over the whole joint range).
    pub oracle_seeds: u32,
    /// Global seeds of the `cylrun` row: the proposed method with refinement and this many
    /// extra seeds over the whole joint range.
    pub cylrun_global_seeds: u32,
}

/// A cavity's dimensions (inner and outer diameter, length).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CavityDims {
    /// Inner diameter.
    pub inner_diameter: Length,
    /// Outer diameter.
    pub outer_diameter: Length,
    /// Depth.
    pub length: Length,
}

impl Default for BenchSpec {
    /// The paper's protocol (§IV-A, §IV-B).
    fn default() -> Self {
        Self {
            configurations: 100,
            seed: 1,
            depth_min: Length(0.40),
            depth_max: Length(0.70),
            tilt_max: Angle(50f64.to_radians()),
            image_fraction: 0.5,
            cavity: CavityDims {
                inner_diameter: Length(0.05),
                outer_diameter: Length(0.06),
                length: Length(0.055),
            },
            view_samples: 24,
            ik_restarts: 500,
            ik_time_budget_s: 0.005,
            ik_tolerance: 1e-5,
            oracle_seeds: 512,
            cylrun_global_seeds: 8,
        }
    }
}

/// Perception settings (§III-C): every gate and weight of the front end, with defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionSpec {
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
    /// Above this ρ = B/A the view is near-frontal: the axis sign is unreliable and the
    /// confidence is halved.
    pub near_frontal_ratio: f64,
    /// Beyond the paper: the body mask tells what hides the rim. A tube's opening is always
    /// ringed by its own rim, so where the opening mask borders pixels outside the body mask,
    /// something in front occludes it (or the mask leaks): edges there are not the rim, and
    /// ellipse hypotheses are scored only where the image can show the rim.
    pub occlusion_aware: bool,
    /// At a second look (beyond the paper), fit the axis from the bottom circle's image.
    pub bottom_axis: bool,
    /// Largest tilt of the bottom fit away from the prior axis, deg.
    pub bottom_search_deg: f64,
    /// Largest mean distance of the fitted bottom circle to the edges, px.
    pub bottom_max_chamfer_px: f64,
    /// Smallest fraction of the bottom circle the rim must leave visible.
    pub bottom_min_visible: f64,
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

impl PerceptionSpec {
    /// Settings that cannot work, as `(field, what is wrong)`.
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        let mut need = |ok: bool, field: &'static str, what: &str| {
            if !ok {
                out.push((field, what.to_owned()));
            }
        };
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
        out
    }
}

impl Default for PerceptionSpec {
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
            border_margin_px: 2.0,
            pose: PoseModel::Conic,
            center_kc: 0.1,
            center_kmax: 0.1,
            axis_from_viewing_ray: true,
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
            bottom_axis: true,
            bottom_search_deg: 8.0,
            bottom_max_chamfer_px: 1.0,
            bottom_min_visible: 0.3,
        }
    }
}

/// How plans reach the platform agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DispatchSpec {
    /// `embedded` starts the simulated agent in-process (still over Zenoh on loopback);
    /// `zenoh` talks to a `cylrun agent` at `endpoints`.
    pub mode: DispatchMode,
    /// Zenoh endpoints to connect to, e.g. `tcp/192.168.1.20:7447` (mode `zenoh`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub endpoints: Vec<String>,
    /// Prefix of every key expression (`<prefix>/<platform>/execute`, ...).
    pub key_prefix: String,
    /// Zenoh configuration file (JSON5) passed through: authentication, TLS, ACL.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zenoh_config: Option<PathBuf>,
    /// How long to wait for the agent's liveliness token, in seconds.
    pub connect_timeout_s: f64,
    /// Timeout of one execute query beyond the plan's duration, in seconds.
    pub query_timeout_s: f64,
    /// Retries of a timed-out execute query (same plan id, so the agent executes once).
    pub retries: u32,
}

impl Default for DispatchSpec {
    fn default() -> Self {
        Self {
            mode: DispatchMode::Embedded,
            endpoints: Vec::new(),
            key_prefix: "cylrun".to_owned(),
            zenoh_config: None,
            connect_timeout_s: 5.0,
            query_timeout_s: 5.0,
            retries: 2,
        }
    }
}

/// Dispatch mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DispatchMode {
    /// The simulated agent runs in this process, reached over Zenoh on loopback.
    #[default]
    Embedded,
    /// A remote `cylrun agent`, reached over Zenoh.
    Zenoh,
}
