//! The MDP of paper §4.3 with the observed wind in the state (docs/architecture.md §3).
//!
//! A state is `(cell, o)`: column, layer and the observation `o` of the wind measured on board — its
//! sector `0..8`, or calm (`o = 8`) below the calm threshold. The goal column (any layer, any
//! observation) is absorbing with value 0; leaving the grid is absorbing failure, its
//! −200 paid in the reward of the hop that leaves. For an action `a = (h, v)` the next column is the
//! neighbour in the sector of the ground velocity (Monte Carlo, [`transitions`]); the layer moves
//! deterministically by `round(rate_v·δt̂/Δz)`; the next observation `o'` follows `P(o' | j)` at the
//! new cell. Hence
//! `Q(s, a) = R(s, a) + γ Σ_d P(d | s, h) · W(j_d, layer_a)` with `W(j) = Σ_o' P(o' | j)·V(j, o')`.
//!
//! Storage is compact on purpose: per (state, h) the 8 movement probabilities and δt̂ (f32); per
//! (state, a) the next layer (u8, [`INVALID`] when the action is not allowed) and the reward (f32).
//! Neighbour columns are implicit in the geometry. The layout is private to this module: outside it the
//! MDP is read through [`Mdp::step`] (one allowed action of one state as the chain sees it, [`Step`]),
//! [`Mdp::policy_step`] (a policy's chain), and the hot loops of the solver ([`Mdp::best`], [`Mdp::q`],
//! [`Mdp::cell_values`], [`Mdp::policy_rows`], and [`sweep`], the same backup as [`Mdp::best`] in
//! AVX-512 and AVX2 intrinsics), which index the arrays directly.

pub mod actions;
#[allow(unsafe_code)]
mod draws_avx2;
mod evaluation;
mod movement;
pub mod quadrature;
pub mod reward;
pub mod sampling;
#[allow(unsafe_code)]
pub mod simd;
#[allow(unsafe_code)]
pub(crate) mod sweep;
pub mod transitions;

#[cfg(test)]
mod tests;
pub mod timed;

use crate::grid::Geometry;
use crate::scenario::{Objective, Scenario};
use crate::wind::uncertain::OBSERVATIONS;
use crate::wind::WindModel;
use actions::{ACTIONS, HORIZONTAL};
pub use evaluation::{EvaluationW, PolicyRows};
pub(crate) use movement::MovementBuffers;

/// Marks an action that is not allowed in `next_layer`.
pub const INVALID: u8 = u8::MAX;
pub use crate::limits::MAX_LAYERS;
const _: () = assert!(MAX_LAYERS < INVALID as usize, "a layer index must fit in u8 beside INVALID");

/// The built MDP. Its arrays are private to `mdp/`: the layout (per (state, h), per (state, a), per
/// column, per cell; docs/architecture.md §3) is read through [`Mdp::step`], [`Step`] and the accessors
/// below, so that it can change without touching the analyses.
#[derive(Clone, Debug)]
pub struct Mdp {
    /// The discretised space.
    geometry: Geometry,
    /// The reward used.
    objective: Objective,
    /// Per (state, h): probability of moving into each of the 8 neighbour sectors.
    prob: Vec<MovementRow>,
    /// Per (state, h): expected hop time δt̂, hours (Eq. 17).
    hop_h: Vec<f32>,
    /// Per (state, a): layer after the action, or [`INVALID`].
    next_layer: Vec<u8>,
    /// Per (state, a): expected immediate reward.
    reward: Vec<f32>,
    /// Per column: neighbour column in each sector, [`OFF_GRID`] off the grid.
    neighbour: Vec<[u32; 8]>,
    /// Per cell: `P(o | cell)` of the nine observations.
    observation_mass: Vec<[f64; OBSERVATIONS]>,
    /// Per column: whether it is the goal.
    goal_column: Vec<bool>,
}

/// One allowed action `a = (h, v)` of one state `s`, as the Markov chain sees it: the movement
/// probabilities `P(d | s, h)` (Eq. 15), the expected hop time δt̂ (Eq. 17), the reward (Eq. 16–22)
/// and the layer it reaches; [`Step::next_cell`] and [`Step::successors`] name the cells it moves to.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    /// `P(d | s, h)` per movement sector `d`.
    pub prob: &'a [f32; 8],
    /// Expected hop time δt̂, hours.
    pub hop_h: f32,
    /// Expected immediate reward.
    pub reward: f32,
    /// The layer after the action.
    pub layer: usize,
    /// `layer · columns`: the first cell of that layer.
    base: usize,
    /// The neighbour columns of the state's column.
    neighbour: &'a [u32; 8],
}

