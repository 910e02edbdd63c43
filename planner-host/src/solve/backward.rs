//! Backward induction over the time bins of a [`TimedMdp`] (docs/architecture.md §12), for either
//! objective: `time` (expected hours, γ = 1) or `paper` (Eq. 16–22, discounted per hop by γ as the
//! static solver does).
//!
//! `Q_b(s, a) = (1 − f)·[R_b(s, a) + γ Σ_d P_b(d | s, h)·W_{b+k}(j_d)] + f·[R_b(s, a) + γ Σ_d P_b(d | s, h)·W_{b+k+1}(j_d)]`
//! with `(k, f)` the split of the hop's δt̂ ([`advance`]), `R_b`, `P_b` of bin `b`'s MDP, and
//! `W_c(j) = Σ_o P_c(o | j)·V_c(j, o)` with the observation masses of bin `c` (the wind met on arrival).
//! Both brackets are [`Mdp::q`] of the static MDP against the cell values of bin `c`, so no transition
//! arithmetic is repeated here: the part that is fixed while bin `b` is iterated (the reward and the
//! later bins) is computed once per bin from [`Mdp::q`] (`Backup::fixed_part`), and each sweep adds the
//! bin's own term `γ·(1 − f)·Σ_d P_b(d)·W_b(j_d)` with [`Mdp::best_affine`] (`affine_sweep`: on a CPU
//! with AVX2 by the static sweep's AVX2 kernel, `mdp/sweep/avx2.rs`, which gives its bits).
//!
//! * **Beyond the horizon** (`c ≥ bins`): `V = ` [`TERMINAL_VALUE`] (−200, the failure reward of leaving
//!   the grid) for every state, the goal's too: a hop that reaches the goal after the horizon has failed,
//!   as it has in continuous flight and on the flight computer, whose table ends there (the share of a
//!   hop's probability that the clock split puts past the horizon fails).
//! * **Within a bin.** Hops shorter than a bin (`k = 0`) make `V_b` depend on itself with weight
//!   `(1 − f)·γ·P(stay on grid) < 1`, so bin `b`'s values are the fixed point of that contraction: value
//!   iteration within the bin, warm-started from `V_{b+1}`, stopped by the static rule (`max |ΔV| < ε`
//!   or the sweep cap, reported per bin), with `solver.evaluation_sweeps` policy-evaluation sweeps between
//!   Bellman sweeps as in the static solver. Only then does the induction move to bin `b − 1`.
//! * Ties go to the lowest action index; every state is computed independently in a fixed order, so the
//!   result does not depend on the thread count.

use crate::mdp::actions::{ACTIONS, HORIZONTAL, VERTICAL};
use crate::mdp::sweep::{Affine, Isa, Run};
use crate::mdp::timed::{advance, TimedMdp};
use crate::mdp::{CellValues, Mdp};
use crate::scenario::{BeyondHorizon, Convergence};
use chrono::{DateTime, Utc};
use rayon::prelude::*;

/// Value of every state beyond the horizon under `"fail"`: the failure reward of leaving the grid.
pub const TERMINAL_VALUE: f64 = crate::mdp::reward::OFF_GRID;

/// How the fixed point of one bin was reached.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BinStats {
    /// Bellman sweeps within the bin.
    pub sweeps: u32,
    /// Policy-evaluation sweeps within the bin.
    pub evaluation_sweeps: u32,
    /// `max |V_{n+1} − V_n|` of the last Bellman sweep.
    pub residual: f64,
    /// Whether the residual fell below ε before the sweep cap.
    pub converged: bool,
}

/// The solved time-aware MDP: per bin, the action and value of every static state, in the static
/// table's state order (`Geometry::state`), the layout [`crate::solve::Solution::policy`] and the
/// static compile use.
#[derive(Clone, Debug, PartialEq)]
pub struct TimePolicy {
    /// UTC start of bin 0.
    pub epoch: DateTime<Utc>,
    /// Length of one bin, seconds.
    pub bin_s: f64,
    /// γ used.
    pub gamma: f64,
    /// Per bin, the greedy action of every state (`None` in the goal column).
    pub policy: Vec<Vec<Option<u8>>>,
    /// Per bin, the value of every state.
    pub value: Vec<Vec<f64>>,
    /// The value of every state beyond the horizon ([`BeyondHorizon`]).
    pub terminal: Vec<f64>,
    /// Per bin, how its fixed point was reached.
    pub stats: Vec<BinStats>,
}

