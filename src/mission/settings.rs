//! The settings sections of a mission compiled into stage settings: units to SI, then every
//! stage's `validate()`, each problem an error at its YAML node.

use std::path::Path;
use std::sync::Arc;

use super::checks::Checker;
use super::robot::relative_to;
use crate::dsl::{
    BenchSpec, DispatchSpec, ErrorKind, ExecutionSpec, MissionSpec, PlannerSpec, RefineSpec,
    SolverSpec,
};
use crate::segment::{SegmentError, Segmenter};
use crate::settings::{
    BenchCavity, BenchSettings, DispatchSettings, ExecutionSettings, MaskFaults, MaskSource,
    PerceptionSettings, PlannerSettings, RefineSettings, SearchSettings, Weights,
};

/// Every stage's settings, compiled from the spec.
#[derive(Clone, Debug)]
pub struct StageSettings {
    /// The multistart search.
    pub search: SearchSettings,
    /// The SOCP refinement.
    pub refine: RefineSettings,
    /// The cost weights.
    pub weights: Weights,
    /// The planner.
    pub planner: PlannerSettings,
    /// The simulated platform's execution.
    pub execution: ExecutionSettings,
    /// Dispatch (the Zenoh configuration path resolved against the spec's folder).
    pub dispatch: DispatchSettings,
    /// Perception.
    pub perception: PerceptionSettings,
    /// The benchmark, when the spec has a `bench:` section.
    pub bench: Option<BenchSettings>,
    /// The learned segmenter, loaded, when `perception.segmenter` names one.
    pub segmenter: Option<Arc<Segmenter>>,
}

/// Compiles the settings sections of `spec` (loaded from `path`) and checks them all; each
/// problem becomes an error in `check`.
pub fn compile_settings(check: &mut Checker<'_>, spec: &MissionSpec, path: &Path) -> StageSettings {
    let settings = StageSettings {
        search: search(&spec.solver),
        refine: refine(&spec.solver.refine),
        weights: spec.solver.weights.clone(),
        planner: planner(&spec.planner),
        execution: execution(&spec.execution),
        dispatch: dispatch(&spec.dispatch, path),
        perception: perception(&spec.perception, path),
        bench: spec.bench.as_ref().map(bench),
        segmenter: None,
    };
    let mut solver = settings.search.validate();
    solver.nested("weights", settings.weights.validate());
    solver.nested("refine", settings.refine.validate());
    check.problems("/solver", solver);
    check.problems("/planner", settings.planner.validate());
    check.problems("/execution", settings.execution.validate());
    check.problems("/perception", settings.perception.validate());
    if let Some(b) = &settings.bench {
        check.problems("/bench", b.validate());
    }
    check.problems("/dispatch", settings.dispatch.validate());
    StageSettings {
        segmenter: segmenter(check, &settings),
        ..settings
    }
}

fn search(s: &SolverSpec) -> SearchSettings {
    SearchSettings {
        seeds: s.seeds as usize,
        seed_radius: s.seed_radius.si(),
        max_updates: s.max_updates,
        step_initial: s.step_initial.si(),
        step_min: s.step_min.si(),
        candidates: s.candidates as usize,
        distinct_min: s.distinct_min,
        rng_seed: s.rng_seed,
        global_seeds: s.global_seeds as usize,
        escalation_seeds: s.escalation_seeds as usize,
        collision_aware: s.collision_aware,
        escalation_rounds: s.escalation_rounds as usize,
        prefer_margin: s.prefer_margin,
        distinct_views: s.distinct_views,
    }
}

fn refine(s: &RefineSpec) -> RefineSettings {
    RefineSettings {
        enabled: s.enabled,
        mode: s.mode,
        max_iterations: s.max_iterations,
        trust_region: s.trust_region.si(),
        candidates: s.candidates as usize,
    }
}

fn planner(p: &PlannerSpec) -> PlannerSettings {
    PlannerSettings {
        padding: p.padding.si(),
        resolution: p.resolution.si(),
        step: p.step.si(),
        max_iterations: p.max_iterations,
        time_budget_s: p.time_budget_s,
        shortcut_attempts: p.shortcut_attempts,
        rng_seed: p.rng_seed,
        sample_period_s: p.sample_period_s,
    }
}

