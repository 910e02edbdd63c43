//! [`Mdp::best`] for a run of states, written with AVX-512 intrinsics: the Bellman sweep's kernel on a
//! CPU that has AVX-512 F, BW and VL (`solve/backup.rs` chooses it at run time).
//!
//! Why a hand-written kernel: the plain loop spends most of its time on branches it cannot predict
//! (which actions are allowed, which `Q` beats the best so far) and on one horizontal sum per action.
//! This one has no data-dependent branch per action: every state computes all 45 futures, eight at a
//! time, and keeps the allowed ones by a mask.
//!
//! * Per state the nine movement rows `P(· | s, h)` are widened to `f64` once, one vector each (lanes =
//!   the 8 sectors `d`). The future of action `a = (h, v)` is the product of row `h` with the 8 gathered
//!   neighbour values of its next layer ([`CellValues`], contiguous), lane by lane — the eight products
//!   `p_d·g_d` of [`super::dot8`], bit for bit.
//! * Eight such product vectors (eight actions) are summed by a transpose: adjacent lanes, then pairs
//!   of 128-bit lanes, then halves, so that lane `k` of the result is action `k`'s
//!   `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))`, the pairwise order of [`super::dot8`] (IEEE addition is
//!   commutative, so `m₁+m₀` is the same number). Then `Q = R + γ·future` lane-wise: a multiply and an
//!   add, never fused (Rust does not contract them).
//! * The best action is the lowest index whose `Q` equals the maximum over the allowed ones: that is
//!   what [`Mdp::best`]'s strict `>` in action order keeps (a `Q` of −0 and one of +0 compare equal
//!   there and here; the value returned is the chosen action's own `Q`).
//!
//! A not-allowed action reads its state's top layer (any in-bounds row would do) and is masked to −∞;
//! a state without allowed actions (the goal column) gives `None`, value 0, as [`Mdp::best`]. The test
//! `the_avx512_sweep_gives_the_mdp_s_own_backup_bit_for_bit` (`solve/tests.rs`) compares every value
//! and action with [`Mdp::best`] on real MDPs.
//!
//! `unsafe`: calling the `#[target_feature]` function (guarded by [`available`]) and the loads through
//! raw pointers, whose bounds are checked once per run of states before the loop (see the SAFETY
//! comments).

use super::actions::{ACTIONS, HORIZONTAL, VERTICAL};
use super::{CellValues, Mdp, INVALID};
use crate::wind::uncertain::OBSERVATIONS;
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Whether this CPU can run the kernel: AVX-512 F, BW and VL (checked once, then a cached flag).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Groups of eight actions per state: 45 actions in 6 groups, the last with 5.
const GROUPS: usize = ACTIONS.div_ceil(8);

