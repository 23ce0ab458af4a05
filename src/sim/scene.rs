//! The render scene of a mission: the true tubes (a simulation's truth, else the given poses)
//! and the platform's and fixture's boxes, lit from above and by a headlight at the camera.

use nalgebra::Vector3;

use super::render::{RenderBox, RenderScene, RenderTube};
use super::{SimCamera, SimulatedArm};
use crate::dispatch::PlatformInfo;
use crate::mission::Mission;
use crate::observe::{Chart, Target, chart_axes};
use crate::platform::Geometry;
use crate::settings::MaskSource;

/// What the simulated camera of a mission sees. Obstacles other than boxes (the A2's legs)
/// are not drawn: they stay below the camera's views.
pub fn scene_from_mission(mission: &Mission, seed: u64) -> RenderScene {
    let tubes = mission
        .targets
        .iter()
        .filter_map(|task| render_tube(&task.id, &task.true_target()?, &task.chart, &task.chart_up))
        .collect();
    platform_scene(mission, tubes, seed)
}

/// A target's tube as the renderer draws it, its chart at the bottom upright toward
/// `chart_up`; `None` when the axis is parallel to `chart_up`.
pub fn render_tube(
    id: &str,
    t: &Target,
    chart: &Chart,
    chart_up: &Vector3<f64>,
) -> Option<RenderTube> {
    let base_from_tube = t.frame();
    let (right, up) = chart_axes(&t.axis, chart_up)?;
    let local = |v: Vector3<f64>| base_from_tube.rotation.inverse() * v;
    Some(RenderTube {
        id: id.to_owned(),
        base_from_tube,
        inner: t.inner_radius,
        outer: t.outer_radius,
        length: t.length,
        chart: chart.clone(),
        chart_axes: [local(right), local(up)],
    })
}

/// `tubes` in the platform's and fixture's boxes, lit from above and by the headlight.
pub fn platform_scene(mission: &Mission, tubes: Vec<RenderTube>, seed: u64) -> RenderScene {
    let boxes = mission
        .platform
        .scene
        .iter()
        .filter_map(|o| match o.geometry {
            Geometry::Box { size_m } => Some(RenderBox {
                base_from_box: o.base_from_shape,
                half: Vector3::from(size_m) / 2.0,
                colour: if size_m[0] > 0.5 && size_m[1] > 0.5 {
                    [0.78, 0.74, 0.66]
                } else {
                    [0.55, 0.57, 0.6]
                },
            }),
            _ => None,
        })
        .collect();
    let world_up = mission.platform.world_from_base.inverse().rotation * Vector3::z();
    RenderScene {
        tubes,
        boxes,
        light: Vector3::new(0.2, 0.3, 0.0) + world_up * 1.2,
        headlight: 0.5,
        seed,
        every_ray: false,
        conditions: Default::default(),
    }
}

impl SimulatedArm {
    /// The simulated arm of a mission's platform, at the mission's start state, with its
    /// tracking error model and a camera that renders the mission's true scene.
    pub fn for_mission(mission: &Mission) -> Self {
        Self::new(
            PlatformInfo::of(&mission.platform, &mission.robot.chain),
            mission.start.clone(),
            mission.execution.clone(),
        )
        .with_camera(SimCamera::for_mission(mission))
    }
}

impl SimCamera {
    /// The simulated camera of a mission's platform: renders the mission's true scene.
    pub fn for_mission(mission: &Mission) -> Self {
        Self {
            scene: scene_from_mission(mission, mission.execution.rng_seed),
            chain: mission.robot.chain.clone(),
            tip_from_camera: mission.robot.tip_from_camera,
            intrinsics: mission.robot.intrinsics,
            captures: 0,
            faults: mission.execution.mask_faults.clone(),
            segmenter: (mission.execution.masks == MaskSource::Segmenter)
                .then(|| mission.segmenter.clone())
                .flatten(),
            image_only: mission.execution.masks == MaskSource::None,
        }
    }
}
