//! How far the quadrature transitions are from the paper's Monte Carlo (N from the scenario, 1000 by
//! default) on the default 3D scenario: the largest and the mean absolute difference of `P(d | s, h)`
//! over every allowed (state, horizontal action) and movement sector. Quoted in the README (speed section).
//!
//! `cargo run --release -p planner-host --example transition_diff [-- SCENARIO.toml]`

use planner_host::grid::Geometry;
use planner_host::mdp::actions::{action, HORIZONTAL, LEVEL};
use planner_host::mdp::Mdp;
use planner_host::scenario::{Mode, Objective, Scenario, TransitionMethod};
use planner_host::wind::WindModel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = match std::env::args().nth(1) {
        Some(path) => Scenario::from_file(std::path::Path::new(&path))?,
        None => Scenario::default_scenario(),
    };
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let wind = WindModel::build(&scenario, &geometry)?;
    scenario.solver.transitions = TransitionMethod::MonteCarlo;
    let mc = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
    scenario.solver.transitions = TransitionMethod::Quadrature;
    let quad = Mdp::build(&scenario, &geometry, &wind, Objective::Paper, None);
    let (mut worst, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    let mut worst_hop = 0.0f64;
    for s in 0..mc.states() {
        for h in 0..HORIZONTAL {
            let level = action(h, LEVEL);
            let (Some(step_mc), Some(step_quad)) = (mc.step(s, level), quad.step(s, level)) else {
                continue;
            };
            let (a, b) = (step_mc.prob, step_quad.prob);
            for d in 0..8 {
                let diff = (f64::from(a[d]) - f64::from(b[d])).abs();
                if diff > worst && std::env::var("DIFF_DEBUG").is_ok() {
                    let (cell, o) = mc.geometry().state_parts(s);
                    let w = &wind.cells[cell];
                    eprintln!(
                        "s {s} o {o} h {h}: speed {:.3} toward {:.1}° mass {:.2e}: mc {a:?} quad {b:?}",
                        w.speed_mps,
                        w.toward_rad.to_degrees(),
                        mc.observation_mass(cell)[o]
                    );
                }
                worst = worst.max(diff);
                sum += diff;
                n += 1;
            }
            let (ha, hb) = (f64::from(step_mc.hop_h), f64::from(step_quad.hop_h));
            worst_hop = worst_hop.max((ha - hb).abs() / ha);
        }
    }
    println!(
        "quadrature ({} lattice points) vs Monte Carlo (N = {}): max |ΔP| = {worst:.4}, mean |ΔP| = {:.5} over {n} probabilities; max relative Δδt̂ = {worst_hop:.4}",
        scenario.solver.quadrature_points,
        scenario.solver.samples,
        sum / n as f64
    );
    Ok(())
}
