//! `cylrun render`: the simulated camera's view of a mission at a posture — image, a target's
//! body and rim masks, and its ground truth.

use std::path::Path;

use super::validate::print_errors;
use super::{Exit, MessageFormat};
use crate::mission::load_mission;
use crate::observe::camera_fk;
use crate::sim::scene_from_mission;

/// Renders `target` of `spec` from `posture` into `out`.
pub fn run(spec: &Path, target: &str, posture: &str, out: &Path) -> Exit {
    let mission = match load_mission(spec) {
        Ok(m) => m,
        Err(errors) => {
            print_errors(&errors, MessageFormat::Human);
            return Exit::InvalidInput;
        }
    };
    let Some(q) = mission.robot.posture(posture) else {
        let names: Vec<&String> = mission.robot.postures.keys().collect();
        eprintln!("cylrun: unknown posture `{posture}` (postures: {names:?})");
        return Exit::InvalidInput;
    };
    let scene = scene_from_mission(&mission, mission.execution.rng_seed);
    let Some(index) = scene.tubes.iter().position(|t| t.id == target) else {
        let ids: Vec<&String> = scene.tubes.iter().map(|t| &t.id).collect();
        eprintln!("cylrun: no target `{target}` with a known true pose (targets: {ids:?})");
        return Exit::InvalidInput;
    };
    let camera = camera_fk(&mission.robot.chain, q, &mission.robot.tip_from_camera);
    let r = scene.render(&camera, &mission.robot.intrinsics);
    let write = || -> Result<(), String> {
        std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
        r.rgb
            .save(out.join("image.png"))
            .map_err(|e| e.to_string())?;
        r.body[index]
            .save(out.join("body_mask.png"))
            .map_err(|e| e.to_string())?;
        r.opening[index]
            .save(out.join("rim_mask.png"))
            .map_err(|e| e.to_string())?;
        let truth = serde_json::to_string_pretty(&r.truth[index]).map_err(|e| e.to_string())?;
        std::fs::write(out.join("truth.json"), truth + "\n").map_err(|e| e.to_string())?;
        let camera =
            serde_json::to_string_pretty(&mission.robot.intrinsics).map_err(|e| e.to_string())?;
        std::fs::write(out.join("camera.json"), camera + "\n").map_err(|e| e.to_string())
    };
    match write() {
        Ok(()) => {
            println!(
                "wrote {}/{{image,body_mask,rim_mask}}.png, truth.json, camera.json ({} opening pixels)",
                out.display(),
                r.truth[index].opening_pixels
            );
            Exit::Success
        }
        Err(e) => {
            eprintln!("cylrun: cannot write {}: {e}", out.display());
            Exit::Internal
        }
    }
}
