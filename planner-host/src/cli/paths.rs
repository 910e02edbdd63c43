//! `planner-host paths`: optimal paths from every start point in 2D at several u_max and in 3D, and the
//! launch-point ranking (paper Tables 3–4).

use super::common::{MapArgs, ScenarioArg};
use planner_host::analysis::launch::{path_rows, ranking, PathRow};
use planner_host::analysis::paths::PathEnd;
use planner_host::export::map::Map;
use planner_host::memory::Work;
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Objective};

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Thrust levels of the 2D plans, m/s (the 3D plan uses the scenario's platform.umax_mps).
    #[arg(long, value_name = "MPS,...", value_delimiter = ',', default_value = "0,2,5", allow_hyphen_values = true)]
    umax_2d: Vec<f64>,
    /// Reward: paper or time. Default: the scenario's solver.objective.
    #[arg(long, value_enum)]
    objective: Option<Objective>,
    /// Also print each path's nodes.
    #[arg(long)]
    nodes: bool,
    #[command(flatten)]
    map: MapArgs,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Plans and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let base = args.scenario.load()?;
    args.map.check()?;
    let objective = args.objective.unwrap_or(base.solver.objective);
    let deadline_h = base.evaluation.reach_deadline_h;
    let limit_h = base.evaluation.mission_limit_h;
    let mut configs: Vec<(Mode, f64)> = args.umax_2d.iter().map(|&u| (Mode::TwoD, u)).collect();
    configs.push((Mode::ThreeD, base.platform.umax_mps));
    let mut rows: Vec<PathRow> = Vec::new();
    let mut label_3d = String::new();
    let mut map: Option<Map> = None;
    for plan in Plan::over_umax(Work::Paths, &base, objective, configs, Progress::Terminal) {
        let plan = plan?;
        let label = plan.label();
        let plan_rows = path_rows(&plan, &label, deadline_h);
        if args.map.wanted() {
            let title = format!("aerostat-planner paths, objective {objective}");
            map.get_or_insert_with(|| Map::new(&plan, &title, deadline_h)).add_paths(&plan, &plan_rows);
        }
        rows.extend(plan_rows);
        if plan.geometry.mode == Mode::ThreeD {
            label_3d = label;
        }
    }
    let written = match &map {
        Some(map) => args.map.write(map)?,
        None => Vec::new(),
    };
    let rows_3d: Vec<PathRow> = rows.iter().filter(|r| r.config == label_3d).cloned().collect();
    let ranks = ranking(&rows_3d);
    if args.json {
        let json = serde_json::json!({
            "objective": objective,
            "deadline_h": deadline_h,
            "mission_limit_h": limit_h,
            "rows": rows,
            "ranking": {
                "config": label_3d,
                "order_by": ["prob_within_deadline, highest first, in whole percentage points", "expected_h, shortest first", "start"],
                "order": ranks,
            },
            "map_files": written,
        });
        out.json(&json)?;
        return Ok(());
    }
    writeln!(
        out,
        "most likely paths and expected flight times, objective {} (E[T] = mean time of the flights arriving \
         within the mission limit, on the MDP's chain; P = probability of arriving within the deadline or the limit)",
        objective
    )?;
    writeln!(out)?;
    writeln!(out,
        "| start | plan | nodes | altitude changes | path time (h) | path ends | E[T] (h) | P(≤ {deadline_h} h) | P(≤ {limit_h} h) |"
    )?;
    writeln!(out, "|---|---|---:|---:|---:|---|---:|---:|---:|")?;
    let mut order: Vec<&PathRow> = rows.iter().collect();
    order.sort_by_key(|r| base.starts.iter().position(|s| s.name == r.start));
    for r in &order {
        let end = match r.end {
            PathEnd::Goal => "goal",
            PathEnd::OffGrid => "off grid",
            PathEnd::Loop => "loops",
        };
        let expected = r.expected_h.map_or("–".to_string(), |t| format!("{t:.2}"));
        writeln!(
            out,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {:.2} | {:.2} |",
            r.start,
            r.config,
            r.nodes,
            r.altitude_changes,
            r.path_h,
            end,
            expected,
            r.prob_within_deadline,
            r.prob_within_limit
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "launch-point ranking ({label_3d}: most likely to arrive within {deadline_h} h first, then shortest expected flight time):"
    )?;
    for k in &ranks {
        let expected = k.expected_h.map_or("never arrives".to_string(), |t| format!("{t:.2} h"));
        writeln!(
            out,
            "  {}. {}: P(≤ {deadline_h} h) = {:.2}, E[T] = {expected}",
            k.rank, k.start, k.prob_within_deadline
        )?;
    }
    for file in &written {
        writeln!(out, "map written: {file}")?;
    }
    if args.nodes {
        writeln!(out)?;
        for r in &order {
            let nodes: Vec<String> =
                r.path.nodes.iter().map(|n| format!("({},{})/{}", n.cell[0], n.cell[1], n.layer)).collect();
            writeln!(out, "{} {}: {}", r.start, r.config, nodes.join(" → "))?;
        }
    }
    Ok(())
}
