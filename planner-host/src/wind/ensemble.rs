//! κ and ρ per cell from the spread of an ensemble (`wind.uncertainty = "ensemble"`), in place of the
//! paper's fixed values. From the members' mean winds `w_1 … w_n` (n ≥ 2) of one cell:
//!
//! * **mean wind**: the members' mean vector `w̄ = Σ w_i / n`;
//! * **κ**: the von Mises maximum-likelihood concentration of the members' directions (toward which
//!   the air moves; calm members have none and are left out), `A(κ) = I₁(κ)/I₀(κ) = R̄` with `R̄` the
//!   mean resultant length `|Σ (sin θ_i, cos θ_i)| / n`, solved by the Best–Fisher approximation
//!   (Best & Fisher 1981; Fisher, *Statistical Analysis of Circular Data*, 1993, Eq. 4.40):
//!   `2R̄ + R̄³ + 5R̄⁵/6` for `R̄ < 0.53`, `−0.4 + 1.39R̄ + 0.43/(1 − R̄)` for `0.53 ≤ R̄ < 0.85`,
//!   `1/(R̄³ − 4R̄² + 3R̄)` above; then clamped to `[KAPPA_MIN, KAPPA_MAX]` (identical directions give
//!   `R̄ = 1`, κ = ∞; fewer than two directed members give `KAPPA_MIN`);
//! * **ρ**: the coefficient of variation of the members' speeds, `s / mean` with the sample standard
//!   deviation `s` (divisor n − 1), clamped to `[0, RHO_MAX]` (`RHO_MAX` when the mean speed is 0).

use nalgebra::Vector2;

/// Smallest κ used, rad⁻² (members in all directions: a nearly uniform direction law).
pub const KAPPA_MIN: f64 = 0.01;
/// Largest κ used, rad⁻² (members in one direction: a spread of about 1.8°).
pub const KAPPA_MAX: f64 = 1000.0;
/// Largest ρ used.
pub const RHO_MAX: f64 = 1.0;

/// The Best–Fisher approximation of the κ whose `A(κ) = I₁(κ)/I₀(κ)` is `r_bar`, before clamping.
pub fn kappa_best_fisher(r_bar: f64) -> f64 {
    if r_bar < 0.53 {
        2.0 * r_bar + r_bar.powi(3) + 5.0 * r_bar.powi(5) / 6.0
    } else if r_bar < 0.85 {
        -0.4 + 1.39 * r_bar + 0.43 / (1.0 - r_bar)
    } else {
        1.0 / (r_bar.powi(3) - 4.0 * r_bar.powi(2) + 3.0 * r_bar)
    }
}

/// Mean wind, κ and ρ of one cell from its members' winds (module doc); `members` has at least 2.
pub fn estimate(members: &[Vector2<f64>]) -> (Vector2<f64>, f64, f64) {
    let n = members.len() as f64;
    let mean = members.iter().sum::<Vector2<f64>>() / n;
    let directed: Vec<&Vector2<f64>> = members.iter().filter(|w| w.norm() > 0.0).collect();
    let kappa = if directed.len() < 2 {
        KAPPA_MIN
    } else {
        let resultant: Vector2<f64> = directed.iter().map(|w| *w / w.norm()).sum();
        let r_bar = resultant.norm() / directed.len() as f64;
        if r_bar >= 1.0 {
            KAPPA_MAX
        } else {
            kappa_best_fisher(r_bar).clamp(KAPPA_MIN, KAPPA_MAX)
        }
    };
    let speeds: Vec<f64> = members.iter().map(|w| w.norm()).collect();
    let mean_speed = speeds.iter().sum::<f64>() / n;
    let rho = if mean_speed > 0.0 {
        let var = speeds.iter().map(|s| (s - mean_speed).powi(2)).sum::<f64>() / (n - 1.0);
        (var.sqrt() / mean_speed).clamp(0.0, RHO_MAX)
    } else {
        RHO_MAX
    };
    (mean, kappa, rho)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_by_hand() {
        // Two members 90° apart, speeds 3 and 5: R̄ = |(1,0)+(0,1)|/2 = √2/2 = 0.70711 (middle branch):
        // κ = −0.4 + 1.39·0.70711 + 0.43/0.29289 = −0.4 + 0.98288 + 1.46812 = 2.05100;
        // speeds mean 4, s = √((1+1)/1) = 1.41421, ρ = 0.35355; mean vector (1.5, 2.5).
        let (mean, kappa, rho) = estimate(&[Vector2::new(3.0, 0.0), Vector2::new(0.0, 5.0)]);
        assert_eq!(mean, Vector2::new(1.5, 2.5));
        assert!((kappa - 2.05100).abs() < 1e-4, "{kappa}");
        assert!((rho - 0.35355).abs() < 1e-5, "{rho}");
        // Identical directions: the cap; opposite: R̄ = 0, the floor; a calm ensemble: ρ's cap.
        assert_eq!(estimate(&[Vector2::new(1.0, 1.0), Vector2::new(2.0, 2.0)]).1, KAPPA_MAX);
        assert_eq!(estimate(&[Vector2::new(1.0, 0.0), Vector2::new(-1.0, 0.0)]).1, KAPPA_MIN);
        assert_eq!(estimate(&[Vector2::zeros(), Vector2::zeros()]).2, RHO_MAX);
        // The branches meet (nearly) continuously.
        for r in [0.53, 0.85] {
            assert!((kappa_best_fisher(r - 1e-9) - kappa_best_fisher(r)).abs() < 0.02, "{r}");
        }
    }
}
