//! `cylrun perceive`: the RGB front end on one image and its two masks, with the estimate,
//! both hypotheses and their scores, and debug overlays.

use std::path::{Path, PathBuf};

use super::segmented::ImageArgs;
use super::{Exit, Failure};
use crate::dsl::Length;
use crate::perceive::{
    Cavity, Estimate, Inputs, band_overlay, estimate, estimate_overlay, find_rim, luminance,
};
use crate::robot::Intrinsics;
use crate::settings::PerceptionSettings;

/// Arguments of `cylrun perceive`.
#[derive(Debug, clap::Args)]
pub struct PerceiveArgs {
    /// The image and its masks, or the segmenter that finds them.
    #[command(flatten)]
    pub input: ImageArgs,
    /// The camera intrinsics (JSON or YAML: width, height, fx, fy, cx, cy), e.g. the
    /// `camera.json` that `cylrun render` writes.
    #[arg(long)]
    pub camera: PathBuf,
    /// The opening's (inner) diameter D, e.g. `50mm`.
    #[arg(long)]
    pub diameter: Length,
    /// The tube's outer diameter, for the side-line gates (default 1.2 D).
    #[arg(long)]
    pub outer_diameter: Option<Length>,
    /// The cavity's depth from the opening to the bottom, e.g. `55mm`: with it the bottom
    /// circle settles a near-frontal view's axis and a tilted view's choice of circle pose, as
    /// in a mission and `cylrun read`; without it the estimate is the rim's alone.
    #[arg(long)]
    pub length: Option<Length>,
    /// Perception settings (YAML, the mission's `perception` section); defaults otherwise.
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// Print the estimate as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write overlays (band.png, estimate.png) to this folder, and the segmenter's masks of
    /// every pipe (segment/body_N.png, segment/opening_N.png, segment/pipes.json).
    #[arg(long)]
    pub debug: Option<PathBuf>,
}

fn read_yaml<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("cannot read the {what} `{}`: {e}", path.display())))?;
    serde_saphyr::from_str(&text)
        .map_err(|e| Failure::Input(format!("the {what} `{}` is invalid: {e}", path.display())))
}

/// Perception settings from a YAML file (a mission's `perception` section), checked; the
/// defaults without one.
pub(super) fn read_settings(path: Option<&Path>) -> Result<PerceptionSettings, Failure> {
    let s = path.map_or(Ok(PerceptionSettings::default()), |p| {
        read_yaml(p, "perception settings")
    })?;
    match s.validate().into_vec().into_iter().next() {
        Some(problem) => Err(Failure::Input(problem.message)),
        None => Ok(s),
    }
}

/// A camera file (YAML intrinsics), checked: every problem is named with its field.
pub(super) fn read_camera(path: &Path) -> Result<Intrinsics, Failure> {
    let k: Intrinsics = read_yaml(path, "camera")?;
    let problems: Vec<String> = k
        .validate()
        .into_vec()
        .into_iter()
        .map(|p| format!("{}: {} (expected {})", p.field, p.message, p.expected))
        .collect();
    if problems.is_empty() {
        Ok(k)
    } else {
        Err(Failure::Input(format!(
            "the camera `{}` cannot work: {}",
            path.display(),
            problems.join("; ")
        )))
    }
}

fn print_human(e: &Estimate) {
    let el = &e.ellipse;
    println!(
        "ellipse      centre ({:.1}, {:.1}) px, axes {:.1} × {:.1} px, angle {:.1}°, score {:.2}",
        el.u,
        el.v,
        el.major,
        el.minor,
        el.angle.to_degrees(),
        e.ellipse_score
    );
    println!(
        "geometry     Z_e {:.3} m, ρ {:.3}, τ {:.1}°",
        e.geometry.depth_m,
        e.geometry.ratio,
        e.geometry.inclination_rad.to_degrees()
    );
    for (i, h) in e.hypotheses.iter().enumerate() {
        let c = h.pose.opening_camera_m;
        let a = h.pose.axis_camera;
        println!(
            "{} s = {:+}   C [{:.4}, {:.4}, {:.4}] m, a [{:.3}, {:.3}, {:.3}], S_rgb {:.3}, S_side {}, score {:.3}",
            if i == e.chosen {
                "chosen  "
            } else {
                "rejected"
            },
            h.pose.sign,
            c[0],
            c[1],
            c[2],
            a[0],
            a[1],
            a[2],
            h.s_rgb,
            h.s_side.map_or("-".to_owned(), |v| format!("{v:.3}")),
            h.score
        );
    }
    println!(
        "decided by   {} (strength {:.2}; hypotheses scored by {}, Q_side {:.2}), confidence {:.2}",
        e.decided_by.cue, e.decided_by.strength, e.cue, e.side_quality, e.confidence
    );
    for w in &e.warnings {
        println!("warning      {w}");
    }
}

