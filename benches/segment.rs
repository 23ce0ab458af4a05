//! Segmenter benchmark: the shipped models (`models/segmenter.json`) through both stages on
//! 640 × 480 images of the simulated camera — the ASTM mission's survey (five pipes) and a
//! view close to one pipe.
//!
//! `cargo bench --bench segment`; the README lists the numbers measured on the CI machine.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use cylrun::mission::{TargetSource, load_mission};
use cylrun::segment::Segmenter;
use cylrun::sim::SimCamera;

fn segment(c: &mut Criterion) {
    let mission = match load_mission(Path::new("specs/astm_bottom.yaml")) {
        Ok(m) => m,
        Err(e) => panic!("spec: {e:?}"),
    };
    let segmenter = match Segmenter::open(Path::new("models/segmenter.json")) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let mut camera = SimCamera::for_mission(&mission);
    let survey = match &mission.targets[0].source {
        TargetSource::Capture { q, .. } => q.clone(),
        _ => panic!("the ASTM mission captures"),
    };
    let close = [0.0, 0.8, -1.0, 0.0, 0.7, 0.0];
    let mut group = c.benchmark_group("segment");
    group.sample_size(20);
    for (name, q) in [("survey", &survey[..]), ("close", &close[..])] {
        let image = camera.capture(q).rgb;
        group.bench_function(name, |b| {
            b.iter(|| black_box(segmenter.segment(black_box(&image))));
        });
    }
    group.finish();
}

criterion_group!(benches, segment);
criterion_main!(benches);
