//! `planner-host plan`: builds and solves the MDP, then prints the most likely path from every start point.

use super::common::PlanArgs;
use planner_host::analysis::paths::{most_likely_path, LikelyPath, PathEnd};
use planner_host::pipeline::{Plan, Progress};
use serde::Serialize;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    plan: PlanArgs,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    time: super::common::TimeArgs,
}

#[derive(Serialize)]
struct StartReport {
    name: String,
    cells: Vec<[u16; 2]>,
    layers: Vec<u16>,
    hop_h: Vec<f64>,
    hours: f64,
    altitude_changes: usize,
    end: PathEnd,
}

impl StartReport {
    fn new(name: &str, path: &LikelyPath) -> StartReport {
        StartReport {
            name: name.to_string(),
            cells: path.nodes.iter().map(|n| n.cell).collect(),
            layers: path.nodes.iter().map(|n| n.layer).collect(),
            hop_h: path.nodes.iter().map(|n| n.hop_h).collect(),
            hours: path.hours,
            altitude_changes: path.altitude_changes(),
            end: path.end,
        }
    }
}

/// Plans and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let (mut scenario, mode, objective) = args.plan.resolve()?;
    args.time.apply(&mut scenario)?;
    if scenario.time.is_some() {
        drop(out);
        return super::plan_timed::run(&scenario, mode, objective, args.json);
    }
    let plan = Plan::run(&scenario, mode, objective, Progress::Terminal)?;
    let rule = scenario.solver.convergence(objective);
    let layer = plan.geometry.station_layer;
    let starts: Vec<StartReport> = scenario
        .starts
        .iter()
        .map(|s| StartReport::new(&s.name, &most_likely_path(&plan.mdp, &plan.solution, s.cell, layer)))
        .collect();
    let sol = &plan.solution;
    if args.json {
        let json = serde_json::json!({
            "mode": mode,
            "objective": objective,
            "umax_mps": scenario.platform.umax_mps,
            "time_aware": false,
            "states": plan.mdp.states(),
            "actions": planner_host::mdp::actions::ACTIONS,
            "sweeps": sol.sweeps,
            "evaluation_sweeps": sol.evaluation_sweeps,
            "seconds_per_sweep": sol.bellman_seconds / f64::from(sol.sweeps.max(1)),
            "seconds_per_evaluation_sweep": sol.evaluation_seconds / f64::from(sol.evaluation_sweeps.max(1)),
            "residual": sol.residual,
            "epsilon": rule.epsilon,
            "max_sweeps": rule.max_sweeps,
            "converged": sol.converged,
            "seconds": plan.seconds,
            "starts": starts,
        });
        out.json(&json)?;
        return Ok(());
    }
    let g = &plan.geometry;
    writeln!(
        out,
        "mode {:?}, objective {:?}, u_max {} m/s: {} states ({}×{} cells × {} layers × 9 observations: 8 wind sectors and calm), 45 actions",
        mode,
        objective,
        scenario.platform.umax_mps,
        plan.mdp.states(),
        g.grid.nx,
        g.grid.ny,
        g.layers()
    )?;
    let verdict = if sol.converged {
        format!("converged (residual < ε = {})", rule.epsilon)
    } else {
        format!("NOT CONVERGED: sweep cap {} reached with residual ≥ ε = {}", rule.max_sweeps, rule.epsilon)
    };
    let evaluations = if sol.evaluation_sweeps > 0 {
        format!(" (+ {} policy-evaluation sweeps)", sol.evaluation_sweeps)
    } else {
        String::new()
    };
    writeln!(
        out,
        "value iteration: {} sweeps{evaluations}, final residual {:.3e}, {verdict}",
        sol.sweeps, sol.residual
    )?;
    writeln!(
        out,
        "wall time: wind {:.3} s, transitions {:.3} s, solve {:.3} s",
        plan.seconds.wind, plan.seconds.transitions, plan.seconds.solve
    )?;
    writeln!(out, "most likely paths (cell ix,iy / layer; layer {} is the station altitude):", layer)?;
    for s in &starts {
        let end = match s.end {
            PathEnd::Goal => "reaches the goal".to_string(),
            PathEnd::OffGrid => "leaves the grid".to_string(),
            PathEnd::Loop => "loops without reaching the goal".to_string(),
        };
        writeln!(
            out,
            "  {}: {end} in {:.2} h, {} hops, {} altitude changes",
            s.name,
            s.hours,
            s.cells.len() - 1,
            s.altitude_changes
        )?;
        let nodes: Vec<String> = s
            .cells
            .iter()
            .zip(&s.layers)
            .zip(&s.hop_h)
            .map(|((c, l), h)| {
                if *h > 0.0 {
                    format!("({},{})/{} {:.2}h", c[0], c[1], l, h)
                } else {
                    format!("({},{})/{}", c[0], c[1], l)
                }
            })
            .collect();
        writeln!(out, "    {}", nodes.join(" → "))?;
    }
    Ok(())
}
