//! Benchmark of the closed-loop evaluation on the default scenario: 5 start points × 4 methods × 100
//! trials, in each simulator (the plans are solved and compiled once, outside the timing). The
//! budget is 10 s per run in a release build.

use criterion::{criterion_group, criterion_main, Criterion};
use planner_host::analysis::evaluate::evaluate;
use planner_host::analysis::methods::{Method, Setup};
use planner_host::analysis::simulate::{SimMode, SimSettings};
use planner_host::scenario::Scenario;

fn default_evaluation(c: &mut Criterion) {
    let scenario = Scenario::default_scenario();
    let setup = Setup::new(&scenario, &Method::ALL).expect("default plans");
    let trials = scenario.evaluation.trials;
    let mut group = c.benchmark_group("evaluate_default_5x4x100");
    group.sample_size(10);
    for sim in [SimMode::Grid, SimMode::Continuous] {
        let settings = SimSettings::from_scenario(&scenario, sim);
        group.bench_function(sim.name(), |b| b.iter(|| evaluate(&setup, trials, &settings).expect("evaluate")));
    }
    group.bench_function("plans_and_tables", |b| b.iter(|| Setup::new(&scenario, &Method::ALL).expect("plans")));
    group.finish();
}

criterion_group!(benches, default_evaluation);
criterion_main!(benches);
