//! `cylrun bench-reading`: the reading of the chart against the truth on rendered views.

use std::path::PathBuf;

use clap::Args;

use super::{Exit, Failure};
use crate::bench::reading::{
    READABLE_PX, ReadingSet, by_gap, by_pixels, by_prediction, reading_html, reading_markdown,
    run_reading_bench,
};
use crate::report::write_atomic;

/// Arguments of `cylrun bench-reading`.
#[derive(Debug, Args)]
pub struct BenchReadingArgs {
    /// Views to render (1000: about 45 s on 2 cores).
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// Seed of the views.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Draw the views from a split: `tune` (where settings are chosen) or `heldout` (where
    /// results are reported), disjoint in seeds, backdrop and light.
    #[arg(long, value_enum)]
    pub split: Option<crate::bench::Split>,
    /// A lab's hard conditions: the rim's shadow across the bottom (the room light 5–35° off
    /// the axis), a weaker headlight, grey and dark grey tubes, vignetting.
    #[arg(long)]
    pub hard: bool,
    /// Write every rendered view to this folder (`view_NNNN.png`, the index of the records).
    #[arg(long)]
    pub images: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "reports/bench_reading")]
    pub out: PathBuf,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// The camera (YAML intrinsics with its `response` and `sensor`); a D435i colour stream
    /// otherwise.
    #[arg(long)]
    pub camera: Option<PathBuf>,
}

/// Runs the benchmark and writes `bench-reading.{md,json,html}` to `args.out`.
pub fn run(args: &BenchReadingArgs) -> Result<Exit, Failure> {
    if args.n == 0 {
        return Err(Failure::Input("--n must be at least 1".to_owned()));
    }
    let k = args.camera.as_deref().map_or(
        Ok(crate::robot::Intrinsics::default()),
        super::perceive::read_camera,
    )?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let counter = super::progress::Counter::new(args.n as u64, "views");
    let tick = || counter.tick();
    let bench = run_reading_bench(
        &ReadingSet {
            n: args.n,
            seed: args.seed,
            split: args.split,
            hard: args.hard,
            images: args.images.clone(),
        },
        &k,
        jobs,
        &tick,
    )?;
    counter.finish();
    let mut text = reading_markdown(&bench.records, args.n, args.seed);
    if args.hard {
        text.insert_str(0, "Under a lab's hard conditions (`--hard`): the rim's shadow across the bottom, a weaker headlight, grey and dark grey tubes, vignetting.\n\n");
    }
    print!("{text}");
    let json = serde_json::json!({
        "cylrun_version": env!("CARGO_PKG_VERSION"),
        "views": args.n,
        "seed": args.seed,
        "split": args.split,
        "hard": args.hard,
        "camera": k,
        "readable_px": READABLE_PX,
        "jobs": jobs,
        "wall_s": bench.wall_s,
        "per_view_s": bench.per_view_s,
        "by_gap": by_gap(&bench.records),
        "by_pixels": by_pixels(&bench.records),
        "by_prediction": by_prediction(&bench.records),
        "view_list": bench.views,
        "records": bench.records,
    });
    let out = &args.out;
    let write = || -> std::io::Result<()> {
        write_atomic(&out.join("bench-reading.md"), text.as_bytes())?;
        let bytes = serde_json::to_vec_pretty(&json).map_err(std::io::Error::other)?;
        write_atomic(&out.join("bench-reading.json"), &bytes)?;
        write_atomic(
            &out.join("bench-reading.html"),
            reading_html(&bench.records, &text).as_bytes(),
        )
    };
    write().map_err(|e| Failure::write(out, e))?;
    eprintln!(
        "{} views in {:.1} s on {jobs} threads ({:.0} ms per view, median); wrote {}/bench-reading.{{md,json,html}}",
        args.n,
        bench.wall_s,
        bench.per_view_s * 1e3,
        out.display()
    );
    Ok(Exit::Success)
}
