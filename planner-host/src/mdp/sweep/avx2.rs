//! [`Mdp::best`] for a run of states, written with AVX2 intrinsics: the Bellman sweep's kernel on a CPU
//! that has AVX2 but not AVX-512 ([`super::Isa::Avx2`]: most laptops, AMD before Zen 4, Intel client
//! parts since Alder Lake; `solve/backup.rs` chooses it at run time).
//!
//! The same computation as the AVX-512 kernel ([`super::avx512`], whose module doc says why a
//! hand-written kernel pays) at half the width:
//!
//! * The kernel reads the cell values' second copy, whose rows hold the 8 gathered neighbour values of
//!   a (cell, layer) in the sector order 0, 2, 4, 6, 1, 3, 5, 7 ([`CellValues`](super::super::CellValues),
//!   one aligned cache line). Per state the nine movement rows `P(· | s, h)` are widened to `f64` once
//!   in the same order, two vectors each (the even sectors, the odd ones). The future of action
//!   `a = (h, v)` is the product of row `h` with the row of its next layer, lane by lane: the eight
//!   products `p_d·g_d` of [`super::super::dot8`], bit for bit.
//! * Four actions' products are summed by a transpose. An action's two vectors added give
//!   `[m₀+m₁, m₂+m₃, m₄+m₅, m₆+m₇]` (vertical additions: the reason for the order); `hadd` of two such
//!   actions A and B gives `[A₀₁+A₂₃, B₀₁+B₂₃, A₄₅+A₆₇, B₄₅+B₆₇]`; with C and D the same, exchanged by
//!   128-bit halves and added, lane `k` holds action `k`'s `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))`, the
//!   pairwise order of [`super::super::dot8`]. Then `Q = R + γ·future`: a multiply and an add, never
//!   fused. (In the sectors' own order the first sums were `hadd`s too, twice as many, on the
//!   floating-point pipe that limits the kernel: 3.11–3.18 → 2.97–3.00 ms a sweep on one core, README,
//!   Speed.)
//! * The 45 actions are 12 groups of four (the last holds one); a not-allowed action and the three
//!   lanes past the 45th are blended to −∞ by a lane mask from a table, indexed by four bits of a mask
//!   of the state's not-allowed actions made once from its 45 layer bytes. The best action is the
//!   lowest index whose `Q` equals the maximum (a zero read back from memory, whose sign the lowest
//!   action may not share), as in the AVX-512 kernel and [`Mdp::best`].
//! * The last group reads only the 45th layer byte and reward (its other lanes are −∞), so no load
//!   reaches past the state's own bytes.
//! * Two states at a time: both states' `Q` first, then both maxima ([`sweep_states`]).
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
    let states = States::<FUTURES, AFFINE> {
        mdp,
        gathered: w.interleaved.as_ptr().cast::<f64>(),
        layer_offset: mdp.layer_offsets(),
        affine,
        gamma_v: _mm256_set1_pd(gamma),
        minus_inf: _mm256_set1_pd(f64::NEG_INFINITY),
    };
    let mut residual = 0.0f64;
    let mut at_column = Columns::at(first, mdp.geometry.columns());
    let n = next.len();
    let mut finish = |i: usize, q: &[__m256d; GROUPS]| {
        let (v, a) = best(q);
        (next[i], policy[i]) = (v, a);
        residual = residual.max((v - value[first + i]).abs());
    };
    // Two states at a time, both states' `Q` before either maximum: a state's maximum, comparisons and
    // choice are a chain of dependent instructions at its end, and with the next state's groups after
    // it in the code the CPU overlaps the two (on both cores 1.63–1.71 → 1.56–1.59 ms a sweep, README,
    // Speed).
    let mut i = 0;
    while i + 2 <= n {
        let c0 = at_column.column();
        at_column.step();
        let q0 = states.q(first + i, c0);
        let q1 = states.q(first + i + 1, at_column.column());
        at_column.step();
        finish(i, &q0);
        finish(i + 1, &q1);
        i += 2;
    }
    if i < n {
        finish(i, &states.q(first + i, at_column.column()));
    }
    residual
}

/// Groups of four actions a state has: 45 actions in 12 groups, the last with one.
#[cfg(target_arch = "x86_64")]
const GROUPS: usize = PADDED / 4;

