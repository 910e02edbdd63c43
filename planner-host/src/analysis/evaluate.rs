//! Closed-loop Monte Carlo evaluation (paper §5.3, Table 5): every method flies `trials` flights from
//! every start point in one of the [simulators](super::simulate), and we report per start point and
//! method the paper's three indicators:
//!
//! * **AFT** `aft_h`: mean flight time of the successful flights, hours (`NaN`, shown `–`, if none);
//! * **σ** `std_h`: their sample standard deviation (n − 1 in the denominator; 0 for one success);
//! * **SR** `success_rate`: successes ÷ trials (a success reaches the goal within the mission limit).
//!
//! and, for checking the methods against the model, `mean_cost_h`: the mean of the time objective's
//! cost per flight, hours flown plus 200 for a failure ([`Flight::cost_h`]), and for the MDP methods
//! what their own model predicts for the same start (station layer, observed sector drawn from
//! `P(k | cell)`): `model_aft_h = E[T | T ≤ limit]` and `model_success_rate = P(T ≤ limit)`, by the
//! exact arrival-time DP of [`super::reach::arrival`] on the policy's Markov chain. The grid simulator
//! flies the model's hops with freshly drawn winds, so it should land near these; the gap is the
//! Monte Carlo estimate's error plus the simulator's own wind draws. The continuous simulator also
//! differs in geometry (see its module).
//!
//! Trial `i` from start point `s` meets the same winds whatever the method ([`WindDraws`], common
//! random numbers), and flights run in parallel (rayon) without changing any number: each flight's
//! randomness is keyed by `(seed, s, i, cell)`, never by the thread that runs it.

use super::flight::{Pilot, TablePilot};
use super::greedy::Greedy;
use super::methods::{AnalysisError, Method, Setup};
use super::reach::{arrival, Arrival};
use super::simulate::{fly, Flight, SimSettings, WindDraws, World};
use crate::scenario::StartPoint;
use rayon::prelude::*;
use serde::Serialize;

/// One row of Table 5.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Start point name.
    pub start: String,
    /// Method (serialized and printed by its name).
    pub method: Method,
    /// Mean flight time of successful flights, h.
    pub aft_h: f64,
    /// Standard deviation of the successful flight times, h.
    pub std_h: f64,
    /// Share of flights that reached the goal.
    pub success_rate: f64,
    /// Flights flown.
    pub trials: u32,
    /// Successful flights.
    pub successes: u32,
    /// Mean cost under the time objective (hours + 200 per failure), h.
    pub mean_cost_h: f64,
    /// The method's model: `E[T | T ≤ limit]` from the start, h (`None` for greedy, or if no flight
    /// of the model arrives in time).
    pub model_aft_h: Option<f64>,
    /// The method's model: probability of arriving within the limit (`None` for greedy).
    pub model_success_rate: Option<f64>,
}

