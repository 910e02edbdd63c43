//! [`Mdp::best`] for a run of states, written with AVX2 intrinsics: the Bellman sweep's kernel on a CPU
//! that has AVX2 but not AVX-512 ([`super::Isa::Avx2`]: most laptops, AMD before Zen 4, Intel client
//! parts since Alder Lake; `solve/backup.rs` chooses it at run time).
//!
//! The same computation as the AVX-512 kernel ([`super::avx512`], whose module doc says why a
//! hand-written kernel pays) at half the width:
//!
//! * Per state the nine movement rows `P(· | s, h)` are widened to `f64` once, two vectors each (lanes
//!   = sectors 0–3 and 4–7). The future of action `a = (h, v)` is the product of row `h` with the 8
//!   gathered neighbour values of its next layer ([`CellValues`](super::super::CellValues), one aligned cache line), lane by lane:
//!   the eight products `p_d·g_d` of [`super::super::dot8`], bit for bit.
//! * Four actions' products are summed by a transpose: `hadd` of two actions' low halves gives
//!   `[A₀+A₁, B₀+B₁, A₂+A₃, B₂+B₃]`; two such, exchanged by 128-bit halves and added, give lane `k` =
//!   action `k`'s `(m₀+m₁)+(m₂+m₃)`; the same for the high halves, and the two added, so each lane holds
//!   `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))`, the pairwise order of [`super::super::dot8`]. Then
//!   `Q = R + γ·future`: a multiply and an add, never fused.
//! * The 45 actions are 12 groups of four (the last holds one); a not-allowed action and the three
//!   lanes past the 45th are blended to −∞ from a mask built from the layer bytes. The best action is
//!   the lowest index whose `Q` equals the maximum (a zero read back from memory, whose sign the lowest
//!   action may not share), as in the AVX-512 kernel and [`Mdp::best`].
//! * The last group reads only the 45th layer byte and reward (its other lanes are −∞), so no load
//!   reaches past the state's own bytes.
//!
//! * **Time-aware bins** (`AFFINE`, [`super::Affine`]): `Q = constant + coef_h·future` in place of
//!   `R + γ·future`, [`Mdp::best_affine`]'s arithmetic: the constants read as the rewards are, the weights
//!   of the group's lanes from the state's nine, and the future taken as +0 where the weight is 0 (as
//!   `best_affine` does not compute it there).
//!
//! The test `the_avx2_sweep_gives_the_mdp_s_own_backup_bit_for_bit` (`solve/tests.rs`) compares every
//! value and action with [`Mdp::best`] on real MDPs (on a CPU with AVX2, as CI's), and
//! `the_avx2_kernel_sweeps_a_bin_as_best_affine_does` (`solve/backward_tests.rs`) with
//! [`Mdp::best_affine`] on the bins of a real time-aware plan.
//!
//! `unsafe`: the loads through raw pointers, whose bounds [`Mdp::sweep_vector`] checks once per run of
//! states before the loop (SAFETY comments); it also guards the call by the CPU check.

#[cfg(target_arch = "x86_64")]
use {
    super::super::actions::{ACTIONS, HORIZONTAL, VERTICAL},
    super::super::{Mdp, INVALID},
    super::{pick, Columns, Run},
    std::arch::x86_64::*,
};

/// Actions padded to whole groups of four: 45 in 12 groups, the last with one.
#[cfg(target_arch = "x86_64")]
const PADDED: usize = ACTIONS.div_ceil(4) * 4;

