//! `cylrun bench`: the viewpoint strategies of the paper's Table I on generated (or given)
//! target configurations.

use std::path::{Path, PathBuf};

use super::{Exit, Failure};
use crate::bench::output::{BenchOutput, markdown, write_all};
use crate::bench::{Strategy, TargetsFile, ceiling, run_bench};
use crate::mission::load_mission;
use crate::observe::VisibilityModel;

/// Runs the benchmark of `spec` on `jobs` threads, optionally under another visibility model.
pub fn run(
    spec: &Path,
    targets: Option<&Path>,
    strategies: &[Strategy],
    out: Option<&Path>,
    (jobs, model): (Option<usize>, Option<VisibilityModel>),
) -> Result<Exit, Failure> {
    let mut mission = load_mission(spec).map_err(Failure::spec)?;
    if let Some(model) = model {
        mission.defaults.visibility_model = model;
    }
    let strategies = if strategies.is_empty() {
        Strategy::ALL.to_vec()
    } else {
        strategies.to_vec()
    };
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let configurations = mission.bench.as_ref().map_or(100, |b| b.configurations) as u64;
    let counter = super::progress::Counter::new(configurations * strategies.len() as u64, "trials");
    let tick = || counter.tick();
    let run = run_bench(&mission, targets, &strategies, jobs, &tick)?;
    counter.finish();
    let n = run.configurations.len();
    let gaps = ceiling::gaps(&run.records, &strategies);
    let unsolved = ceiling::unsolved(&run.records, &strategies);
    let mut text = markdown(&run.rows, &run.records, n);
    text.push_str(&ceiling::markdown(
        &gaps,
        &unsolved,
        &run.invalid,
        run.rejected_draws,
    ));
    print!("{text}");
    let dir: PathBuf = out.map_or_else(
        || Path::new("reports").join(&mission.name),
        Path::to_path_buf,
    );
    let output = BenchOutput {
        cylrun_version: env!("CARGO_PKG_VERSION"),
        spec: spec.display().to_string(),
        spec_sha256: mission.spec_sha256.clone(),
        configurations_from: targets.map_or("generated".to_owned(), |p| p.display().to_string()),
        q0: &run.q0,
        configurations: n,
        jobs,
        wall_s: run.wall_s,
        rows: &run.rows,
        trials: &run.records,
        invalid_configurations: &run.invalid,
        rejected_draws: run.rejected_draws,
        targets: TargetsFile::of(&run.q0, &run.configurations),
        gaps: &gaps,
        unsolved: &unsolved,
    };
    write_all(&dir, &output, &text).map_err(|e| Failure::write(&dir, e))?;
    println!(
        "\n{n} configurations × {} strategies (`{}` visibility) in {:.1} s on {jobs} threads; files: {}/bench.{{md,json,csv,html}}, targets.json",
        strategies.len(),
        mission.defaults.visibility_model.name(),
        run.wall_s,
        dir.display()
    );
    Ok(Exit::Success)
}
