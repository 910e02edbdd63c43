//! Benchmarks of the time-aware plan (docs/architecture.md §12) on the default scenario with the default
//! `[time]` section: 24 bins of 1 h, 24 × 43,659 ≈ 1.05 M states × 45 actions, built and solved by
//! backward induction (objective time). The default soundings are one undated time, so the 24 bins
//! share one MDP: `quadrature` builds it with the quadrature lattice, `monte_carlo` with N = 1000 draws.
//! Targets: ≤ 3 s and ≤ 15 s, ≤ 1 GB peak (README, "Planning in time").

use criterion::{criterion_group, criterion_main, Criterion};
use planner_host::pipeline::Progress;
use planner_host::scenario::{Mode, Objective, Scenario, TimeSpec, TransitionMethod};
use planner_host::timed_plan::TimedPlan;

fn scenario(transitions: TransitionMethod) -> Scenario {
    let mut s = Scenario::default_scenario();
    s.solver.transitions = transitions;
    s.time = Some(TimeSpec { epoch: Some("1999-05-04T00:00:00Z".into()), ..TimeSpec::default() });
    s.validate().expect("valid");
    s
}

fn time_default(c: &mut Criterion) {
    let mut group = c.benchmark_group("time_default_24_bins");
    group.sample_size(10);
    for (name, method) in [("quadrature", TransitionMethod::Quadrature), ("monte_carlo", TransitionMethod::MonteCarlo)]
    {
        let s = scenario(method);
        group.bench_function(name, |b| {
            b.iter(|| TimedPlan::run(&s, Mode::ThreeD, Objective::Time, Progress::Hidden).expect("plan"));
        });
    }
    group.finish();
}

criterion_group!(benches, time_default);
criterion_main!(benches);
