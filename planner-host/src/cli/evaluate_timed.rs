//! `planner-host evaluate` on a `[time]` scenario (or with `--fly-in`): the static, time-aware and
//! re-planned policies in a wind that changes in time ([`planner_host::analysis::timed_eval`]).

use planner_host::analysis::simulate::{SimMode, SimSettings};
use planner_host::analysis::timed_eval::{evaluate_timed, markdown_timed, PlannedOn, TimedSetup, PACKET_LEN};
use planner_host::pipeline::Progress;
use planner_host::scenario::{Objective, Scenario};
use std::time::Instant;

/// Plans every policy for `objective`, flies and prints. `world` has a `[time]` section; `forecast` is
/// `--scenario` under `--fly-in`.
pub fn run(
    world: &Scenario,
    forecast: Option<&Scenario>,
    objective: Objective,
    settings: &SimSettings,
    replan_every_h: Option<f64>,
    json: bool,
    out: &mut super::Out,
) -> Result<(), super::CliError> {
    let trials = world.evaluation.trials;
    let t0 = Instant::now();
    let setup = TimedSetup::new(world, objective, replan_every_h, forecast, Progress::Terminal)?;
    let t1 = Instant::now();
    let rows = evaluate_timed(&setup, trials, settings)?;
    let t2 = Instant::now();
    let p = &setup.plan.policy;
    let epoch = planner_host::wind::grib2::rfc3339(p.epoch);
    let bin_h = p.bin_s / 3600.0;
    let horizon_h = bin_h * p.bins() as f64;
    let uplinks = setup.replan.as_ref().map(|(_, u, _)| u.clone());
    if json {
        let json = serde_json::json!({
            "time_aware": true,
            "sim": settings.mode,
            "trials": trials,
            "mission_limit_h": settings.mission_limit_h,
            "decision_period_s": settings.decision_period_s,
            "dt_s": settings.dt_s,
            "seed": world.solver.seed,
            "objective": objective,
            "umax_mps": world.platform.umax_mps,
            "epoch": epoch,
            "bin_h": bin_h,
            "bins": p.bins(),
            "horizon_h": horizon_h,
            "static_planned_at": epoch,
            "replan_every_h": replan_every_h,
            "packet_bytes": PACKET_LEN,
            "uplinks": uplinks,
            "fly_in": forecast.is_some(),
            "seconds": { "plans": (t1 - t0).as_secs_f64(), "flights": (t2 - t1).as_secs_f64() },
            "rows": rows,
        });
        return out.json(&json);
    }
    let sim = match settings.mode {
        SimMode::Grid => "grid simulator".to_string(),
        SimMode::Continuous => format!("continuous simulator (step {} s)", settings.dt_s),
    };
    writeln!(
        out,
        "{trials} flights per start point and policy, {sim}, wind in time from {epoch}: {} bins of {bin_h} h \
         (horizon {horizon_h} h), mission limit {} h, objective {objective:?}, u_max {} m/s, seed {}",
        p.bins(),
        settings.mission_limit_h,
        world.platform.umax_mps,
        world.solver.seed
    )?;
    writeln!(out)?;
    write!(out, "{}", markdown_timed(&rows))?;
    writeln!(out)?;
    if let Some(uplinks) = &uplinks {
        writeln!(
            out,
            "Re-planning every {} h; the re-plans and the tables the firmware slots accepted:",
            replan_every_h.unwrap_or(0.0)
        )?;
        for (k, u) in uplinks.iter().enumerate() {
            let sent = match (k, u.sent) {
                (0, _) => format!("{} bytes, the factory table at boot, sequence 0", u.bytes),
                (_, true) => format!("{} bytes in {} packets, sequence {}", u.bytes, u.packets, u.accepted_seq),
                (_, false) => format!("{} bytes, the active table (sequence {}): not sent", u.bytes, u.accepted_seq),
            };
            writeln!(
                out,
                "  at {} h: planned on the {} wind ({}), {sent}, crc {}",
                u.at_h,
                match u.planned_on {
                    PlannedOn::World => "world's",
                    PlannedOn::Forecast => "forecast's",
                },
                u.forecast,
                u.crc32
            )?;
        }
        writeln!(out)?;
    }
    writeln!(
        out,
        "static = stationary plan on the wind at the epoch; time-aware = backward induction, the table of the \
         clock's bin; replan = stationary plan on the newest valid time <= the re-plan time (with --fly-in: the \
         forecast's plan at launch, then the truth's newest valid time); forecast = --scenario's plan flown in \
         --fly-in's wind. Same seeded winds for every policy. A flight not at the goal \
         by the end of the horizon fails. SE = standard error; cost - static (- forecast) = mean paired difference of \
         the cost (hours + 200 per failure) from the static (forecast) policy's on the same trial. Wall time: plans {:.2} s, flights {:.2} s.",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64()
    )?;
    Ok(())
}
