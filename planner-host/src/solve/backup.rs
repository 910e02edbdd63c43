//! One Bellman backup of every state (one synchronous value-iteration sweep), by the fastest of three
//! kernels that give the same bits.
//!
//! The sweep computes, for every state `s` and allowed action `a = (h, v)`,
//! `Q(s, a) = R(s, a) + γ·Σ_d P(d | s, h)·W(j_d, layer_a)` (module doc of [`crate::mdp`]) and keeps the
//! largest, ties to the lowest action index — the arithmetic of [`Mdp::best`], operation for operation,
//! so the values and the policy are the same bits (`tests.rs` compares each kernel with [`Mdp::best`]).
//! [`Backup::new`] takes, in this order:
//!
//! 1. **AVX-512** ([`Mdp::sweep_vector`], `mdp/sweep/avx512.rs`) on a CPU with AVX-512 F, BW and VL: all
//!    45 futures of a state, eight at a time, on the MDP's own rows, with no branch per action and no
//!    copy (so at any size, the large scenario's included). It takes 0.43–0.52 of the compact copy's CPU
//!    time a sweep on the machine it was written on (docs/speed.md).
//! 2. **AVX2** (`mdp/sweep/avx2.rs`): the same kernel four actions at a time, on a
//!    CPU with AVX2 but not AVX-512 (most laptops), also without a copy.
//! 3. **The compact copy** (this file) for MDPs of at most [`COMPACT_MAX_STATES`] states, on a CPU
//!    without AVX2. What differs from [`Mdp::best`] is the data it streams:
//!    * Most movement rows have one or two non-zero probabilities (the default 3D MDP: 79 % of its 392 040
//!      rows). Such a row is stored as its sectors and probabilities ([`Row`], 12 bytes instead of 32), and
//!      its future is `p₀·W₀ (+ p₁·W₁)`: the pairwise sum of [`Mdp::best`]'s eight products in which every
//!      other product is an exact zero, so the same number (a zero term adds nothing, in any order).
//!      Rows with three or more go to a dense table and are summed in the full pairwise order.
//!    * `W` is read straight from a per-layer copy with one zero slot per layer for "off the grid", so no
//!      per-cell gather of the eight neighbours is streamed.
//!
//!    The copy costs up to [`BYTES_PER_STATE`] bytes a state (`crate::memory` counts it, [`extra_bytes`])
//!    and is built once per solve, in parallel, from [`Mdp::step`].
//! 4. **[`Mdp::best`]** itself, for an MDP of more than [`COMPACT_MAX_STATES`] states on a CPU without
//!    AVX2: there memory counts more than a sweep's milliseconds (the large scenario must plan in
//!    2 GB), so no copy is made.

use crate::mdp::actions::{ACTIONS, HORIZONTAL, VERTICAL};
use crate::mdp::simd::with_simd;
use crate::mdp::sweep::{Isa, Run};
use crate::mdp::{CellValues, Mdp, INVALID};
use crate::wind::uncertain::OBSERVATIONS;
use rayon::prelude::*;

/// The movement row of one (state, h) for the sweep: up to two `(sector, probability)` pairs, or the
/// index of a dense row.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    /// `n | d₀ << 4 | d₁ << 8` (`n` = 0, 1 or 2 non-zero sectors), or [`DENSE`]` | index` of the row in
    /// [`Backup::dense`].
    head: u32,
    /// The non-zero probabilities, in sector order.
    p: [f32; 2],
}

/// What one chunk of states contributes to the copy (see [`Backup::new`]).
#[derive(Default)]
struct Part {
    /// Per state: its allowed actions.
    count: Vec<u32>,
    action: Vec<u8>,
    layer: Vec<u8>,
    reward: Vec<f32>,
    dense: Vec<[f32; 8]>,
}

/// Flag of a dense [`Row::head`].
const DENSE: u32 = 1 << 31;

