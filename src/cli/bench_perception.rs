//! `cylrun bench-perception`: the RGB front end against ground truth on rendered views with
//! realistic mask degradations, against a naive baseline and the paper's formulas, through the
//! camera's sensor and response curve.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{Exit, Failure};
use crate::bench::Split;
use crate::bench::perception::{
    Degradation, PerceptionRun, camera_line, headline, markdown, reliability, rows,
    run_perception_bench, segmentation_markdown, tails,
};
use crate::report::write_atomic;
use crate::robot::Intrinsics;
use crate::segment::Segmenter;

/// Arguments of `cylrun bench-perception`.
#[derive(Debug, Args)]
pub struct BenchPerceptionArgs {
    /// Views to render.
    #[arg(long, default_value_t = 140)]
    pub n: usize,
    /// Seed of the views.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Draw the views from a split: `tune` (where settings are chosen) or `heldout` (where
    /// results are reported), disjoint in seeds, backdrop and light; the seed is then within
    /// the split's stream.
    #[arg(long, value_enum)]
    pub split: Option<Split>,
    /// Output folder.
    #[arg(long, default_value = "reports/bench_perception")]
    pub out: PathBuf,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Settings of the `cylrun` method (YAML, a mission's `perception` section), to measure
    /// your own; cylrun's defaults otherwise.
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// The camera (YAML intrinsics with its `response` and `sensor`, as `cylrun perceive
    /// --camera` takes); a D435i colour stream with an sRGB response otherwise.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Only these degradations, in turn (comma-separated: clean, eroded, dilated, leak,
    /// holes, occluded, specular); every one otherwise.
    #[arg(long, value_delimiter = ',')]
    pub degradation: Vec<String>,
    /// A gross error (centre > 20 mm or axis > 10°) whose estimate has at least this
    /// confidence counts as a confident one; the settings' `confidence_min` (0.5 by default)
    /// otherwise, the threshold below which a mission does not act on an estimate.
    #[arg(long)]
    pub confidence_min: Option<f64>,
    /// Where the masks come from: `rendered` (the renderer's, then degraded) or `segmenter`
    /// (the learned segmenter's on the rendered image; only `clean` unless --degradation says).
    #[arg(long, default_value = "rendered", value_parser = ["rendered", "segmenter"])]
    pub masks: String,
    /// With `--masks segmenter`: the segmenter's settings.
    #[arg(long, default_value = "models/segmenter.json")]
    pub segmenter: PathBuf,
}

fn degradations(names: &[String]) -> Result<Vec<Degradation>, Failure> {
    names
        .iter()
        .map(|name| {
            serde_json::from_value(serde_json::Value::String(name.clone())).map_err(|_| {
                let known: Vec<String> = Degradation::ALL
                    .iter()
                    .map(|d| {
                        serde_json::to_string(d)
                            .unwrap_or_default()
                            .replace('"', "")
                    })
                    .collect();
                Failure::Input(format!(
                    "--degradation `{name}` is not one of {}",
                    known.join(", ")
                ))
            })
        })
        .collect()
}

fn camera(path: Option<&Path>) -> Result<Intrinsics, Failure> {
    path.map_or(Ok(Intrinsics::default()), super::perceive::read_camera)
}

/// Runs the benchmark and writes the tables and records to `args.out`.
pub fn run(args: &BenchPerceptionArgs) -> Result<Exit, Failure> {
    if args.n == 0 {
        return Err(Failure::Input("--n must be at least 1".to_owned()));
    }
    let settings = super::perceive::read_settings(args.settings.as_deref())?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let confidence_min = args.confidence_min.unwrap_or(settings.confidence_min);
    if !(0.0..=1.0).contains(&confidence_min) {
        return Err(Failure::Input(format!(
            "--confidence-min {confidence_min}: a confidence is in [0, 1]"
        )));
    }
    let k = camera(args.camera.as_deref())?;
    let segmenter = (args.masks == "segmenter")
        .then(|| Segmenter::open(&args.segmenter))
        .transpose()
        .map_err(|e| Failure::Input(e.to_string()))?;
    let mut degradations = degradations(&args.degradation)?;
    if segmenter.is_some() && degradations.is_empty() {
        degradations.push(Degradation::Clean);
    }
    let run = PerceptionRun {
        n: args.n,
        seed: args.seed,
        split: args.split,
        camera: &k,
        degradations: &degradations,
        confidence_min,
        segmenter: segmenter.as_ref(),
    };
    let counter = super::progress::Counter::new(args.n as u64, "views");
    let tick = || counter.tick();
    let bench = run_perception_bench(&run, jobs, &settings, &tick)?;
    counter.finish();
    let mut text = markdown(&bench.records, &run);
    if segmenter.is_some() {
        text += &segmentation_markdown(&bench.segmentation, &args.segmenter.display().to_string());
    }
    print!("{text}");
    let (by_tilt, by_degradation) = rows(&bench.records);
    let json = serde_json::json!({
        "cylrun_version": env!("CARGO_PKG_VERSION"),
        "views": args.n,
        "seed": args.seed,
        "split": args.split,
        "camera": k,
        "image_formation": camera_line(&run),
        "jobs": jobs,
        "cylrun_settings": settings,
        "wall_s": bench.wall_s,
        "headline": headline(&bench.records),
        "by_tilt": by_tilt,
        "by_degradation": by_degradation,
        "tails": tails(&bench.records, confidence_min),
        "reliability": reliability(&bench.records),
        "masks": args.masks,
        "segmentation": bench.segmentation,
        "view_list": bench.views,
        "records": bench.records,
    });
    let out = &args.out;
    let write = || -> std::io::Result<()> {
        write_atomic(&out.join("bench_perception.md"), text.as_bytes())?;
        let bytes = serde_json::to_vec_pretty(&json).map_err(std::io::Error::other)?;
        write_atomic(&out.join("bench_perception.json"), &bytes)
    };
    write().map_err(|e| Failure::write(out, e))?;
    eprintln!(
        "{} views in {:.1} s on {jobs} threads; wrote {}/bench_perception.{{md,json}}",
        args.n,
        bench.wall_s,
        out.display()
    );
    Ok(Exit::Success)
}
