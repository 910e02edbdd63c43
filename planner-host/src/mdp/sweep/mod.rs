//! [`Mdp::best`] for a run of states in vector intrinsics: the Bellman sweep's kernels, one per
//! instruction set ([`Isa`]), chosen at run time by `solve/backup.rs`.
//!
//! * [`avx512`]: eight actions at a time, on a CPU with AVX-512 F, BW and VL.
//! * [`avx2`]: four actions at a time, on a CPU with AVX2 (most laptops: AMD before Zen 4, Intel
//!   client parts since Alder Lake).
//!
//! Both give [`Mdp::best`]'s values and actions bit for bit (the tests `the_avx512_sweep_…` and
//! `the_avx2_sweep_…` in `solve/tests.rs`). The AVX2 kernel also sweeps the time-aware bins
//! ([`Affine`]: [`Mdp::best_affine`]'s bits, the test `the_avx2_kernel_sweeps_a_bin_…` in
//! `solve/backward_tests.rs`); on a CPU with AVX-512 it is the one that does (AVX-512 CPUs have AVX2). This module holds what they share: the checks of the
//! bounds their raw-pointer loads rely on, the run-time guard of the instruction set
//! ([`Mdp::sweep_vector`]), the choice of the best action from the lanes equal to the maximum
//! ([`pick`]) and the column count ([`Columns`]).
//!
//! `unsafe` (here and in the two kernels, the only `unsafe` of planner-host beside `mdp/simd.rs`):
//! calling a `#[target_feature]` function, guarded by [`Isa::available`], and the kernels' loads
//! through raw pointers, whose bounds [`Mdp::sweep_vector`] asserts once per run of states.

// Elsewhere than x86-64 no kernel runs (`Mdp::sweep_vector` gives `None`), so what they share is unused.
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]

mod avx2;
mod avx512;

use super::actions::{ACTIONS, HORIZONTAL};
use super::{CellValues, Mdp};
use crate::wind::uncertain::OBSERVATIONS;

/// An instruction set a sweep kernel is written for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 F, BW and VL: [`avx512`].
    Avx512,
    /// AVX2: [`avx2`].
    Avx2,
}

impl Isa {
    /// Whether this CPU can run the kernel (checked once, then a cached flag).
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                Isa::Avx512 => {
                    std::arch::is_x86_feature_detected!("avx512f")
                        && std::arch::is_x86_feature_detected!("avx512bw")
                        && std::arch::is_x86_feature_detected!("avx512vl")
                }
                Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = self;
            false
        }
    }
}

/// One run of consecutive states for a kernel: the states `first..first + next.len()`, the values
/// `value` of the sweep before (indexed by state), the cell values `w` made from them ([`Mdp::cell_values`])
/// and γ; the new values go to `next`, the actions to `policy`. With `affine`, the backup is
/// [`Mdp::best_affine`]'s instead of [`Mdp::best`]'s (γ is then not read).
pub(crate) struct Run<'a> {
    pub(crate) first: usize,
    pub(crate) w: &'a CellValues,
    pub(crate) gamma: f64,
    pub(crate) value: &'a [f64],
    pub(crate) next: &'a mut [f64],
    pub(crate) policy: &'a mut [Option<u8>],
    pub(crate) affine: Option<Affine<'a>>,
}

/// The backup of a time-aware bin ([`Mdp::best_affine`], `solve/backward.rs`): per state `s`,
/// `Q(s, a) = constant[s][a] + coef[s][h]·Σ_d P(d | s, h)·W(j_d, layer_a)`, the future taken as +0 where
/// `coef[s][h] = 0`, in place of `R(s, a) + γ·Σ_d …`. Indexed by state, like `value`. The AVX2 kernel
/// only: [`Mdp::sweep_vector`] gives `None` for it on [`Isa::Avx512`].
#[derive(Clone, Copy)]
pub(crate) struct Affine<'a> {
    pub(crate) constant: &'a [[f64; ACTIONS]],
    pub(crate) coef: &'a [[f64; HORIZONTAL]],
}

