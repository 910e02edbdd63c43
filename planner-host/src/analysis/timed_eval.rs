//! `evaluate` on a scenario with a `[time]` section (docs/architecture.md §7, §12): three policies fly the
//! same world whose wind changes in time, on the same seeded winds (common random numbers, see
//! [`super::simulate`]).
//!
//! * **static**: the stationary solver (§3) on the wind **at the epoch** (the launch time, interpolated
//!   between valid times if it falls between two), compiled into one table; it ignores the clock.
//! * **time-aware**: backward induction (§12) over the scenario's bins; one table per bin (bin `b`'s
//!   policy in the static state order, compiled by the same compiler), the pilot flying the table of the
//!   bin the clock is in ([`ScheduledPilot`]).
//! * **replan** (`--replan-every H`): at every `k·H` hours of mission time before the end of the horizon
//!   the ground plans again with the stationary solver on the **newest forecast available then**: the
//!   latest valid time `≤ epoch + k·H` (for a sounding series, the last sounding launched by then; the
//!   wind is that valid time's, not an interpolation towards a future one). The plan covers every
//!   cell, so it is the plan "from the aerostat's current position" whatever that is. Each table goes
//!   up through the firmware's own uplink path ([`uplink_chain`]): the first is the factory table
//!   installed at boot (`Slots::boot` over `SimFlash`, sequence 0); each later one is cut into
//!   [`PACKET_LEN`]-byte packets written with `slots.receive()` / `rx.write(packet)` and committed by
//!   `rx.finish(slots.next_sequence())`, so the accepted sequence numbers are 1, 2, …. A re-plan whose
//!   table is byte for byte the one the firmware flies (the same newest forecast, or a new forecast
//!   that plans the same) is not sent: the ground knows the table it last uplinked (and the firmware
//!   reports the active table's CRC-32), and an identical uplink would only cost link time and the
//!   other slot's erase cycles; the report lists it with `sent: false`. The pilot flies the bytes read
//!   back from the active slot after each acceptance, decoded by policy-runtime.
//!   With `--fly-in` the world is the truth and `--scenario` the forecast, and the schedule is the
//!   flight team's: at launch (`k = 0`) it has only the forecast, so the factory table is the
//!   forecast's plan, byte for byte the `forecast` policy's table; every later re-plan (`k ≥ 1`) is on
//!   the truth's newest valid time `≤ epoch + k·H` (the soundings launched by then). The re-plans are
//!   stationary, not time-aware: what the ground knows at a re-plan is one wind, the newest sounding,
//!   with nothing about the wind to come (a time-aware plan on a wind held constant differs from the
//!   stationary one only through the deadline, §12), and a static table is the smaller uplink.
//!
//! Per start point and policy the report gives AFT, success rate and mean cost (hours + 200 per failure,
//! the time objective) with their standard errors, and the mean paired difference of the cost from the
//! static policy's on the same trial, with its standard error (the paired estimate is what common
//! random numbers make precise). A flight not at the goal by the end of the horizon ends
//! [`End::OutOfHorizon`](super::simulate::End::OutOfHorizon), a failure, for every policy.

use super::evaluate::fly_all;
use super::evaluate::{row, Row};
use super::flight::{Pilot, ScheduledPilot, TablePilot};
use super::methods::{compile_table, AnalysisError, Method};
use super::simulate::{Clock, Flight, SimSettings, World};
use crate::pipeline::{Plan, PlanError, Progress};
use crate::scenario::{Mode, Objective, Scenario};
use crate::timed_plan::TimedPlan;
use crate::wind::WindModel;
use firmware_example::flash::sim::SimFlash;
use firmware_example::flash::Flash;
use firmware_example::slots::{Slots, SLOTS};
use serde::Serialize;

/// Bytes per uplink packet (the firmware replay's packet length).
pub use firmware_example::replay::PACKET_LEN;

crate::names::named_enum! {
    /// A policy of the evaluation in time, in report order.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum TimeMethod {
        /// Stationary solver on the wind at the epoch.
        Static = "static",
        /// Backward induction over the bins.
        TimeAware = "time-aware",
        /// Stationary re-plans on the newest forecast, uplinked through the firmware slots.
        Replan = "replan",
        /// Stationary plan on another scenario's wind (`--fly-in`: the forecast flown in this truth).
        Forecast = "forecast",
    }
}

