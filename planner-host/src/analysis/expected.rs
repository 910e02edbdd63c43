//! Policy evaluation of a fixed policy on the MDP's own Markov chain: the probability of ever reaching
//! the goal and the expected flight time, per state.
//!
//! The chain is the model's: from state `s = (cell, k)` the policy's action `a = (h, v)` moves to the
//! neighbour in sector `d` with probability `P(d | s, h)` (the MDP's Monte Carlo estimate), to the layer
//! `next_layer(s, a)`, and the next observed sector `k'` follows `P(k' | j)`; every hop lasts the
//! action's expected hop time δt̂ (Eq. 17, the same number the rewards use). The goal column is
//! absorbing (reached), leaving the grid is absorbing (failed), and a policy may also circle forever.
//!
//! **Definition of the expected flight time.** `expected_h(s) = E[T | the flight reaches the goal]`,
//! the mean time of the flights that do arrive (with no deadline), computed as `M(s) / P(s)` from
//! `P(s) = Pr(reach)` and `M(s) = E[T · 1{reach}]`, which satisfy
//! `P(s) = Σ_d P(d) W_P(j_d)` and `M(s) = Σ_d P(d) (δt̂ · W_P(j_d) + W_M(j_d))` with the sector-averaged
//! cell values `W(j) = Σ_k' P(k' | j) · (·)(j, k')`. This is the `time` cost's policy evaluation
//! restricted to the arriving flights: it does not mix hours with the −200 failure penalty, and it is
//! finite even where some flights never arrive. A cell's value averages over its observed sector:
//! `P(cell) = Σ_k P(k | cell) P(cell, k)` and `expected_h(cell) = Σ_k P(k|cell) M(cell, k) / P(cell)`.
//!
//! Both are solved by Gauss–Seidel sweeps from `P = M = 0` (monotone increasing to the solution), until
//! the largest change is below [`TOLERANCE`] or after [`MAX_SWEEPS`] sweeps.

use crate::mdp::Mdp;
use serde::Serialize;

/// Stop when no value changes by more than this in a sweep.
pub const TOLERANCE: f64 = 1e-10;
/// Sweep cap.
pub const MAX_SWEEPS: u32 = 100_000;

/// The evaluation of a policy.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PolicyEval {
    /// Per state: probability of ever reaching the goal.
    pub reach: Vec<f64>,
    /// Per state: `E[T · 1{reach}]`, hours.
    pub time_mass_h: Vec<f64>,
    /// Per cell: `Σ_k P(k|cell) reach(cell, k)`.
    pub cell_reach: Vec<f64>,
    /// Per cell: `Σ_k P(k|cell) time_mass(cell, k)`, hours.
    pub cell_time_mass_h: Vec<f64>,
    /// Sweeps done.
    pub sweeps: u32,
}

impl PolicyEval {
    /// `E[T | reach]` of a cell, hours; `None` if the goal is never reached from it.
    pub fn expected_h(&self, cell: usize) -> Option<f64> {
        let p = self.cell_reach[cell];
        (p > 1e-12).then(|| self.cell_time_mass_h[cell] / p)
    }

    /// `E[T | reach]` of a state, hours; `None` if the goal is never reached from it.
    pub fn expected_state_h(&self, s: usize) -> Option<f64> {
        let p = self.reach[s];
        (p > 1e-12).then(|| self.time_mass_h[s] / p)
    }
}

/// Evaluates `policy` (one action per state, `None` at terminal states) on `mdp`.
pub fn evaluate_policy(mdp: &Mdp, policy: &[Option<u8>]) -> PolicyEval {
    let g = mdp.geometry();
    let columns = g.columns();
    let cells = g.cells();
    let mut reach = vec![0.0; g.states()];
    let mut mass = vec![0.0; g.states()];
    let mut cell_reach = vec![0.0; cells];
    let mut cell_mass = vec![0.0; cells];
    for cell in 0..cells {
        if mdp.is_goal_column(cell % columns) {
            cell_reach[cell] = 1.0;
            reach[g.state(cell, 0)..g.state(cell + 1, 0)].fill(1.0);
        }
    }
    let mut sweeps = 0;
    while sweeps < MAX_SWEEPS {
        sweeps += 1;
        let mut change: f64 = 0.0;
        for cell in 0..cells {
            if mdp.is_goal_column(cell % columns) {
                continue;
            }
            let (mut wp, mut wm) = (0.0, 0.0);
            for (k, &w) in mdp.observation_mass(cell).iter().enumerate() {
                let s = g.state(cell, k);
                let (p, m) = match mdp.policy_step(s, policy) {
                    Some(step) => {
                        let hop = f64::from(step.hop_h);
                        (step.expect(|j| cell_reach[j]), step.expect(|j| hop * cell_reach[j] + cell_mass[j]))
                    }
                    None => (0.0, 0.0),
                };
                change = change.max((p - reach[s]).abs()).max((m - mass[s]).abs());
                reach[s] = p;
                mass[s] = m;
                wp += w * p;
                wm += w * m;
            }
            cell_reach[cell] = wp;
            cell_mass[cell] = wm;
        }
        if change < TOLERANCE {
            break;
        }
    }
    PolicyEval { reach, time_mass_h: mass, cell_reach, cell_time_mass_h: cell_mass, sweeps }
}
