//! Optimal paths and the launch-point ranking (paper §5.1.2 and §5.2.2, Tables 3–4).
//!
//! For every start point and plan: the policy's most likely path ([`super::paths`]: its nodes, number of
//! altitude changes and summed hop times), and from the arrival DP ([`super::reach`]) the expected flight
//! time `E[T | T ≤ mission limit]` from the start cell at the station altitude (averaged over the wind
//! sector observed at launch) and the probabilities of arriving within the mission limit and within the
//! reach deadline. The ranking orders the start points by expected flight
//! time, shortest first; start points from which the goal is never reached come last.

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

/// Ranks the rows of one plan by expected flight time (shortest first; never-reached last, then by name).
pub fn ranking(rows: &[PathRow]) -> Vec<Rank> {
    let mut order: Vec<&PathRow> = rows.iter().collect();
    order.sort_by(|a, b| {
        let key = |r: &PathRow| r.expected_h.unwrap_or(f64::INFINITY);
        key(a).total_cmp(&key(b)).then_with(|| a.start.cmp(&b.start))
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