crate::names::named_enum! {
    /// The wind an uplinked table was planned on.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum PlannedOn {
        /// The evaluated world's own wind (the scenario's; under `--fly-in`, the truth's).
        World = "world",
        /// `--scenario`'s wind under `--fly-in`: the forecast, all the team has at launch.
        Forecast = "forecast",
    }
}

/// One uplink of the re-planning schedule.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Uplink {
    /// Mission time of the re-plan, hours since the epoch.
    pub at_h: f64,
    /// Whose wind the table was planned on.
    pub planned_on: PlannedOn,
    /// The valid time of the wind used (RFC 3339; `undated` for a CSV source).
    pub forecast: String,
    /// Table bytes.
    pub bytes: usize,
    /// Whether it went up: `false` for the factory table installed at boot and for a re-plan whose
    /// table is byte for byte the active one (module doc).
    pub sent: bool,
    /// Packets sent (0 where not sent).
    pub packets: usize,
    /// The sequence number of the table the firmware flies after this re-plan: the one it accepted
    /// this table with (0: the factory table), or, where not sent, the active table's.
    pub accepted_seq: u32,
    /// That table's CRC-32, hex.
    pub crc32: String,
}

/// Everything ready to fly.
pub struct TimedSetup {
    /// The time-aware plan (its geometry, its wind in time, its policy).
    pub plan: TimedPlan,
    /// The static policy's table.
    pub static_table: Vec<u8>,
    /// The time-aware policy's tables, one per bin.
    pub bin_tables: Vec<Vec<u8>>,
    /// `--replan-every` hours and the tables the firmware accepted, one per uplink (under `--fly-in`
    /// the first is the forecast's plan, the later ones the truth's).
    pub replan: Option<(f64, Vec<Uplink>, Vec<Vec<u8>>)>,
    /// `--fly-in`: the table planned on the forecast scenario's own wind.
    pub forecast_table: Option<Vec<u8>>,
    /// The world's wind at the epoch (the greedy-style forecast of a static world; the static plan's).
    pub epoch_wind: WindModel,
}

/// The scenario without its `[time]` section, for the stationary solver.
fn stationary(scenario: &Scenario) -> Scenario {
    let mut s = scenario.clone();
    s.time = None;
    s
}

impl TimedSetup {
    /// Plans the time-aware policy of `scenario` (which has a `[time]` section), the static one at the
    /// epoch, with `forecast` the stationary plan of that scenario (the same grid and goal, refused
    /// otherwise naming `--fly-in`, before any planning) with `scenario`'s objective, and the re-plans
    /// every `replan_every_h` hours (if given): all on `scenario`'s wind, or with `forecast` the first
    /// (at launch) on the forecast's and the later ones on `scenario`'s (the truth's).
    pub fn new(
        scenario: &Scenario,
        objective: Objective,
        replan_every_h: Option<f64>,
        forecast: Option<&Scenario>,
        progress: Progress,
    ) -> Result<TimedSetup, AnalysisError> {
        let spec = scenario.time.clone().unwrap_or_default();
        let bins = spec.bins();
        let uplinks = replan_every_h.map_or(0, |h| (spec.horizon_h / h).ceil() as usize);
        let geometry = crate::grid::Geometry::new(scenario, Mode::ThreeD);
        if let Some(f) = forecast {
            let fg = crate::grid::Geometry::new(f, Mode::ThreeD);
            if fg.grid != geometry.grid || fg.goal != geometry.goal {
                return Err(AnalysisError::FlyIn(
                    "--fly-in: the truth scenario's grid or goal differs from --scenario's (the forecast's)".into(),
                ));
            }
        }
        crate::memory::check_evaluate_timed(scenario, &geometry, bins, uplinks, crate::memory::machine_bytes())
            .map_err(PlanError::from)?;
        let plan = TimedPlan::run(scenario, Mode::ThreeD, objective, progress)?;
        let epoch = plan.policy.epoch;
        let epoch_wind = plan.wind.model_at(epoch).map_err(PlanError::from)?;
        let base = stationary(scenario);
        let mut static_plan = Plan::on_wind(&base, plan.geometry.clone(), epoch_wind.clone(), objective, progress);
        let static_table = compile_table(&static_plan, Method::Mdp3dTime)?;
        let mut bin_tables = Vec::with_capacity(bins);
        for policy in &plan.policy.policy {
            bin_tables.push(compile_policy(&mut static_plan, policy.clone())?);
        }
        drop(static_plan);
        let forecast_table = match forecast {
            Some(f) => {
                let fp = Plan::run(f, Mode::ThreeD, objective, progress)?;
                Some(compile_table(&fp, Method::Mdp3dTime)?)
            }
            None => None,
        };
        let launch = forecast
            .zip(forecast_table.as_deref())
            .map(|(f, table)| Launch { forecast: f.wind.time.clone().unwrap_or_else(|| UNDATED.to_string()), table });
        let replan = match replan_every_h {
            Some(every_h) => {
                let (uplinks, tables) =
                    replan_schedule(&plan, &base, objective, every_h, spec.horizon_h, launch, progress)?;
                Some((every_h, uplinks, tables))
            }
            None => None,
        };
        Ok(TimedSetup { plan, static_table, bin_tables, replan, forecast_table, epoch_wind })
    }

