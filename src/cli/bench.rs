//! `cylrun bench`: the viewpoint strategies of the paper's Table I on generated (or given)
//! target configurations.

use std::path::{Path, PathBuf};

use super::{Exit, Failure};
use crate::bench::output::{BenchOutput, markdown, per_seed, write_all};
use crate::bench::{
    BenchPlan, Strategy, Survey, SurveyMasks, Surveyor, TargetsFile, ceiling, run_repeated,
    surveys_markdown,
};
use crate::mission::{Mission, load_mission};
use crate::observe::VisibilityModel;
use crate::segment::Segmenter;

/// Arguments of `cylrun bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// A mission with a `bench` section (e.g. specs/bench_paper.yaml).
    pub spec: PathBuf,
    /// Configurations from a JSON or YAML file instead of the generator.
    #[arg(long)]
    pub targets: Option<PathBuf>,
    /// Strategies to run, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    pub strategies: Vec<Strategy>,
    /// Output folder (default `reports/<mission>/`, or `reports/<mission>_perceived/` with
    /// `--perception`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Which V decides success: `aperture` (the paper's) or `in_image` (default: the spec's
    /// `observation.visibility_model`).
    #[arg(long, value_parser = visibility_model())]
    pub visibility_model: Option<VisibilityModel>,
    /// Table I from the image: perceive each target from its survey, rendered from the start
    /// posture, with the renderer's masks or the segmenter's from the image alone; every
    /// strategy then works on the estimate and success is judged against the truth. Without
    /// it the targets are given (the paper's protocol).
    #[arg(long, value_enum)]
    pub perception: Option<SurveyMasks>,
    /// With `--perception segmenter`: the segmenter's settings (default: the spec's
    /// `perception.segmenter`, else this file).
    #[arg(long, default_value = "models/segmenter.json")]
    pub segmenter: PathBuf,
    /// Run the benchmark this many times, the i-th with the spec's `bench.seed` + i, pooled
    /// (success with Wilson 95 % intervals, and per seed).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub repeat: u64,
}

fn visibility_model() -> impl clap::builder::TypedValueParser<Value = VisibilityModel> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(["aperture", "in_image"]).map(|s| match s.as_str() {
        "in_image" => VisibilityModel::InImage,
        _ => VisibilityModel::Aperture,
    })
}

/// Runs the benchmark `args` describe.
pub fn run(args: &BenchArgs) -> Result<Exit, Failure> {
    let spec = args.spec.as_path();
    let mut mission = load_mission(spec).map_err(Failure::spec)?;
    if let Some(model) = args.visibility_model {
        mission.defaults.visibility_model = model;
    }
    let strategies = if args.strategies.is_empty() {
        Strategy::ALL.to_vec()
    } else {
        args.strategies.clone()
    };
    let jobs =
        (args.jobs).unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let surveyor = args
        .perception
        .map(|masks| surveyor(&mission, masks, &args.segmenter));
    let surveyor = surveyor.transpose()?;
    let configurations = mission.bench.as_ref().map_or(100, |b| b.configurations) as u64;
    let trials = configurations * strategies.len() as u64 * args.repeat;
    let counter = super::progress::Counter::new(trials, "trials");
    let tick = || counter.tick();
    let plan = BenchPlan {
        targets: args.targets.as_deref(),
        strategies: &strategies,
        jobs,
        surveyor: surveyor.as_ref(),
    };
    let run = run_repeated(&mission, &plan, args.repeat as usize, &tick)?;
    counter.finish();
    let targets = args.targets.as_deref();
    let n = run.configurations.len();
    let gaps = ceiling::gaps(&run.records, &strategies);
    let unsolved = ceiling::unsolved(&run.records, &strategies);
    let mut text = markdown(&run.rows, &run.records, n);
    text.push_str(&per_seed(&run, &strategies));
    let surveys: Vec<&Survey> = (run.records.iter())
        .filter(|r| r.strategy == strategies[0])
        .filter_map(|r| r.survey.as_ref())
        .collect();
    if !surveys.is_empty() {
        text.push_str(&surveys_markdown(&surveys));
    }
    text.push_str(&ceiling::markdown(
        &gaps,
        &unsolved,
        &run.invalid,
        run.rejected_draws,
    ));
    print!("{text}");
    let folder = match args.perception {
        None => mission.name.clone(),
        Some(_) => format!("{}_perceived", mission.name),
    };
    let dir: PathBuf =
        (args.out.as_deref()).map_or_else(|| Path::new("reports").join(folder), Path::to_path_buf);
    let output = BenchOutput {
        cylrun_version: env!("CARGO_PKG_VERSION"),
        spec: spec.display().to_string(),
        spec_sha256: mission.spec_sha256.clone(),
        configurations_from: targets.map_or("generated".to_owned(), |p| p.display().to_string()),
        q0: &run.q0,
        configurations: n,
        jobs,
        wall_s: run.wall_s,
        seeds: &run.seeds,
        perception: args.perception,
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

/// The surveyor of `--perception`: the segmenter the spec names, else the file given.
fn surveyor(mission: &Mission, masks: SurveyMasks, file: &Path) -> Result<Surveyor, Failure> {
    let segmenter = match (masks, &mission.segmenter) {
        (SurveyMasks::Rendered, _) => None,
        (SurveyMasks::Segmenter, Some(s)) => Some(s.clone()),
        (SurveyMasks::Segmenter, None) => Some(std::sync::Arc::new(
            Segmenter::open(file).map_err(|e| Failure::Input(e.to_string()))?,
        )),
    };
    Ok(Surveyor { masks, segmenter })
}
