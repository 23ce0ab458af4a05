//! Renderer benchmarks: one capture of the simulated camera (640 × 480, 3 × 3 rays per pixel,
//! exposed) at the survey posture of the ASTM mission (five pipes, the rail, the table) and at
//! a view close to one pipe.
//!
//! `cargo bench --bench render`; the README lists the numbers measured on the CI machine.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use cylrun::mission::{TargetSource, load_mission};
use cylrun::sim::SimCamera;

fn captures(c: &mut Criterion) {
    let mission = match load_mission(Path::new("specs/astm_bottom.yaml")) {
        Ok(m) => m,
        Err(e) => panic!("spec: {e:?}"),
    };
    let mut camera = SimCamera::for_mission(&mission);
    let survey = match &mission.targets[0].source {
        TargetSource::Capture { q, .. } => q.clone(),
        _ => panic!("the ASTM mission captures"),
    };
    let close = [0.0, 0.8, -1.0, 0.0, 0.7, 0.0];
    let mut group = c.benchmark_group("render");
    group.sample_size(20);
    group.bench_function("capture_survey", |b| {
        b.iter(|| black_box(camera.capture(black_box(&survey))));
    });
    group.bench_function("capture_close", |b| {
        b.iter(|| black_box(camera.capture(black_box(&close))));
    });
    group.finish();
}

criterion_group!(benches, captures);
criterion_main!(benches);
