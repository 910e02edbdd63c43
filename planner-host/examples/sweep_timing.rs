//! Wall time of the Bellman sweep as the solver meets it, for "What the kernel was waiting for" in
//! docs/speed.md: per state on the default 2D MDP (its rows fit the caches) and on the 3D one, on the
//! threads rayon has (run under `taskset -c 0` for one core); and the time of each of the 23 sweeps of a
//! solve from `V₀ = 0`, in two rounds of one process — the first on freshly allocated buffers, as in
//! `planner-host plan`, the second on reused ones. A benchmark, not a test: the numbers move with the
//! machine's load.
//!
//! `cargo run --release -p planner-host --example sweep_timing [-- SWEEPS]` (SWEEPS: how many steady
//! sweeps to time per MDP, default 1000).

use planner_host::grid::Geometry;
use planner_host::mdp::Mdp;
use planner_host::scenario::{Mode, Objective, Scenario};
use planner_host::solve::Backup;
use planner_host::wind::WindModel;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sweeps: u32 = std::env::args().nth(1).map_or(Ok(1000), |n| n.parse())?;
    if sweeps == 0 {
        return Err("SWEEPS: at least 1".into());
    }
    let scenario = Scenario::default_scenario();
    let gamma = scenario.solver.paper.gamma;
    let threads = rayon::current_num_threads();
    for mode in [Mode::TwoD, Mode::ThreeD] {
        let geometry = Geometry::new(&scenario, mode);
        let wind = WindModel::build(&scenario, &geometry)?;
        let mdp = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
        let states = mdp.states();
        if mode == Mode::ThreeD {
            // Before the steady sweeps below allocate anything: the first round's buffers are fresh.
            for round in 1..=2 {
                let t0 = Instant::now();
                let mut backup = Backup::new(&mdp);
                // Allocated as `solve::modified_policy_iteration` does: the values written at once.
                let (mut value, mut next) = (Vec::with_capacity(states), Vec::with_capacity(states));
                value.resize(states, 0.0);
                next.resize(states, 0.0);
                let mut policy = vec![None; states];
                let each_ms: Vec<String> = (0..23)
                    .map(|_| {
                        let t = Instant::now();
                        backup.sweep(gamma, &value, &mut next, &mut policy);
                        std::mem::swap(&mut value, &mut next);
                        format!("{:.2}", t.elapsed().as_secs_f64() * 1e3)
                    })
                    .collect();
                let total_ms = t0.elapsed().as_secs_f64() * 1e3;
                println!("3D solve, round {round}: {total_ms:.2} ms in all; sweeps (ms): {}", each_ms.join(" "));
            }
        }
        let mut backup = Backup::new(&mdp);
        let (mut value, mut next, mut policy) = (vec![0.0; states], vec![0.0; states], vec![None; states]);
        // Values 30 sweeps in, as the bench: every future has its real operands.
        for _ in 0..30 {
            backup.sweep(gamma, &value, &mut next, &mut policy);
            std::mem::swap(&mut value, &mut next);
        }
        let t = Instant::now();
        for _ in 0..sweeps {
            backup.sweep(gamma, &value, &mut next, &mut policy);
        }
        let sweep_s = t.elapsed().as_secs_f64() / f64::from(sweeps);
        println!(
            "{mode:?}: {states} states, {threads} thread(s): {:.3} ms a sweep, {:.1} ns a state per thread",
            sweep_s * 1e3,
            sweep_s * 1e9 * threads as f64 / states as f64
        );
    }
    Ok(())
}
