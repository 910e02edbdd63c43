//! The MDP of paper §4.3 with the observed wind sector in the state (DESIGN.md §3).
//!
//! A state is `(cell, k)`: column, layer and the sector `k` of the wind measured on board. The goal
//! column (any layer, any sector) is absorbing with value 0; leaving the grid is absorbing failure, its
//! −200 paid in the reward of the hop that leaves. For an action `a = (h, v)` the next column is the
//! neighbour in the sector of the ground velocity (Monte Carlo, [`transitions`]); the layer moves
//! deterministically by `round(rate_v·δt̂/Δz)`; the next observed sector `k'` follows `P(k' | j)` at the
//! new cell. Hence
//! `Q(s, a) = R(s, a) + γ Σ_d P(d | s, h) · W(j_d, layer_a)` with `W(j) = Σ_k' P(k' | j)·V(j, k')`.
//!
//! Storage is compact on purpose: per (state, h) the 8 movement probabilities and δt̂ (f32); per
//! (state, a) the next layer (u8, [`INVALID`] when the action is not allowed) and the reward (f32).
//! Neighbour columns are implicit in the geometry.

pub mod actions;
pub mod reward;
pub mod transitions;

#[cfg(test)]
mod tests;

use crate::grid::Geometry;
use crate::scenario::{Objective, Scenario};
use crate::wind::WindModel;
use actions::{ACTIONS, HORIZONTAL};

/// Marks an action that is not allowed in `next_layer`.
pub const INVALID: u8 = u8::MAX;
/// Largest layer count the compact layout supports.
pub const MAX_LAYERS: usize = 250;

/// The built MDP.
#[derive(Clone, Debug)]
pub struct Mdp {
    /// The discretised space.
    pub geometry: Geometry,
    /// The reward used.
    pub objective: Objective,
    /// Per (state, h): probability of moving into each of the 8 neighbour sectors.
    pub prob: Vec<[f32; 8]>,
    /// Per (state, h): expected hop time δt̂, hours (Eq. 17).
    pub hop_h: Vec<f32>,
    /// Per (state, a): layer after the action, or [`INVALID`].
    pub next_layer: Vec<u8>,
    /// Per (state, a): expected immediate reward.
    pub reward: Vec<f32>,
    /// Per column: neighbour column in each sector, `u32::MAX` off the grid.
    pub neighbour: Vec<[u32; 8]>,
    /// Per cell: `P(k | cell)`.
    pub sector_mass: Vec<[f64; 8]>,
    /// Per column: whether it is the goal.
    pub goal_column: Vec<bool>,
    /// Per column: neighbour columns with off-grid mapped to `columns` (the zero slot of the cell values).
    neighbour_padded: Vec<[u32; 8]>,
}

/// Off-grid marker in [`Mdp::neighbour`].
pub const OFF_GRID: u32 = u32::MAX;

impl Mdp {
    /// Builds the MDP of `scenario` on `geometry` with the wind model (in parallel; see [`transitions`]).
    pub fn build(
        scenario: &Scenario,
        geometry: &Geometry,
        wind: &WindModel,
        objective: Objective,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Mdp {
        transitions::build(scenario, geometry, wind, objective, progress)
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.geometry.states()
    }

    /// Whether state `s` is terminal (its column is the goal).
    pub fn is_terminal(&self, s: usize) -> bool {
        let (column, _) = self.geometry.cell_parts(s / 8);
        self.goal_column[column]
    }

    /// Whether action `a` is allowed in state `s`.
    pub fn is_valid(&self, s: usize, a: usize) -> bool {
        self.next_layer[s * ACTIONS + a] != INVALID
    }

    /// Length of the cell-value buffer of [`Mdp::cell_values`]: one slot per cell plus one zero slot per
    /// layer that off-grid neighbours point at (so the backup needs no branch for them).
    pub fn cell_values_len(&self) -> usize {
        self.geometry.layers() * (self.geometry.columns() + 1)
    }

    /// `W(j) = Σ_k P(k | j)·V(j, k)` for every cell, at `layer·(columns + 1) + column`; the slot
    /// `layer·(columns + 1) + columns` is 0 (off the grid: the failure is already in the reward).
    pub fn cell_values(&self, value: &[f64], out: &mut [f64]) {
        use rayon::prelude::*;
        let columns = self.geometry.columns();
        out.par_chunks_mut(columns + 1).enumerate().for_each(|(layer, row)| {
            for (column, w) in row.iter_mut().enumerate() {
                *w = if column == columns {
                    0.0
                } else {
                    let cell = self.geometry.cell(column, layer);
                    let mass = &self.sector_mass[cell];
                    let v = &value[cell * 8..cell * 8 + 8];
                    (0..8).map(|k| mass[k] * v[k]).sum()
                };
            }
        });
    }

    /// `Q(s, a)` from the cell values `w` of [`Mdp::cell_values`], or `None` if `a` is not allowed.
    #[inline]
    pub fn q(&self, s: usize, a: usize, w: &[f64], gamma: f64) -> Option<f64> {
        let layer = self.next_layer[s * ACTIONS + a];
        if layer == INVALID {
            return None;
        }
        let column = (s / 8) % self.geometry.columns();
        let future = self.future(&self.prob[s * HORIZONTAL + a / actions::VERTICAL], column, layer, w);
        Some(f64::from(self.reward[s * ACTIONS + a]) + gamma * future)
    }

    /// `Σ_d P(d)·W(neighbour_d, layer)`.
    #[inline(always)]
    fn future(&self, prob: &[f32; 8], column: usize, layer: u8, w: &[f64]) -> f64 {
        let stride = self.geometry.columns() + 1;
        let row = &w[usize::from(layer) * stride..(usize::from(layer) + 1) * stride];
        let nbr = &self.neighbour_padded[column];
        let mut sum = 0.0;
        for d in 0..8 {
            sum += f64::from(prob[d]) * row[nbr[d] as usize];
        }
        sum
    }

    /// The best allowed action of `s` and its value (ties go to the lowest action index), from the cell
    /// values `w` of [`Mdp::cell_values`]; `None` for terminal states.
    #[inline]
    pub fn best(&self, s: usize, w: &[f64], gamma: f64) -> Option<(usize, f64)> {
        let column = (s / 8) % self.geometry.columns();
        let layers = &self.next_layer[s * ACTIONS..(s + 1) * ACTIONS];
        let rewards = &self.reward[s * ACTIONS..(s + 1) * ACTIONS];
        let mut best: Option<(usize, f64)> = None;
        for h in 0..HORIZONTAL {
            let prob = &self.prob[s * HORIZONTAL + h];
            for v in 0..actions::VERTICAL {
                let a = h * actions::VERTICAL + v;
                if layers[a] == INVALID {
                    continue;
                }
                let q = f64::from(rewards[a]) + gamma * self.future(prob, column, layers[a], w);
                if best.is_none_or(|(_, b)| q > b) {
                    best = Some((a, q));
                }
            }
        }
        best
    }
}
