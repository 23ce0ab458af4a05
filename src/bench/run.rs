//! Running Table I: every strategy on every configuration, in parallel, deterministically.

use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;

use super::{
    BenchError, Configuration, Context, Row, Strategy, TrialRecord, aggregate, base_world,
    generate, read_targets, run_trial,
};
use crate::ik::IkSettings;
use crate::mission::{Cavity, Mission};
use crate::observe::camera_fk;

/// A finished benchmark.
pub struct BenchRun {
    /// The configurations used.
    pub configurations: Vec<Configuration>,
    /// q0.
    pub q0: Vec<f64>,
    /// One row per strategy.
    pub rows: Vec<Row>,
    /// One record per strategy × configuration, in configuration then strategy order.
    pub records: Vec<TrialRecord>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Seed of one trial, from the spec's seed, the configuration and the strategy.
fn trial_seed(seed: u64, configuration: usize, strategy: Strategy) -> u64 {
    let mut x = seed
        ^ (configuration as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (strategy as u64 + 1).wrapping_mul(0xbf58_476d_1ce4_e5b9);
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
    let (q0, configurations) = match targets {
        Some(path) => read_targets(path, &base_from_world, mission.robot.chain.dof())?,
        None => {
            let camera = camera_fk(
                &mission.robot.chain,
                &mission.start,
                &mission.robot.tip_from_camera,
            );
            (
                mission.start.clone(),
                generate(&spec, &camera, &mission.robot.intrinsics),
            )
        }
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
            trial_seed(spec.seed, c, s),
        );
        tick();
        record
    };
    // One job: trials one after another, each search parallel over every core (per-target
    // latency as the main job sees it). More jobs: trials in parallel, searches nested.
    let records: Vec<TrialRecord> = if jobs <= 1 {
        pairs.iter().map(trial).collect()
    } else {
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| BenchError::Threads {
                jobs,
                reason: e.to_string(),
            })?
            .install(|| pairs.par_iter().map(trial).collect())
    };
    let rows = aggregate(&records, strategies);
    Ok(BenchRun {
        configurations,
        q0,
        rows,
        records,
        wall_s: started.elapsed().as_secs_f64(),
    })
}
