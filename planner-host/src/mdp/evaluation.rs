//! Policy evaluation, the cheap sweeps of modified policy iteration (`solve/mod.rs`): one policy's rows
//! copied out of the MDP ([`PolicyRows`]) and the sweep `V'(s) = Q(s, π(s))` from them
//! ([`Mdp::evaluate`]).
//!
//! An evaluation sweep is one pass over the states. It reads the cell values `W` of its input per cell
//! ([`EvaluationW`]: 4 851 numbers on the default 3D grid, which stay in the cache) rather than gathered
//! per cell as the Bellman sweep reads them, and it writes the `W` of its output as it goes, a cell's
//! nine states together, so the next evaluation sweep needs no pass of its own to make them. The rows
//! and the neighbours are read with their sectors in the order 0, 2, 4, 6, 1, 3, 5, 7, so that the
//! products pair up lane by lane (as in the AVX2 Bellman kernel, `mdp/sweep/avx2.rs`), and the loop is
//! compiled for the widest vector unit ([`with_simd`]). The arithmetic is [`Mdp::q`]'s for the
//! policy's action, so are the values, bit for bit (docs/speed.md: 0.42 ms an evaluation sweep of the
//! default 3D MDP a state at a time with a gather pass of its own, now 0.16 ms: `examples/evaluation_timing.rs`).

use super::actions::{self, ACTIONS, HORIZONTAL};
use super::simd::with_simd;
use super::{Mdp, INTERLEAVED, INVALID};
use crate::wind::uncertain::OBSERVATIONS;
use rayon::prelude::*;

/// One policy's rows of the MDP, copied out contiguously for policy-evaluation sweeps: per state the
/// chosen action's movement probabilities (sectors in the order [`INTERLEAVED`]), next layer ([`INVALID`] for terminal states) and reward —
/// 37 bytes a state, where the full rows are about 510. Evaluation sweeps are limited by memory
/// traffic, so streaming these instead of picking one action out of each full row is several times
/// faster.
#[derive(Clone, Debug, Default)]
pub struct PolicyRows {
    prob: Vec<[f32; 8]>,
    next_layer: Vec<u8>,
    reward: Vec<f32>,
    /// The policy the rows are of: [`Mdp::policy_rows`] copies again only the states whose action
    /// changed (few, once value iteration is under way).
    policy: Vec<Option<u8>>,
}

/// Cells a task of [`Mdp::evaluate`] takes (576 states).
pub(super) const CELLS: usize = 64;

impl Mdp {
    /// Makes `out` the rows of `policy` (one action per state, `None` for terminal states), copying
    /// only the states whose action differs from the policy `out` was made for.
    pub fn policy_rows(&self, policy: &[Option<u8>], out: &mut PolicyRows) {
        // States a task; each task reads its states' own stretch of the full rows.
        const STATES: usize = 512;
        let states = self.states();
        assert_eq!(policy.len(), states);
        if out.policy.len() != states {
            // Rows of no policy yet: every state's, made in parallel straight into fresh memory (a
            // zeroed copy first was a one-thread pass over 1.6 MB of new pages on the default 3D MDP).
            let (prob, (next_layer, reward)) =
                policy.par_iter().enumerate().with_min_len(STATES).map(|(s, &a)| self.policy_row(s, a)).unzip();
            *out = PolicyRows { prob, next_layer, reward, policy: policy.to_vec() };
            return;
        }
        let copies = (out.prob.par_chunks_mut(STATES), out.next_layer.par_chunks_mut(STATES));
        let copies = (copies.0, copies.1, out.reward.par_chunks_mut(STATES));
        let policies = (policy.par_chunks(STATES), out.policy.par_chunks_mut(STATES));
        (policies.into_par_iter(), copies.into_par_iter()).into_par_iter().enumerate().for_each(
            |(chunk, ((policy, of), (prob, layer, reward)))| {
                for (i, (&a, of)) in policy.iter().zip(of).enumerate() {
                    if a == *of {
                        continue;
                    }
                    *of = a;
                    let (p, (l, r)) = self.policy_row(chunk * STATES + i, a);
                    (prob[i], layer[i], reward[i]) = (p, l, r);
                }
            },
        );
    }

    /// State `s`'s row under action `a` (none for `None` or a not-allowed action): its movement
    /// probabilities in the order [`INTERLEAVED`], next layer ([`INVALID`] for none) and reward.
    #[inline]
    fn policy_row(&self, s: usize, a: Option<u8>) -> ([f32; 8], (u8, f32)) {
        let a = a.map(usize::from).filter(|&a| a < ACTIONS && self.next_layer[s * ACTIONS + a] != INVALID);
        match a {
            Some(a) => (
                INTERLEAVED.map(|d| self.prob[s * HORIZONTAL + a / actions::VERTICAL].0[d]),
                (self.next_layer[s * ACTIONS + a], self.reward[s * ACTIONS + a]),
            ),
            None => ([0.0; 8], (INVALID, 0.0)),
        }
    }

