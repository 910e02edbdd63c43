//! `planner-host reach`: regional reachability for several thrust levels (paper Table 2).

use super::common::{MapArgs, ScenarioArg};
use planner_host::analysis::reach::{reach_map, ReachMap, BIN_H};
use planner_host::export::map::Map;
use planner_host::memory::Work;
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Objective, Scenario, Setting};

/// Flags.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// 3d: layers across the band; 2d: one layer at the station altitude (the paper's Table 2).
    #[arg(long, value_enum, default_value = "3d")]
    mode: Mode,
    /// Thrust levels u_max to compare, m/s (comma-separated).
    #[arg(long, value_name = "MPS,...", value_delimiter = ',', default_value = "0,2,5", allow_hyphen_values = true)]
    umax: Vec<f64>,
    /// Reward: paper or time. Default: the scenario's solver.objective.
    #[arg(long, value_enum)]
    objective: Option<Objective>,
    /// Deadline, hours (default: the scenario's evaluation.reach_deadline_h).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    deadline: Option<f64>,
    /// Required probability (default: the scenario's evaluation.reach_probability).
    #[arg(long, value_name = "P", allow_hyphen_values = true)]
    probability: Option<f64>,
    /// Also print the per-cell map of expected flight times.
    #[arg(long)]
    cells: bool,
    #[command(flatten)]
    map: MapArgs,
    /// One JSON object instead of text (includes the per-cell maps).
    #[arg(long)]
    json: bool,
}

/// Settings of a reachability study, resolved from the flags and the scenario.
pub struct Study {
    /// The scenario.
    pub scenario: Scenario,
    /// Objective.
    pub objective: Objective,
    /// Deadline, h.
    pub deadline_h: f64,
    /// Required probability.
    pub probability: f64,
}

/// Resolves the deadline and probability overrides.
pub fn study(
    scenario: &ScenarioArg,
    objective: Option<Objective>,
    deadline: Option<f64>,
    probability: Option<f64>,
) -> Result<Study, super::CliError> {
    let mut scenario = scenario.load()?;
    if let Some(h) = deadline {
        scenario.set_by_flag("--deadline", Setting::ReachDeadlineH(h))?;
    }
    if let Some(p) = probability {
        scenario.set_by_flag("--probability", Setting::ReachProbability(p))?;
    }
    let objective = objective.unwrap_or(scenario.solver.objective);
    let (deadline_h, probability) = (scenario.evaluation.reach_deadline_h, scenario.evaluation.reach_probability);
    Ok(Study { scenario, objective, deadline_h, probability })
}

/// Solves one plan per u_max and maps its reachability; with `geo`, also adds each plan's reachable
/// cells to a map of that title.
pub fn maps(
    study: &Study,
    mode: Mode,
    umax: &[f64],
    geo: Option<&str>,
) -> Result<(Vec<ReachMap>, Option<Map>), super::CliError> {
    let configs = umax.iter().map(|&u| (mode, u));
    let mut maps = Vec::new();
    let mut geo_map: Option<Map> = None;
    for plan in Plan::over_umax(Work::Reach, &study.scenario, study.objective, configs, Progress::Terminal) {
        let plan = plan?;
        let reach = reach_map(&plan, study.deadline_h, study.probability).0;
        if let Some(title) = geo {
            geo_map.get_or_insert_with(|| Map::new(&plan, title, study.deadline_h)).add_reach(&plan, &reach);
        }
        maps.push(reach);
    }
    Ok((maps, geo_map))
}

/// Computes and prints.
pub fn run(args: Args) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    if args.umax.is_empty() {
        return Err("--umax: give at least one value".into());
    }
    let study = study(&args.scenario, args.objective, args.deadline, args.probability)?;
    args.map.check()?;
    let title = format!(
        "aerostat-planner reachability, objective {}: cells reaching the goal within {} h with probability ≥ {}",
        study.objective, study.deadline_h, study.probability
    );
    let (maps, geo_map) = maps(&study, args.mode, &args.umax, args.map.wanted().then_some(title.as_str()))?;
    let written = match &geo_map {
        Some(map) => args.map.write(map)?,
        None => Vec::new(),
    };
    let rows: Vec<_> = maps.iter().map(ReachMap::row).collect();
    if args.json {
        let json = serde_json::json!({
            "mode": args.mode,
            "objective": study.objective,
            "deadline_h": study.deadline_h,
            "probability": study.probability,
            "method": format!("exact DP over (state, {BIN_H} h time bin) on the MDP's Markov chain"),
            "rows": rows,
            "maps": maps,
            "map_files": written,
        });
        out.json(&json)?;
        return Ok(());
    }
    let g = &study.scenario.grid;
    let mode = match args.mode {
        Mode::TwoD => "2D",
        Mode::ThreeD => "3D",
    };
    writeln!(
        out,
        "reachability, {mode}, objective {}: cells at the station altitude ({} m) from which the policy reaches \
         the goal ({}, {}) within {} h with probability ≥ {}",
        study.objective, g.station_alt_m, g.goal[0], g.goal[1], study.deadline_h, study.probability
    )?;
    writeln!(out, "(exact DP over (state, {BIN_H} h time bin) on the MDP's chain; E[T] = mean time of the flights arriving within the mission limit)")?;
    writeln!(out)?;
    writeln!(
        out,
        "| u_max (m/s) | reachable cells | share (%) | mean E[T] of reachable (h) | max E[T] of reachable (h) |"
    )?;
    writeln!(out, "|---:|---:|---:|---:|---:|")?;
    let num = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "–".to_string() };
    for r in &rows {
        writeln!(
            out,
            "| {} | {} / {} | {:.1} | {} | {} |",
            r.umax_mps,
            r.reachable,
            r.cells,
            100.0 * r.share,
            num(r.mean_expected_h),
            num(r.max_expected_h)
        )?;
    }
    for file in &written {
        writeln!(out, "map written: {file}")?;
    }
    if args.cells {
        for m in &maps {
            writeln!(out)?;
            writeln!(out,
                "u_max {} m/s: E[T] per cell, hours (north up; * reachable, · no arrival within the mission limit, G goal)",
                m.umax_mps
            )?;
            for iy in (0..m.ny).rev() {
                let line: Vec<String> = (0..m.nx)
                    .map(|ix| {
                        let c = usize::from(iy) * usize::from(m.nx) + usize::from(ix);
                        if [ix, iy] == m.goal {
                            "     G".to_string()
                        } else {
                            match m.expected_h[c] {
                                Some(t) => format!("{:5.1}{}", t, if m.reachable[c] { '*' } else { ' ' }),
                                None => "     ·".to_string(),
                            }
                        }
                    })
                    .collect();
                writeln!(out, "{:>3} {}", iy, line.join(""))?;
            }
        }
    }
    Ok(())
}
