//! The standard Normal distribution's CDF `Φ` and quantile `Φ⁻¹`, for the speed quantiles of the
//! quadrature transitions: the speed law of Eq. 7, Normal(mean, (ρ·mean)²) truncated at 0, inverted at a
//! quantile `v` as `mean·(1 + ρ·Φ⁻¹(Φ(−1/ρ) + v·(1 − Φ(−1/ρ))))` (`mdp::quadrature::Lattice`).
//!
//! Each is a classical closed-form approximation, accurate far beyond what the lattice needs, with its
//! source named below; the tests check both against independently tabulated values to the stated
//! accuracy. (The Monte Carlo speed draws do not use these: they take `rand_distr`'s Normal and reject
//! negative speeds, `wind::uncertain`.)

/// Standard normal CDF `Φ(x) = erfc(−x/√2)/2`, with `erfc` from Numerical Recipes' `erfcc` (Press et al.,
/// *Numerical Recipes in C*, 2nd ed., §6.2: a Chebyshev fit of `erfc(z)·exp(z²)` in `t = 1/(1 + z/2)`,
/// fractional error below 1.2e-7 for every `z ≥ 0`). The smaller of `Φ(x)` and `1 − Φ(x)` is
/// `erfc(|x|/√2)/2`, so it keeps that relative accuracy deep in both tails, where `1 − Φ` by cancellation
/// (or Abramowitz–Stegun 7.1.26, absolute error 1.5e-7) would not.
pub fn normal_cdf(x: f64) -> f64 {
    // Press et al.'s coefficients, evaluated by Horner's rule; `erfc` of |x|, reflected for x ≥ 0.
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

/// Standard normal quantile Φ⁻¹(p) for p in (0, 1): P. J. Acklam's rational approximation (a rational
/// function of `p − ½` in the centre, of `√(−2 ln p)` in the tails below 0.02425 and above 0.97575;
/// relative error below 1.15e-9), without his optional Newton refinement step. `p` is clamped into
/// `(0, 1)` so that the tails stay finite.
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] =
        [7.784_695_709_041_462e-3, 3.224_671_290_700_398e-1, 2.445_134_137_142_996, 3.754_408_661_907_416];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.024_25 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.024_25 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ at x, to 17 digits (computed with mpmath at 30 digits; e.g. Φ(1) = 0.8413447460685429).
    const CDF: [(f64, f64); 7] = [
        (-5.0, 2.866_515_718_791_939e-7),
        (-3.0, 1.349_898_031_630_094_6e-3),
        (-1.0, 0.158_655_253_931_457_05),
        (0.0, 0.5),
        (1.0, 0.841_344_746_068_542_9),
        (1.959_963_984_540_054, 0.975),
        (2.0, 0.977_249_868_051_820_8),
    ];

    /// Φ⁻¹ at p, to 17 digits (the same way; e.g. Φ⁻¹(0.975) = 1.959963984540054).
    const QUANTILE: [(f64, f64); 7] = [
        (1e-6, -4.753_424_308_822_899),
        (0.001, -3.090_232_306_167_813_5),
        (0.024, -1.977_368_428_181_946_7),
        (0.1, -1.281_551_565_544_600_5),
        (0.5, 0.0),
        (0.975, 1.959_963_984_540_054),
        (0.9999, 3.719_016_485_455_680_6),
    ];

    /// The smaller tail `min(Φ, 1 − Φ)` has relative error below Numerical Recipes' 1.2e-7 bound.
    #[test]
    fn cdf_matches_tabulated_values_to_the_erfcc_bound() {
        for (x, p) in CDF {
            let got = normal_cdf(x);
            let (tail, tail_got) = if x < 0.0 { (p, got) } else { (1.0 - p, 1.0 - got) };
            let rel = (tail_got - tail).abs() / tail;
            assert!(rel < 1.2e-7, "Φ({x}) = {got}, tabulated {p}: relative tail error {rel:e}");
        }
    }

    /// Relative error below Acklam's 1.15e-9 bound (absolute at the median, where Φ⁻¹ = 0).
    #[test]
    fn quantile_matches_tabulated_values_to_acklams_bound() {
        for (p, z) in QUANTILE {
            let got = normal_quantile(p);
            let err = if z == 0.0 { got.abs() } else { ((got - z) / z).abs() };
            assert!(err < 1.15e-9, "Φ⁻¹({p}) = {got}, tabulated {z}: error {err:e}");
        }
    }

    /// The two are inverse to each other to the CDF's accuracy (1.2e-7 of the smaller tail, plus the
    /// quantile's far smaller share), across both tails and the centre.
    #[test]
    fn quantile_inverts_cdf() {
        for i in 1..200 {
            let p = f64::from(i) / 200.0;
            let back = normal_cdf(normal_quantile(p));
            assert!((back - p).abs() < 1.3e-7 * p.min(1.0 - p), "Φ(Φ⁻¹({p})) = {back}");
        }
    }
}