fn execution(e: &ExecutionSpec) -> ExecutionSettings {
    ExecutionSettings {
        noise_std: e.noise_std.iter().map(|a| a.si()).collect(),
        bias: e.bias.iter().map(|a| a.si()).collect(),
        rng_seed: e.rng_seed,
        realtime_factor: e.realtime_factor,
        mask_faults: e.mask_faults.as_ref().map(|f| MaskFaults {
            kind: f.kind,
            targets: f.targets.clone(),
            captures: f.captures,
            seed: f.seed,
        }),
        masks: e.masks,
    }
}

/// The perception section with the segmenter's model paths resolved against the spec's
/// folder.
fn perception(p: &PerceptionSettings, path: &Path) -> PerceptionSettings {
    let mut p = p.clone();
    if let Some(s) = &mut p.segmenter {
        for model in [&mut s.body, &mut s.opening] {
            model.path = relative_to(path, &model.path);
        }
    }
    p
}

/// The segmenter of `settings`, loaded and checked against its models; `None` without one
/// (and an error when the simulated camera's masks need one).
fn segmenter(check: &mut Checker<'_>, settings: &StageSettings) -> Option<Arc<Segmenter>> {
    let Some(s) = &settings.perception.segmenter else {
        let masks = settings.execution.masks;
        if !masks.is_rendered() {
            let name = if masks == MaskSource::None {
                "none"
            } else {
                "segmenter"
            };
            check.error(
                ErrorKind::UnknownName,
                "/execution/masks",
                format!("`masks: {name}` but the spec has no `perception.segmenter`"),
                "a `perception.segmenter` with the body and opening models",
            );
        }
        return None;
    };
    if !s.validate().into_vec().is_empty() {
        return None; // reported at its fields
    }
    match Segmenter::load(s, Path::new("")) {
        Ok(loaded) => Some(Arc::new(loaded)),
        Err(e) => {
            let kind = match e {
                SegmentError::Load { .. } => ErrorKind::MissingFile,
                _ => ErrorKind::OutOfRange,
            };
            check.error(
                kind,
                "/perception/segmenter",
                e.to_string(),
                "ONNX models whose shapes match the settings",
            );
            None
        }
    }
}

fn dispatch(d: &DispatchSpec, path: &Path) -> DispatchSettings {
    DispatchSettings {
        mode: d.mode,
        endpoints: d.endpoints.clone(),
        key_prefix: d.key_prefix.clone(),
        zenoh_config: d.zenoh_config.as_ref().map(|c| relative_to(path, c)),
        connect_timeout_s: d.connect_timeout_s,
        query_timeout_s: d.query_timeout_s,
        retries: d.retries,
    }
}

fn bench(b: &BenchSpec) -> BenchSettings {
    BenchSettings {
        configurations: b.configurations,
        seed: b.seed,
        depth_min: b.depth_min.si(),
        depth_max: b.depth_max.si(),
        tilt_max: b.tilt_max.si(),
        image_fraction: b.image_fraction,
        cavity: BenchCavity {
            inner_diameter: b.cavity.inner_diameter.si(),
            outer_diameter: b.cavity.outer_diameter.si(),
            length: b.cavity.length.si(),
        },
        view_samples: b.view_samples,
        ik_restarts: b.ik_restarts,
        ik_time_budget_s: b.ik_time_budget_s,
        ik_tolerance: b.ik_tolerance,
        oracle_seeds: b.oracle_seeds,
        cylrun_global_seeds: b.cylrun_global_seeds,
    }
}

/// The Zenoh configuration file the dispatch section names must exist.
pub fn check_zenoh_config(check: &mut Checker<'_>, dispatch: &DispatchSettings) {
    if let Some(resolved) = &dispatch.zenoh_config
        && !resolved.exists()
    {
        check.error(
            ErrorKind::MissingFile,
            "/dispatch/zenoh_config",
            format!(
                "Zenoh configuration not found: tried `{}`",
                resolved.display()
            ),
            "an existing JSON5 file",
        );
    }
}