impl TimePolicy {
    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.policy.len()
    }

    /// The policy of every bin as slices, for an encoder that takes one action array per bin.
    pub fn bin_policies(&self) -> Vec<&[Option<u8>]> {
        self.policy.iter().map(Vec::as_slice).collect()
    }

    /// Whether every bin converged.
    pub fn converged(&self) -> bool {
        self.stats.iter().all(|s| s.converged)
    }
}

/// What one backup reads: bin `b`'s MDP, the cell values of bins `0..=bins` (the last one is beyond the
/// horizon), the bin length and γ.
pub(super) struct Backup<'a> {
    pub(super) mdp: &'a Mdp,
    pub(super) b: usize,
    pub(super) w: &'a [CellValues],
    pub(super) bin_h: f64,
    pub(super) gamma: f64,
}

impl Backup<'_> {
    /// The bins `k` a hop of `hop_h` hours advances the clock by for sure, the two cell values it lands
    /// in and the weight of the second ([`advance`]; indices past the horizon read the terminal values).
    #[inline(always)]
    fn landing(&self, hop_h: f32) -> (usize, &CellValues, &CellValues, f64) {
        let adv = advance(f64::from(hop_h), self.bin_h);
        let last = self.w.len() - 1;
        let first = (self.b + adv.bins).min(last);
        (adv.bins, &self.w[first], &self.w[(first + 1).min(last)], adv.p_next)
    }

    /// [`Backup::landing`] of the hops of horizontal action `h` in `s` (one hop time per (s, h), so one
    /// landing for its five `v`), `None` if no action `(h, ·)` is allowed.
    #[inline(always)]
    fn landing_of(&self, s: usize, h: usize) -> Option<(usize, &CellValues, &CellValues, f64)> {
        let step = (h * VERTICAL..(h + 1) * VERTICAL).find_map(|a| self.mdp.step(s, a))?;
        Some(self.landing(step.hop_h))
    }

    /// `Q_b(s, a)` of the module doc from [`Mdp::q`], `None` when `a` is not allowed in `s`.
    #[inline]
    pub(super) fn q(&self, s: usize, a: usize) -> Option<f64> {
        let step = self.mdp.step(s, a)?;
        let (_, w0, w1, f) = self.landing(step.hop_h);
        let q0 = self.mdp.q(s, a, w0, self.gamma)?;
        if f == 0.0 {
            return Some(q0);
        }
        Some((1.0 - f) * q0 + f * self.mdp.q(s, a, w1, self.gamma)?)
    }

    /// [`Backup::q`] of all 45 actions of `s`, in action order: the same numbers, with each horizontal
    /// action's landing bins found once and its `Q`s against them by [`Mdp::q_vertical`].
    pub(super) fn q_all(&self, s: usize) -> [Option<f64>; ACTIONS] {
        let mut out = [None; ACTIONS];
        for (h, out) in out.chunks_exact_mut(VERTICAL).enumerate() {
            let Some((_, w0, w1, f)) = self.landing_of(s, h) else { continue };
            let q0 = self.mdp.q_vertical(s, h, w0, self.gamma);
            if f == 0.0 {
                out.copy_from_slice(&q0);
                continue;
            }
            let q1 = self.mdp.q_vertical(s, h, w1, self.gamma);
            for ((q, q0), q1) in out.iter_mut().zip(q0).zip(q1) {
                *q = q0.zip(q1).map(|(q0, q1)| (1.0 - f) * q0 + f * q1);
            }
        }
        out
    }

    /// The parts of `Q_b(s, ·)` that do not change while bin `b`'s fixed point is iterated: per action
    /// the reward and the later bins' term, per horizontal action the weight `γ·(1 − f)` of bin `b`'s own
    /// cell values (0 when the hop leaves the bin for sure, `k ≥ 1`). Built from [`Mdp::q`]:
    /// `k = 0`: `(1 − f)·R + f·q(W_{b+1})`; `k ≥ 1`: `(1 − f)·q(W_{b+k}) + f·q(W_{b+k+1})`.
    fn fixed_part(&self, s: usize, constant: &mut [f64; ACTIONS], coef: &mut [f64; HORIZONTAL]) {
        *coef = [0.0; HORIZONTAL];
        for (h, coef) in coef.iter_mut().enumerate() {
            // The landing bins and the `Q`s against them once for the five `v` (`Mdp::q_vertical`:
            // `Mdp::q`'s numbers).
            let Some((k, w0, w1, f)) = self.landing_of(s, h) else { continue };
            let q0 = if k == 0 { [None; VERTICAL] } else { self.mdp.q_vertical(s, h, w0, self.gamma) };
            let q1 = if f == 0.0 { [None; VERTICAL] } else { self.mdp.q_vertical(s, h, w1, self.gamma) };
            for v in 0..VERTICAL {
                let a = h * VERTICAL + v;
                let Some(step) = self.mdp.step(s, a) else { continue };
                let q1 = q1[v].unwrap_or(0.0);
                constant[a] = if k == 0 {
                    *coef = self.gamma * (1.0 - f);
                    (1.0 - f) * f64::from(step.reward) + f * q1
                } else {
                    (1.0 - f) * q0[v].unwrap_or(0.0) + f * q1
                };
            }
        }
    }
}