    /// The world: the time-aware plan's geometry and wind in time, up to the end of its horizon.
    pub fn world(&self) -> World<'_> {
        let mut world = World::new(&self.plan.scenario, &self.plan.geometry, &self.epoch_wind);
        let p = &self.plan.policy;
        world.clock = Some(Clock { wind: &self.plan.wind, epoch: p.epoch, horizon_s: p.bin_s * p.bins() as f64 });
        world
    }
}

/// Compiles `policy` (one action per state in the static order) with the project's compiler, as the
/// table of `plan` (whose geometry, scenario and fingerprint inputs it shares); `plan` is unchanged after.
fn compile_policy(plan: &mut Plan, mut policy: Vec<Option<u8>>) -> Result<Vec<u8>, AnalysisError> {
    std::mem::swap(&mut plan.solution.policy, &mut policy);
    let table = compile_table(plan, Method::Mdp3dTime);
    std::mem::swap(&mut plan.solution.policy, &mut policy);
    table
}

/// The label of an undated (CSV) wind's valid time.
const UNDATED: &str = "undated";

/// Under `--fly-in`, the table the team uplinks at launch: the forecast's plan.
struct Launch<'a> {
    /// The forecast's valid time (its `wind.time`, or [`UNDATED`]).
    forecast: String,
    /// Its compiled table.
    table: &'a [u8],
}

