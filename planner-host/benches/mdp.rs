//! Benchmarks of the default 3D scenario (21 × 21 × 11 × 9 = 43,659 states × 45 actions): building the
//! transitions, value iteration capped at one sweep (`first_sweep`: the sweep from `V₀ = 0`, which the
//! AVX-512 kernel does on the rewards alone; on a CPU without AVX-512 it includes making the compact
//! sweep's copy of the rows; `benches/sweep.rs` times a sweep on real values), and the whole build +
//! solve; and the sector count of the
//! transition build's hot loop in each vector variant (`movement/baseline`, `movement/avx2`,
//! `movement/avx512`), so that a variant that stops vectorising shows here although it gives the same
//! numbers (a variant the CPU lacks is reported as skipped).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use planner_host::grid::Geometry;
use planner_host::mdp::actions::{horizontal_allowed, thrust_mps, HORIZONTAL};
use planner_host::mdp::sampling::{stream, Draws};
use planner_host::mdp::simd::Simd;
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
    group.bench_function("first_sweep", |b| b.iter(|| value_iteration(&mdp, &one, None)));
    group.bench_function("build_and_solve", |b| {
        b.iter(|| Plan::run(&scenario, Mode::ThreeD, Objective::Paper, Progress::Hidden).expect("plan"));
    });
    group.finish();
}

/// The 8 states of one default-scenario cell (the start point SP1's, at the station layer), N draws each,
/// counted under each of the 9 horizontal actions: 72 × 1000 sector classifications per iteration, the
/// work of one cell of the transition build.
fn movement(c: &mut Criterion) {
    let scenario = Scenario::default_scenario();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let wind = WindModel::build(&scenario, &geometry).expect("default wind");
    let start = &scenario.starts[0];
    let cell = geometry.cell(geometry.column(start.cell[0], start.cell[1]), geometry.layers() / 2);
    let n = scenario.solver.samples as usize;
    let calm = scenario.platform.calm_wind_mps;
    let draws: Vec<Draws> = (0..policy_runtime::OBSERVATIONS as usize)
        .map(|k| Draws::new(&wind.cells[cell], k, calm, n, &mut stream(scenario.solver.seed, cell, k)))
        .collect();
    let platform = &scenario.platform;
    let thrusts: Vec<_> =
        (0..HORIZONTAL).filter(|&h| horizontal_allowed(platform, h)).map(|h| thrust_mps(platform, h)).collect();
    let mut group = c.benchmark_group("movement");
    group.throughput(Throughput::Elements((draws.len() * thrusts.len() * n) as u64));
    for (level, name) in Simd::ALL.into_iter().zip(["baseline", "avx2", "avx512"]) {
        if !level.available() {
            eprintln!("movement/{name}: skipped: CPU lacks {level:?}");
            continue;
        }
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut total = 0.0;
                for d in &draws {
                    for &u in &thrusts {
                        total += d.movement_at(level, u).expect("available")[0];
                    }
                }
                total
            })
        });
    }
    group.finish();
}

criterion_group!(benches, default_3d, movement);
criterion_main!(benches);
