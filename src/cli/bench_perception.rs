//! `cylrun bench-perception`: the RGB front end against ground truth on rendered views with
//! realistic mask degradations, against a naive baseline and the paper's formulas.

use std::path::Path;

use super::{Exit, Failure};
use crate::bench::perception::{markdown, rows, run_perception_bench};
use crate::report::write_atomic;
use crate::robot::Intrinsics;

/// Runs `n` views from `seed` and writes the tables and records to `out`.
pub fn run(
    n: usize,
    seed: u64,
    out: &Path,
    jobs: Option<usize>,
    settings: Option<&Path>,
) -> Result<Exit, Failure> {
    if n == 0 {
        return Err(Failure::Input("--n must be at least 1".to_owned()));
    }
    let settings = super::perceive::read_settings(settings)?;
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let k = Intrinsics::default();
    let counter = super::progress::Counter::new(n as u64, "views");
    let tick = || counter.tick();
    let bench = run_perception_bench(n, seed, &k, jobs, &settings, &tick)?;
    counter.finish();
    let text = markdown(&bench.records, n, seed);
    print!("{text}");
    let (by_tilt, by_degradation) = rows(&bench.records);
    let json = serde_json::json!({
        "cylrun_version": env!("CARGO_PKG_VERSION"),
        "views": n,
        "seed": seed,
        "camera": k,
        "jobs": jobs,
        "cylrun_settings": settings,
        "wall_s": bench.wall_s,
        "by_tilt": by_tilt,
        "by_degradation": by_degradation,
        "view_list": bench.views,
        "records": bench.records,
    });
    let write = || -> std::io::Result<()> {
        write_atomic(&out.join("bench_perception.md"), text.as_bytes())?;
        let bytes = serde_json::to_vec_pretty(&json).map_err(std::io::Error::other)?;
        write_atomic(&out.join("bench_perception.json"), &bytes)
    };
    write().map_err(|e| Failure::write(out, e))?;
    eprintln!(
        "{n} views in {:.1} s on {jobs} threads; wrote {}/bench_perception.{{md,json}}",
        bench.wall_s,
        out.display()
    );
    Ok(Exit::Success)
}