const CHUNK: usize = 512;

/// The cell values `W_b` of every bin from the values a [`TimePolicy`] stores, and beyond the horizon
/// (index `bins`) the terminal values: what [`Backup`] reads, rebuilt after the induction.
pub(super) fn cell_values_of(timed: &TimedMdp, policy: &TimePolicy) -> Vec<CellValues> {
    let bins = policy.bins();
    let last = timed.mdp(bins - 1);
    let mut w: Vec<CellValues> = (0..=bins).map(|_| last.new_cell_values()).collect();
    for (b, v) in policy.value.iter().enumerate() {
        timed.mdp(b).cell_values(v, &mut w[b]);
    }
    last.cell_values(&policy.terminal, &mut w[bins]);
    w
}

/// The values beyond the horizon under `"fail"`: [`TERMINAL_VALUE`] for every state, the goal's too
/// (an arrival after the horizon is no arrival).
fn terminal_values(mdp: &Mdp) -> Vec<f64> {
    vec![TERMINAL_VALUE; mdp.states()]
}

/// Backward induction over all bins (module doc); `progress` advances once per bin.
pub fn backward_induction(
    timed: &TimedMdp,
    rule: &Convergence,
    evaluation: u32,
    beyond: BeyondHorizon,
    progress: Option<&indicatif::ProgressBar>,
) -> TimePolicy {
    let bins = timed.bins.bins;
    let last = timed.mdp(bins - 1);
    let terminal = match beyond {
        BeyondHorizon::Fail => terminal_values(last),
        BeyondHorizon::Continue => crate::solve::modified_policy_iteration(last, rule, evaluation, None).value,
    };
    let mut w: Vec<CellValues> = (0..=bins).map(|_| last.new_cell_values()).collect();
    last.cell_values(&terminal, &mut w[bins]);
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); bins];
    let mut policies: Vec<Vec<Option<u8>>> = vec![Vec::new(); bins];
    let mut stats = Vec::with_capacity(bins);
    let mut warm = terminal.clone();
    for b in (0..bins).rev() {
        let mdp = timed.mdp(b);
        let (value, policy, stat) = solve_bin(mdp, b, &mut w, warm, timed.bins.bin_h, rule, evaluation);
        warm = value.clone();
        values[b] = value;
        policies[b] = policy;
        stats.push(stat);
        if let Some(bar) = progress {
            bar.inc(1);
        }
    }
    stats.reverse();
    TimePolicy {
        epoch: timed.bins.epoch,
        bin_s: timed.bins.bin_s(),
        gamma: rule.gamma,
        policy: policies,
        value: values,
        terminal,
        stats,
    }
}