/// Most bytes a state adds for the sweep: its nine rows (a dense one each, at worst), next layer and
/// reward per action.
pub const BYTES_PER_STATE: usize = HORIZONTAL * (std::mem::size_of::<Row>() + std::mem::size_of::<[f32; 8]>())
    + std::mem::size_of::<u32>()
    + ACTIONS * (2 * std::mem::size_of::<u8>() + std::mem::size_of::<f32>());

/// The largest MDP, in states, whose sweep gets the compact copy (2²⁰: the 41 × 41 × 13 grid of the
/// scaling table has 196 677 states, the large scenario 1 927 881).
pub const COMPACT_MAX_STATES: usize = 1 << 20;

/// Bytes the sweep may add to an MDP of `states` states and `cells` cells: at most [`BYTES_PER_STATE`]
/// a state and `W` once more per cell for the compact copy, nothing above [`COMPACT_MAX_STATES`]. An
/// upper bound whatever the CPU (the vector kernels make no copy), so that a memory limit accepts or
/// refuses a scenario alike on every machine.
pub fn extra_bytes(states: usize, cells: usize) -> u64 {
    if states > COMPACT_MAX_STATES {
        return 0;
    }
    (states * BYTES_PER_STATE + cells * std::mem::size_of::<f64>()) as u64
}

/// Which code a [`Backup`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernel {
    /// [`Mdp::sweep_vector`] for an instruction set the CPU has, on the MDP's own rows (no copy).
    Vector(Isa),
    /// [`Backup::best`] on the compact copy, compiled for the widest vector unit.
    Compact,
    /// [`Mdp::best`] on the MDP's own rows.
    Direct,
}

impl Kernel {
    /// The fastest kernel this CPU has for an MDP of `states` states (module doc).
    fn choose(states: usize) -> Kernel {
        if let Some(isa) = [Isa::Avx512, Isa::Avx2].into_iter().find(|isa| isa.available()) {
            Kernel::Vector(isa)
        } else if states <= COMPACT_MAX_STATES {
            Kernel::Compact
        } else {
            Kernel::Direct
        }
    }
}

/// The Bellman sweep of one MDP: `V_{n+1}(s) = max_a Q(s, a)` for every state from `V_n`.
#[derive(Debug)]
pub struct Backup<'m> {
    mdp: &'m Mdp,
    /// The code that runs; the compact copy below is made only for [`Kernel::Compact`] (else its arrays
    /// are empty).
    kernel: Kernel,
    /// Per (state, h): the movement row.
    rows: Vec<Row>,
    /// Rows with three or more non-zero probabilities, all eight.
    dense: Vec<[f32; 8]>,
    /// Per state: where its allowed actions start in `action`, `layer` and `reward` (and, last, their
    /// total).
    start: Vec<u32>,
    /// Per allowed (state, a), in state then action order: `a`.
    action: Vec<u8>,
    /// Per allowed (state, a): the next layer.
    layer: Vec<u8>,
    /// Per allowed (state, a): the expected immediate reward.
    reward: Vec<f32>,
    /// Per column: its neighbour column in each sector, `columns` (the zero slot) off the grid.
    neighbour: Vec<[u32; 8]>,
    /// `W` of the current sweep by layer: `layer·(columns + 1) + column`, then a zero.
    w_slots: Vec<f64>,
    /// The MDP's cell values (`W` is computed by [`Mdp::cell_values`], not here).
    w: CellValues,
}

