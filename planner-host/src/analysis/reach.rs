//! Regional reachability (paper §5.1.1 and §5.2.1, Table 2) and the expected flight time: from which
//! cells at the station altitude does the policy reach the goal within the deadline with at least the
//! required probability, and how long do the flights that arrive take?
//!
//! **Method: exact dynamic programming over (state, elapsed-time bin)** on the MDP's own Markov chain
//! (no simulation). The chain is the model's: from state `s = (cell, k)` the policy's action
//! `a = (h, v)` moves to the neighbour in sector `d` with probability `P(d | s, h)`, to the layer
//! `next_layer(s, a)`, the next observed sector `k'` follows `P(k' | j)`, and the hop lasts the action's
//! expected hop time δt̂ (Eq. 17, the number the rewards use). Time is cut into bins of [`BIN_H`] hours
//! and each δt̂ is rounded to the nearest whole number of bins (at least one). With `R_n(s)` the
//! probability of reaching the goal within `n` bins from `s`: `R_n(goal) = 1`, and otherwise
//! `R_n(s) = Σ_d P(d | s, h) · Σ_k' P(k' | j_d) · R_{n−b(s)}(j_d, k')` (0 when `n < b(s)`, 0 off the
//! grid), for `n = 0 … max(deadline, mission limit)/BIN_H`. The only approximation is the rounding of
//! hop times: at most half a bin (0.01 h) per hop, a few hundredths of an hour over a flight.
//!
//! **Expected flight time** (per cell): `E[T | T ≤ mission limit]`, the mean time of the flights that
//! arrive within the mission limit: the model's counterpart of the simulators' AFT (Table 5), read
//! off the same DP as `Σ_n t_n (R_n − R_{n−1}) / R_N`. Flights that would arrive later, or never, are
//! failures, as in the simulators; so the number is finite wherever some flights arrive, and does not
//! mix hours with the −200 failure penalty. ([`super::expected`] gives the no-deadline version.)
//!
//! A cell's values average over the wind sector observed at launch: `P(cell) = Σ_k P(k | cell)
//! R(cell, k)`, and likewise the time mass. A cell is *reachable* when `P(cell) ≥ reach_probability`
//! within the deadline; the share is over the `nx·ny − 1` cells other than the goal.

use crate::mdp::Mdp;
use crate::pipeline::Plan;
use crate::wind::uncertain::OBSERVATIONS;
use rayon::prelude::*;
use serde::Serialize;

/// Width of a time bin, hours.
pub const BIN_H: f64 = 0.02;

/// Arrival probabilities and times of a policy, per cell (sector-averaged, see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Arrival {
    /// Deadline, h.
    pub deadline_h: f64,
    /// Mission limit, h.
    pub limit_h: f64,
    /// Per cell: probability of arriving within the deadline.
    pub within_deadline: Vec<f64>,
    /// Per cell: probability of arriving within the mission limit.
    pub within_limit: Vec<f64>,
    /// Per cell: `E[T · 1{T ≤ limit}]`, h.
    pub time_mass_h: Vec<f64>,
}

impl Arrival {
    /// `E[T | T ≤ limit]` of a cell, hours; `None` if no flight arrives within the limit.
    pub fn expected_h(&self, cell: usize) -> Option<f64> {
        let p = self.within_limit[cell];
        (p > 1e-12).then(|| self.time_mass_h[cell] / p)
    }
}

/// Hop length of each state under `policy`, in bins of [`BIN_H`]: δt̂ rounded, at least one bin (0 for
/// terminal states).
fn hop_bins(mdp: &Mdp, policy: &[Option<u8>]) -> Vec<usize> {
    (0..mdp.states())
        .map(|s| mdp.policy_step(s, policy).map_or(0, |step| ((f64::from(step.hop_h) / BIN_H).round() as usize).max(1)))
        .collect()
}

/// The bins of the DP for a deadline and a mission limit: `(deadline, limit, last bin)`.
pub fn bins(deadline_h: f64, limit_h: f64) -> (usize, usize, usize) {
    let deadline_bins = (deadline_h / BIN_H).round().max(0.0) as usize;
    let limit_bins = (limit_h / BIN_H).round().max(0.0) as usize;
    (deadline_bins, limit_bins, deadline_bins.max(limit_bins))
}

/// Rows of per-cell values the DP keeps at once for its longest hop `longest_bins` over `bins` bins:
/// `R_n` reads `R_{n−b}` for `1 ≤ b ≤ longest`, so `longest + 1` rows (a ring) are enough, whatever the
/// horizon; never more than the `bins + 1` of the whole history. (At least two once there is a second
/// bin: the time mass reads row `n − 1` after row `n` is written.)
pub fn ring_rows(longest_bins: usize, bins: usize) -> usize {
    longest_bins.max(1).min(bins) + 1
}

