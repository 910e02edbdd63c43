//! The winds of a sector state's Monte Carlo draws, four draws at a time in AVX2 intrinsics: the second
//! loop of [`Draws::new_from`](super::sampling::Draws::new_from), on a CPU with AVX2.
//!
//! Per draw `n`, from its 64 random bits `b_n` and its speed `s_n` (m/s), the wind (east, north) is
//! [`SectorSampler::unit_at_bits`]`(b_n >> 11)·s_n`: the knot `j = b >> 57` and fraction of the inverse
//! CDF, the bearing `φ` between knots `j` and `j + 1`, its bin and offset, and the bin's tabulated lower
//! edge rotated by the offset with fourth-order series. The scalar loop (`sampling.rs`) does one draw
//! after the other, a chain of some 60 dependent instructions each (two table reads, two conversions,
//! the series), which the CPU overlaps for only a few draws at a time: 17 % of the default's transition
//! build. Here four draws go down the same chain side by side.
//!
//! The same bits as the scalar loop, operation for operation (the test in `tests.rs` compares them on
//! every sector of real winds and on edge bits):
//! * the fraction, a 46-bit integer, is made a double by the exponent trick (`2⁵² + m` as bits, minus
//!   `2⁵²`), exact as the scalar conversion is, since AVX2 has no 64-bit integer conversion;
//! * `(φ/w) as u32` then `.min(127)` is a clamp to `[0, 127]` (`NaN` to 0, as `as` does) and a
//!   truncation; the offset's `clamp(0, w)` keeps a `NaN`, as `f64::clamp` does (the operand order of
//!   `max`/`min` below);
//! * no fused multiply-add (each product rounded, as in the scalar code);
//! * the sums of the winds run in draw order, the four draws of a vector one after the other.
//!
//! `unsafe`: calling the `#[target_feature]` kernel, guarded by the CPU check, and its loads and
//! stores through raw pointers: the draws' four arrays have one length (asserted), the knots are read
//! at `j`, `j + 1 ≤ 128` and the edges at `2·bin + 1 ≤ 255`, inside their tables.

use crate::wind::uncertain::SectorSampler;
#[cfg(target_arch = "x86_64")]
use crate::wind::uncertain::{BIN_WIDTH_RAD, SAMPLER_BINS};

/// Whether this CPU runs [`sector_winds`] (AVX2 on x86-64; never elsewhere).
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(super) fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The winds of the draws `bits` (random bits) and `speeds` (m/s) of `sampler`'s sector, as `f32` into
/// `east` and `north` (m/s), and the `f64` sums of their east and north components in draw order:
/// what the scalar loop of `Draws::new_from` gives, bit for bit. `None`, nothing written, on a CPU
/// without AVX2.
pub(super) fn sector_winds(
    sampler: &SectorSampler<'_>,
    bits: &[u64],
    speeds: &[f64],
    east: &mut [f32],
    north: &mut [f32],
) -> Option<(f64, f64)> {
    let n = bits.len();
    assert!(speeds.len() == n && east.len() == n && north.len() == n, "one speed and wind a draw");
    #[cfg(target_arch = "x86_64")]
    {
        if available() {
            let (knots, edges) = sampler.tables();
            let whole = n / 4 * 4;
            // SAFETY: the CPU has AVX2, and the kernel reads and writes `..whole` of arrays of length `n`.
            let sums = unsafe { four_at_a_time(knots, edges, bits, speeds, east, north, whole) };
            // The last 0–3 draws one at a time, their sums going on from the vector's.
            let direction = super::sampling::Direction::Sector(sampler);
            let (east, north) = (&mut east[whole..], &mut north[whole..]);
            return Some(super::sampling::winds_one_at_a_time(
                &direction,
                &bits[whole..],
                &speeds[whole..],
                east,
                north,
                sums,
            ));
        }
    }
    let _ = (sampler, east, north);
    None
}

