//! Wall time of the policy-evaluation sweeps of modified policy iteration on the default 3D MDP, for the
//! README's Speed and "Third session" in docs/speed.md: the policy's rows made fresh and made again for the same policy,
//! the cell values of a solution, one evaluation sweep (100 in a row, three rounds), and whole solves
//! with 0 … 8 evaluation sweeps after each Bellman sweep (three each, in one process). A benchmark, not
//! a test: the numbers move with the machine's load.
//!
//! `cargo run --release -p planner-host --example evaluation_timing`

use planner_host::grid::Geometry;
use planner_host::mdp::{Mdp, PolicyRows};
use planner_host::scenario::{Mode, Objective, Scenario};
use planner_host::solve::modified_policy_iteration;
use planner_host::wind::WindModel;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::default_scenario();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let wind = WindModel::build(&scenario, &geometry)?;
    let mdp = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
    let rule = scenario.solver.convergence(Objective::Paper).clone();
    let gamma = rule.gamma;
    let solution = modified_policy_iteration(&mdp, &rule, 0, None);
    let mut rows = PolicyRows::default();
    for what in ["fresh", "same policy"] {
        let t = Instant::now();
        mdp.policy_rows(&solution.policy, &mut rows);
        println!("policy rows, {what}: {:.3} ms", t.elapsed().as_secs_f64() * 1e3);
    }
    let t = Instant::now();
    let w = mdp.evaluation_w(&solution.value);
    println!("cell values for evaluation: {:.3} ms", t.elapsed().as_secs_f64() * 1e3);
    let (mut next, mut w_next) = (solution.value.clone(), mdp.evaluation_w(&solution.value));
    for round in 1..=3 {
        let t = Instant::now();
        for _ in 0..100 {
            mdp.evaluate(&rows, &w, gamma, &mut next, &mut w_next);
        }
        println!("evaluation sweep, round {round}: {:.3} ms each", t.elapsed().as_secs_f64() * 1e3 / 100.0);
    }
    for m in [0u32, 1, 2, 3, 4, 5, 6, 8] {
        let solves: Vec<String> = (0..3)
            .map(|_| {
                let t = Instant::now();
                let s = modified_policy_iteration(&mdp, &rule, m, None);
                format!(
                    "{:.1} ms ({} Bellman, {} evaluation)",
                    t.elapsed().as_secs_f64() * 1e3,
                    s.sweeps,
                    s.evaluation_sweeps
                )
            })
            .collect();
        println!("evaluation sweeps {m}: {}", solves.join("; "));
    }
    Ok(())
}
