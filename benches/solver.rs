//! Solver benchmarks: FK + Jacobian per call, one graph evaluation, the full 48-seed search on
//! a representative target, refinement of one candidate.
//!
//! `cargo bench --bench solver`; the README lists the numbers measured on the CI machine.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use cylrun::graph::{Graph, Objective};
use cylrun::mission::{Mission, load_mission};
use cylrun::pipeline::solve_target;
use cylrun::refine::{RefineSettings, refine};
use cylrun::robot::{FkCache, Iso, fk_frames, jacobian};
use cylrun::search::{SearchOutcome, SearchSettings, search};
use nalgebra::Vector6;

/// The ASTM mission's third pipe (facing the robot) from the survey posture.
fn setup() -> (Mission, Graph, Vec<f64>) {
    let mission = match load_mission(Path::new("specs/astm_bottom.yaml")) {
        Ok(m) => m,
        Err(e) => panic!("spec: {e:?}"),
    };
    let task = &mission.targets[2];
    let center = mission
        .survey
        .clone()
        .unwrap_or_else(|| mission.start.clone());
    let target = task.known_target().expect("pose target");
    let graph = Graph::for_task(&mission, task, target, &center, None);
    (mission, graph, center)
}

fn benches(c: &mut Criterion) {
    let (mission, graph, center) = setup();
    let chain = &mission.robot.chain;
    let q = center.clone();

    let mut frames = vec![Iso::identity(); chain.dof() + 1];
    let mut columns = vec![Vector6::zeros(); chain.dof()];
    c.bench_function("fk_and_jacobian", |b| {
        b.iter(|| {
            fk_frames(chain, black_box(&q), &mut frames);
            let camera = graph.camera(&frames);
            jacobian(chain, &frames, &camera.translation.vector, &mut columns);
            black_box(&columns);
        })
    });

    let fk = FkCache::new(chain, &q);
    c.bench_function("graph_evaluate", |b| {
        b.iter(|| black_box(graph.evaluate_against(black_box(fk.q()), fk.frames(), None)))
    });

    let settings = SearchSettings::from(&mission.solver);
    c.bench_function("search_48_seeds", |b| {
        b.iter(|| {
            black_box(search(
                &graph,
                chain,
                black_box(std::slice::from_ref(&center)),
                &settings,
            ))
        })
    });

    let result = search(&graph, chain, std::slice::from_ref(&center), &settings);
    let SearchOutcome::Feasible(candidates) = result.outcome else {
        panic!("the benchmark target is feasible");
    };
    let refine_settings = RefineSettings::from(&mission.solver.refine);
    c.bench_function("refine_one_candidate", |b| {
        b.iter(|| black_box(refine(&graph, chain, &candidates[0], &refine_settings)))
    });

    // The whole viewpoint stage of one target at paper settings: search + refinement.
    let task = &mission.targets[2];
    c.bench_function("solve_target_search_and_refine", |b| {
        b.iter(|| {
            let target = task.known_target().expect("pose target");
            black_box(solve_target(
                &mission,
                task,
                target,
                black_box(&center),
                None,
            ))
        })
    });
}

criterion_group! {
    name = solver;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(solver);