    /// The `W` of `value` (the numbers [`Mdp::cell_values`] makes first), as an evaluation sweep reads
    /// them: the input of the first evaluation sweep after a Bellman sweep.
    pub fn evaluation_w(&self, value: &[f64]) -> EvaluationW {
        let (columns, cells) = (self.geometry.columns(), self.geometry.cells());
        assert_eq!(value.len(), self.states());
        let mut w = vec![0.0; cells / columns * (columns + 1)];
        w.par_chunks_mut(columns + 1).enumerate().for_each(|(layer, w)| {
            for (column, w) in w[..columns].iter_mut().enumerate() {
                let cell = layer * columns + column;
                *w = self.w_of(cell, &value[cell * OBSERVATIONS..(cell + 1) * OBSERVATIONS]);
            }
        });
        EvaluationW { w, columns }
    }

    /// One policy-evaluation sweep, in parallel: `next(s) = R + γ·Σ_d P(d)·W(j_d, layer)` of the
    /// action of `rows`' policy, 0 for a terminal state ([`Mdp::q`] of that action, bit for bit), from
    /// `w`, the `W` of the values before ([`Mdp::evaluation_w`], or the `w_next` of the sweep before);
    /// writes `w_next`, the `W` of `next`.
    pub fn evaluate(&self, rows: &PolicyRows, w: &EvaluationW, gamma: f64, next: &mut [f64], w_next: &mut EvaluationW) {
        let columns = self.geometry.columns();
        let (states, cells) = (self.states(), self.geometry.cells());
        assert!(rows.policy.len() == states && next.len() == states);
        assert!(w.w.len() == cells / columns * (columns + 1) && w_next.w.len() == w.w.len());
        let w = &w.w;
        // A layer of `w_next` at a time, so that its zero slot is never written.
        let layers = (next.par_chunks_mut(columns * OBSERVATIONS), w_next.w.par_chunks_mut(columns + 1));
        layers.into_par_iter().enumerate().for_each(|(layer, (next, w_next))| {
            let first = layer * columns;
            let tasks = (next.par_chunks_mut(CELLS * OBSERVATIONS), w_next[..columns].par_chunks_mut(CELLS));
            tasks.into_par_iter().enumerate().for_each(|(task, (next, w_next))| {
                with_simd(
                    #[inline(always)]
                    || {
                        for (k, (next, w_next)) in next.chunks_mut(OBSERVATIONS).zip(w_next).enumerate() {
                            let column = task * CELLS + k;
                            let cell = first + column;
                            // Off the grid (`OFF_GRID`, `u32::MAX`) is the layer's zero slot, `columns`.
                            let neighbour = &self.neighbour[column];
                            let n: [usize; 8] =
                                std::array::from_fn(|i| neighbour[INTERLEAVED[i]].min(columns as u32) as usize);
                            let at = cell * OBSERVATIONS..(cell + 1) * OBSERVATIONS;
                            let rows =
                                rows.prob[at.clone()].iter().zip(&rows.next_layer[at.clone()]).zip(&rows.reward[at]);
                            for (v, ((prob, &layer), &reward)) in next.iter_mut().zip(rows) {
                                *v = if layer == INVALID {
                                    0.0
                                } else {
                                    let w = &w[usize::from(layer) * (columns + 1)..][..columns + 1];
                                    q_interleaved(prob, std::array::from_fn(|i| w[n[i]]), reward, gamma)
                                };
                            }
                            *w_next = self.w_of(cell, next);
                        }
                    },
                )
            });
        });
    }
}

/// The cell values `W` of one evaluation sweep's input or output: per layer, `W` of its columns and
/// one +0 slot after them for "off the grid" (so a neighbour is read without a branch).
#[derive(Clone, Debug)]
pub struct EvaluationW {
    w: Vec<f64>,
    columns: usize,
}

impl EvaluationW {
    /// `W(cell)`.
    pub fn of(&self, cell: usize) -> f64 {
        self.w[cell / self.columns * (self.columns + 1) + cell % self.columns]
    }
}

/// `R + γ·dot8(P, g)` ([`Mdp::q`]) from the row `p` and the neighbours' `W` `g`, both with their sectors
/// in the order [`INTERLEAVED`]: lane `k` of the first sums is `m_{2k} + m_{2k+1}`, and the rest is
/// `dot8`'s pairwise order, `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))`.
#[inline(always)]
fn q_interleaved(p: &[f32; 8], g: [f64; 8], reward: f32, gamma: f64) -> f64 {
    let s: [f64; 4] = std::array::from_fn(|k| f64::from(p[k]) * g[k] + f64::from(p[k + 4]) * g[k + 4]);
    f64::from(reward) + gamma * ((s[0] + s[1]) + (s[2] + s[3]))
}
