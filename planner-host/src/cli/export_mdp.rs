//! `planner-host export-mdp`: the MDP and our solution as a numpy `.npz` (format in `export::npz`).

use super::common::PlanArgs;
use planner_host::atomic::{check_target, write_atomically};
use planner_host::memory::Work;
use planner_host::pipeline::{Plan, Progress};
use std::path::PathBuf;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    plan: PlanArgs,
    /// Output file (.npz).
    #[arg(short = 'o', long = "output", value_name = "FILE.npz")]
    output: PathBuf,
}

/// Builds, solves and writes the `.npz` atomically.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    if args.plan.evaluation_sweeps.is_some_and(|m| m > 0) {
        return Err("--evaluation-sweeps: export-mdp solves by plain value iteration, the semantics the .npz \
                    documents (a scenario's solver.evaluation_sweeps is set to 0 here)"
            .into());
    }
    let (mut scenario, mode, objective) = args.plan.resolve()?;
    // The exported solution follows the documented semantics: plain synchronous value iteration.
    scenario.solver.evaluation_sweeps = 0;
    // A bad output path is refused before the plan is solved.
    check_target(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let plan = Plan::run_for(Work::ExportMdp, &scenario, mode, objective, Progress::Terminal)?;
    let rule = scenario.solver.convergence(objective);
    write_atomically(&args.output, |out| planner_host::export::npz::write(out, &plan.mdp, rule, &plan.solution))
        .map_err(|e| format!("{}: {e}", args.output.display()))?;
    writeln!(
        out,
        "{}: {} states + 1 failure state, 45 actions, 64 slots; {} sweeps, converged: {}",
        args.output.display(),
        plan.mdp.states(),
        plan.solution.sweeps,
        plan.solution.converged
    )?;
    Ok(())
}
