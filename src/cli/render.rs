//! `cylrun render`: the simulated camera's view of a mission at a posture — image, a target's
//! body and rim masks, and its ground truth — or a labelled training set for the segmenter.

use std::path::{Path, PathBuf};

use clap::Args;
use image::GrayImage;

use super::{Exit, Failure};
use crate::mission::load_mission;
use crate::observe::camera_fk;
use crate::sim::{dataset_view, fixture_view, instance_labels, scene_from_mission};

/// Arguments of `cylrun render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The mission (its camera renders the dataset too).
    #[arg(required_unless_present_any = ["dataset"])]
    pub spec: Option<PathBuf>,
    /// The target.
    #[arg(long, required_unless_present = "dataset")]
    pub target: Option<String>,
    /// The posture to look from.
    #[arg(long, required_unless_present = "dataset")]
    pub posture: Option<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Render a training set of this many random views instead (README, "Retraining the
    /// segmenter"): `images/NNNNN.png` and the instance labels `body/NNNNN.png` and
    /// `opening/NNNNN.png` (each pixel the 1-based pipe index, 0 where none), and the camera
    /// in `camera.json`.
    #[arg(long, conflicts_with_all = ["target", "posture"])]
    pub dataset: Option<usize>,
    /// Seed of the training set's views.
    #[arg(long, default_value_t = 1, requires = "dataset")]
    pub seed: u64,
    /// The training set's camera (YAML intrinsics with its `response` and `sensor`); the
    /// mission's when a spec is given, a D435i colour stream otherwise.
    #[arg(long, requires = "dataset", conflicts_with = "spec")]
    pub camera: Option<PathBuf>,
    /// With `--dataset` and a spec: views of the spec's own fixture (its targets' truths and
    /// its scene) from random viewpoints, instead of random fixtures.
    #[arg(long, requires_all = ["dataset", "spec"])]
    pub fixture: bool,
}

/// Renders one view or a training set, as `args` say.
pub fn run(args: &RenderArgs) -> Result<Exit, Failure> {
    match (args.dataset, &args.spec, &args.target, &args.posture) {
        (Some(n), ..) => dataset(args, n),
        (None, Some(spec), Some(target), Some(posture)) => view(spec, target, posture, &args.out),
        _ => Err(Failure::Input(
            "give a spec, --target and --posture, or --dataset N".to_owned(),
        )),
    }
}

/// Renders `target` of `spec` from `posture` into `out`.
fn view(spec: &Path, target: &str, posture: &str, out: &Path) -> Result<Exit, Failure> {
    let mission = load_mission(spec).map_err(Failure::spec)?;
    let Some(q) = mission.robot.posture(posture) else {
        let names: Vec<&String> = mission.robot.postures.keys().collect();
        return Err(Failure::Input(format!(
            "unknown posture `{posture}` (postures: {names:?})"
        )));
    };
    let scene = scene_from_mission(&mission, mission.execution.rng_seed);
    let Some(index) = scene.tubes.iter().position(|t| t.id == target) else {
        let ids: Vec<&String> = scene.tubes.iter().map(|t| &t.id).collect();
        return Err(Failure::Input(format!(
            "no target `{target}` with a known true pose (targets: {ids:?})"
        )));
    };
    let camera = camera_fk(&mission.robot.chain, q, &mission.robot.tip_from_camera);
    let r = scene.render(&camera, &mission.robot.intrinsics);
    let failed = |e: &dyn std::fmt::Display| Failure::write(out, e);
    std::fs::create_dir_all(out).map_err(|e| failed(&e))?;
    r.rgb.save(out.join("image.png")).map_err(|e| failed(&e))?;
    let body = &r.body[index];
    body.save(out.join("body_mask.png"))
        .map_err(|e| failed(&e))?;
    let rim = &r.opening[index];
    rim.save(out.join("rim_mask.png")).map_err(|e| failed(&e))?;
    let truth = serde_json::to_string_pretty(&r.truth[index]).map_err(|e| failed(&e))?;
    std::fs::write(out.join("truth.json"), truth + "\n").map_err(|e| failed(&e))?;
    let camera = serde_json::to_string_pretty(&mission.robot.intrinsics).map_err(|e| failed(&e))?;
    std::fs::write(out.join("camera.json"), camera + "\n").map_err(|e| failed(&e))?;
    println!(
        "wrote {}/{{image,body_mask,rim_mask}}.png, truth.json, camera.json ({} opening pixels)",
        out.display(),
        r.truth[index].opening_pixels
    );
    Ok(Exit::Success)
}

/// Renders `n` random views of the training set of `args.seed` into `args.out`.
fn dataset(args: &RenderArgs, n: usize) -> Result<Exit, Failure> {
    let mission = match &args.spec {
        Some(spec) => Some(load_mission(spec).map_err(Failure::spec)?),
        None => None,
    };
    let k = match (&mission, &args.camera) {
        (Some(mission), _) => mission.robot.intrinsics,
        (None, Some(camera)) => super::perceive::read_camera(camera)?,
        (None, None) => crate::robot::Intrinsics::default(),
    };
    let fixture = mission
        .as_ref()
        .filter(|_| args.fixture)
        .map(|m| scene_from_mission(m, m.execution.rng_seed));
    if fixture.as_ref().is_some_and(|f| f.tubes.is_empty()) {
        return Err(Failure::Input(
            "--fixture: the spec has no target with a `truth` to render".to_owned(),
        ));
    }
    let out = &args.out;
    for folder in ["images", "body", "opening"] {
        std::fs::create_dir_all(out.join(folder)).map_err(|e| Failure::write(out, e))?;
    }
    let save = |image: &GrayImage, folder: &str, name: &str| {
        let path = out.join(folder).join(name);
        image.save(&path).map_err(|e| Failure::write(&path, e))
    };
    let camera = serde_json::to_string_pretty(&k).map_err(|e| Failure::write(out, e))?;
    let path = out.join("camera.json");
    std::fs::write(&path, camera + "\n").map_err(|e| Failure::write(&path, e))?;
    let counter = super::progress::Counter::new(n as u64, "views");
    let mut pipes = 0;
    for index in 0..n {
        let view = match &fixture {
            Some(scene) => fixture_view(scene, args.seed, index as u64).ok_or_else(|| {
                Failure::Input("--fixture: its openings face no common way".to_owned())
            })?,
            None => dataset_view(args.seed, index as u64),
        };
        let rendered = view.scene.render(&view.camera, &k);
        let name = format!("{index:05}.png");
        let path = out.join("images").join(&name);
        (rendered.rgb.save(&path)).map_err(|e| Failure::write(&path, e))?;
        let (body, opening) = instance_labels(&rendered);
        save(&body, "body", &name)?;
        save(&opening, "opening", &name)?;
        pipes += rendered
            .truth
            .iter()
            .filter(|t| t.opening_pixels > 0)
            .count();
        counter.tick();
    }
    counter.finish();
    println!(
        "wrote {n} views to {}/{{images,body,opening}} and camera.json (seed {}, {pipes} openings in view)",
        out.display(),
        args.seed
    );
    Ok(Exit::Success)
}