/// The AVX2 kernel of [`Mdp::sweep_vector`] (module doc); the caller has checked the bounds it asserts
/// and that the CPU has AVX2.
/// `FUTURES = false` where every cell value is +0: every future is then +0 and the rows are not read.
/// `AFFINE`: the backup of a time-aware bin, from `run.affine` ([`super::Affine`]), else `R + γ·future`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn sweep_states<const FUTURES: bool, const AFFINE: bool>(mdp: &Mdp, run: Run<'_>) -> f64 {
    let Run { first, w, gamma, value, next, policy, affine } = run;
    let gathered = w.gathered.as_ptr().cast::<f64>();
    let layer_offset = mdp.layer_offsets();
    let gamma_v = _mm256_set1_pd(gamma);
    let minus_inf = _mm256_set1_pd(f64::NEG_INFINITY);
    let invalid = _mm256_set1_epi64x(i64::from(INVALID));
    let mut residual = 0.0f64;
    let mut at_column = Columns::at(first, mdp.geometry.columns());
    let mut all = [0.0f64; PADDED];
    for (i, (v_out, p_out)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
        let s = first + i;
        // SAFETY (all loads below): `s < states` (asserted by the caller), so the nine rows at
        // `s·9..s·9 + 9` and the 45 layers and rewards at `s·45..s·45 + 45` are inside their arrays (the
        // last group reads only the 45th), as are the 45 affine constants of `s` (a `[f64; 45]`, read the
        // same way); a gathered row `(l·columns + column)·8..+8` with `l ≤ top` is inside `w.gathered`.
        let layers = mdp.next_layer.as_ptr().add(s * ACTIONS);
        let rewards = mdp.reward.as_ptr().add(s * ACTIONS);
        let prob = mdp.prob.as_ptr().add(s * HORIZONTAL).cast::<f32>();
        let mut p = [[_mm256_setzero_pd(); 2]; HORIZONTAL];
        if FUTURES {
            for (h, row) in p.iter_mut().enumerate() {
                *row =
                    [_mm256_cvtps_pd(_mm_load_ps(prob.add(h * 8))), _mm256_cvtps_pd(_mm_load_ps(prob.add(h * 8 + 4)))];
            }
        }
        // The affine terms of `s` (`AFFINE` only; else never read).
        let (constant, coef) = match &affine {
            Some(affine) if AFFINE => (affine.constant[s].as_ptr(), &affine.coef[s]),
            _ => (std::ptr::null(), &NO_COEF),
        };
        let at = Actions::<AFFINE> {
            p: &p,
            g_column: gathered.add(at_column.column() * 8),
            layers,
            rewards,
            constant,
            coef,
            layer_offset: &layer_offset,
            futures: FUTURES,
            gamma_v,
            minus_inf,
            invalid,
        };
        let q = [
            at.group::<0>(),
            at.group::<1>(),
            at.group::<2>(),
            at.group::<3>(),
            at.group::<4>(),
            at.group::<5>(),
            at.group::<6>(),
            at.group::<7>(),
            at.group::<8>(),
            at.group::<9>(),
            at.group::<10>(),
            at.group::<11>(),
        ];
        // The maximum of the twelve, a tree, then in every lane: halves exchanged, then neighbours.
        let m01 = _mm256_max_pd(_mm256_max_pd(q[0], q[1]), _mm256_max_pd(q[2], q[3]));
        let m23 = _mm256_max_pd(_mm256_max_pd(q[4], q[5]), _mm256_max_pd(q[6], q[7]));
        let m45 = _mm256_max_pd(_mm256_max_pd(q[8], q[9]), _mm256_max_pd(q[10], q[11]));
        let max = _mm256_max_pd(_mm256_max_pd(m01, m23), m45);
        let max_v = _mm256_max_pd(max, _mm256_permute2f128_pd::<0x01>(max, max));
        let max_v = _mm256_max_pd(max_v, _mm256_permute_pd::<0b0101>(max_v));
        let max = _mm256_cvtsd_f64(max_v);
        let mut equal = 0u64;
        for (g, q_g) in q.iter().enumerate() {
            equal |= (_mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(*q_g, max_v)) as u64) << (4 * g);
        }
        (*v_out, *p_out) = pick(max, equal, PADDED, |a| {
            for (g, q_g) in q.iter().enumerate() {
                _mm256_storeu_pd(all.as_mut_ptr().add(4 * g), *q_g);
            }
            all[a]
        });
        residual = residual.max((*v_out - value[s]).abs());
        at_column.step();
    }
    residual
}

/// The `coef` of a state where the backup is not affine (never read).
#[cfg(target_arch = "x86_64")]
const NO_COEF: [f64; HORIZONTAL] = [0.0; HORIZONTAL];

/// What the groups of one state's actions read (see [`Actions::group`]); `AFFINE` as in
/// [`sweep_states`].
#[cfg(target_arch = "x86_64")]
struct Actions<'a, const AFFINE: bool> {
    /// The nine movement rows, widened: sectors 0–3 and 4–7.
    p: &'a [[__m256d; 2]; HORIZONTAL],
    /// The gathered values of the state's column at layer 0.
    g_column: *const f64,
    /// The state's 45 next layers.
    layers: *const u8,
    /// The state's 45 rewards (read unless `AFFINE`).
    rewards: *const f32,
    /// `AFFINE`: the state's 45 constant terms (else null).
    constant: *const f64,
    /// `AFFINE`: the state's 9 weights of the future, one per horizontal action.
    coef: &'a [f64; HORIZONTAL],
    /// Per layer, the `f64` offset of its gathered row from `g_column` (`INVALID`: the top layer's).
    layer_offset: &'a [u32; 256],
    /// Whether to compute the futures (else every one is +0: [`sweep_states`]).
    futures: bool,
    gamma_v: __m256d,
    minus_inf: __m256d,
    invalid: __m256i,
}

