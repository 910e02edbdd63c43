//! `planner-host evaluate`: closed-loop Monte Carlo evaluation of the methods (paper Table 5).

use super::common::ScenarioArg;
use planner_host::analysis::evaluate::{add_model_predictions, evaluate, markdown};
use planner_host::analysis::methods::{Method, Setup};
use planner_host::analysis::simulate::{SimMode, SimSettings, DEFAULT_DT_S};
use planner_host::scenario::{Objective, Setting};
use std::time::Instant;

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Flights per start point and method (default: the scenario's evaluation.trials).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    trials: Option<u32>,
    /// Mission limit, hours (default: the scenario's evaluation.mission_limit_h).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    max_hours: Option<f64>,
    /// Simulator: grid (cell-centre hops, the paper's) or continuous (metres, fixed time step).
    #[arg(long, value_enum, default_value = "grid")]
    sim: SimMode,
    /// Continuous simulator: integration step, seconds.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_DT_S, allow_hyphen_values = true)]
    dt: f64,
    /// Methods to compare (comma-separated; default 3d-mdp,3d-mdp-time,2d-mdp,greedy). Not with a
    /// [time] scenario, which compares the static, time-aware and re-planned policies.
    #[arg(long, value_enum, value_delimiter = ',')]
    methods: Option<Vec<Method>>,
    /// [time] scenario: re-plan every H hours of mission time on the newest forecast available then,
    /// each table uplinked through the firmware's slots (one equal to the table the firmware flies is
    /// not sent). With --fly-in: the forecast's plan at launch, then at each re-plan the truth's
    /// newest valid time (the soundings launched by then).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    replan_every: Option<f64>,
    /// [time] scenario (or --fly-in): the objective every policy is planned for, paper (Eq. 16–22) or
    /// time (expected hours, the cost the evaluation measures). Default: the world's solver.objective.
    /// Not for the methods of Table 5, which fix their own.
    #[arg(long, value_enum)]
    objective: Option<Objective>,
    /// Fly the --scenario's stationary plan (the forecast) in the wind of this [time] scenario (the
    /// truth: same grid and goal), beside the truth's own static, time-aware and re-planned policies.
    #[arg(long, value_name = "FILE")]
    fly_in: Option<std::path::PathBuf>,
    /// The world's [time] keys (the --fly-in truth's, else --scenario's).
    #[command(flatten)]
    time: super::common::TimeArgs,
    /// Seed of the wind draws (default: the scenario's solver.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// One JSON object instead of the Markdown table.
    #[arg(long)]
    json: bool,
}

/// Evaluates and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let mut scenario = args.scenario.load()?;
    if let Some(h) = args.max_hours {
        scenario.set_by_flag("--max-hours", Setting::MissionLimitH(h))?;
    }
    if let Some(n) = args.trials {
        scenario.set_by_flag("--trials", Setting::Trials(n))?;
    }
    let trials = scenario.evaluation.trials;
    let mut settings = SimSettings::from_scenario(&scenario, args.sim);
    if !(args.dt.is_finite() && args.dt > 0.0) {
        return Err(format!("--dt: must be a finite number > 0 (got {})", args.dt).into());
    }
    settings.dt_s = args.dt;
    if let Some(seed) = args.seed {
        scenario.solver.seed = seed;
    }
    if let Some(h) = args.replan_every {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("--replan-every: must be a finite number of hours > 0 (got {h})").into());
        }
    }
    let truth = match &args.fly_in {
        Some(path) => {
            let mut t = planner_host::scenario::Scenario::from_file(path).map_err(|e| format!("--fly-in: {e}"))?;
            if t.time.is_none() {
                return Err(format!("--fly-in: {}: the truth scenario needs a [time] section", path.display()).into());
            }
            if let Some(n) = args.trials {
                t.set_by_flag("--trials", Setting::Trials(n))?;
            }
            if let Some(h) = args.max_hours {
                t.set_by_flag("--max-hours", Setting::MissionLimitH(h))?;
            }
            args.time.apply(&mut t)?;
            t.solver.seed = scenario.solver.seed;
            Some(t)
        }
        None => {
            args.time.apply(&mut scenario)?;
            None
        }
    };
    if scenario.time.is_some() || truth.is_some() {
        if args.methods.is_some() {
            return Err(
                "--methods: a [time] scenario (or --fly-in) compares the static, time-aware and re-planned policies, \
                 not methods"
                    .into(),
            );
        }
        let forecast = truth.as_ref().map(|_| &scenario);
        let world = truth.as_ref().unwrap_or(&scenario);
        let mut settings = SimSettings::from_scenario(world, args.sim);
        settings.dt_s = args.dt;
        let objective = args.objective.unwrap_or(world.solver.objective);
        return super::evaluate_timed::run(
            world,
            forecast,
            objective,
            &settings,
            args.replan_every,
            args.json,
            &mut out,
        );
    }
    if args.replan_every.is_some() {
        return Err("--replan-every: applies to a scenario with a [time] section".into());
    }
    if args.objective.is_some() {
        return Err(
            "--objective: applies to a scenario with a [time] section or --fly-in (the methods fix their own)".into()
        );
    }
    let mut methods: Vec<Method> = Vec::new();
    let asked = args.methods.unwrap_or_else(|| vec![Method::Mdp3d, Method::Mdp3dTime, Method::Mdp2d, Method::Greedy]);
    for m in &asked {
        if !methods.contains(m) {
            methods.push(*m);
        }
    }
    let t0 = Instant::now();
    let setup = Setup::new(&scenario, &methods)?;
    let t1 = Instant::now();
    let mut rows = evaluate(&setup, trials, &settings)?;
    let t2 = Instant::now();
    add_model_predictions(&setup, settings.mission_limit_h, &mut rows);
    let t3 = Instant::now();
    if args.json {
        let json = serde_json::json!({
            "sim": settings.mode,
            "trials": trials,
            "mission_limit_h": settings.mission_limit_h,
            "decision_period_s": settings.decision_period_s,
            "dt_s": settings.dt_s,
            "seed": scenario.solver.seed,
            "umax_mps": scenario.platform.umax_mps,
            "seconds": {
                "plans": (t1 - t0).as_secs_f64(),
                "flights": (t2 - t1).as_secs_f64(),
                "model": (t3 - t2).as_secs_f64(),
            },
            "rows": rows,
        });
        out.json(&json)?;
        return Ok(());
    }
    let sim = match settings.mode {
        SimMode::Grid => "grid simulator (cell-centre hops)".to_string(),
        SimMode::Continuous => format!(
            "continuous simulator (step {} s, a decision every {} s)",
            settings.dt_s, settings.decision_period_s
        ),
    };
    writeln!(
        out,
        "{trials} flights per start point and method, {sim}, mission limit {} h, u_max {} m/s, seed {}",
        settings.mission_limit_h, scenario.platform.umax_mps, scenario.solver.seed
    )?;
    writeln!(out)?;
    write!(out, "{}", markdown(&rows))?;
    writeln!(out)?;
    writeln!(
        out,
        "AFT and σ over the successful flights; SR = share reaching the goal within the limit; mean cost = hours \
         + 200 per failure (the time objective). Model AFT and SR: what the method's own MDP predicts for the \
         same start and limit (exact arrival-time DP of its policy). Wall time: plans {:.2} s, flights {:.2} s, \
         model {:.2} s.",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        (t3 - t2).as_secs_f64()
    )?;
    Ok(())
}