impl Mdp {
    /// For the states `first..first + next.len()`: `next(s) = max_a Q(s, a)` and its argmax in `policy`
    /// (`None`, value 0, where no action is allowed), from the cell values `w` of
    /// [`Mdp::cell_values`] — what [`Mdp::best`] gives, bit for bit (module doc). Returns
    /// `max |next(s) − value(s)|` over those states, or `None` (nothing written) on a CPU without the
    /// instructions ([`available`]).
    pub(crate) fn sweep_avx512(
        &self,
        first: usize,
        w: &CellValues,
        gamma: f64,
        value: &[f64],
        next: &mut [f64],
        policy: &mut [Option<u8>],
    ) -> Option<f64> {
        if !available() {
            return None;
        }
        let end = first + next.len();
        // The bounds every raw-pointer load of the kernel relies on.
        assert!(end <= self.states() && value.len() >= end && policy.len() == next.len(), "states out of range");
        assert!(self.prob.len() == self.states() * HORIZONTAL, "movement rows");
        assert!(self.next_layer.len() == self.states() * ACTIONS && self.reward.len() == self.next_layer.len());
        assert!(w.gathered.len() == self.geometry.cells(), "cell values of another MDP");
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: the CPU has AVX-512 F, BW and VL (`available` above), all the kernel needs.
            Some(unsafe { sweep_states(self, first, w, gamma, value, next, policy) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (first, w, gamma, value, next, policy);
            None
        }
    }
}

/// The kernel of [`Mdp::sweep_avx512`] (module doc); the caller has checked the bounds it asserts.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl")]
unsafe fn sweep_states(
    mdp: &Mdp,
    first: usize,
    w: &CellValues,
    gamma: f64,
    value: &[f64],
    next: &mut [f64],
    policy: &mut [Option<u8>],
) -> f64 {
    let columns = mdp.geometry.columns();
    let top = mdp.geometry.layers() - 1;
    // `f64`s between the gathered values of one column at two adjacent layers.
    let layer_stride = columns * 8;
    let gathered = w.gathered.as_ptr().cast::<f64>();
    let gamma_v = _mm512_set1_pd(gamma);
    let minus_inf = _mm512_set1_pd(f64::NEG_INFINITY);
    let all_actions: u64 = (1 << ACTIONS) - 1;
    let mut residual = 0.0f64;
    for (i, (v_out, p_out)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
        let s = first + i;
        let column = (s / OBSERVATIONS) % columns;
        // SAFETY (all loads below): `s < states` (asserted by the caller), so the nine rows at
        // `s·9..s·9 + 9`, the 45 layers and rewards at `s·45..s·45 + 45` are inside their arrays (the
        // reward loads past them are masked off, and masked lanes are never read); a gathered row
        // `(l·columns + column)·8..+8` with `l ≤ top` is inside `w.gathered`, of `cells` rows.
        let prob = mdp.prob.as_ptr().add(s * HORIZONTAL).cast::<f32>();
        let mut p = [_mm512_setzero_pd(); HORIZONTAL];
        for (h, row) in p.iter_mut().enumerate() {
            *row = _mm512_cvtps_pd(_mm256_loadu_ps(prob.add(h * 8)));
        }
        let layers = mdp.next_layer.as_ptr().add(s * ACTIONS);
        let rewards = mdp.reward.as_ptr().add(s * ACTIONS);
        let layer_bytes = _mm512_maskz_loadu_epi8(all_actions, layers.cast::<i8>());
        let allowed = _mm512_mask_cmpneq_epi8_mask(all_actions, layer_bytes, _mm512_set1_epi8(INVALID as i8));
        let g_column = gathered.add(column * 8);
        let mut q = [minus_inf; GROUPS];
        for (g, q_g) in q.iter_mut().enumerate() {
            let mut m = [_mm512_setzero_pd(); 8];
            for (j, m_j) in m.iter_mut().enumerate() {
                let a = g * 8 + j;
                if a < ACTIONS {
                    let l = usize::from(*layers.add(a)).min(top);
                    *m_j = _mm512_mul_pd(p[a / VERTICAL], _mm512_loadu_pd(g_column.add(l * layer_stride)));
                }
            }
            let future = sum8(&m);
            let lanes = (all_actions >> (8 * g)) as u8;
            let reward = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(lanes, rewards.add(8 * g)));
            let q_all = _mm512_add_pd(reward, _mm512_mul_pd(gamma_v, future));
            *q_g = _mm512_mask_blend_pd((allowed >> (8 * g)) as u8, minus_inf, q_all);
        }
        let mut max = q[0];
        for q_g in &q[1..] {
            max = _mm512_max_pd(max, *q_g);
        }
        let max = _mm512_reduce_max_pd(max);
        (*v_out, *p_out) = if max == f64::NEG_INFINITY {
            (0.0, None)
        } else {
            let max_v = _mm512_set1_pd(max);
            let mut equal = 0u64;
            for (g, q_g) in q.iter().enumerate() {
                equal |= u64::from(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(*q_g, max_v)) << (8 * g);
            }
            let a = equal.trailing_zeros() as usize;
            let mut all = [0.0f64; GROUPS * 8];
            for (g, q_g) in q.iter().enumerate() {
                _mm512_storeu_pd(all.as_mut_ptr().add(8 * g), *q_g);
            }
            (all[a], Some(a as u8))
        };
        residual = residual.max((*v_out - value[s]).abs());
    }
    residual
}

/// Lane `k` of the result is `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))` of `m[k]`'s lanes `0..8`: eight
/// horizontal sums in the pairwise order of [`super::dot8`], by a transpose.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn sum8(m: &[__m512d; 8]) -> __m512d {
    // Adjacent lanes: [A₀₁, B₀₁, A₂₃, B₂₃, A₄₅, B₄₅, A₆₇, B₆₇] for the pair (A, B).
    let pair = |a: __m512d, b: __m512d| _mm512_add_pd(_mm512_unpacklo_pd(a, b), _mm512_unpackhi_pd(a, b));
    let ab = pair(m[0], m[1]);
    let cd = pair(m[2], m[3]);
    let ef = pair(m[4], m[5]);
    let gh = pair(m[6], m[7]);
    // 128-bit lanes 0 and 2 of both, plus lanes 1 and 3: [A₀₋₃, B₀₋₃, A₄₋₇, B₄₋₇, C₀₋₃, D₀₋₃, C₄₋₇, D₄₋₇].
    let quad = |x: __m512d, y: __m512d| {
        _mm512_add_pd(_mm512_shuffle_f64x2::<0x88>(x, y), _mm512_shuffle_f64x2::<0xDD>(x, y))
    };
    let abcd = quad(ab, cd);
    let efgh = quad(ef, gh);
    // The same once more: [A₀₋₃ + A₄₋₇, B…, …, H₀₋₃ + H₄₋₇].
    quad(abcd, efgh)
}