impl<'m> Backup<'m> {
    /// The sweep of `mdp`, the fastest this CPU has: the AVX-512 kernel ([`Mdp::sweep_vector`], no
    /// copy) if it can run it, else the AVX2 one (no copy), else the compact copy
    /// up to [`COMPACT_MAX_STATES`] states, else [`Mdp::best`]. All four give the same bits.
    pub fn new(mdp: &'m Mdp) -> Backup<'m> {
        Backup::with_kernel(mdp, Kernel::choose(mdp.states()))
    }

    /// The sweep of `mdp` on the AVX2 kernel even where AVX-512 would run, for the bench and the
    /// tests; `None` on a CPU without AVX2.
    pub fn avx2(mdp: &'m Mdp) -> Option<Backup<'m>> {
        Isa::Avx2.available().then(|| Backup::with_kernel(mdp, Kernel::Vector(Isa::Avx2)))
    }

    /// The sweep of `mdp` on the compact copy, whatever the CPU has: what [`Backup::new`] gives without
    /// AVX-512, for the bench and the tests.
    pub fn compact(mdp: &'m Mdp) -> Backup<'m> {
        Backup::with_kernel(mdp, Kernel::Compact)
    }

    /// The sweep of `mdp` without the compact copy, on the MDP's own rows ([`Mdp::best`]): what
    /// [`Backup::new`] gives above [`COMPACT_MAX_STATES`] without AVX-512, and the bench's reference.
    pub fn direct(mdp: &'m Mdp) -> Backup<'m> {
        Backup::with_kernel(mdp, Kernel::Direct)
    }

    /// Which code this sweep runs: `"AVX-512 kernel"`, `"AVX2 kernel"`, `"compact copy"` or `"direct"`.
    pub fn kernel_name(&self) -> &'static str {
        match self.kernel {
            Kernel::Vector(Isa::Avx512) => "AVX-512 kernel",
            Kernel::Vector(Isa::Avx2) => "AVX2 kernel",
            Kernel::Compact => "compact copy",
            Kernel::Direct => "direct",
        }
    }

    /// The sweep of `mdp` with `kernel`, making the compact copy if it needs it.
    fn with_kernel(mdp: &'m Mdp, kernel: Kernel) -> Backup<'m> {
        if kernel != Kernel::Compact {
            let w = mdp.new_cell_values();
            let (rows, dense, start, action, layer, reward, neighbour) = Default::default();
            return Backup { mdp, kernel, rows, dense, start, action, layer, reward, neighbour, w_slots: vec![], w };
        }
        let states = mdp.states();
        let geometry = mdp.geometry();
        let columns = geometry.columns();
        let neighbour =
            (0..columns).map(|c| std::array::from_fn(|d| geometry.neighbour(c, d).unwrap_or(columns) as u32)).collect();
        let mut rows = vec![Row::default(); states * HORIZONTAL];
        // Per chunk of states: its allowed actions and its dense rows, numbered in state order after.
        const CHUNK: usize = 512;
        let parts: Vec<Part> = rows
            .par_chunks_mut(CHUNK * HORIZONTAL)
            .enumerate()
            .map(|(chunk, rows)| {
                let mut part = Part::default();
                for i in 0..rows.len() / HORIZONTAL {
                    let s = chunk * CHUNK + i;
                    part.count.push(0);
                    for h in 0..HORIZONTAL {
                        let mut prob = None;
                        for v in 0..VERTICAL {
                            let a = h * VERTICAL + v;
                            if let Some(step) = mdp.step(s, a) {
                                part.action.push(a as u8);
                                part.layer.push(step.layer as u8);
                                part.reward.push(step.reward);
                                *part.count.last_mut().expect("pushed") += 1;
                                prob = Some(*step.prob);
                            }
                        }
                        let Some(prob) = prob else { continue };
                        let nonzero: Vec<usize> = (0..8).filter(|&d| prob[d] != 0.0).collect();
                        rows[i * HORIZONTAL + h] = if nonzero.len() <= 2 {
                            let mut row = Row { head: nonzero.len() as u32, p: [0.0; 2] };
                            for (k, &d) in nonzero.iter().enumerate() {
                                row.head |= (d as u32) << (4 + 4 * k);
                                row.p[k] = prob[d];
                            }
                            row
                        } else {
                            part.dense.push(prob);
                            Row { head: DENSE | (part.dense.len() - 1) as u32, p: [0.0; 2] }
                        };
                    }
                }
                part
            })
            .collect();
        let mut offset = 0u32;
        for (chunk, part) in rows.chunks_mut(CHUNK * HORIZONTAL).zip(&parts) {
            for row in chunk.iter_mut().filter(|r| r.head & DENSE != 0) {
                row.head += offset;
            }
            offset += part.dense.len() as u32;
        }
        let mut start = Vec::with_capacity(states + 1);
        let mut total = 0u32;
        start.push(0);
        for count in parts.iter().flat_map(|p| &p.count) {
            total += count;
            start.push(total);
        }
        let dense = parts.iter().flat_map(|p| p.dense.iter().copied()).collect();
        let action = parts.iter().flat_map(|p| p.action.iter().copied()).collect();
        let layer = parts.iter().flat_map(|p| p.layer.iter().copied()).collect();
        let reward = parts.iter().flat_map(|p| p.reward.iter().copied()).collect();
        let w_slots = vec![0.0; geometry.layers() * (columns + 1)];
        Backup { mdp, kernel, rows, dense, start, action, layer, reward, neighbour, w_slots, w: mdp.new_cell_values() }
    }

    /// Bytes one sweep reads and writes: the compact rows, next layers and rewards, the values read
    /// (twice: for `W` and for the residual), written and the policy, and per cell its observation
    /// masses and `W` (written by [`Mdp::cell_values`], copied, read), the gathered neighbour values
    /// and their second copy in the AVX2 kernel's order (both written, one read).
    pub fn bytes_per_sweep(&self) -> usize {
        use std::mem::size_of_val;
        let states = self.mdp.states();
        let cells = self.mdp.geometry().cells();
        size_of_val(&self.rows[..])
            + size_of_val(&self.dense[..])
            + size_of_val(&self.start[..])
            + size_of_val(&self.action[..])
            + size_of_val(&self.layer[..])
            + size_of_val(&self.reward[..])
            + states * (3 * 8 + 2)
            + cells * (OBSERVATIONS * 8 + 3 * 8 * 8 + 3 * 8)
            // Without the copy: the MDP's own rows (8 probabilities per h; next layer and reward per a).
            + if self.kernel == Kernel::Compact { 0 } else { states * (HORIZONTAL * 32 + ACTIONS * 5) }
    }

    /// `(dense rows, all rows)`: how many (state, h) rows have three or more non-zero probabilities.
    #[cfg(test)]
    pub(super) fn row_counts(&self) -> (usize, usize) {
        (self.dense.len(), self.rows.len())
    }

    /// One sweep: `next(s) = max_a Q(s, a)` and its argmax in `policy` (`None` at terminal states, whose
    /// value is 0); returns `max_s |next(s) − value(s)|`.
    pub fn sweep(&mut self, gamma: f64, value: &[f64], next: &mut [f64], policy: &mut [Option<u8>]) -> f64 {
        let geometry = self.mdp.geometry();
        let columns = geometry.columns();
        self.mdp.cell_values(value, &mut self.w);
        for (cell, slot) in (0..if self.kernel == Kernel::Compact { geometry.cells() } else { 0 }).map(|cell| {
            let (column, layer) = geometry.cell_parts(cell);
            (cell, layer * (columns + 1) + column)
        }) {
            self.w_slots[slot] = self.w.of(cell);
        }
        let this = &*self;
        const CHUNK: usize = 512;
        next.par_chunks_mut(CHUNK)
            .zip(policy.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(chunk, (next, policy))| {
                let first = chunk * CHUNK;
                let vector = match this.kernel {
                    Kernel::Vector(isa) => {
                        let run = Run {
                            first,
                            w: &this.w,
                            gamma,
                            value,
                            next: &mut *next,
                            policy: &mut *policy,
                            affine: None,
                        };
                        this.mdp.sweep_vector(isa, run)
                    }
                    _ => None,
                };
                // Else compiled for the widest vector unit the CPU has: IEEE arithmetic without fused
                // multiply-adds, so the same bits on any (`crate::mdp::simd`).
                vector.unwrap_or_else(|| {
                    with_simd(
                        #[inline(always)]
                        || this.sweep_chunk(first, gamma, value, next, policy),
                    )
                })
            })
            .reduce(|| 0.0, f64::max)
    }

    /// [`Backup::sweep`] of the states `first..first + next.len()`; returns their residual.
    #[inline(always)]
    fn sweep_chunk(&self, first: usize, gamma: f64, value: &[f64], next: &mut [f64], policy: &mut [Option<u8>]) -> f64 {
        let mut residual = 0.0f64;
        for (s, ((v, p), old)) in next.iter_mut().zip(policy.iter_mut()).zip(&value[first..]).enumerate() {
            let best = if self.kernel == Kernel::Compact {
                self.best(first + s, gamma)
            } else {
                self.mdp.best(first + s, &self.w, gamma)
            };
            (*v, *p) = match best {
                Some((a, q)) => (q, Some(a as u8)),
                None => (0.0, None),
            };
            residual = residual.max((*v - old).abs());
        }
        residual
    }

    /// The best allowed action of `s` and its `Q`, ties to the lowest index; `None` if none is allowed
    /// (terminal states). The order of [`Mdp::best`]: `h`, then `v`, a layer's future computed once.
    #[inline(always)]
    fn best(&self, s: usize, gamma: f64) -> Option<(usize, f64)> {
        let columns = self.neighbour.len();
        let neighbour = &self.neighbour[(s / OBSERVATIONS) % columns];
        let rows = &self.rows[s * HORIZONTAL..(s + 1) * HORIZONTAL];
        let allowed = self.start[s] as usize..self.start[s + 1] as usize;
        let (actions, layers, rewards) =
            (&self.action[allowed.clone()], &self.layer[allowed.clone()], &self.reward[allowed]);
        let mut best: Option<(usize, f64)> = None;
        let (mut last_h, mut last_layer, mut future) = (usize::MAX, INVALID, 0.0);
        for ((&a, &layer), &reward) in actions.iter().zip(layers).zip(rewards) {
            let a = usize::from(a);
            let h = a / VERTICAL;
            if h != last_h || layer != last_layer {
                let w = &self.w_slots[usize::from(layer) * (columns + 1)..][..columns + 1];
                future = self.future(&rows[h], neighbour, w);
                (last_h, last_layer) = (h, layer);
            }
            let q = f64::from(reward) + gamma * future;
            if best.is_none_or(|(_, b)| q > b) {
                best = Some((a, q));
            }
        }
        best
    }

    /// `Σ_d P(d)·W(neighbour_d)` of one row at one layer (`w`: that layer's slots): the pairwise order of
    /// [`Mdp::best`], `((0+1)+(2+3)) + ((4+5)+(6+7))`, in which the terms of zero probability add
    /// exact zeros and are left out.
    #[inline(always)]
    fn future(&self, row: &Row, neighbour: &[u32; 8], w: &[f64]) -> f64 {
        let g = |d: u32| w[neighbour[(d & 7) as usize] as usize];
        let head = row.head;
        if head & DENSE != 0 {
            let p = &self.dense[(head & !DENSE) as usize];
            let m: [f64; 8] = std::array::from_fn(|d| f64::from(p[d]) * g(d as u32));
            return ((m[0] + m[1]) + (m[2] + m[3])) + ((m[4] + m[5]) + (m[6] + m[7]));
        }
        match head & 15 {
            0 => 0.0,
            1 => f64::from(row.p[0]) * g(head >> 4),
            _ => f64::from(row.p[0]) * g(head >> 4) + f64::from(row.p[1]) * g(head >> 8),
        }
    }
}
