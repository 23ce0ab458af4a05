//! The simulated camera's renderer against the images it gave before it cast fewer rays
//! (README, "A faster renderer"): `tests/fixtures/render/` holds the survey and `observe`
//! captures of `specs/astm_bottom.yaml` rendered at commit da374bf, when every pixel integrated
//! all its 3 × 3 rays, with the sensor noise off (so the files compress; the noise stream is
//! unchanged). The masks must be the same pixel for pixel; the image may differ by one grey
//! level where a flat surface is interpolated or shaded from one ray.

use std::path::Path;

use cylrun::mission::{TargetSource, load_mission};
use cylrun::sim::SimCamera;

#[test]
fn captures_show_what_they_showed_when_every_pixel_cast_all_its_rays() {
    let mission = load_mission(Path::new("specs/astm_bottom.yaml")).expect("spec");
    let mut camera = SimCamera::for_mission(&mission);
    camera.intrinsics.sensor.noise = 0.0;
    let TargetSource::Capture { q: survey, .. } = &mission.targets[0].source else {
        panic!("the ASTM mission captures");
    };
    let observe = vec![0.0, 1.2, -1.0, 0.0, 0.55, 0.0];
    let fixtures = Path::new("tests/fixtures/render");
    for (name, q) in [("survey", survey.clone()), ("observe", observe)] {
        let capture = camera.capture(&q);
        let before = image::open(fixtures.join(format!("{name}.png")))
            .expect("fixture")
            .to_rgb8();
        assert_eq!(capture.rgb.dimensions(), before.dimensions());
        let mut differ = 0;
        for (now, then) in capture.rgb.pixels().zip(before.pixels()) {
            let d = (0..3)
                .map(|c| now.0[c].abs_diff(then.0[c]))
                .max()
                .unwrap_or(0);
            assert!(d <= 1, "{name}: a pixel changed by {d} grey levels");
            differ += usize::from(d > 0);
        }
        let share = differ as f64 / f64::from(before.width() * before.height());
        assert!(share < 0.005, "{name}: {differ} pixels changed");
        for id in ["pipe_3", "pipe_4"] {
            let (_, body, rim) = capture
                .masks
                .iter()
                .find(|(t, _, _)| t == id)
                .expect("every pipe has masks");
            for (mask, kind) in [(body, "body"), (rim, "rim")] {
                let before = image::open(fixtures.join(format!("{name}_{id}_{kind}.png")))
                    .expect("fixture")
                    .to_luma8();
                assert!(mask == &before, "{name}: {id}'s {kind} mask changed");
                assert!(mask.pixels().any(|p| p.0[0] > 0), "{name}: {id} is in view");
            }
        }
    }
}
