//! The simulated camera's renderer against its reference mode (README, "A faster renderer"):
//! the survey and `observe` captures of `specs/astm_bottom.yaml`, rendered as they are and
//! with every pixel integrating all its 3 × 3 rays (`RenderScene::every_ray`, the renderer
//! before it interpolated flat surfaces), with the sensor noise off. The masks must be the
//! same pixel for pixel; the image may differ by one grey level where a flat surface is
//! interpolated or shaded from one ray.

use std::path::Path;

use cylrun::mission::{TargetSource, load_mission};
use cylrun::sim::SimCamera;

#[test]
fn captures_show_what_they_show_when_every_pixel_casts_all_its_rays() {
    let mission = load_mission(Path::new("specs/astm_bottom.yaml")).expect("spec");
    let mut camera = SimCamera::for_mission(&mission);
    camera.intrinsics.sensor.noise = 0.0;
    let mut reference = SimCamera::for_mission(&mission);
    reference.intrinsics.sensor.noise = 0.0;
    reference.scene.every_ray = true;
    let TargetSource::Capture { q: survey, .. } = &mission.targets[0].source else {
        panic!("the ASTM mission captures");
    };
    let observe = vec![0.0, 1.2, -1.0, 0.0, 0.55, 0.0];
    for (name, q) in [("survey", survey.clone()), ("observe", observe)] {
        let capture = camera.capture(&q);
        let before = reference.capture(&q);
        assert_eq!(capture.rgb.dimensions(), before.rgb.dimensions());
        let mut differ = 0;
        for (now, then) in capture.rgb.pixels().zip(before.rgb.pixels()) {
            let d = (0..3)
                .map(|c| now.0[c].abs_diff(then.0[c]))
                .max()
                .unwrap_or(0);
            assert!(d <= 1, "{name}: a pixel differs by {d} grey levels");
            differ += usize::from(d > 0);
        }
        let share = differ as f64 / f64::from(capture.rgb.width() * capture.rgb.height());
        assert!(share < 0.005, "{name}: {differ} pixels differ");
        assert_eq!(capture.masks.len(), 5, "{name}: every pipe has masks");
        for ((id, body, rim), (_, body0, rim0)) in capture.masks.iter().zip(&before.masks) {
            assert!(body == body0, "{name}: {id}'s body mask differs");
            assert!(rim == rim0, "{name}: {id}'s rim mask differs");
        }
        let seen = |id: &str| {
            capture
                .masks
                .iter()
                .any(|(t, b, _)| t == id && b.pixels().any(|p| p.0[0] > 0))
        };
        assert!(
            seen("pipe_3") && seen("pipe_4"),
            "{name}: the pipes are in view"
        );
    }
}
