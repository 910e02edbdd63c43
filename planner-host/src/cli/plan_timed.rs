//! `planner-host plan` on a scenario with a `[time]` section (or `--bin-h`/`--horizon-h`): the
//! time-aware MDP solved by backward induction (docs/architecture.md §12), printed per bin.

use planner_host::pipeline::Progress;
use planner_host::scenario::{BeyondHorizon, Mode, Objective, Scenario};
use planner_host::timed_plan::TimedPlan;
use planner_host::wind::grib2::rfc3339;
use serde::Serialize;

/// One bin of the report.
#[derive(Serialize)]
struct BinReport {
    bin: usize,
    start: String,
    wind_time: String,
    mdp: usize,
    sweeps: u32,
    evaluation_sweeps: u32,
    residual: f64,
    converged: bool,
    /// States whose action differs from the bin before's (0 in bin 0): what the time-sliced table pays for.
    changed: usize,
    /// States that keep the bin before's action only by holding (`solve::hold`, `time.hold_fraction`).
    held: usize,
    /// Per start point (scenario order), `W_b` of its cell at the station layer: the value averaged over
    /// the observation's distribution in that bin.
    start_values: Vec<f64>,
}

/// Plans the time-aware MDP and prints it (text, or one JSON object with `json`).
pub fn run(scenario: &Scenario, mode: Mode, objective: Objective, json: bool) -> Result<(), super::CliError> {
    let mut out = super::Out::lock();
    let plan = TimedPlan::run(scenario, mode, objective, Progress::Terminal)?;
    let (g, tp, bins) = (&plan.geometry, &plan.policy, &plan.mdp.bins);
    let rule = scenario.solver.convergence(objective);
    let spec = plan.scenario.time.clone().unwrap_or_default();
    let cells: Vec<usize> =
        scenario.starts.iter().map(|s| g.cell(g.column(s.cell[0], s.cell[1]), usize::from(g.station_layer))).collect();
    let reports: Vec<BinReport> = (0..tp.bins())
        .map(|b| {
            let mdp = plan.mdp.mdp(b);
            let mut w = mdp.new_cell_values();
            mdp.cell_values(&tp.value[b], &mut w);
            let st = &tp.stats[b];
            BinReport {
                bin: b,
                start: rfc3339(bins.at_h(b as f64 * bins.bin_h)),
                wind_time: rfc3339(bins.centre(b)),
                mdp: plan.mdp.mdp_index()[b],
                sweeps: st.sweeps,
                evaluation_sweeps: st.evaluation_sweeps,
                residual: st.residual,
                converged: st.converged,
                changed: if b == 0 {
                    0
                } else {
                    tp.policy[b].iter().zip(&tp.policy[b - 1]).filter(|(now, before)| now != before).count()
                },
                held: plan.held[b],
                start_values: cells.iter().map(|&c| w.of(c)).collect(),
            }
        })
        .collect();
    let valid_times: Vec<String> = plan.wind.times.iter().map(|t| rfc3339(*t)).collect();
    if json {
        let json = serde_json::json!({
            "mode": mode,
            "objective": objective,
            "umax_mps": scenario.platform.umax_mps,
            "time_aware": true,
            "epoch": rfc3339(tp.epoch),
            "bin_s": tp.bin_s,
            "bins": tp.bins(),
            "states_per_bin": plan.mdp.states(),
            "states": plan.mdp.states() * tp.bins(),
            "actions": planner_host::mdp::actions::ACTIONS,
            "distinct_mdps": plan.mdp.distinct(),
            "valid_times": valid_times,
            "wind_source": plan.wind.origin(),
            "gamma": tp.gamma,
            "epsilon": rule.epsilon,
            "max_sweeps": rule.max_sweeps,
            "beyond_horizon": spec.beyond_horizon,
            "terminal_value": match spec.beyond_horizon {
                BeyondHorizon::Fail => Some(planner_host::solve::backward::TERMINAL_VALUE),
                BeyondHorizon::Continue => None,
            },
            "hold_fraction": spec.hold_fraction,
            "converged": tp.converged(),
            "seconds": plan.seconds,
            "starts": scenario.starts.iter().map(|s| &s.name).collect::<Vec<_>>(),
            "per_bin": reports,
        });
        out.json(&json)?;
        return Ok(());
    }
    writeln!(
        out,
        "mode {mode:?}, objective {objective:?}, u_max {} m/s, time-aware: {} bins of {} h from {} ({} × {} states, 45 actions)",
        scenario.platform.umax_mps,
        tp.bins(),
        bins.bin_h,
        rfc3339(tp.epoch),
        tp.bins(),
        plan.mdp.states()
    )?;
    writeln!(
        out,
        "wind {}: valid times {}; each bin uses the wind at its centre, linear in time between valid times; {} distinct bin MDP(s)",
        plan.wind.origin(),
        if valid_times.is_empty() { "none (undated: the same wind at every time)".to_string() } else { valid_times.join(", ") },
        plan.mdp.distinct()
    )?;
    let verdict =
        if tp.converged() { "every bin converged".to_string() } else { "NOT CONVERGED in some bin".to_string() };
    let beyond = match spec.beyond_horizon {
        BeyondHorizon::Fail => format!(
            "beyond the horizon every state is worth {} (an arrival after the horizon fails)",
            planner_host::solve::backward::TERMINAL_VALUE
        ),
        BeyondHorizon::Continue => {
            "beyond the horizon every state is worth its stationary value under the last bin's wind".to_string()
        }
    };
    writeln!(
        out,
        "backward induction: {beyond}; {verdict} (ε = {}); a state holds its action of the bin before within {} % of the best",
        rule.epsilon,
        spec.hold_fraction * 100.0
    )?;
    writeln!(
        out,
        "wall time: wind {:.3} s, transitions {:.3} s, solve {:.3} s",
        plan.seconds.wind, plan.seconds.transitions, plan.seconds.solve
    )?;
    let names: Vec<&str> = scenario.starts.iter().map(|s| s.name.as_str()).collect();
    writeln!(
        out,
        "bin  start                 mdp  sweeps  residual   changed    held   value at start (station layer): {}",
        names.join(" ")
    )?;
    for r in &reports {
        let values: Vec<String> = r.start_values.iter().map(|v| format!("{v:.2}")).collect();
        writeln!(
            out,
            "{:>3}  {}  {:>3}  {:>6}  {:.2e}{}  {:>7}  {:>6}   {}",
            r.bin,
            r.start,
            r.mdp,
            r.sweeps,
            r.residual,
            if r.converged { " " } else { "!" },
            r.changed,
            r.held,
            values.join(" ")
        )?;
    }
    Ok(())
}
