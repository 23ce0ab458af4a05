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
use cylrun::refine::refine;
use cylrun::robot::{FkCache, Iso, fk_frames, jacobian};
use cylrun::search::{SearchOutcome, search};
use nalgebra::Vector6;

/// The ASTM mission's third pipe (facing the robot) from the survey posture.
fn setup() -> (Mission, Graph, Vec<f64>) {
    let mission = match load_mission(Path::new("specs/astm_bottom_given.yaml")) {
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

/// Pose IK on 1000 random reachable link6 poses (TRAC-IK's protocol: 5 ms, 1e-5), from the
/// `observe` posture; printed, since a solve rate is not a time.
fn ik_calibration(chain: &cylrun::robot::Chain) {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
    let settings = cylrun::ik::IkSettings::default();
    let seed = [0.0, 1.2, -1.0, 0.0, 0.55, 0.0];
    let mut times = Vec::new();
    let mut solved = 0;
    for _ in 0..1000 {
        let q: Vec<f64> = chain
            .joints
            .iter()
            .map(|j| rng.random_range(j.lower..=j.upper))
            .collect();
        let goal = cylrun::robot::fk_tip(chain, &q);
        let started = std::time::Instant::now();
        let r = cylrun::ik::solve_pose(chain, &Iso::identity(), &goal, &seed, &settings, &mut rng);
        times.push(started.elapsed().as_secs_f64() * 1e3);
        solved += usize::from(r.converged);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "ik: solved {solved}/1000 random reachable link6 poses, mean {:.3} ms, median {:.3} ms",
        times.iter().sum::<f64>() / 1000.0,
        times[500]
    );
}

fn benches(c: &mut Criterion) {
    let (mission, graph, center) = setup();
    let chain = &mission.robot.chain;
    ik_calibration(chain);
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

    let settings = mission.search.clone();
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
    let refine_settings = mission.refine.clone();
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