/// What every state of a run reads beside its own rows; `FUTURES` and `AFFINE` as in [`sweep_states`].
#[cfg(target_arch = "x86_64")]
struct States<'a, const FUTURES: bool, const AFFINE: bool> {
    mdp: &'a Mdp,
    /// The cell values, each row's sectors in the order 0, 2, 4, 6, 1, 3, 5, 7
    /// ([`CellValues`](super::super::CellValues)).
    gathered: *const f64,
    layer_offset: [u32; 256],
    affine: Option<super::Affine<'a>>,
    gamma_v: __m256d,
    minus_inf: __m256d,
}

#[cfg(target_arch = "x86_64")]
impl<const FUTURES: bool, const AFFINE: bool> States<'_, FUTURES, AFFINE> {
    /// The `Q` of state `s`'s 48 lanes (−∞ where not allowed and past the 45th), `column` its column.
    #[target_feature(enable = "avx2")]
    unsafe fn q(&self, s: usize, column: usize) -> [__m256d; GROUPS] {
        let mdp = self.mdp;
        // SAFETY (all loads below): `s < states` (asserted by the caller), so the nine rows at
        // `s·9..s·9 + 9` and the 45 layers and rewards at `s·45..s·45 + 45` are inside their arrays (the
        // last group reads only the 45th), as are the 45 affine constants of `s` (a `[f64; 45]`, read the
        // same way); a gathered row `(l·columns + column)·8..+8` with `l ≤ top` is inside the cell values.
        let layers = mdp.next_layer.as_ptr().add(s * ACTIONS);
        let prob = mdp.prob.as_ptr().add(s * HORIZONTAL).cast::<f32>();
        let mut p = [[_mm256_setzero_pd(); 2]; HORIZONTAL];
        if FUTURES {
            // Each row as its even and its odd sectors, the order of the cell values.
            for (h, row) in p.iter_mut().enumerate() {
                let (lo, hi) = (_mm_load_ps(prob.add(h * 8)), _mm_load_ps(prob.add(h * 8 + 4)));
                *row = [
                    _mm256_cvtps_pd(_mm_shuffle_ps::<0b10_00_10_00>(lo, hi)),
                    _mm256_cvtps_pd(_mm_shuffle_ps::<0b11_01_11_01>(lo, hi)),
                ];
            }
        }
        // The affine terms of `s` (`AFFINE` only; else never read).
        let (constant, coef) = match &self.affine {
            Some(affine) if AFFINE => (affine.constant[s].as_ptr(), &affine.coef[s]),
            _ => (std::ptr::null(), &NO_COEF),
        };
        let at = Actions::<AFFINE> {
            p: &p,
            g_column: self.gathered.add(column * 8),
            layers,
            rewards: mdp.reward.as_ptr().add(s * ACTIONS),
            constant,
            coef,
            not_allowed: not_allowed(layers),
            layer_offset: &self.layer_offset,
            futures: FUTURES,
            gamma_v: self.gamma_v,
            minus_inf: self.minus_inf,
        };
        [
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
        ]
    }
}

/// A state's value and action from its `Q` lanes ([`pick`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn best(q: &[__m256d; GROUPS]) -> (f64, Option<u8>) {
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
    pick(max, equal, PADDED, |a| {
        let mut all = [0.0f64; PADDED];
        for (g, q_g) in q.iter().enumerate() {
            // SAFETY: `4·g + 4 ≤ 48`, inside `all`.
            unsafe { _mm256_storeu_pd(all.as_mut_ptr().add(4 * g), *q_g) };
        }
        all[a]
    })
}

/// Bit `a` of the result: action `a` of the state whose 45 layer bytes start at `layers` is not allowed
/// (its byte is `INVALID`); bits 45–47, the lanes past the 45th, are set too.
///
/// SAFETY: `layers..layers + 45` is readable (the two loads read bytes 0–31 and 29–44).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn not_allowed(layers: *const u8) -> u64 {
    let invalid = _mm256_set1_epi8(INVALID as i8);
    let low = _mm256_movemask_epi8(_mm256_cmpeq_epi8(_mm256_loadu_si256(layers.cast()), invalid)) as u32;
    let high = _mm_movemask_epi8(_mm_cmpeq_epi8(
        _mm_loadu_si128(layers.add(ACTIONS - 16).cast()),
        _mm256_castsi256_si128(invalid),
    )) as u32;
    u64::from(low) | (u64::from(high) << (ACTIONS - 16)) | (0b111 << ACTIONS)
}