/// The fixed point of bin `b` from the warm start `value`; leaves `w[b]` holding its cell values.
fn solve_bin(
    mdp: &Mdp,
    b: usize,
    w: &mut [CellValues],
    mut value: Vec<f64>,
    bin_h: f64,
    rule: &Convergence,
    evaluation: u32,
) -> (Vec<f64>, Vec<Option<u8>>, BinStats) {
    let states = value.len();
    let mut next = vec![0.0; states];
    let mut policy: Vec<Option<u8>> = vec![None; states];
    let mut stat = BinStats { sweeps: 0, evaluation_sweeps: 0, residual: f64::INFINITY, converged: false };
    // The later bins' part of every Q, fixed while this bin's values are iterated.
    let mut constant = vec![[0.0; ACTIONS]; states];
    let mut coef = vec![[0.0; HORIZONTAL]; states];
    {
        let backup = Backup { mdp, b, w: &*w, bin_h, gamma: rule.gamma };
        (constant.par_iter_mut(), coef.par_iter_mut())
            .into_par_iter()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(s, (c, k))| backup.fixed_part(s, c, k));
    }
    while stat.sweeps < rule.max_sweeps {
        mdp.cell_values(&value, &mut w[b]);
        let own = &w[b];
        let terms = FixedParts { constant: &constant, coef: &coef };
        stat.residual = affine_sweep(mdp, own, terms, &value, &mut next, &mut policy, Isa::Avx2.available());
        std::mem::swap(&mut value, &mut next);
        stat.sweeps += 1;
        if stat.residual < rule.epsilon {
            stat.converged = true;
            break;
        }
        for _ in 0..evaluation {
            mdp.cell_values(&value, &mut w[b]);
            let backup = Backup { mdp, b, w: &*w, bin_h, gamma: rule.gamma };
            next.par_iter_mut().enumerate().with_min_len(CHUNK).for_each(|(s, v)| {
                *v = policy[s].and_then(|a| backup.q(s, usize::from(a))).unwrap_or(0.0);
            });
            std::mem::swap(&mut value, &mut next);
            stat.evaluation_sweeps += 1;
        }
    }
    mdp.cell_values(&value, &mut w[b]);
    (value, policy, stat)
}

/// What [`Backup::fixed_part`] made for every state of a bin: per state its constant terms and the weights
/// of the bin's own cell values.
#[derive(Clone, Copy)]
pub(super) struct FixedParts<'a> {
    constant: &'a [[f64; ACTIONS]],
    coef: &'a [[f64; HORIZONTAL]],
}

/// One Bellman sweep of a bin's fixed point: `next(s) = max_a constant[s][a] + coef[s][h]·Σ_d P·W_own`
/// and its argmax in `policy` (`None`, 0, where no action is allowed); returns `max |next − value|`.
/// [`Mdp::best_affine`] per state, or the AVX2 kernel where `vector` (on a CPU with AVX2: the same
/// bits, the test `the_avx2_kernel_sweeps_a_bin_as_best_affine_does`).
pub(super) fn affine_sweep(
    mdp: &Mdp,
    own: &CellValues,
    terms: FixedParts<'_>,
    value: &[f64],
    next: &mut [f64],
    policy: &mut [Option<u8>],
    vector: bool,
) -> f64 {
    let FixedParts { constant, coef } = terms;
    next.par_chunks_mut(CHUNK)
        .zip(policy.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(chunk, (next, policy))| {
            let first = chunk * CHUNK;
            if vector {
                let affine = Some(Affine { constant, coef });
                // γ is not read: the weights hold it.
                let run = Run { first, w: own, gamma: 1.0, value, next: &mut *next, policy: &mut *policy, affine };
                if let Some(residual) = mdp.sweep_vector(Isa::Avx2, run) {
                    return residual;
                }
            }
            let mut residual = 0.0f64;
            for (i, (v, p)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
                let s = first + i;
                (*p, *v) = match mdp.best_affine(s, own, &constant[s], &coef[s]) {
                    Some((a, q)) => (Some(a as u8), q),
                    None => (None, 0.0),
                };
                residual = residual.max((*v - value[s]).abs());
            }
            residual
        })
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
#[path = "backward_tests.rs"]
pub(crate) mod tests;
