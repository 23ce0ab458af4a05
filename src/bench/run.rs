//! Running Table I: every strategy on every configuration, in parallel, deterministically.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;

use super::survey::{Survey, Surveyor, survey};
use super::{
    BenchError, Configuration, Context, Row, Strategy, TrialRecord, aggregate, base_world,
    generate, invalid_reason, read_targets, run_trial, trial_target,
};
use crate::ik::IkSettings;
use crate::mission::{Cavity, Mission};
use crate::observe::camera_fk;

/// A finished benchmark.
pub struct BenchRun {
    /// The configurations used (physically valid ones only).
    pub configurations: Vec<Configuration>,
    /// Configurations of a targets file that are not physically valid, with the reason; no
    /// strategy runs on them and no row counts them (`invalid_configuration`).
    pub invalid: Vec<InvalidConfiguration>,
    /// Generated draws rejected as physically invalid (and drawn again).
    pub rejected_draws: usize,
    /// q0.
    pub q0: Vec<f64>,
    /// One row per strategy.
    pub rows: Vec<Row>,
    /// One record per strategy × configuration, in configuration then strategy order.
    pub records: Vec<TrialRecord>,
    /// The bench seeds run (one, or `--repeat`'s); with several, each configuration id is
    /// prefixed by its seed (`s2026/c000`).
    pub seeds: Vec<u64>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// A configuration no strategy ran on: its tube is not physically possible.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InvalidConfiguration {
    /// Configuration id.
    pub id: String,
    /// Why (`the tube intersects table`).
    pub reason: String,
}

/// Seed of one trial, from the spec's seed, the configuration's id and the strategy: a
/// configuration gives the same trial whatever set or position it is run in.
fn trial_seed(seed: u64, configuration: &str, strategy: Strategy) -> u64 {
    mixed_seed(seed, configuration, strategy as u64 + 1)
}

/// Seed of a configuration's survey image (its rendering noise): one per configuration,
/// shared by every strategy, apart from every trial's.
fn survey_seed(seed: u64, configuration: &str) -> u64 {
    mixed_seed(seed, configuration, 0x5355_5256)
}

/// `seed`, the configuration's id and a salt, mixed.
fn mixed_seed(seed: u64, configuration: &str, salt: u64) -> u64 {
    // FNV-1a over the id: stable across platforms and releases, unlike `DefaultHasher`.
    let id = configuration
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
    let mut x = seed ^ id ^ salt.wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 31;
    x.wrapping_mul(0x94d0_49bb_1331_11eb)
}

/// What to run: the configurations' source, the strategies, the threads, and whether the
/// targets are given (the paper's protocol) or perceived from the survey image.
#[derive(Clone, Copy)]
pub struct BenchPlan<'a> {
    /// Configurations from this targets file instead of the generator.
    pub targets: Option<&'a Path>,
    /// The strategies, in row order.
    pub strategies: &'a [Strategy],
    /// Worker threads.
    pub jobs: usize,
    /// Perceive each target from its survey (Table I from the image), else given.
    pub surveyor: Option<&'a Surveyor>,
}