/// Runs the DP of the module doc for `policy` on `mdp`. It keeps per-cell rows `Σ_k P(k|cell) R_n(cell,
/// k)` only for the last `longest hop + 1` bins ([`ring_rows`]), row `n` in slot `n mod rows`, so its
/// memory does not grow with the deadline or the mission limit; the arithmetic is that of the full
/// history, so are the numbers.
pub fn arrival(mdp: &Mdp, policy: &[Option<u8>], deadline_h: f64, limit_h: f64) -> Arrival {
    let g = mdp.geometry();
    let columns = g.columns();
    let cells = g.cells();
    let (deadline_bins, limit_bins, bins) = bins(deadline_h, limit_h);
    let hop_bins = hop_bins(mdp, policy);
    let rows = ring_rows(hop_bins.iter().copied().max().unwrap_or(0), bins);
    // ring[n % rows][cell] = Σ_o P(o|cell) R_n(cell, o).
    let mut ring: Vec<Vec<f64>> = vec![vec![0.0; cells]; rows];
    let mut state_now = vec![0.0; g.states()];
    let mut time_mass = vec![0.0; cells];
    let mut within_deadline = vec![0.0; cells];
    let mut within_limit = vec![0.0; cells];
    for n in 0..=bins {
        let now = n % rows;
        let ring_ref = &ring;
        state_now.par_chunks_mut(OBSERVATIONS).enumerate().with_min_len(64).for_each(|(cell, out)| {
            if mdp.is_goal_column(cell % columns) {
                out.fill(1.0);
                return;
            }
            for (k, r) in out.iter_mut().enumerate() {
                let s = g.state(cell, k);
                let b = hop_bins[s];
                // b = 0: no action (terminal); b > n: the hop cannot end within n bins.
                *r = match (1..=n).contains(&b).then(|| mdp.policy_step(s, policy)).flatten() {
                    Some(step) => {
                        // Row n − b is slot (n − b) mod rows, from slot n mod rows without a division.
                        let w = &ring_ref[if b <= now { now - b } else { now + rows - b }];
                        step.expect(|j| w[j])
                    }
                    _ => 0.0,
                };
            }
        });
        let before = n.checked_sub(1).map(|m| m % rows);
        for cell in 0..cells {
            let mass = mdp.observation_mass(cell);
            ring[now][cell] = (0..OBSERVATIONS).map(|o| mass[o] * state_now[g.state(cell, o)]).sum();
        }
        if let Some(before) = before.filter(|_| n <= limit_bins) {
            let t = n as f64 * BIN_H;
            for cell in 0..cells {
                if !mdp.is_goal_column(cell % columns) {
                    time_mass[cell] += t * (ring[now][cell] - ring[before][cell]);
                }
            }
        }
        if n == deadline_bins {
            within_deadline.clone_from(&ring[now]);
        }
        if n == limit_bins {
            within_limit.clone_from(&ring[now]);
        }
    }
    Arrival { deadline_h, limit_h, within_deadline, within_limit, time_mass_h: time_mass }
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
    /// Per column: probability of reaching the goal within the mission limit.
    pub prob_within_limit: Vec<f64>,
    /// Per column: `E[T | T ≤ mission limit]`, hours (`None` where no flight arrives in time).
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
    /// Mean of `E[T | T ≤ limit]` over the reachable cells, hours.
    pub mean_expected_h: f64,
    /// Largest `E[T | T ≤ limit]` over the reachable cells, hours.
    pub max_expected_h: f64,
}

