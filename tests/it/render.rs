//! The simulated camera's renderer against its reference mode (README, "A faster renderer"):
//! the survey and `observe` captures of `specs/astm_bottom.yaml`, rendered as they are and
//! with every pixel integrating all its 3 × 3 rays (`RenderScene::every_ray`, the renderer
//! before it interpolated flat surfaces), with the sensor noise off. The masks must be the
//! same pixel for pixel; the image may differ by one grey level where a flat surface is
//! interpolated, a surface is shaded from the pixel's centre ray, or an edge pixel's four
//! corner rays stand for its nine. Both views hold charts whose strokes are thinner than a
//! pixel. Then one tube in front of the camera: its masks, and the seeded noise.

use std::path::Path;

use cylrun::mission::{TargetSource, load_mission};
use cylrun::observe::Chart;
use cylrun::robot::{Intrinsics, Iso};
use cylrun::sim::{RenderScene, RenderTube, SimCamera};
use nalgebra::Vector3;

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

/// A tube 30 cm in front of the camera, facing it, tilted 20° about x.
fn one_tube() -> (RenderScene, Iso, Intrinsics) {
    let camera = Iso::identity();
    let tube = RenderTube {
        id: "t".to_owned(),
        base_from_tube: Iso::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, 0.3),
            nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 20f64.to_radians()),
        ),
        inner: 0.025,
        outer: 0.03,
        length: 0.055,
        chart: Chart::single(5.8e-3, 0.0),
        chart_axes: [Vector3::x(), Vector3::y()],
    };
    let s = RenderScene {
        tubes: vec![tube],
        boxes: Vec::new(),
        light: Vector3::new(0.0, -0.5, 0.0),
        headlight: 0.0,
        seed: 1,
        every_ray: false,
        conditions: Default::default(),
    };
    (s, camera, Intrinsics::default())
}

#[test]
fn the_opening_mask_is_the_projected_aperture_inside_the_body() {
    let (s, camera, k) = one_tube();
    let r = s.render(&camera, &k);
    let opening = r.opening[0].pixels().filter(|p| p.0[0] > 0).count();
    let body = r.body[0].pixels().filter(|p| p.0[0] > 0).count();
    // The aperture of 25 mm at 30 cm, foreshortened by cos 20°: π (615·0.025/0.3)² cos 20°.
    let expected =
        std::f64::consts::PI * (615.0 * 0.025 / 0.3f64).powi(2) * 20f64.to_radians().cos();
    assert!(
        (opening as f64 - expected).abs() / expected < 0.06,
        "{opening} vs {expected:.0}"
    );
    assert!(body > opening);
    for (b, o) in r.body[0].pixels().zip(r.opening[0].pixels()) {
        assert!(o.0[0] == 0 || b.0[0] > 0, "opening pixels are body pixels");
    }
    let t = &r.truth[0];
    assert!((t.opening_camera_m[2] - 0.3).abs() < 1e-12);
}

#[test]
fn noise_is_seeded() {
    let (mut s, camera, k) = one_tube();
    let a = s.render(&camera, &k).rgb;
    assert_eq!(a, s.render(&camera, &k).rgb);
    s.seed = 2;
    assert_ne!(a, s.render(&camera, &k).rgb, "another seed, other noise");
}

#[test]
fn the_rim_casts_its_shadow_inside_the_tube_and_nowhere_else() {
    let (mut s, camera, k) = one_tube();
    let frame = s.tubes[0].base_from_tube;
    let axis = frame.rotation * Vector3::z();
    let across = axis.cross(&Vector3::x()).normalize();
    // The room light 1 m away, 15° off the axis: the shadow covers L tan 15° = 15 mm of the
    // 50 mm bottom, and part of the inner wall.
    let off = 15f64.to_radians();
    s.light = frame.translation.vector - axis * off.cos() + across * off.sin();
    let plain = s.render(&camera, &k);
    s.conditions.rim_shadow = true;
    let shadowed = s.render(&camera, &k);
    assert_eq!(plain.opening, shadowed.opening, "the masks do not change");
    let (mut inside, mut darker, mut outside_changed) = (0usize, 0usize, 0usize);
    let pixels = plain.rgb.pixels().zip(shadowed.rgb.pixels());
    for ((p, q), o) in pixels.zip(plain.opening[0].pixels()) {
        if o.0[0] == 0 {
            outside_changed += usize::from(p != q);
            continue;
        }
        inside += 1;
        assert!(q.0[0] <= p.0[0], "a shadow never brightens");
        darker += usize::from(u16::from(q.0[0]) + 8 < u16::from(p.0[0]));
    }
    let share = darker as f64 / inside as f64;
    assert!((0.15..0.85).contains(&share), "{darker} of {inside} darker");
    assert!(
        outside_changed * 100 < inside,
        "{outside_changed} pixels outside changed"
    );
    // Vignetting darkens the corners and leaves the centre.
    s.conditions.vignetting = 0.5;
    let vignetted = s.render(&camera, &k).rgb;
    let grey = |im: &image::RgbImage, x: u32, y: u32| u16::from(im.get_pixel(x, y).0[0]);
    assert!(grey(&vignetted, 2, 2) < grey(&shadowed.rgb, 2, 2));
    assert!(grey(&vignetted, 320, 240).abs_diff(grey(&shadowed.rgb, 320, 240)) <= 1);
}
