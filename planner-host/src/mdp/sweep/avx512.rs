//! [`Mdp::best`] for a run of states, written with AVX-512 intrinsics: the Bellman sweep's kernel on a
//! CPU that has AVX-512 F, BW and VL ([`super::Isa::Avx512`]; `solve/backup.rs` chooses it at run time).
//!
//! Why a hand-written kernel: the portable loops ([`Mdp::best`], the compact copy of `solve/backup.rs`)
//! branch on the data about once per action (the kind of row, whether the action is allowed, whether
//! its `Q` beats the best so far), branches a predictor cannot learn, and do one horizontal sum per
//! action; the compiler does not vectorise across actions. This kernel has no data-dependent branch
//! per action: every state computes all 45 futures, eight at a time, and keeps the allowed ones by a
//! mask. It takes 0.43–0.52 of the compact copy's CPU time a sweep (docs/speed.md; the virtual machine
//! shows no performance counters, so where exactly the old loops lost their time is inferred, not
//! counted).
//!
//! * Per state the nine movement rows `P(· | s, h)` are widened to `f64` once, one vector each (lanes =
//!   the 8 sectors `d`). The future of action `a = (h, v)` is the product of row `h` with the 8 gathered
//!   neighbour values of its next layer ([`CellValues`](super::super::CellValues), contiguous), lane by lane — the eight products
//!   `p_d·g_d` of [`super::super::dot8`], bit for bit.
//! * Eight such product vectors (eight actions) are summed by a transpose: adjacent lanes, then pairs
//!   of 128-bit lanes, then halves, so that lane `k` of the result is action `k`'s
//!   `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))`, the pairwise order of [`super::super::dot8`] (IEEE addition is
//!   commutative, so `m₁+m₀` is the same number). Then `Q = R + γ·future` lane-wise: a multiply and an
//!   add, never fused (Rust does not contract them).
//! * The best action is the lowest index whose `Q` equals the maximum over the allowed ones: that is
//!   what [`Mdp::best`]'s strict `>` in action order keeps (a `Q` of −0 and one of +0 compare equal
//!   there and here; the value returned is the chosen action's own `Q`: the maximum itself, read back
//!   from memory only where it is a zero, whose sign the lowest action may not share).
//! * Where every cell value is +0 (the first sweep, from `V₀ = 0`) every future is +0, so the kernel
//!   reads only the rewards ([`sweep_states`]'s `FUTURES`).
//! * Nothing the loads depend on goes through a store just made: the gathered row of an action is
//!   found from its layer byte through a small table, and the maximum is spread to every lane by
//!   shuffles. A load that must wait for a wider store to reach it stalls the loads after it; with
//!   the addresses and the value stored and read back so, a sweep took 1.4 times as long on one core
//!   (docs/speed.md).
//!
//! A not-allowed action reads its state's top layer (any in-bounds row would do) and is masked to −∞;
//! a state without allowed actions (the goal column) gives `None`, value 0, as [`Mdp::best`]. The test
//! `the_avx512_sweep_gives_the_mdp_s_own_backup_bit_for_bit` (`solve/tests.rs`) compares every value
//! and action with [`Mdp::best`] on real MDPs.
//!
//! `unsafe`: the loads through raw pointers, whose bounds [`Mdp::sweep_vector`] checks once per run of
//! states before the loop (see the SAFETY comments); it also guards the call by the CPU check.

#[cfg(target_arch = "x86_64")]
use {
    super::super::actions::{ACTIONS, HORIZONTAL, VERTICAL},
    super::super::{Mdp, INVALID},
    super::{pick, Columns, Run},
    std::arch::x86_64::*,
};

/// Groups of eight actions per state: 45 actions in 6 groups, the last with 5.
#[cfg(target_arch = "x86_64")]
const GROUPS: usize = ACTIONS.div_ceil(8);