/// The draws `..whole` (a multiple of 4, at most the arrays' common length), four at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn four_at_a_time(
    knots: &[f64; SAMPLER_BINS + 1],
    edges: &[[f64; 2]; SAMPLER_BINS],
    bits: &[u64],
    speeds: &[f64],
    east: &mut [f32],
    north: &mut [f32],
    whole: usize,
) -> (f64, f64) {
    use std::arch::x86_64::*;
    const FRACTION_BITS: i32 = 53 - SAMPLER_BINS.trailing_zeros() as i32;
    const _: () = assert!(FRACTION_BITS == 46 && SAMPLER_BINS == 128, "the shifts below");
    let fraction_mask = _mm256_set1_epi64x((1 << FRACTION_BITS) - 1);
    let two_52_bits = _mm256_set1_epi64x(0x4330_0000_0000_0000);
    let two_52 = _mm256_set1_pd(4_503_599_627_370_496.0);
    let fraction_scale = _mm256_set1_pd(1.0 / (1u64 << FRACTION_BITS) as f64);
    let (per_bin, width) = (_mm256_set1_pd(1.0 / BIN_WIDTH_RAD), _mm256_set1_pd(BIN_WIDTH_RAD));
    let (zero, last_bin) = (_mm256_setzero_pd(), _mm256_set1_pd((SAMPLER_BINS - 1) as f64));
    let (one, sixth) = (_mm256_set1_pd(1.0), _mm256_set1_pd(1.0 / 6.0));
    let (half, twenty_fourth) = (_mm256_set1_pd(0.5), _mm256_set1_pd(1.0 / 24.0));
    let (knot, edge) = (knots.as_ptr(), edges.as_ptr().cast::<f64>());
    let mut sum = _mm_setzero_pd(); // [east, north]
    let mut i = 0;
    while i < whole {
        // SAFETY (loads and stores): `i + 4 ≤ whole ≤` every array's length.
        let bits53 = _mm256_srli_epi64::<11>(_mm256_loadu_si256(bits.as_ptr().add(i).cast()));
        let m = _mm256_or_si256(_mm256_and_si256(bits53, fraction_mask), two_52_bits);
        let frac = _mm256_mul_pd(_mm256_sub_pd(_mm256_castsi256_pd(m), two_52), fraction_scale);
        // SAFETY: `j < 2⁷ = SAMPLER_BINS`, so `j` and `j + 1` index the knots.
        let j: [usize; 4] = std::array::from_fn(|k| (*bits.get_unchecked(i + k) >> 57) as usize);
        let (k0, k1) = pairs(knot, j);
        let phi = _mm256_add_pd(k0, _mm256_mul_pd(frac, _mm256_sub_pd(k1, k0)));
        // `max(x, 0)` gives 0 for NaN (its second operand), as `NaN as u32` does.
        let bin_f = _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(phi, per_bin), zero), last_bin);
        let bin = _mm256_cvttpd_epi32(bin_f);
        let below = _mm256_sub_pd(phi, _mm256_mul_pd(_mm256_cvtepi32_pd(bin), width));
        // `max(0, x)` and `min(w, x)` return `x` where it is NaN, as `f64::clamp` does.
        let delta = _mm256_min_pd(width, _mm256_max_pd(zero, below));
        // SAFETY: `bin ≤ 127`, so `2·bin + 1 ≤ 255` indexes the 128 `[sin, cos]` pairs.
        let mut bins = [0i32; 4];
        _mm_storeu_si128(bins.as_mut_ptr().cast(), bin);
        let (sin_a, cos_a) = pairs(edge, bins.map(|b| 2 * b as usize));
        let d2 = _mm256_mul_pd(delta, delta);
        let sin_d = _mm256_mul_pd(delta, _mm256_sub_pd(one, _mm256_mul_pd(d2, sixth)));
        let cos_d = _mm256_add_pd(
            _mm256_sub_pd(one, _mm256_mul_pd(d2, half)),
            _mm256_mul_pd(_mm256_mul_pd(d2, d2), twenty_fourth),
        );
        let x = _mm256_add_pd(_mm256_mul_pd(sin_a, cos_d), _mm256_mul_pd(cos_a, sin_d));
        let y = _mm256_sub_pd(_mm256_mul_pd(cos_a, cos_d), _mm256_mul_pd(sin_a, sin_d));
        let speed = _mm256_loadu_pd(speeds.as_ptr().add(i));
        let (we, wn) = (_mm256_mul_pd(x, speed), _mm256_mul_pd(y, speed));
        _mm_storeu_ps(east.as_mut_ptr().add(i), _mm256_cvtpd_ps(we));
        _mm_storeu_ps(north.as_mut_ptr().add(i), _mm256_cvtpd_ps(wn));
        // Draws i, i + 2 | i + 1, i + 3 as (east, north) pairs, added in draw order.
        let (even, odd) = (_mm256_unpacklo_pd(we, wn), _mm256_unpackhi_pd(we, wn));
        sum = _mm_add_pd(sum, _mm256_castpd256_pd128(even));
        sum = _mm_add_pd(sum, _mm256_castpd256_pd128(odd));
        sum = _mm_add_pd(sum, _mm256_extractf128_pd::<1>(even));
        sum = _mm_add_pd(sum, _mm256_extractf128_pd::<1>(odd));
        i += 4;
    }
    (_mm_cvtsd_f64(sum), _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum)))
}

/// `([t[i₀], t[i₁], t[i₂], t[i₃]], [t[i₀ + 1], …, t[i₃ + 1]])`: the pairs at four indices of a table, as
/// two vectors: four 16-byte loads and a transpose (with AVX2 gathers in their place this function took
/// 9.9 % of a default plan's samples under `perf`, with the loads 8.0 %). SAFETY: the caller keeps
/// every `iₖ + 1` inside the table.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pairs(t: *const f64, i: [usize; 4]) -> (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) {
    use std::arch::x86_64::*;
    let load = |k: usize| _mm_loadu_pd(t.add(i[k]));
    let (a, b) = (_mm256_set_m128d(load(2), load(0)), _mm256_set_m128d(load(3), load(1)));
    (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b))
}