/// The re-plans at `k·every_h < horizon_h`, each on the world's newest valid time `≤ epoch + k·every_h`
/// (with `launch`, the one at `k = 0` is `launch`'s table instead), and their uplink through the
/// firmware slots ([`uplink_chain`]).
fn replan_schedule(
    plan: &TimedPlan,
    base: &Scenario,
    objective: Objective,
    every_h: f64,
    horizon_h: f64,
    launch: Option<Launch<'_>>,
    progress: Progress,
) -> Result<(Vec<Uplink>, Vec<Vec<u8>>), AnalysisError> {
    let wind = &plan.wind;
    let epoch = plan.policy.epoch;
    // Per re-plan: its hour, the world's valid-time index planned on (`None`: the launch forecast), table.
    let mut made: Vec<(f64, Option<usize>, Vec<u8>)> = Vec::new();
    let mut k = 0u32;
    while f64::from(k) * every_h < horizon_h {
        let at_h = f64::from(k) * every_h;
        if let (0, Some(l)) = (k, &launch) {
            made.push((at_h, None, l.table.to_vec()));
            k += 1;
            continue;
        }
        let at = epoch + chrono::Duration::milliseconds((at_h * 3_600_000.0).round() as i64);
        let newest = wind.times.partition_point(|t| *t <= at).saturating_sub(1);
        let table = match made.last() {
            Some((_, Some(i), table)) if *i == newest => table.clone(),
            _ => {
                let model = WindModel::from_means(
                    wind.sources[newest].clone(),
                    wind.means[newest].clone(),
                    wind.kappa,
                    wind.rho,
                );
                let p = Plan::on_wind(base, plan.geometry.clone(), model, objective, progress);
                compile_table(&p, Method::Mdp3dTime)?
            }
        };
        made.push((at_h, Some(newest), table));
        k += 1;
    }
    let tables: Vec<Vec<u8>> = made.iter().map(|(_, _, t)| t.clone()).collect();
    let (accepted, flown) = uplink_chain(&tables)?;
    let uplinks = made
        .iter()
        .zip(&accepted)
        .map(|((at_h, source, table), &Accepted { seq, crc, sent })| {
            let (planned_on, forecast) = match source {
                None => (PlannedOn::Forecast, launch.as_ref().map_or(UNDATED.to_string(), |l| l.forecast.clone())),
                Some(i) => (
                    PlannedOn::World,
                    wind.times.get(*i).map_or(UNDATED.to_string(), |t| crate::wind::grib2::rfc3339(*t)),
                ),
            };
            Uplink {
                at_h: *at_h,
                planned_on,
                forecast,
                bytes: table.len(),
                sent,
                packets: if sent { table.len().div_ceil(PACKET_LEN) } else { 0 },
                accepted_seq: seq,
                crc32: format!("{crc:#010x}"),
            }
        })
        .collect();
    Ok((uplinks, flown))
}

/// What the firmware flies after one table of [`uplink_chain`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Accepted {
    /// The active table's sequence number.
    pub seq: u32,
    /// The active table's CRC-32 (of its bytes before the CRC, as the firmware reports it).
    pub crc: u32,
    /// Whether this table was sent (never the first, the factory table; not one equal to the active).
    pub sent: bool,
}

/// Per table, what the firmware flies after it, and the bytes read back from the active slot.
pub type Chain = (Vec<Accepted>, Vec<Vec<u8>>);

/// The firmware's uplink path on the host flash simulator: `tables[0]` is installed as the factory table
/// at boot; every later one that differs from the active table is sent in packets and committed with
/// the next sequence number, and one byte for byte the active table is not sent (module doc). Returns
/// per table what the firmware flies after it and the bytes read back from the active slot.
pub fn uplink_chain(tables: &[Vec<u8>]) -> Result<Chain, AnalysisError> {
    let uplink_error = |k: usize, why: String| AnalysisError::Uplink { k, why };
    let Some(factory) = tables.first() else { return Ok((Vec::new(), Vec::new())) };
    let (mut slots, _) = Slots::boot(SimFlash::new(), factory).map_err(|(_, e)| uplink_error(0, format!("{e:?}")))?;
    let read_active = |slots: &Slots<SimFlash>, len: usize| -> Result<Vec<u8>, String> {
        slots.flash().read(SLOTS[slots.active()].offset, len).map(<[u8]>::to_vec).map_err(|e| format!("{e:?}"))
    };
    let mut accepted = vec![Accepted { seq: slots.sequence(), crc: slots.policy().crc32(), sent: false }];
    let mut flown = vec![read_active(&slots, factory.len()).map_err(|e| uplink_error(0, e))?];
    for (k, table) in tables.iter().enumerate().skip(1) {
        let active = flown.last().expect("the factory table's");
        if table == active {
            let same = Accepted { sent: false, ..*accepted.last().expect("the factory table's") };
            accepted.push(same);
            flown.push(active.clone());
            continue;
        }
        let sequence = slots.next_sequence();
        let mut rx = slots.receive();
        for packet in table.chunks(PACKET_LEN) {
            rx.write(packet);
        }
        let ok = rx.finish(sequence).map_err(|r| uplink_error(k, r.to_string()))?;
        accepted.push(Accepted { seq: ok.seq, crc: ok.crc, sent: true });
        flown.push(read_active(&slots, table.len()).map_err(|e| uplink_error(k, e))?);
    }
    Ok((accepted, flown))
}