/// Reachability of a solved plan at its station layer (deadline and probability from the caller, the
/// mission limit from the plan's scenario).
pub fn reach_map(plan: &Plan, deadline_h: f64, probability: f64) -> (ReachMap, Arrival) {
    let mdp = &plan.mdp;
    let g = &plan.geometry;
    let arrival = arrival(mdp, &plan.solution.policy, deadline_h, plan.scenario.evaluation.mission_limit_h);
    let layer = usize::from(g.station_layer);
    let mut map = ReachMap {
        umax_mps: plan.scenario.platform.umax_mps,
        nx: g.grid.nx,
        ny: g.grid.ny,
        prob_within_deadline: Vec::new(),
        prob_within_limit: Vec::new(),
        expected_h: Vec::new(),
        reachable: Vec::new(),
        goal: [g.goal.0, g.goal.1],
    };
    for column in 0..g.columns() {
        let cell = g.cell(column, layer);
        let p = arrival.within_deadline[cell];
        map.prob_within_deadline.push(p);
        map.prob_within_limit.push(arrival.within_limit[cell]);
        map.expected_h.push(arrival.expected_h(cell));
        // A tiny tolerance so that a probability of exactly the threshold, rounded, still counts.
        map.reachable.push(!g.is_goal(column) && p >= probability - 1e-12);
    }
    (map, arrival)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::expected::evaluate_policy;
    use crate::scenario::{Mode, Objective, Scenario};

    fn small_plan() -> Plan {
        let text = crate::scenario::DEFAULT_TOML
            .replace("nx = 21 ", "nx = 9 ")
            .replace("ny = 21 ", "ny = 9 ")
            .replace("goal = [10, 10]", "goal = [4, 4]")
            .replace("samples = 1000", "samples = 200")
            .replace("cell = [3, 15]", "cell = [3, 6]")
            .replace("cell = [16, 6]", "cell = [7, 6]")
            .replace("cell = [17, 14]", "cell = [8, 5]");
        let scenario = Scenario::from_toml(&text, "test").unwrap();
        Plan::run(&scenario, Mode::TwoD, Objective::Time, crate::pipeline::Progress::Hidden).unwrap()
    }

    /// The DP of the module doc with the whole time history `R_n` per state, written from the
    /// definition: the reference the ring of [`arrival`] must equal bit for bit.
    fn full_history(mdp: &Mdp, policy: &[Option<u8>], deadline_bins: usize, limit_bins: usize) -> [Vec<f64>; 3] {
        let g = mdp.geometry();
        let (states, cells) = (g.states(), g.cells());
        let goal = |s: usize| mdp.is_goal_column(g.cell_parts(g.state_parts(s).0).0);
        // cell_r[n][cell] = Σ_k P(k | cell) R_n(cell, k), for every n from 0.
        let mut cell_r: Vec<Vec<f64>> = Vec::new();
        for n in 0..=deadline_bins.max(limit_bins) {
            let r: Vec<f64> = (0..states)
                .map(|s| {
                    if goal(s) {
                        return 1.0;
                    }
                    let Some(step) = policy[s].and_then(|a| mdp.step(s, usize::from(a))) else {
                        return 0.0;
                    };
                    let b = ((f64::from(step.hop_h) / BIN_H).round() as usize).max(1);
                    if b > n {
                        return 0.0;
                    }
                    let mut sum = 0.0;
                    for d in 0..8 {
                        if let (true, Some(j)) = (step.prob[d] != 0.0, step.next_cell(d)) {
                            sum += f64::from(step.prob[d]) * cell_r[n - b][j];
                        }
                    }
                    sum
                })
                .collect();
            cell_r.push(
                (0..cells)
                    .map(|c| mdp.observation_mass(c).iter().enumerate().map(|(k, m)| m * r[g.state(c, k)]).sum())
                    .collect(),
            );
        }
        let mut time_mass = vec![0.0; cells];
        for (c, mass) in time_mass.iter_mut().enumerate() {
            if !goal(g.state(c, 0)) {
                for n in 1..=limit_bins {
                    *mass += n as f64 * BIN_H * (cell_r[n][c] - cell_r[n - 1][c]);
                }
            }
        }
        [cell_r[deadline_bins].clone(), cell_r[limit_bins].clone(), time_mass]
    }

    #[test]
    fn the_ring_of_the_longest_hop_gives_the_full_history_numbers_bit_for_bit() {
        let plan = small_plan();
        let policy = &plan.solution.policy;
        let longest = hop_bins(&plan.mdp, policy).into_iter().max().unwrap();
        for (deadline_h, limit_h) in [(20.0, 30.0), (30.0, 20.0), (0.5, 3.0)] {
            let (deadline_bins, limit_bins, all) = bins(deadline_h, limit_h);
            if deadline_h > 1.0 {
                // The ring wraps many times over such horizons: it is the longest hop, not the horizon.
                assert!(ring_rows(longest, all) == longest + 1 && 5 * (longest + 1) < all + 1, "{longest} {all}");
            }
            let ring = arrival(&plan.mdp, policy, deadline_h, limit_h);
            let [within_deadline, within_limit, time_mass] = full_history(&plan.mdp, policy, deadline_bins, limit_bins);
            assert_eq!(ring.within_deadline, within_deadline, "{deadline_h} {limit_h}");
            assert_eq!(ring.within_limit, within_limit, "{deadline_h} {limit_h}");
            assert_eq!(ring.time_mass_h, time_mass, "{deadline_h} {limit_h}");
            if deadline_h > 1.0 {
                assert!(within_limit.iter().any(|&p| p > 0.0 && p < 1.0), "a case with partial arrival");
            }
        }
        // Shorter horizons than the longest hop keep no more rows than the history has.
        assert_eq!(ring_rows(longest, 3), 4);
        assert_eq!(ring_rows(0, 0), 1);
    }

    #[test]
    fn a_long_limit_matches_the_no_deadline_policy_evaluation() {
        let plan = small_plan();
        let policy = &plan.solution.policy;
        let long = arrival(&plan.mdp, policy, 20.0, 400.0);
        let eval = evaluate_policy(&plan.mdp, policy);
        for cell in 0..plan.geometry.cells() {
            assert!((long.within_limit[cell] - eval.cell_reach[cell]).abs() < 1e-6, "cell {cell}");
            if eval.cell_reach[cell] > 1e-3 {
                let (a, b) = (long.expected_h(cell).unwrap(), eval.expected_h(cell).unwrap());
                // Only the rounding of hop times to 0.02 h bins differs.
                assert!((a - b).abs() < 0.05 + 0.01 * b, "cell {cell}: {a} vs {b}");
            }
            // Probabilities grow with the time allowed.
            assert!(long.within_deadline[cell] <= long.within_limit[cell] + 1e-12);
        }
    }
}
