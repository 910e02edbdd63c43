//! `solver.transitions = "quadrature"`: the N random draws of [`Draws::new`] replaced by the
//! deterministic nodes of a [`Lattice`] — the same conditional law and the same counting
//! ([`Draws::movement`]), so everything downstream is unchanged. The README gives its largest
//! difference from N = 1000 Monte Carlo on the default scenario.

use super::sampling::Draws;
use crate::wind::normal::{normal_cdf, normal_quantile};
use crate::wind::CellWind;
use nalgebra::Vector2;

/// The quadrature nodes, shared by every state: a rank-1 Fibonacci-type lattice on the unit square,
/// `(u_i, v_i) = ((i + ½)/M, frac(i·g/M + ½/M))` with `g = round(M/φ)`. A lattice covers the square far
/// more evenly than M random draws, and than a product grid, which matters for the step-shaped functions
/// (which neighbour?) being integrated. `u` is a direction quantile within the observed sector; `v` a
/// speed quantile, stored as the factor `speed/mean`: for Normal(mean, (ρ·mean)²) truncated at 0 (Eq. 7)
/// it is `1 + ρ·Φ⁻¹(Φ(−1/ρ) + v·(1 − Φ(−1/ρ)))`, the same for every cell since ρ is.
pub struct Lattice {
    /// Direction quantiles.
    pub direction_u: Vec<f64>,
    /// Speed ÷ mean speed at the speed quantiles.
    pub speed_factor: Vec<f64>,
}

impl Lattice {
    /// `points` nodes for relative speed spread `rho`.
    pub fn new(points: usize, rho: f64) -> Lattice {
        let m = points.max(1);
        let g = ((m as f64) / ((1.0 + 5f64.sqrt()) / 2.0)).round() as usize;
        let below = if rho > 0.0 { normal_cdf(-1.0 / rho) } else { 0.0 };
        let direction_u = (0..m).map(|i| (i as f64 + 0.5) / m as f64).collect();
        let speed_factor = (0..m)
            .map(|i| {
                let v = (((i * g) % m) as f64 + 0.5) / m as f64;
                if rho > 0.0 {
                    (1.0 + rho * normal_quantile(below + v * (1.0 - below))).max(0.0)
                } else {
                    1.0
                }
            })
            .collect();
        Lattice { direction_u, speed_factor }
    }
}

impl Draws {
    /// Deterministic quadrature of the same law (quasi-Monte Carlo) on the nodes of `lattice`: each
    /// node's direction quantile goes through the sector's inverse CDF (the same one the Monte Carlo
    /// draws use), its speed quantile through the truncated Normal; equal weights.
    pub fn quadrature(wind: &CellWind, k: usize, lattice: &Lattice) -> Draws {
        let sampler = wind.sampler(k);
        let m = lattice.direction_u.len();
        let (mut east, mut north) = (Vec::with_capacity(m), Vec::with_capacity(m));
        let mut sum = Vector2::zeros();
        for (&u, &factor) in lattice.direction_u.iter().zip(&lattice.speed_factor) {
            let w = sampler.unit_at(u) * (wind.speed_mps * factor);
            sum += w;
            east.push(w.x as f32);
            north.push(w.y as f32);
        }
        Draws { east, north, mean_mps: sum / m as f64, sector: k as u8 }
    }
}