/// Summary statistics of a set of flights.
pub fn row(start: &str, method: Method, flights: &[Flight]) -> Row {
    let times: Vec<f64> = flights.iter().filter(|f| f.success()).map(|f| f.hours).collect();
    let n = times.len();
    let aft_h = if n == 0 { f64::NAN } else { times.iter().sum::<f64>() / n as f64 };
    let std_h = if n < 2 {
        if n == 1 {
            0.0
        } else {
            f64::NAN
        }
    } else {
        (times.iter().map(|t| (t - aft_h).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    };
    let trials = flights.len() as u32;
    Row {
        start: start.to_string(),
        method,
        aft_h,
        std_h,
        success_rate: n as f64 / flights.len().max(1) as f64,
        trials,
        successes: n as u32,
        mean_cost_h: flights.iter().map(Flight::cost_h).sum::<f64>() / flights.len().max(1) as f64,
        model_aft_h: None,
        model_success_rate: None,
    }
}

/// Flies `trials` flights of every pilot from every start point; `flights[start][pilot][trial]`.
pub fn fly_all(
    world: &World,
    starts: &[StartPoint],
    pilots: &[&dyn Pilot],
    trials: u32,
    settings: &SimSettings,
) -> Vec<Vec<Vec<Flight>>> {
    let g = world.geometry;
    let jobs: Vec<(usize, usize, u32)> = (0..starts.len())
        .flat_map(|s| (0..pilots.len()).flat_map(move |p| (0..trials).map(move |t| (s, p, t))))
        .collect();
    let flights: Vec<Flight> = jobs
        .par_iter()
        .with_min_len(4)
        .map(|&(s, p, t)| {
            let start = g.column(starts[s].cell[0], starts[s].cell[1]);
            let mut draws = WindDraws::new(world.seed, s, t);
            fly(world, pilots[p], start, &mut draws, settings, false)
        })
        .collect();
    let mut it = flights.into_iter();
    (0..starts.len())
        .map(|_| (0..pilots.len()).map(|_| it.by_ref().take(trials as usize).collect()).collect())
        .collect()
}

/// Evaluates the prepared methods of `setup` from every start point of its scenario.
pub fn evaluate(setup: &Setup, trials: u32, settings: &SimSettings) -> Result<Vec<Row>, AnalysisError> {
    let world = setup.world();
    // One entry per method, in order: the table's pilot for an MDP method, `None` for greedy.
    let table_pilots = setup
        .methods
        .iter()
        .map(|m| {
            m.mdp
                .as_ref()
                .map(|solved| TablePilot::new(&solved.table, &setup.scenario.platform))
                .transpose()
                .map_err(|source| AnalysisError::Table { method: m.method, source })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let greedy = Greedy::new(&world, settings.mode, settings.decision_period_s);
    let pilots: Vec<(Method, &dyn Pilot)> = setup
        .methods
        .iter()
        .zip(&table_pilots)
        .map(|(m, table)| (m.method, table.as_ref().map_or(&greedy as &dyn Pilot, |p| p as &dyn Pilot)))
        .collect();
    let only: Vec<&dyn Pilot> = pilots.iter().map(|(_, p)| *p).collect();
    let starts = &setup.scenario.starts;
    let flights = fly_all(&world, starts, &only, trials, settings);
    let mut rows = Vec::new();
    for (s, per_pilot) in starts.iter().zip(&flights) {
        for ((method, _), f) in pilots.iter().zip(per_pilot) {
            rows.push(row(&s.name, *method, f));
        }
    }
    Ok(rows)
}

/// Fills the model columns of the `rows` of `setup` (matched by start name and method): for every MDP
/// method, the arrival DP of its plan with the mission limit `limit_h` (the methods in parallel).
pub fn add_model_predictions(setup: &Setup, limit_h: f64, rows: &mut [Row]) {
    let models: Vec<Option<(&crate::pipeline::Plan, Arrival)>> = setup
        .methods
        .par_iter()
        .map(|m| m.mdp.as_ref().map(|s| (&s.plan, arrival(&s.plan.mdp, &s.plan.solution.policy, limit_h, limit_h))))
        .collect();
    for r in rows.iter_mut() {
        let model = setup.methods.iter().zip(&models).find(|(m, _)| m.method == r.method);
        let start = setup.scenario.starts.iter().find(|s| s.name == r.start);
        if let (Some((_, Some((plan, arrival)))), Some(start)) = (model, start) {
            let g = &plan.geometry;
            let cell = g.cell(g.column(start.cell[0], start.cell[1]), usize::from(g.station_layer));
            r.model_aft_h = arrival.expected_h(cell);
            r.model_success_rate = Some(arrival.within_limit[cell]);
        }
    }
}

/// Table 5 as Markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| start | method | AFT (h) | σ (h) | SR (%) | trials | mean cost (h) | model AFT (h) | model SR (%) |\n",
    );
    out.push_str("|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    let num = |x: f64| if x.is_finite() { format!("{x:.2}") } else { "–".to_string() };
    let model = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or("–".to_string(), f);
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.0} | {} | {} | {} | {} |\n",
            r.start,
            r.method,
            num(r.aft_h),
            num(r.std_h),
            100.0 * r.success_rate,
            r.trials,
            num(r.mean_cost_h),
            model(r.model_aft_h, &num),
            model(r.model_success_rate, &|p| format!("{:.0}", 100.0 * p)),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::simulate::End;

    fn flight(end: End, hours: f64) -> Flight {
        Flight { end, hours, decisions: 1, track: Vec::new() }
    }

    #[test]
    fn statistics_of_successful_flights_and_the_cost_with_the_failure_penalty() {
        let flights =
            [flight(End::Goal, 2.0), flight(End::Goal, 4.0), flight(End::OffGrid, 1.0), flight(End::TimeLimit, 30.0)];
        let r = row("SP1", Method::Greedy, &flights);
        assert_eq!((r.start.as_str(), r.method, r.trials, r.successes), ("SP1", Method::Greedy, 4, 2));
        assert_eq!(r.aft_h, 3.0);
        assert!((r.std_h - 2f64.sqrt()).abs() < 1e-12, "sample standard deviation");
        assert_eq!(r.success_rate, 0.5);
        assert_eq!(r.mean_cost_h, (2.0 + 4.0 + 201.0 + 230.0) / 4.0);
        let none = row("SP1", Method::Mdp3d, &flights[2..]);
        assert!(none.aft_h.is_nan() && none.std_h.is_nan());
        assert_eq!(row("SP1", Method::Mdp3d, &flights[..1]).std_h, 0.0);
        let text = markdown(&[r, none.clone()]);
        assert!(text.contains("| SP1 | greedy | 3.00 | 1.41 | 50 | 4 | 109.25 | – | – |"), "{text}");
        assert!(text.contains("| SP1 | 3d-mdp | – | – | 0 | 2 |"), "{text}");
        let modelled = Row { model_aft_h: Some(7.126), model_success_rate: Some(0.876), ..none };
        assert!(markdown(&[modelled]).contains("| 7.13 | 88 |"), "model columns");
    }
}