#[cfg(target_arch = "x86_64")]
impl<const AFFINE: bool> Actions<'_, AFFINE> {
    /// `Q` of actions `4G..4G + 4` (−∞ for those not allowed and past the 45th), `G < 12`.
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn group<const G: usize>(&self) -> __m256d {
        // Actions `4G..4G + N`: the last group has one.
        let n = if 4 * G + 4 <= ACTIONS { 4 } else { ACTIONS - 4 * G };
        let mut m = [[_mm256_setzero_pd(); 2]; 4];
        if self.futures {
            for (j, m_j) in m.iter_mut().enumerate() {
                if j < n {
                    let a = 4 * G + j;
                    // SAFETY: the offset is `l·columns·8` with `l ≤ top` (see `sweep_states`).
                    let row = self.g_column.add(self.layer_offset[usize::from(*self.layers.add(a))] as usize);
                    let [lo, hi] = self.p[a / VERTICAL];
                    *m_j = [_mm256_mul_pd(lo, _mm256_load_pd(row)), _mm256_mul_pd(hi, _mm256_load_pd(row.add(4)))];
                }
            }
        }
        let future = sum4(&m);
        // The rewards and layer bytes straight from the MDP's arrays (a copy into a padded buffer made
        // the loads wait for the copy's wider stores: module doc of `super::avx512`); the last group
        // reads only the 45th of each.
        let lane_layers = if n == 4 {
            _mm_cvtsi32_si128(self.layers.add(4 * G).cast::<i32>().read_unaligned())
        } else {
            _mm_cvtsi32_si128(i32::from_le_bytes([*self.layers.add(4 * G), INVALID, INVALID, INVALID]))
        };
        let q = if AFFINE {
            // `constant + coef·future` (`Mdp::best_affine`), the future +0 where its weight is 0 (a
            // product 0·future may be −0, and `c + (−0)` keeps a constant's −0). Lanes past the 45th
            // read the 45th action's weight and +0 as their constant; they are −∞ below.
            let h = |j: usize| (4 * G + j).min(ACTIONS - 1) / VERTICAL;
            let coef = _mm256_setr_pd(self.coef[h(0)], self.coef[h(1)], self.coef[h(2)], self.coef[h(3)]);
            let constant = if n == 4 {
                _mm256_loadu_pd(self.constant.add(4 * G))
            } else {
                _mm256_setr_pd(*self.constant.add(4 * G), 0.0, 0.0, 0.0)
            };
            let weightless = _mm256_cmp_pd::<_CMP_EQ_OQ>(coef, _mm256_setzero_pd());
            _mm256_add_pd(constant, _mm256_andnot_pd(weightless, _mm256_mul_pd(coef, future)))
        } else {
            let reward =
                if n == 4 { _mm_loadu_ps(self.rewards.add(4 * G)) } else { _mm_load_ss(self.rewards.add(4 * G)) };
            _mm256_add_pd(_mm256_cvtps_pd(reward), _mm256_mul_pd(self.gamma_v, future))
        };
        // Lane k not allowed: its layer byte is INVALID (so are the lanes past the 45th).
        let not_allowed = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_cvtepu8_epi64(lane_layers), self.invalid));
        _mm256_blendv_pd(q, self.minus_inf, not_allowed)
    }
}

/// Lane `k` of the result is `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))` of action `k`'s eight products
/// `m[k] = [m₀..m₃, m₄..m₇]`: four horizontal sums in the pairwise order of [`super::super::dot8`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sum4(m: &[[__m256d; 2]; 4]) -> __m256d {
    // [A₀₁, B₀₁, A₂₃, B₂₃] and [C₀₁, D₀₁, C₂₃, D₂₃]; then the low halves of both against the high halves:
    // [A₀₋₃, B₀₋₃, C₀₋₃, D₀₋₃].
    let half = |k: usize| {
        let ab = _mm256_hadd_pd(m[0][k], m[1][k]);
        let cd = _mm256_hadd_pd(m[2][k], m[3][k]);
        _mm256_add_pd(_mm256_permute2f128_pd::<0x20>(ab, cd), _mm256_permute2f128_pd::<0x31>(ab, cd))
    };
    _mm256_add_pd(half(0), half(1))
}