impl Step<'_> {
    /// The cell the hop reaches in movement sector `d` (at [`Step::layer`]), `None` off the grid.
    #[inline(always)]
    pub fn next_cell(&self, d: usize) -> Option<usize> {
        match self.neighbour[d] {
            OFF_GRID => None,
            n => Some(self.base + n as usize),
        }
    }

    /// `(P(d | s, h), next cell)` of every sector `d` with a non-zero probability that stays on the grid,
    /// in sector order: the chain's successor cells (the rest of the mass leaves the grid and fails).
    #[inline(always)]
    pub fn successors(&self) -> impl Iterator<Item = (f64, usize)> + '_ {
        (0..8).filter(|&d| self.prob[d] != 0.0).filter_map(|d| Some((f64::from(self.prob[d]), self.next_cell(d)?)))
    }

    /// `Σ_d P(d | s, h) · f(j_d)` over [`Step::successors`], summed in sector order: the one-hop
    /// expectation of a per-cell quantity on the policy's chain (0 for the off-grid mass).
    #[inline(always)]
    pub fn expect(&self, mut f: impl FnMut(usize) -> f64) -> f64 {
        let mut sum = 0.0;
        for (p, j) in self.successors() {
            sum += p * f(j);
        }
        sum
    }
}

/// The cell values of one sweep: `W` per cell and, per cell, its 8 neighbours' `W` at the same layer.
#[derive(Clone, Debug)]
pub struct CellValues {
    w: Vec<f64>,
    gathered: Vec<Neighbours>,
    /// `gathered` again, each row's sectors in the order 0, 2, 4, 6, 1, 3, 5, 7: the AVX2 kernel's
    /// (`mdp/sweep/avx2.rs`), whose products of a row then pair up by vertical additions.
    interleaved: Vec<Neighbours>,
    /// Whether every `W` is +0 (the values of `V = 0`, the first sweep's): then every future is +0
    /// and the vector sweeps ([`Mdp::sweep_vector`]) read only the rewards.
    zero: bool,
}

/// The sectors of a row of [`CellValues`]'s second copy, in its order.
pub(crate) const INTERLEAVED: [usize; 8] = [0, 2, 4, 6, 1, 3, 5, 7];

/// One cell's 8 neighbour values `W(j_d)`, aligned to a cache line: the sweep loads a row as one
/// vector, and a row across two lines is two loads (with the rows at 16 bytes past a page, as a fresh
/// allocation puts them, every row was: a sweep took 1.2 times as long, docs/speed.md).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(crate) struct Neighbours(pub(crate) [f64; 8]);

/// The 8 movement probabilities `P(d | s, h)` of one (state, h), aligned to 32 bytes so that a row never
/// lies across two cache lines (see [`Neighbours`]).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct MovementRow(pub(crate) [f32; 8]);

impl CellValues {
    /// `W(cell)`.
    pub fn of(&self, cell: usize) -> f64 {
        self.w[cell]
    }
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

    /// The discretised space the MDP is built on.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The reward it was built with.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// `P(o | cell)`: the distribution of the observation in `cell`, the eight sectors and calm
    /// (docs/architecture.md §3).
    pub fn observation_mass(&self, cell: usize) -> &[f64; OBSERVATIONS] {
        &self.observation_mass[cell]
    }

    /// Whether `column` is the goal (absorbing at every layer).
    pub fn is_goal_column(&self, column: usize) -> bool {
        self.goal_column[column]
    }

    /// Whether state `s` is terminal (its column is the goal).
    pub fn is_terminal(&self, s: usize) -> bool {
        let (column, _) = self.geometry.cell_parts(s / OBSERVATIONS);
        self.goal_column[column]
    }

