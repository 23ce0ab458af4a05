//! `cylrun render`: the simulated camera's view of a mission at a posture — image, a target's
//! body and rim masks, and its ground truth.

use std::path::Path;

use super::{Exit, Failure};
use crate::mission::load_mission;
use crate::observe::camera_fk;
use crate::sim::scene_from_mission;

/// Renders `target` of `spec` from `posture` into `out`.
pub fn run(spec: &Path, target: &str, posture: &str, out: &Path) -> Result<Exit, Failure> {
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
