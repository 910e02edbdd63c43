//! Regional reachability (paper §5.1.1 and §5.2.1, Table 2): from which cells at the station altitude
//! does the policy reach the goal within the deadline with at least the required probability?
//!
//! **Method: exact dynamic programming over (state, elapsed-time bin)** on the MDP's own Markov chain
//! (the chain of [`super::expected`]; no simulation). Time is cut into bins of [`BIN_H`] hours and each
//! hop's expected time δt̂ is rounded to the nearest whole number of bins (at least one). With
//! `R_n(s)` the probability of reaching the goal within `n` bins from `s`,
//! `R_n(goal) = 1`, and otherwise `R_n(s) = Σ_d P(d | s, h) · Σ_k' P(k' | j_d) · R_{n−b(s)}(j_d, k')`
//! (0 when `n < b(s)`, 0 off the grid), computed for `n = 0 … deadline/BIN_H`. The only approximation
//! is the rounding of hop times: at most half a bin (0.01 h) per hop, so a few hundredths of an hour
//! over a whole flight.
//!
//! A cell's probability averages over the wind sector observed at launch:
//! `P(cell) = Σ_k P(k | cell) R(cell, k)`. A cell is *reachable* when `P(cell) ≥ reach_probability`;
//! the share is over the `nx·ny − 1` cells other than the goal. The expected flight time of a cell is
//! [`super::expected`]'s `E[T | reach]` (no deadline).

use super::expected::{evaluate_policy, PolicyEval};
use crate::mdp::actions::{split, ACTIONS, HORIZONTAL};
use crate::mdp::{Mdp, OFF_GRID};
use crate::pipeline::Plan;
use rayon::prelude::*;
use serde::Serialize;

/// Width of a time bin, hours.
pub const BIN_H: f64 = 0.02;

/// Per state, the probability of reaching the goal within `deadline_h` under `policy`.
pub fn reach_within(mdp: &Mdp, policy: &[Option<u8>], deadline_h: f64) -> Vec<f64> {
    let g = &mdp.geometry;
    let columns = g.columns();
    let cells = g.cells();
    let bins = (deadline_h / BIN_H).round().max(0.0) as usize;
    // Per state: hop length in bins, or 0 for terminal / no action.
    let hop_bins: Vec<usize> = (0..cells * 8)
        .map(|s| match policy[s] {
            Some(a) => {
                let (h, _) = split(usize::from(a));
                ((f64::from(mdp.hop_h[s * HORIZONTAL + h]) / BIN_H).round() as usize).max(1)
            }
            None => 0,
        })
        .collect();
    // history[n][cell] = Σ_k P(k|cell) R_n(cell, k).
    let mut history: Vec<Vec<f64>> = Vec::with_capacity(bins + 1);
    let mut state_now = vec![0.0; cells * 8];
    for n in 0..=bins {
        state_now.par_chunks_mut(8).enumerate().with_min_len(64).for_each(|(cell, out)| {
            let column = cell % columns;
            if mdp.goal_column[column] {
                out.fill(1.0);
                return;
            }
            for (k, r) in out.iter_mut().enumerate() {
                let s = cell * 8 + k;
                let b = hop_bins[s];
                *r = match policy[s] {
                    Some(a) if b <= n => {
                        let a = usize::from(a);
                        let (h, _) = split(a);
                        let prob = &mdp.prob[s * HORIZONTAL + h];
                        let base = usize::from(mdp.next_layer[s * ACTIONS + a]) * columns;
                        let w = &history[n - b];
                        let mut r = 0.0;
                        for (d, &nb) in mdp.neighbour[column].iter().enumerate() {
                            if nb != OFF_GRID && prob[d] != 0.0 {
                                r += f64::from(prob[d]) * w[base + nb as usize];
                            }
                        }
                        r
                    }
                    _ => 0.0,
                };
            }
        });
        let cell_now: Vec<f64> =
            (0..cells).map(|cell| (0..8).map(|k| mdp.sector_mass[cell][k] * state_now[cell * 8 + k]).sum()).collect();
        history.push(cell_now);
    }
    state_now
}

/// Reachability of one plan, per column at the station layer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReachMap {
    /// u_max of the plan, m/s.
    pub umax_mps: f64,
    /// Grid size.
    pub nx: u16,
    /// Grid size.
    pub ny: u16,
    /// Per column (`iy·nx + ix`): probability of reaching the goal within the deadline.
    pub prob_within_deadline: Vec<f64>,
    /// Per column: probability of ever reaching the goal.
    pub prob_ever: Vec<f64>,
    /// Per column: `E[T | reach]`, hours (`None` where the goal is never reached).
    pub expected_h: Vec<Option<f64>>,
    /// Per column: whether it counts as reachable.
    pub reachable: Vec<bool>,
    /// Goal column.
    pub goal: [u16; 2],
}

/// One row of Table 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReachRow {
    /// u_max, m/s.
    pub umax_mps: f64,
    /// Reachable cells (the goal excluded).
    pub reachable: usize,
    /// Cells counted (`nx·ny − 1`).
    pub cells: usize,
    /// `reachable / cells`.
    pub share: f64,
    /// Mean of `E[T | reach]` over the reachable cells, hours.
    pub mean_expected_h: f64,
    /// Largest `E[T | reach]` over the reachable cells, hours.
    pub max_expected_h: f64,
}

/// Reachability of a solved plan at its station layer.
pub fn reach_map(plan: &Plan, deadline_h: f64, probability: f64) -> (ReachMap, PolicyEval) {
    let mdp = &plan.mdp;
    let g = &plan.geometry;
    let within = reach_within(mdp, &plan.solution.policy, deadline_h);
    let eval = evaluate_policy(mdp, &plan.solution.policy);
    let layer = usize::from(g.station_layer);
    let mut map = ReachMap {
        umax_mps: plan.scenario.platform.umax_mps,
        nx: g.grid.nx,
        ny: g.grid.ny,
        prob_within_deadline: Vec::new(),
        prob_ever: Vec::new(),
        expected_h: Vec::new(),
        reachable: Vec::new(),
        goal: [g.goal.0, g.goal.1],
    };
    for column in 0..g.columns() {
        let cell = g.cell(column, layer);
        let p: f64 = (0..8).map(|k| mdp.sector_mass[cell][k] * within[cell * 8 + k]).sum();
        map.prob_within_deadline.push(p);
        map.prob_ever.push(eval.cell_reach[cell]);
        map.expected_h.push(eval.expected_h(cell));
        // A tiny tolerance so that a probability of exactly the threshold, rounded, still counts.
        map.reachable.push(!g.is_goal(column) && p >= probability - 1e-12);
    }
    (map, eval)
}

impl ReachMap {
    /// The Table 2 row of this map.
    pub fn row(&self) -> ReachRow {
        let goal = usize::from(self.goal[1]) * usize::from(self.nx) + usize::from(self.goal[0]);
        let cells = self.reachable.len() - 1;
        let times: Vec<f64> = (0..self.reachable.len())
            .filter(|&c| c != goal && self.reachable[c])
            .filter_map(|c| self.expected_h[c])
            .collect();
        let reachable = self.reachable.iter().filter(|&&r| r).count();
        ReachRow {
            umax_mps: self.umax_mps,
            reachable,
            cells,
            share: reachable as f64 / cells.max(1) as f64,
            mean_expected_h: if times.is_empty() { f64::NAN } else { times.iter().sum::<f64>() / times.len() as f64 },
            max_expected_h: times.iter().copied().fold(f64::NAN, f64::max),
        }
    }
}