    /// Action `a` of state `s` as the chain sees it, or `None` if it is not allowed there (terminal
    /// states allow none).
    #[inline(always)]
    pub fn step(&self, s: usize, a: usize) -> Option<Step<'_>> {
        let layer = self.next_layer[s * ACTIONS + a];
        if layer == INVALID {
            return None;
        }
        let (h, _) = actions::split(a);
        let columns = self.geometry.columns();
        let layer = usize::from(layer);
        Some(Step {
            prob: &self.prob[s * HORIZONTAL + h].0,
            hop_h: self.hop_h[s * HORIZONTAL + h],
            reward: self.reward[s * ACTIONS + a],
            layer,
            base: layer * columns,
            neighbour: &self.neighbour[(s / OBSERVATIONS) % columns],
        })
    }

    /// The step of `policy`'s action in `s` (one action per state, `None` at terminal states): the
    /// policy's Markov chain, which the analyses walk (docs/architecture.md §7).
    #[inline(always)]
    pub fn policy_step(&self, s: usize, policy: &[Option<u8>]) -> Option<Step<'_>> {
        self.step(s, usize::from(policy[s]?))
    }

    /// Whether action `a` is allowed in state `s`.
    pub fn is_valid(&self, s: usize, a: usize) -> bool {
        self.next_layer[s * ACTIONS + a] != INVALID
    }

    /// An all-zero [`CellValues`] for this MDP (the values of `V = 0`).
    pub fn new_cell_values(&self) -> CellValues {
        CellValues {
            w: vec![0.0; self.geometry.cells()],
            gathered: vec![Neighbours::default(); self.geometry.cells()],
            interleaved: vec![Neighbours::default(); self.geometry.cells()],
            zero: true,
        }
    }

    /// `W(j) = Σ_o P(o | j)·V(j, o)` for every cell, then gathered per cell as the 8 neighbours' `W` at
    /// the same layer (0 off the grid: the failure is already in the reward), so that each backup reads
    /// 8 contiguous numbers (docs/architecture.md §3).
    pub fn cell_values(&self, value: &[f64], out: &mut CellValues) {
        use rayon::prelude::*;
        let columns = self.geometry.columns();
        // One task a layer: a cell's neighbours are in its own layer, so each layer's `W` and gathered
        // rows need nothing from the others (one parallel pass, not two, on the default grid's layers
        // of 441 cells). A layer of more than `SPLIT` cells is split again, its `W` first (a single
        // layer of millions of cells, as in a large 2D plan, would otherwise run on one thread).
        const SPLIT: usize = 4096;
        (out.w.par_chunks_mut(columns), out.gathered.par_chunks_mut(columns), out.interleaved.par_chunks_mut(columns))
            .into_par_iter()
            .enumerate()
            .for_each(|(layer, (w, gathered, interleaved))| {
                let first = layer * columns;
                w.par_iter_mut().enumerate().with_min_len(SPLIT).for_each(|(column, w)| {
                    let cell = first + column;
                    *w = self.w_of(cell, &value[cell * OBSERVATIONS..(cell + 1) * OBSERVATIONS]);
                });
                let w = &*w;
                (gathered, interleaved).into_par_iter().enumerate().with_min_len(SPLIT).for_each(
                    |(column, (g, interleaved))| {
                        g.0 = self.gather(column, w);
                        interleaved.0 = INTERLEAVED.map(|d| g.0[d]);
                    },
                );
            });
        // Bits, not `== 0.0`: a −0 in `W` can make a product −0, and `R + (−0)` keeps a reward's −0.
        out.zero = out.w.iter().all(|w| w.to_bits() == 0);
    }

    /// `W(cell) = Σ_o P(o | cell)·V(cell, o)` from the cell's nine values `v`.
    #[inline(always)]
    fn w_of(&self, cell: usize, v: &[f64]) -> f64 {
        let mass = &self.observation_mass[cell];
        (0..OBSERVATIONS).map(|o| mass[o] * v[o]).sum()
    }

    /// The 8 neighbours' `W` of `column` from its layer's `W` (`w_layer`, one per column), +0 off the
    /// grid.
    #[inline(always)]
    fn gather(&self, column: usize, w_layer: &[f64]) -> [f64; 8] {
        self.neighbour[column].map(|n| if n == OFF_GRID { 0.0 } else { w_layer[n as usize] })
    }

    /// `Q(s, a)` from the cell values of [`Mdp::cell_values`], or `None` if `a` is not allowed.
    #[inline]
    pub fn q(&self, s: usize, a: usize, w: &CellValues, gamma: f64) -> Option<f64> {
        let layer = self.next_layer[s * ACTIONS + a];
        if layer == INVALID {
            return None;
        }
        let column = (s / OBSERVATIONS) % self.geometry.columns();
        let future = self.future(&self.prob[s * HORIZONTAL + a / actions::VERTICAL].0, column, layer, w);
        Some(f64::from(self.reward[s * ACTIONS + a]) + gamma * future)
    }

    /// [`Mdp::q`] of the five actions `(h, v)` of `s`, `None` where not allowed: the same numbers, with
    /// the state's column and the row of `h` found once and each reached layer's sum computed once.
    #[inline]
    pub fn q_vertical(&self, s: usize, h: usize, w: &CellValues, gamma: f64) -> [Option<f64>; actions::VERTICAL] {
        let column = (s / OBSERVATIONS) % self.geometry.columns();
        let prob = self.prob[s * HORIZONTAL + h].0.map(f64::from);
        let mut out = [None; actions::VERTICAL];
        let (mut last_layer, mut future) = (INVALID, 0.0);
        for (v, q) in out.iter_mut().enumerate() {
            let a = actions::action(h, v);
            let layer = self.next_layer[s * ACTIONS + a];
            if layer == INVALID {
                continue;
            }
            if layer != last_layer {
                future = dot8(&prob, &w.gathered[usize::from(layer) * self.geometry.columns() + column].0);
                last_layer = layer;
            }
            *q = Some(f64::from(self.reward[s * ACTIONS + a]) + gamma * future);
        }
        out
    }

    /// `Σ_d P(d)·W(neighbour_d, layer)`.
    #[inline(always)]
    fn future(&self, prob: &[f32; 8], column: usize, layer: u8, w: &CellValues) -> f64 {
        let g = &w.gathered[usize::from(layer) * self.geometry.columns() + column].0;
        dot8(&prob.map(f64::from), g)
    }

    /// The best allowed action of `s` and its value (ties go to the lowest action index), from the cell
    /// values `w` of [`Mdp::cell_values`]; `None` for terminal states.
    #[inline]
    pub fn best(&self, s: usize, w: &CellValues, gamma: f64) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for h in 0..HORIZONTAL {
            // Vertical actions often reach the same layer: `q_vertical` computes each layer's future once.
            for (v, q) in self.q_vertical(s, h, w, gamma).into_iter().enumerate() {
                let Some(q) = q else { continue };
                if best.is_none_or(|(_, b)| q > b) {
                    best = Some((actions::action(h, v), q));
                }
            }
        }
        best
    }
}