fn write_debug(
    dir: &Path,
    inputs: &Inputs,
    estimate: Option<&Estimate>,
    k: &Intrinsics,
    s: &PerceptionSettings,
    ratio: f64,
) -> Result<Vec<PathBuf>, Failure> {
    std::fs::create_dir_all(dir).map_err(|e| Failure::write(dir, e))?;
    let mut written = Vec::new();
    let image = luminance(&inputs.rgb, k.response);
    if let Some(rim) = find_rim(&image, &inputs.opening, &inputs.body, s, ratio) {
        let path = dir.join("band.png");
        band_overlay(inputs, &rim, s)
            .save(&path)
            .map_err(|e| Failure::write(&path, e))?;
        written.push(path);
    }
    if let Some(e) = estimate {
        let path = dir.join("estimate.png");
        estimate_overlay(inputs, e)
            .save(&path)
            .map_err(|err| Failure::write(&path, err))?;
        written.push(path);
    }
    Ok(written)
}

/// Runs `cylrun perceive`.
pub fn run(args: &PerceiveArgs) -> Result<Exit, Failure> {
    let setup = || -> Result<(Intrinsics, PerceptionSettings), Failure> {
        let k = read_camera(&args.camera)?;
        let s = read_settings(args.settings.as_deref())?;
        let d = args.diameter.si();
        if d <= 0.0 {
            return Err(Failure::Input(format!(
                "--diameter must be positive, got {d} m"
            )));
        }
        if let Some(outer) = args.outer_diameter
            && outer.si() <= d
        {
            return Err(Failure::Input(format!(
                "--outer-diameter ({} m) must exceed --diameter ({d} m)",
                outer.si()
            )));
        }
        Ok((k, s))
    };
    let (k, s) = setup()?;
    let inputs = args.input.inputs(args.debug.as_deref())?;
    if inputs.rgb.dimensions() != (k.width, k.height) {
        return Err(Failure::Input(format!(
            "the image is {}×{} but the camera `{}` is {}×{}",
            inputs.rgb.width(),
            inputs.rgb.height(),
            args.camera.display(),
            k.width,
            k.height
        )));
    }
    let d = args.diameter.si();
    let ratio = args.outer_diameter.map_or(1.2, |o| o.si() / d);
    let length = args.length.map(Length::si);
    if let Some(l) = length.filter(|l| !(*l > 0.0 && l.is_finite())) {
        return Err(Failure::Input(format!(
            "--length must be positive, got {l} m"
        )));
    }
    let cavity = Cavity {
        inner_radius_m: d / 2.0,
        outer_radius_m: ratio * d / 2.0,
        length_m: length,
    };
    let result = estimate(&inputs, &k, &cavity, None, &s).map(|p| p.estimate);
    if let Some(dir) = &args.debug {
        match write_debug(dir, &inputs, result.as_ref().ok(), &k, &s, ratio) {
            Ok(paths) => {
                for p in paths {
                    eprintln!("wrote {}", p.display());
                }
            }
            Err(e) => e.print(),
        }
    }
    match result {
        Ok(e) => {
            if args.json {
                let text = serde_json::to_string_pretty(&e)
                    .map_err(|err| Failure::write(Path::new("-"), err))?;
                println!("{text}");
            } else {
                print_human(&e);
            }
            Ok(Exit::Success)
        }
        Err(failure) => {
            if args.json {
                println!("{}", serde_json::json!({ "failure": failure }));
            }
            eprintln!("cylrun: perception failed: {failure}");
            Ok(Exit::TargetFailed)
        }
    }
}
