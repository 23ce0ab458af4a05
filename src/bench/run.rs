//! Running Table I: every strategy on every configuration, in parallel, deterministically.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;

use super::{
    BenchError, Configuration, Context, Row, Strategy, TrialRecord, aggregate, base_world,
    generate, invalid_reason, read_targets, run_trial,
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
    // FNV-1a over the id: stable across platforms and releases, unlike `DefaultHasher`.
    let id = configuration
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
    let mut x = seed ^ id ^ (strategy as u64 + 1).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x ^= x >> 31;
    x.wrapping_mul(0x94d0_49bb_1331_11eb)
}

/// Runs the benchmark of `mission` (its `bench` section, or defaults) with `jobs` threads.
///
/// # Errors
/// A message when the targets file or the robot files cannot be read.
pub fn run_bench(
    mission: &Mission,
    targets: Option<&Path>,
    strategies: &[Strategy],
    jobs: usize,
    tick: &(dyn Fn() + Sync),
) -> Result<BenchRun, BenchError> {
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
    let trial = |&(c, s): &(usize, Strategy)| {
        let record = run_trial(
            &ctx,
            &world,
            cavity,
            &configurations[c],
            s,
            trial_seed(spec.seed, &configurations[c].id, s),
        );
        tick();
        record
    };
    // One job: trials one after another, each search parallel over every core (per-target
    // latency as the main job sees it). More jobs: trials in parallel, searches nested.
    let records: Vec<TrialRecord> = if jobs <= 1 {
        pairs.iter().map(trial).collect()
    } else {
        super::error::pool(jobs)?.install(|| pairs.par_iter().map(trial).collect())
    };
    let rows = aggregate(&records, strategies);
    Ok(BenchRun {
        configurations,
        invalid,
        rejected_draws,
        q0,
        rows,
        records,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