/// The AVX-512 kernel of [`Mdp::sweep_vector`] (module doc); the caller has checked the bounds it
/// asserts and that the CPU has AVX-512 F, BW and VL.
/// `FUTURES = false` where every cell value is +0 (`CellValues::zero`): every product
/// `P(d)·W` is then +0 (`P ≥ 0`), so is every pairwise sum, and the kernel skips reading the rows.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vl")]
pub(super) unsafe fn sweep_states<const FUTURES: bool>(mdp: &Mdp, run: Run<'_>) -> f64 {
    let Run { first, w, gamma, value, next, policy, affine: _ } = run;
    let gathered = w.gathered.as_ptr().cast::<f64>();
    let layer_offset = mdp.layer_offsets();
    let gamma_v = _mm512_set1_pd(gamma);
    let minus_inf = _mm512_set1_pd(f64::NEG_INFINITY);
    let all_actions: u64 = (1 << ACTIONS) - 1;
    let mut residual = 0.0f64;
    let mut at_column = Columns::at(first, mdp.geometry.columns());
    let mut all = [0.0f64; GROUPS * 8];
    for (i, (v_out, p_out)) in next.iter_mut().zip(policy.iter_mut()).enumerate() {
        let s = first + i;
        // SAFETY (all loads below): `s < states` (asserted by the caller), so the nine rows at
        // `s·9..s·9 + 9`, the 45 layers and rewards at `s·45..s·45 + 45` are inside their arrays (the
        // loads past them are masked off, and masked lanes are never read); a gathered row
        // `(l·columns + column)·8..+8` with `l ≤ top` is inside `w.gathered`, of `cells` rows.
        let prob = mdp.prob.as_ptr().add(s * HORIZONTAL).cast::<f32>();
        let mut p = [_mm512_setzero_pd(); HORIZONTAL];
        if FUTURES {
            for (h, row) in p.iter_mut().enumerate() {
                *row = _mm512_cvtps_pd(_mm256_loadu_ps(prob.add(h * 8)));
            }
        }
        let layers = _mm512_maskz_loadu_epi8(all_actions, mdp.next_layer.as_ptr().add(s * ACTIONS).cast::<i8>());
        let allowed = _mm512_mask_cmpneq_epi8_mask(all_actions, layers, _mm512_set1_epi8(INVALID as i8));
        let at = Actions {
            p: &p,
            g_column: gathered.add(at_column.column() * 8),
            layers: mdp.next_layer.as_ptr().add(s * ACTIONS),
            layer_offset: &layer_offset,
            rewards: mdp.reward.as_ptr().add(s * ACTIONS),
            allowed,
            futures: FUTURES,
            gamma_v,
            minus_inf,
        };
        let q = [at.group::<0>(), at.group::<1>(), at.group::<2>(), at.group::<3>(), at.group::<4>(), at.group::<5>()];
        let max = _mm512_max_pd(
            _mm512_max_pd(_mm512_max_pd(q[0], q[1]), _mm512_max_pd(q[2], q[3])),
            _mm512_max_pd(q[4], q[5]),
        );
        // The maximum in every lane: halves, then pairs of 128-bit lanes, then neighbours swapped.
        let max_v = _mm512_max_pd(max, _mm512_shuffle_f64x2::<0x4E>(max, max));
        let max_v = _mm512_max_pd(max_v, _mm512_shuffle_f64x2::<0xB1>(max_v, max_v));
        let max_v = _mm512_max_pd(max_v, _mm512_permute_pd::<0x55>(max_v));
        let max = _mm512_cvtsd_f64(max_v);
        let mut equal = 0u64;
        for (g, q_g) in q.iter().enumerate() {
            equal |= u64::from(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(*q_g, max_v)) << (8 * g);
        }
        (*v_out, *p_out) = pick(max, equal, GROUPS * 8, |a| {
            for (g, q_g) in q.iter().enumerate() {
                _mm512_storeu_pd(all.as_mut_ptr().add(8 * g), *q_g);
            }
            all[a]
        });
        residual = residual.max((*v_out - value[s]).abs());
        at_column.step();
    }
    residual
}

/// What the groups of one state's actions read (see [`Actions::group`]).
#[cfg(target_arch = "x86_64")]
struct Actions<'a> {
    /// The nine movement rows, widened.
    p: &'a [__m512d; HORIZONTAL],
    /// The gathered values of the state's column at layer 0.
    g_column: *const f64,
    /// The state's 45 next layers.
    layers: *const u8,
    /// Per layer, the `f64` offset of its gathered row from `g_column` (a not-allowed action's,
    /// [`INVALID`], that of the top layer).
    layer_offset: &'a [u32; 256],
    /// The state's 45 rewards.
    rewards: *const f32,
    /// Bit `a`: action `a` is allowed.
    allowed: u64,
    /// Whether to compute the futures (else every one is +0: [`sweep_states`]).
    futures: bool,
    gamma_v: __m512d,
    minus_inf: __m512d,
}

#[cfg(target_arch = "x86_64")]
impl Actions<'_> {
    /// `Q` of actions `8G..8G + 8` (−∞ for those not allowed and past the 45th).
    #[target_feature(enable = "avx512f,avx512bw,avx512vl")]
    #[inline]
    unsafe fn group<const G: usize>(&self) -> __m512d {
        let mut m = [_mm512_setzero_pd(); 8];
        if self.futures {
            for (j, m_j) in m.iter_mut().enumerate() {
                let a = G * 8 + j;
                if a < ACTIONS {
                    // SAFETY: the offset is `l·columns·8` with `l ≤ top` (see `sweep_states`).
                    let layer = usize::from(*self.layers.add(a));
                    let g = _mm512_loadu_pd(self.g_column.add(self.layer_offset[layer] as usize));
                    *m_j = _mm512_mul_pd(self.p[a / VERTICAL], g);
                }
            }
        }
        let future = sum8(&m);
        let lanes = (((1u64 << ACTIONS) - 1) >> (8 * G)) as u8;
        // SAFETY: lanes past the 45th are masked off, so not read.
        let reward = _mm512_cvtps_pd(_mm256_maskz_loadu_ps(lanes, self.rewards.add(8 * G)));
        let q = _mm512_add_pd(reward, _mm512_mul_pd(self.gamma_v, future));
        _mm512_mask_blend_pd((self.allowed >> (8 * G)) as u8, self.minus_inf, q)
    }
}

/// Lane `k` of the result is `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))` of `m[k]`'s lanes `0..8`: eight
/// horizontal sums in the pairwise order of [`super::super::dot8`], by a transpose.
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
    let quad =
        |x: __m512d, y: __m512d| _mm512_add_pd(_mm512_shuffle_f64x2::<0x88>(x, y), _mm512_shuffle_f64x2::<0xDD>(x, y));
    let abcd = quad(ab, cd);
    let efgh = quad(ef, gh);
    // The same once more: [A₀₋₃ + A₄₋₇, B…, …, H₀₋₃ + H₄₋₇].
    quad(abcd, efgh)
}
