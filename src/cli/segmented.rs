//! The image and masks of `cylrun perceive` and `cylrun read`, taken the same way: given
//! masks, or without them the segmenter finds every pipe in the image and the chosen one's
//! masks become perception's inputs; `--debug` writes every pipe's masks.

use std::path::{Path, PathBuf};

use super::Failure;
use crate::perceive::Inputs;
use crate::segment::{Segmented, Segmenter, largest_opening};

/// The image and its masks, or the segmenter that finds them: the flags `cylrun perceive` and
/// `cylrun read` share.
#[derive(Debug, clap::Args)]
pub struct ImageArgs {
    /// The colour image (PNG).
    #[arg(long)]
    pub image: PathBuf,
    /// The cylinder body mask (PNG, nonzero inside); without masks the segmenter finds them.
    #[arg(long, requires = "rim_mask")]
    pub body_mask: Option<PathBuf>,
    /// The opening (rim) mask (PNG, nonzero inside).
    #[arg(long, requires = "body_mask")]
    pub rim_mask: Option<PathBuf>,
    /// Without masks: the segmenter's settings (README, "Segmentation from the RGB image").
    #[arg(
        long,
        default_value = "models/segmenter.json",
        conflicts_with = "body_mask"
    )]
    pub segmenter: PathBuf,
    /// Without masks: which of the segmented pipes to perceive, 1-based in the order the
    /// segmenter lists them (default: the one with the largest opening).
    #[arg(long, conflicts_with = "body_mask")]
    pub pipe: Option<usize>,
}

impl ImageArgs {
    /// The inputs: the files given, or the segmenter's masks of the chosen pipe (its masks
    /// written under `debug` when given).
    pub(super) fn inputs(&self, debug: Option<&Path>) -> Result<Inputs, Failure> {
        match (&self.body_mask, &self.rim_mask) {
            (Some(body), Some(rim)) => {
                Inputs::read(&self.image, body, rim).map_err(|e| Failure::Input(e.to_string()))
            }
            _ => segmented_inputs(&Unmasked {
                image: &self.image,
                segmenter: &self.segmenter,
                pipe: self.pipe,
                debug,
            }),
        }
    }
}

/// What an image without masks segments: the image, the segmenter's settings, the pipe asked
/// for (1-based; the largest opening when `None`) and the debug folder.
struct Unmasked<'a> {
    pub image: &'a Path,
    pub segmenter: &'a Path,
    pub pipe: Option<usize>,
    pub debug: Option<&'a Path>,
}

/// The image and the masks the segmenter gives the chosen pipe.
fn segmented_inputs(args: &Unmasked<'_>) -> Result<Inputs, Failure> {
    let segmenter = Segmenter::open(args.segmenter).map_err(|e| {
        Failure::Input(format!(
            "{e} (without --body-mask and --rim-mask the segmenter finds the masks)"
        ))
    })?;
    let rgb = image::open(args.image)
        .map_err(|e| {
            Failure::Input(format!(
                "cannot read the image `{}`: {e}",
                args.image.display()
            ))
        })?
        .to_rgb8();
    let pipes = segmenter
        .segment(&rgb)
        .map_err(|e| Failure::Input(e.to_string()))?;
    if let Some(dir) = args.debug {
        write_segments(&dir.join("segment"), &pipes)?;
    }
    let opening = |p: &Segmented| p.opening.pixels().filter(|v| v[0] > 0).count();
    let chosen = match args.pipe {
        Some(n) => pipes.get(n.wrapping_sub(1)).ok_or_else(|| {
            Failure::Input(format!(
                "--pipe {n}: the segmenter found {} pipe(s) in `{}`",
                pipes.len(),
                args.image.display()
            ))
        })?,
        None => largest_opening(&pipes).ok_or_else(|| {
            Failure::Input(format!(
                "the segmenter found no pipe in `{}`",
                args.image.display()
            ))
        })?,
    };
    eprintln!(
        "segmenter: {} pipe(s); perceiving the one at ({}, {}) {}×{} px, {} opening px",
        pipes.len(),
        chosen.roi.x,
        chosen.roi.y,
        chosen.roi.width,
        chosen.roi.height,
        opening(chosen)
    );
    let inputs = Inputs {
        rgb,
        body: chosen.body.clone(),
        opening: chosen.opening.clone(),
    };
    inputs.check().map_err(|e| Failure::Input(e.to_string()))?;
    Ok(inputs)
}

/// Every pipe's masks as `body_N.png` / `opening_N.png` and their regions in `pipes.json`.
fn write_segments(dir: &Path, pipes: &[Segmented]) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| Failure::write(dir, e))?;
    for (i, pipe) in pipes.iter().enumerate() {
        for (name, mask) in [("body", &pipe.body), ("opening", &pipe.opening)] {
            let path = dir.join(format!("{name}_{}.png", i + 1));
            mask.save(&path).map_err(|e| Failure::write(&path, e))?;
        }
    }
    let listed: Vec<_> = pipes
        .iter()
        .map(|p| serde_json::json!({ "roi": p.roi, "body_px": p.area_px }))
        .collect();
    let path = dir.join("pipes.json");
    let text = serde_json::to_string_pretty(&listed).map_err(|e| Failure::write(&path, e))?;
    std::fs::write(&path, text + "\n").map_err(|e| Failure::write(&path, e))?;
    eprintln!("wrote {} pipe(s)' masks to {}", pipes.len(), dir.display());
    Ok(())
}