impl Mdp {
    /// [`Mdp::best`] for a backup that is affine in `W`: `Q(s, a) = constant[a] + coef[h]·Σ_d P(d | s, h)·W(j_d,
    /// layer_a)` over the allowed actions `a = (h, v)` (the time-aware MDP, docs/architecture.md §12,
    /// where `constant` holds the reward and the later bins' part and `coef[h] = γ·(1 − f)` the weight of
    /// the current bin). Each reached layer's sum is computed once per `h`, and not at all when
    /// `coef[h] = 0`. Ties go to the lowest action index; `None` for terminal states.
    #[inline]
    pub fn best_affine(
        &self,
        s: usize,
        w: &CellValues,
        constant: &[f64; ACTIONS],
        coef: &[f64; HORIZONTAL],
    ) -> Option<(usize, f64)> {
        let column = (s / OBSERVATIONS) % self.geometry.columns();
        let layers = &self.next_layer[s * ACTIONS..(s + 1) * ACTIONS];
        let mut best: Option<(usize, f64)> = None;
        for (h, &weight) in coef.iter().enumerate() {
            let prob = &self.prob[s * HORIZONTAL + h].0;
            let mut last_layer = INVALID;
            let mut future = 0.0;
            for v in 0..actions::VERTICAL {
                let a = h * actions::VERTICAL + v;
                let layer = layers[a];
                if layer == INVALID {
                    continue;
                }
                if layer != last_layer && weight != 0.0 {
                    future = weight * self.future(prob, column, layer, w);
                    last_layer = layer;
                }
                let q = constant[a] + future;
                if best.is_none_or(|(_, b)| q > b) {
                    best = Some((a, q));
                }
            }
        }
        best
    }
}

/// The index of the largest of N probabilities, ties to the lowest index: the most probable class of a
/// distribution (`P(o | cell)` over the nine observations, or `P(d | s, h)` over the 8 sectors), the
/// rule of the most likely path and of the figures' arrows.
pub fn most_probable<T: Copy + PartialOrd, const N: usize>(p: &[T; N]) -> usize {
    let mut best = 0;
    for (k, v) in p.iter().enumerate() {
        if *v > p[best] {
            best = k;
        }
    }
    best
}

/// `Σ_d p_d·g_d` over the 8 neighbours, summed pairwise (`((0+1)+(2+3)) + ((4+5)+(6+7))`): the same
/// order everywhere, so equal inputs give equal values, and four independent products at a time.
#[inline(always)]
fn dot8(p: &[f64; 8], g: &[f64; 8]) -> f64 {
    let m: [f64; 8] = std::array::from_fn(|d| p[d] * g[d]);
    ((m[0] + m[1]) + (m[2] + m[3])) + ((m[4] + m[5]) + (m[6] + m[7]))
}