/// One row of the report in time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimedRow {
    /// Start point name.
    pub start: String,
    /// Policy.
    pub policy: TimeMethod,
    /// AFT, σ, SR, mean cost (the method column of [`Row`] is not used).
    #[serde(flatten)]
    pub stats: Stats,
    /// Standard error of the AFT, h (σ/√successes).
    pub aft_se_h: f64,
    /// Standard error of the success rate, √(p(1 − p)/n).
    pub success_rate_se: f64,
    /// Standard error of the mean cost, h.
    pub mean_cost_se_h: f64,
    /// Mean over trials of (this cost − the static policy's cost on the same winds), h.
    pub cost_minus_static_h: f64,
    /// Its standard error, h.
    pub cost_minus_static_se_h: f64,
    /// Under `--fly-in`: mean over trials of (this cost − the forecast policy's cost on the same winds), h
    /// (`null` without `--fly-in`).
    pub cost_minus_forecast_h: Option<f64>,
    /// Its standard error, h.
    pub cost_minus_forecast_se_h: Option<f64>,
}

/// The statistics of [`Row`] without its method.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Mean flight time of successful flights, h.
    pub aft_h: f64,
    /// Their sample standard deviation, h.
    pub std_h: f64,
    /// Share of flights that reached the goal.
    pub success_rate: f64,
    /// Flights flown.
    pub trials: u32,
    /// Successful flights.
    pub successes: u32,
    /// Mean cost (hours + 200 per failure), h.
    pub mean_cost_h: f64,
}

/// Mean and standard error of the mean (sample standard deviation / √n; 0 for n < 2).
pub fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Mean and standard error of the paired difference of the cost, `flights` − `baseline`, trial by trial.
fn paired(flights: &[Flight], baseline: &[Flight]) -> (f64, f64) {
    let diffs: Vec<f64> = flights.iter().zip(baseline).map(|(f, b)| f.cost_h() - b.cost_h()).collect();
    mean_se(&diffs)
}

fn timed_row(
    start: &str,
    policy: TimeMethod,
    flights: &[Flight],
    baseline: &[Flight],
    forecast: Option<&[Flight]>,
) -> TimedRow {
    let Row { aft_h, std_h, success_rate, trials, successes, mean_cost_h, .. } = row(start, Method::Mdp3dTime, flights);
    let costs: Vec<f64> = flights.iter().map(Flight::cost_h).collect();
    let (cost_minus_static_h, cost_minus_static_se_h) = paired(flights, baseline);
    let minus_forecast = forecast.map(|f| paired(flights, f));
    let n = f64::from(trials.max(1));
    TimedRow {
        start: start.to_string(),
        policy,
        stats: Stats { aft_h, std_h, success_rate, trials, successes, mean_cost_h },
        aft_se_h: if successes == 0 { f64::NAN } else { std_h / f64::from(successes).sqrt() },
        success_rate_se: (success_rate * (1.0 - success_rate) / n).sqrt(),
        mean_cost_se_h: mean_se(&costs).1,
        cost_minus_static_h,
        cost_minus_static_se_h,
        cost_minus_forecast_h: minus_forecast.map(|d| d.0),
        cost_minus_forecast_se_h: minus_forecast.map(|d| d.1),
    }
}