/// Runs the benchmark of `mission` (its `bench` section, or defaults) as `plan` says.
///
/// # Errors
/// A message when the targets file or the robot files cannot be read.
pub fn run_bench(
    mission: &Mission,
    plan: &BenchPlan<'_>,
    tick: &(dyn Fn() + Sync),
) -> Result<BenchRun, BenchError> {
    let BenchPlan {
        targets,
        strategies,
        jobs,
        surveyor,
    } = *plan;
    let started = Instant::now();
    let spec = mission.bench.clone().unwrap_or_default();
    let base_from_world = mission.platform.world_from_base.inverse();
    let (q0, file) = match targets {
        Some(path) => {
            let (q0, list) = read_targets(path, &base_from_world, mission.robot.chain.dof())?;
            (q0, Some(list))
        }
        None => (mission.start.clone(), None),
    };
    let cavity = Cavity {
        inner_radius: spec.cavity.inner_diameter / 2.0,
        outer_radius: spec.cavity.outer_diameter / 2.0,
        length: spec.cavity.length,
    };
    let world = base_world(mission)?;
    let ctx = Context {
        mission,
        q0: &q0,
        ik: IkSettings {
            restarts: spec.ik_restarts,
            time_budget_s: spec.ik_time_budget_s,
            tolerance: spec.ik_tolerance,
            ..IkSettings::default()
        },
        view_samples: spec.view_samples,
        oracle_seeds: spec.oracle_seeds,
        cylrun_global_seeds: spec.cylrun_global_seeds,
        base_from_world,
    };
    let check = |c: &Configuration| invalid_reason(&ctx, &world, cavity, c);
    let (configurations, invalid, rejected_draws) = match file {
        Some(list) => {
            let (mut valid, mut invalid) = (Vec::new(), Vec::new());
            for c in list {
                match check(&c) {
                    Some(reason) => invalid.push(InvalidConfiguration { id: c.id, reason }),
                    None => valid.push(c),
                }
            }
            (valid, invalid, 0)
        }
        None => {
            let camera = camera_fk(&mission.robot.chain, &q0, &mission.robot.tip_from_camera);
            let generated = generate(&spec, &camera, &mission.robot.intrinsics, &mut |c| {
                check(c).is_none()
            });
            (generated.configurations, Vec::new(), generated.rejected)
        }
    };
    let pairs: Vec<(usize, Strategy)> = (0..configurations.len())
        .flat_map(|c| strategies.iter().map(move |&s| (c, s)))
        .collect();
    let survey_of = |c: &Configuration| {
        let (_, truth) = trial_target(&ctx, cavity, c);
        surveyor.map(|s| survey(&ctx, (c, &truth), s, survey_seed(spec.seed, &c.id)))
    };
    let trial = |surveys: &[Option<Survey>], &(c, s): &(usize, Strategy)| {
        let record = run_trial(
            &ctx,
            &world,
            cavity,
            (&configurations[c], surveys[c].as_ref()),
            s,
            trial_seed(spec.seed, &configurations[c].id, s),
        );
        tick();
        record
    };
    // One job: trials one after another, each search parallel over every core (per-target
    // latency as the main job sees it). More jobs: trials in parallel, searches nested.
    let records: Vec<TrialRecord> = if jobs <= 1 {
        let surveys: Vec<_> = configurations.iter().map(survey_of).collect();
        pairs.iter().map(|p| trial(&surveys, p)).collect()
    } else {
        super::error::pool(jobs)?.install(|| {
            let surveys: Vec<_> = configurations.par_iter().map(survey_of).collect();
            pairs.par_iter().map(|p| trial(&surveys, p)).collect()
        })
    };
    let rows = aggregate(&records, strategies);
    Ok(BenchRun {
        configurations,
        invalid,
        rejected_draws,
        q0,
        rows,
        records,
        seeds: vec![spec.seed],
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Runs the benchmark `repeat` times, the i-th with the spec's bench seed + i (other
/// configurations from the generator, other trial and survey seeds), pooled into one run.
///
/// # Errors
/// As [`run_bench`].
pub fn run_repeated(
    mission: &Mission,
    plan: &BenchPlan<'_>,
    repeat: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<BenchRun, BenchError> {
    if repeat <= 1 {
        return run_bench(mission, plan, tick);
    }
    let started = Instant::now();
    let first = mission.bench.clone().unwrap_or_default().seed;
    let run_seed = |seed: u64| {
        let mut m = mission.clone();
        m.bench = Some(crate::settings::BenchSettings {
            seed,
            ..mission.bench.clone().unwrap_or_default()
        });
        let mut run = run_bench(&m, plan, tick)?;
        let tag = |id: &mut String| *id = format!("s{seed}/{id}");
        run.configurations.iter_mut().for_each(|c| tag(&mut c.id));
        run.invalid.iter_mut().for_each(|c| tag(&mut c.id));
        run.records
            .iter_mut()
            .for_each(|r| tag(&mut r.configuration));
        Ok::<_, BenchError>(run)
    };
    let mut run = run_seed(first)?;
    for seed in (1..repeat as u64).map(|i| first.wrapping_add(i)) {
        let mut more = run_seed(seed)?;
        run.configurations.append(&mut more.configurations);
        run.invalid.append(&mut more.invalid);
        run.rejected_draws += more.rejected_draws;
        run.records.append(&mut more.records);
        run.seeds.push(seed);
    }
    run.rows = aggregate(&run.records, plan.strategies);
    run.wall_s = started.elapsed().as_secs_f64();
    Ok(run)
}
