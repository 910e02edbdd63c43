//! Benchmarks of the default 3D scenario (21 × 21 × 11 × 8 = 38,808 states × 45 actions): building the
//! transitions, one value-iteration sweep, and the whole build + solve.

use criterion::{criterion_group, criterion_main, Criterion};
use planner_host::grid::Geometry;
use planner_host::mdp::Mdp;
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Convergence, Mode, Objective, Scenario};
use planner_host::solve::value_iteration;
use planner_host::wind::WindModel;

fn default_3d(c: &mut Criterion) {
    let scenario = Scenario::default_scenario();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let wind = WindModel::build(&scenario, &geometry).expect("default wind");
    let mut group = c.benchmark_group("default_3d");
    group.sample_size(10);
    group.bench_function("transitions", |b| {
        b.iter(|| Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None));
    });
    let mdp = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
    let one = Convergence { max_sweeps: 1, ..scenario.solver.paper.clone() };
    group.bench_function("one_sweep", |b| b.iter(|| value_iteration(&mdp, &one, None)));
    group.bench_function("build_and_solve", |b| {
        b.iter(|| Plan::run(&scenario, Mode::ThreeD, Objective::Paper, Progress::Hidden).expect("plan"));
    });
    group.finish();
}

criterion_group!(benches, default_3d);
criterion_main!(benches);
