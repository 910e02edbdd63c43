//! Optimal paths and the launch-point ranking (paper §5.1.2 and §5.2.2, Tables 3–4).
//!
//! For every start point and plan: the policy's most likely path ([`super::paths`]: its nodes, number of
//! altitude changes and summed hop times), and from the arrival DP ([`super::reach`]) the expected flight
//! time `E[T | T ≤ mission limit]` from the start cell at the station altitude (averaged over the wind
//! sector observed at launch) and the probabilities of arriving within the mission limit and within the
//! reach deadline.
//!
//! **The ranking** ([`ranking`]) is for a flight team choosing where to launch: first the probability of
//! arriving within the reach deadline, highest first, compared in whole percentage points (as printed,
//! two decimals: closer probabilities are within the Monte Carlo model's own error, whose transition
//! probabilities have standard errors up to 0.016 at N = 1000, so the time decides between them); then
//! the expected flight time `E[T | T ≤ mission limit]`, shortest first; then the name. A start that
//! arrives in 39 % of flights therefore ranks below one that arrives in 81 %, however fast its few
//! arrivals are: a mean over the flights that arrive says nothing about how many do. (The `time`
//! objective's expected cost, hours plus 200 per failure, would mix the two with an arbitrary exchange
//! rate; the lexicographic order needs none, and both of its figures are printed for every start.)

use super::paths::{most_likely_path, LikelyPath, PathEnd};
use super::reach::arrival;
use crate::pipeline::Plan;
use serde::Serialize;

/// One row of Tables 3–4.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PathRow {
    /// Start point name.
    pub start: String,
    /// The plan's label, e.g. `2D u_max 2` or `3D u_max 5`.
    pub config: String,
    /// Path nodes (start and end included).
    pub nodes: usize,
    /// Altitude changes along the path.
    pub altitude_changes: usize,
    /// Flight time of the most likely path, h.
    pub path_h: f64,
    /// How the most likely path ends.
    pub end: PathEnd,
    /// `E[T | T ≤ mission limit]` from the start, h (`None` if no flight arrives in time).
    pub expected_h: Option<f64>,
    /// Probability of reaching it within the mission limit.
    pub prob_within_limit: f64,
    /// Probability of reaching it within the deadline.
    pub prob_within_deadline: f64,
    /// The path itself.
    pub path: LikelyPath,
}

/// The rows of one plan, one per start point of its scenario.
pub fn path_rows(plan: &Plan, config: &str, deadline_h: f64) -> Vec<PathRow> {
    let mdp = &plan.mdp;
    let g = &plan.geometry;
    let arrival = arrival(mdp, &plan.solution.policy, deadline_h, plan.scenario.evaluation.mission_limit_h);
    let layer = g.station_layer;
    plan.scenario
        .starts
        .iter()
        .map(|s| {
            let path = most_likely_path(mdp, &plan.solution, s.cell, layer);
            let cell = g.cell(g.column(s.cell[0], s.cell[1]), usize::from(layer));
            PathRow {
                start: s.name.clone(),
                config: config.to_string(),
                nodes: path.nodes.len(),
                altitude_changes: path.altitude_changes(),
                path_h: path.hours,
                end: path.end,
                expected_h: arrival.expected_h(cell),
                prob_within_limit: arrival.within_limit[cell],
                prob_within_deadline: arrival.within_deadline[cell],
                path,
            }
        })
        .collect()
}

/// One entry of the launch-point ranking.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Rank {
    /// 1 = best.
    pub rank: usize,
    /// Start point name.
    pub start: String,
    /// `E[T | T ≤ mission limit]`, h.
    pub expected_h: Option<f64>,
    /// Probability of reaching the goal within the deadline.
    pub prob_within_deadline: f64,
}

/// The probability of a row as the ranking compares it: whole percentage points (see the module doc).
fn percent(p: f64) -> i64 {
    (100.0 * p).round() as i64
}

/// Ranks the rows of one plan (see the module doc): higher probability of arriving within the deadline
/// (in whole percentage points) first, then shorter expected flight time (never-arriving last), then name.
pub fn ranking(rows: &[PathRow]) -> Vec<Rank> {
    let mut order: Vec<&PathRow> = rows.iter().collect();
    order.sort_by(|a, b| {
        let time = |r: &PathRow| r.expected_h.unwrap_or(f64::INFINITY);
        percent(b.prob_within_deadline)
            .cmp(&percent(a.prob_within_deadline))
            .then_with(|| time(a).total_cmp(&time(b)))
            .then_with(|| a.start.cmp(&b.start))
    });
    order
        .iter()
        .enumerate()
        .map(|(i, r)| Rank {
            rank: i + 1,
            start: r.start.clone(),
            expected_h: r.expected_h,
            prob_within_deadline: r.prob_within_deadline,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row with only the figures the ranking reads.
    fn row(start: &str, expected_h: Option<f64>, prob_within_deadline: f64) -> PathRow {
        PathRow {
            start: start.to_string(),
            config: "3D u_max 5".to_string(),
            nodes: 1,
            altitude_changes: 0,
            path_h: 0.0,
            end: PathEnd::Goal,
            expected_h,
            prob_within_limit: prob_within_deadline,
            prob_within_deadline,
            path: LikelyPath { nodes: Vec::new(), hours: 0.0, end: PathEnd::Goal },
        }
    }

    fn names(ranks: &[Rank]) -> Vec<&str> {
        ranks.iter().map(|r| r.start.as_str()).collect()
    }

    #[test]
    fn probability_of_arriving_in_time_ranks_before_the_expected_time() {
        // The two criteria disagree: FAST's few arrivals are quick, SURE arrives far more often.
        let rows = [row("FAST", Some(6.0), 0.39), row("SURE", Some(14.0), 0.81), row("NEVER", None, 0.0)];
        let ranks = ranking(&rows);
        assert_eq!(names(&ranks), ["SURE", "FAST", "NEVER"]);
        assert_eq!(ranks.iter().map(|r| r.rank).collect::<Vec<_>>(), [1, 2, 3]);
        assert_eq!((ranks[0].expected_h, ranks[0].prob_within_deadline), (Some(14.0), 0.81));
        // The order by expected time alone, the one this replaces, would have put FAST first.
        let mut by_time = rows.to_vec();
        by_time.sort_by(|a, b| a.expected_h.unwrap_or(f64::INFINITY).total_cmp(&b.expected_h.unwrap_or(f64::INFINITY)));
        assert_eq!(by_time[0].start, "FAST");
    }

    #[test]
    fn equal_probabilities_to_the_percentage_point_are_ranked_by_expected_time() {
        // 0.996 and 1.0 both print as 1.00: the faster start wins; 0.984 is a point lower and loses.
        let rows = [row("A", Some(9.0), 1.0), row("B", Some(7.0), 0.996), row("C", Some(5.0), 0.984)];
        assert_eq!(names(&ranking(&rows)), ["B", "A", "C"]);
        // Equal in both: by name.
        let rows = [row("Y", Some(7.0), 0.5), row("X", Some(7.0), 0.5)];
        assert_eq!(names(&ranking(&rows)), ["X", "Y"]);
        // Arriving after the deadline only (probability 0 within it) still ranks by time among equals.
        let rows = [row("LATE", Some(25.0), 0.0), row("NONE", None, 0.0), row("LATER", Some(28.0), 0.0)];
        assert_eq!(names(&ranking(&rows)), ["LATE", "LATER", "NONE"]);
    }
}