/// Lane masks of four actions, indexed by their four not-allowed bits: lane `k` all ones where bit `k`
/// is set.
#[cfg(target_arch = "x86_64")]
#[repr(align(32))]
struct LaneMasks([[u64; 4]; 16]);

#[cfg(target_arch = "x86_64")]
static LANE_MASKS: LaneMasks = LaneMasks({
    let mut masks = [[0u64; 4]; 16];
    let mut bits = 0;
    while bits < 16 {
        let mut k = 0;
        while k < 4 {
            if bits >> k & 1 == 1 {
                masks[bits][k] = u64::MAX;
            }
            k += 1;
        }
        bits += 1;
    }
    masks
});

/// The `coef` of a state where the backup is not affine (never read).
#[cfg(target_arch = "x86_64")]
const NO_COEF: [f64; HORIZONTAL] = [0.0; HORIZONTAL];

/// What the groups of one state's actions read (see [`Actions::group`]); `AFFINE` as in
/// [`sweep_states`].
#[cfg(target_arch = "x86_64")]
struct Actions<'a, const AFFINE: bool> {
    /// The nine movement rows, widened: the even sectors and the odd ones.
    p: &'a [[__m256d; 2]; HORIZONTAL],
    /// The state's column's row of the cell values' second copy at layer 0.
    g_column: *const f64,
    /// The state's 45 next layers.
    layers: *const u8,
    /// The state's 45 rewards (read unless `AFFINE`).
    rewards: *const f32,
    /// `AFFINE`: the state's 45 constant terms (else null).
    constant: *const f64,
    /// `AFFINE`: the state's 9 weights of the future, one per horizontal action.
    coef: &'a [f64; HORIZONTAL],
    /// Bit `a`: action `a` is not allowed (bits 45–47 set: the lanes past the 45th).
    not_allowed: u64,
    /// Per layer, the `f64` offset of its gathered row from `g_column` (`INVALID`: the top layer's).
    layer_offset: &'a [u32; 256],
    /// Whether to compute the futures (else every one is +0: [`sweep_states`]).
    futures: bool,
    gamma_v: __m256d,
    minus_inf: __m256d,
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
                    // SAFETY: the offset is `l·columns·8` with `l ≤ top` (see `States::q`).
                    let row = self.g_column.add(self.layer_offset[usize::from(*self.layers.add(a))] as usize);
                    let [lo, hi] = self.p[a / VERTICAL];
                    *m_j = [_mm256_mul_pd(lo, _mm256_load_pd(row)), _mm256_mul_pd(hi, _mm256_load_pd(row.add(4)))];
                }
            }
        }
        let future = sum4(&m);
        // The rewards straight from the MDP's arrays (a copy into a padded buffer made the loads wait
        // for the copy's wider stores: module doc of `super::avx512`); the last group reads only the
        // 45th.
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
        // Lane k not allowed: its layer byte is INVALID (so are the lanes past the 45th). The lane mask
        // from a table, a plain load: widening the four layer bytes and comparing them took three cycles
        // of a floating-point pipe a group (llvm-mca, znver3; docs/speed.md).
        let lanes = LANE_MASKS.0[((self.not_allowed >> (4 * G)) & 15) as usize];
        _mm256_blendv_pd(q, self.minus_inf, _mm256_castsi256_pd(_mm256_load_si256(lanes.as_ptr().cast())))
    }
}

/// Lane `k` of the result is `((m₀+m₁)+(m₂+m₃))+((m₄+m₅)+(m₆+m₇))` of action `k`'s eight products
/// `m[k] = [[m₀, m₂, m₄, m₆], [m₁, m₃, m₅, m₇]]`: four horizontal sums in the pairwise order of
/// [`super::super::dot8`] (module doc).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sum4(m: &[[__m256d; 2]; 4]) -> __m256d {
    let pair = |j: usize| _mm256_add_pd(m[j][0], m[j][1]);
    let ab = _mm256_hadd_pd(pair(0), pair(1));
    let cd = _mm256_hadd_pd(pair(2), pair(3));
    _mm256_add_pd(_mm256_permute2f128_pd::<0x20>(ab, cd), _mm256_permute2f128_pd::<0x31>(ab, cd))
}
