//! Where in time the time-aware policy wins or loses against the static one: flies, from one start point
//! and on the same seeded winds, schedules that mix the two tables by bin — the time-aware tables before
//! hour k and the static table after ("time-aware < k h"), and the reverse ("static < k h") — in the grid
//! and the continuous simulator, and prints each schedule's mean cost and its paired difference from the
//! static policy (hours). Quoted in docs/never-worse-check.md ("Why SP1 loses in continuous flight").
//!
//! `cargo run --release -p planner-host --example split_schedules -- SCENARIO.toml [START] [TRIALS]`
//! (a scenario with a `[time]` section; default start SP1, 1000 flights).

use planner_host::analysis::evaluate::fly_all;
use planner_host::analysis::flight::{Pilot, ScheduledPilot, TablePilot};
use planner_host::analysis::simulate::{Flight, SimMode, SimSettings};
use planner_host::analysis::timed_eval::{mean_se, TimedSetup};
use planner_host::pipeline::Progress;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: split_schedules SCENARIO.toml [START] [TRIALS]")?;
    let start = args.next().unwrap_or_else(|| "SP1".to_string());
    let trials: u32 = args.next().map_or(Ok(1000), |t| t.parse())?;
    let scenario = planner_host::scenario::Scenario::from_file(std::path::Path::new(&path))?;
    let setup = TimedSetup::new(&scenario, scenario.solver.objective, None, None, Progress::Hidden)?;
    let bins = setup.bin_tables.len();
    let bin_h = setup.plan.policy.bin_s / 3600.0;
    let split = |k: usize, early: &[Vec<u8>], late: &[Vec<u8>]| -> Vec<Vec<u8>> {
        (0..bins).map(|b| if b < k { early[b].clone() } else { late[b].clone() }).collect()
    };
    let statics = vec![setup.static_table.clone(); bins];
    let mut schedules: Vec<(String, Vec<Vec<u8>>)> = Vec::new();
    for k in 1..bins {
        schedules.push((format!("time-aware < {} h", k as f64 * bin_h), split(k, &setup.bin_tables, &statics)));
    }
    for k in 1..bins {
        schedules.push((format!("static < {} h", k as f64 * bin_h), split(k, &statics, &setup.bin_tables)));
    }
    schedules.push(("time-aware".to_string(), setup.bin_tables.clone()));
    let platform = &scenario.platform;
    let static_pilot = TablePilot::new(&setup.static_table, platform)?;
    let scheduled: Vec<ScheduledPilot> = schedules
        .iter()
        .map(|(_, tables)| ScheduledPilot::new(setup.plan.policy.bin_s, tables, platform))
        .collect::<Result<_, _>>()?;
    let mut pilots: Vec<&dyn Pilot> = vec![&static_pilot];
    pilots.extend(scheduled.iter().map(|p| p as &dyn Pilot));
    let starts: Vec<_> = scenario.starts.iter().filter(|s| s.name == start).cloned().collect();
    if starts.is_empty() {
        return Err(format!("no start point named {start}").into());
    }
    let world = setup.world();
    for mode in [SimMode::Grid, SimMode::Continuous] {
        let flights = fly_all(&world, &starts, &pilots, trials, &SimSettings::from_scenario(&scenario, mode));
        let baseline: &[Flight] = &flights[0][0];
        println!("{start}, {trials} flights, {mode:?} simulator: mean cost, and minus the static policy's (paired)");
        let names = std::iter::once("static").chain(schedules.iter().map(|(n, _)| n.as_str()));
        for (name, f) in names.zip(&flights[0]) {
            let costs: Vec<f64> = f.iter().map(Flight::cost_h).collect();
            let diffs: Vec<f64> = f.iter().zip(baseline).map(|(a, b)| a.cost_h() - b.cost_h()).collect();
            let ((mean, _), (d, se)) = (mean_se(&costs), mean_se(&diffs));
            println!("  {name:>20}: {mean:7.3} h   {d:+.3} ± {se:.3} h");
        }
    }
    Ok(())
}