impl Mdp {
    /// For the states of `run`: `next(s) = max_a Q(s, a)` and its argmax in `policy` (`None`, value 0,
    /// where no action is allowed), by the kernel of `isa` — what [`Mdp::best`] gives, bit for bit, or
    /// with `run.affine` what [`Mdp::best_affine`] gives. Returns `max |next(s) − value(s)|` over those
    /// states, or `None` (nothing written) on a CPU without `isa` and for `run.affine` on
    /// [`Isa::Avx512`].
    pub(crate) fn sweep_vector(&self, isa: Isa, run: Run<'_>) -> Option<f64> {
        if !isa.available() || (isa == Isa::Avx512 && run.affine.is_some()) {
            return None;
        }
        let end = run.first + run.next.len();
        // The bounds every raw-pointer load of the kernels relies on.
        assert!(end <= self.states() && run.value.len() >= end, "states out of range");
        assert!(run.policy.len() == run.next.len(), "one action per value");
        assert!(self.prob.len() == self.states() * HORIZONTAL, "movement rows");
        assert!(self.next_layer.len() == self.states() * ACTIONS && self.reward.len() == self.next_layer.len());
        assert!(run.w.gathered.len() == self.geometry.cells(), "cell values of another MDP");
        assert!(run.w.interleaved.len() == run.w.gathered.len(), "both copies of the cell values");
        assert!(self.geometry.cells() * 8 <= i32::MAX as usize, "offsets into the cell values fit 32 bits");
        if let Some(affine) = &run.affine {
            assert!(affine.constant.len() >= end && affine.coef.len() >= end, "affine terms per state");
        }
        #[cfg(target_arch = "x86_64")]
        {
            let futures = !run.w.zero;
            // SAFETY: the CPU has the instructions of `isa` (`available` above), all its kernel needs.
            Some(unsafe {
                match (isa, futures, run.affine.is_some()) {
                    (Isa::Avx512, false, _) => avx512::sweep_states::<false>(self, run),
                    (Isa::Avx512, true, _) => avx512::sweep_states::<true>(self, run),
                    (Isa::Avx2, false, false) => avx2::sweep_states::<false, false>(self, run),
                    (Isa::Avx2, true, false) => avx2::sweep_states::<true, false>(self, run),
                    (Isa::Avx2, false, true) => avx2::sweep_states::<false, true>(self, run),
                    (Isa::Avx2, true, true) => avx2::sweep_states::<true, true>(self, run),
                }
            })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = run;
            None
        }
    }

    /// Per next layer, the `f64` offset of its gathered row of `W` from the column's row at layer 0 (a
    /// not-allowed action's, `INVALID`, that of the top layer: any in-bounds row would do, its lane is
    /// masked). The kernels look an action's row up here from its layer byte, both loads from memory:
    /// offsets computed in vector registers and stored for the loads to read back made every row load
    /// wait for a wide store to reach a narrow load (module doc of [`avx512`]).
    fn layer_offsets(&self) -> [u32; 256] {
        let (top, columns) = (self.geometry.layers() - 1, self.geometry.columns());
        std::array::from_fn(|l| (l.min(top) * columns * 8) as u32)
    }
}

/// The value and action of one state from the maximum `max` of its `Q` lanes (−∞ where no action is
/// allowed) and the mask `equal` of the lanes equal to it (bit `a` = action `a`, of `lanes` in all):
/// the lowest such action, which is what [`Mdp::best`]'s strict `>` in action order keeps, with its own
/// `Q` — the maximum itself, unless that is a zero (−0 and +0 compare equal, so the lowest such action
/// may hold the other sign) or not a number, where `q_of(a)` reads it back.
#[inline(always)]
fn pick(max: f64, equal: u64, lanes: usize, q_of: impl FnOnce(usize) -> f64) -> (f64, Option<u8>) {
    if max == f64::NEG_INFINITY {
        return (0.0, None);
    }
    // Some lane equals the maximum of the lanes, so `a < lanes`; it is allowed (the others are −∞).
    let a = equal.trailing_zeros() as usize % lanes;
    if max != 0.0 && !max.is_nan() {
        (max, Some(a as u8))
    } else {
        (q_of(a), Some(a as u8))
    }
}

/// The column of consecutive states, kept by counting (a division per state would cost more than a
/// group of actions).
struct Columns {
    columns: usize,
    column: usize,
    o: usize,
}

impl Columns {
    /// At state `first` of a grid of `columns` columns.
    fn at(first: usize, columns: usize) -> Columns {
        Columns { columns, column: (first / OBSERVATIONS) % columns, o: first % OBSERVATIONS }
    }

    /// The current state's column.
    fn column(&self) -> usize {
        self.column
    }

    /// On to the next state.
    #[inline(always)]
    fn step(&mut self) {
        self.o += 1;
        if self.o == OBSERVATIONS {
            self.o = 0;
            self.column += 1;
            if self.column == self.columns {
                self.column = 0;
            }
        }
    }
}