/// Flies every policy of `setup` `trials` times from every start point, on the same winds.
pub fn evaluate_timed(setup: &TimedSetup, trials: u32, settings: &SimSettings) -> Result<Vec<TimedRow>, AnalysisError> {
    let platform = &setup.plan.scenario.platform;
    let table_error = |source| AnalysisError::Table { method: Method::Mdp3dTime, source };
    let static_pilot = TablePilot::new(&setup.static_table, platform).map_err(table_error)?;
    let bin_pilot = ScheduledPilot::new(setup.plan.policy.bin_s, &setup.bin_tables, platform).map_err(table_error)?;
    let mut pilots: Vec<(TimeMethod, Box<dyn Pilot + '_>)> =
        vec![(TimeMethod::Static, Box::new(static_pilot)), (TimeMethod::TimeAware, Box::new(bin_pilot))];
    if let Some((every_h, _, tables)) = &setup.replan {
        let p = ScheduledPilot::new(every_h * 3600.0, tables, platform).map_err(table_error)?;
        pilots.push((TimeMethod::Replan, Box::new(p)));
    }
    if let Some(table) = &setup.forecast_table {
        pilots.push((TimeMethod::Forecast, Box::new(TablePilot::new(table, platform).map_err(table_error)?)));
    }
    let only: Vec<&dyn Pilot> = pilots.iter().map(|(_, p)| p.as_ref()).collect();
    let world = setup.world();
    let starts = &setup.plan.scenario.starts;
    let flights = fly_all(&world, starts, &only, trials, settings);
    let mut rows = Vec::new();
    let forecast_index = pilots.iter().position(|(m, _)| *m == TimeMethod::Forecast);
    for (s, per_pilot) in starts.iter().zip(&flights) {
        let forecast = forecast_index.map(|i| per_pilot[i].as_slice());
        for ((method, _), f) in pilots.iter().zip(per_pilot) {
            rows.push(timed_row(&s.name, *method, f, &per_pilot[0], forecast));
        }
    }
    Ok(rows)
}

/// The report in time as Markdown; with `--fly-in` (rows with a paired difference from the forecast) two
/// more columns give it.
pub fn markdown_timed(rows: &[TimedRow]) -> String {
    let fly_in = rows.iter().any(|r| r.cost_minus_forecast_h.is_some());
    let mut out = String::from(
        "| start | policy | AFT (h) | ± SE | SR (%) | ± SE | mean cost (h) | ± SE | cost − static (h) | ± SE |",
    );
    out.push_str(if fly_in { " cost − forecast (h) | ± SE |\n" } else { "\n" });
    out.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    out.push_str(if fly_in { "---:|---:|\n" } else { "\n" });
    let num = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "–".to_string() };
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.0} | {:.0} | {} | {} | {} | {} |",
            r.start,
            r.policy,
            num(r.stats.aft_h),
            num(r.aft_se_h),
            100.0 * r.stats.success_rate,
            100.0 * r.success_rate_se,
            num(r.stats.mean_cost_h),
            num(r.mean_cost_se_h),
            num(r.cost_minus_static_h),
            num(r.cost_minus_static_se_h),
        ));
        if fly_in {
            let d = r.cost_minus_forecast_h.unwrap_or(f64::NAN);
            let se = r.cost_minus_forecast_se_h.unwrap_or(f64::NAN);
            out.push_str(&format!(" {} | {} |", num(d), num(se)));
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The firmware flies every table of the schedule in turn, and one equal to the active table, byte
    /// for byte, is not sent: its sequence and CRC stay the active table's.
    #[test]
    fn a_re_plan_equal_to_the_active_table_is_not_sent() {
        let scenario = crate::test_support::small(5, 3, [2, 2], [0, 2]);
        let mut plan = Plan::run(&scenario, Mode::ThreeD, Objective::Time, Progress::Hidden).unwrap();
        let a = compile_table(&plan, Method::Mdp3dTime).unwrap();
        let mut policy = plan.solution.policy.clone();
        let s = policy.iter().position(|p| matches!(p, Some(a) if *a != 0)).unwrap();
        policy[s] = Some(0);
        let b = compile_policy(&mut plan, policy).unwrap();
        assert_ne!(a, b);
        let tables = [a.clone(), a.clone(), b.clone(), b.clone(), a.clone()];
        let (accepted, flown) = uplink_chain(&tables).unwrap();
        assert_eq!(flown, tables, "the bytes in the active slot after each");
        let sent: Vec<bool> = accepted.iter().map(|x| x.sent).collect();
        assert_eq!(sent, [false, false, true, false, true]);
        let seq: Vec<u32> = accepted.iter().map(|x| x.seq).collect();
        assert_eq!(seq, [0, 0, 1, 1, 2]);
        let crc = |t: &[u8]| policy_runtime::crc32(&t[..t.len() - 4]);
        let crcs: Vec<u32> = accepted.iter().map(|x| x.crc).collect();
        assert_eq!(crcs, [crc(&a), crc(&a), crc(&b), crc(&b), crc(&a)]);
    }
}
