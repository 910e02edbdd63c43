//! `solver.transitions = "quadrature"`: the N random draws of [`Draws::new`] replaced by the
//! deterministic nodes of a [`Lattice`] — the same conditional law and the same counting
//! ([`Draws::movement`]), so everything downstream is unchanged. The README gives its largest
//! difference from N = 1000 Monte Carlo on the default scenario.

use super::sampling::{fallback_sector, samplers, Direction, Draws};
use crate::wind::uncertain::SectorSampler;
use crate::wind::CellWind;
use nalgebra::Vector2;

/// The quadrature nodes, shared by every state: a rank-1 Fibonacci-type lattice on the unit square,
/// `(u_i, v_i) = ((i + ½)/M, frac(i·g/M + ½/M))` with `g = round(M/φ)`. A lattice covers the square far
/// more evenly than M random draws, and than a product grid, which matters for the step-shaped functions
/// (which neighbour?) being integrated. `u` is a direction quantile within the observed sector (over the
/// whole circle for calm); `v` a speed quantile of the observation's speed law (Eq. 7 restricted to
/// `[c, ∞)` or, for calm, `[0, c)`: [`SpeedLaw::quantile`](crate::wind::uncertain::SpeedLaw::quantile)).
pub struct Lattice {
    /// Direction quantiles.
    pub direction_u: Vec<f64>,
    /// Speed quantiles.
    pub speed_v: Vec<f64>,
}

impl Lattice {
    /// `points` nodes.
    pub fn new(points: usize) -> Lattice {
        let m = points.max(1);
        let g = ((m as f64) / ((1.0 + 5f64.sqrt()) / 2.0)).round() as usize;
        let direction_u = (0..m).map(|i| (i as f64 + 0.5) / m as f64).collect();
        let speed_v = (0..m).map(|i| (((i * g) % m) as f64 + 0.5) / m as f64).collect();
        Lattice { direction_u, speed_v }
    }

    /// The speed of every node for observation `o` of `wind`: its speed quantile through the
    /// observation's truncated Normal. The eight sectors' laws are the same (`[c, ∞)`), so a cell's
    /// sector states share one list (the quantiles took 8 % of the large scenario's build, docs/speed.md).
    pub fn speeds(&self, wind: &CellWind, o: usize, calm_mps: f64) -> Vec<f64> {
        let speed = wind.observed_speed_law(o, calm_mps);
        self.speed_v.iter().map(|&v| speed.quantile(v)).collect()
    }
}

impl Draws {
    /// Deterministic quadrature of the same law (quasi-Monte Carlo) on the nodes of `lattice`: each
    /// node's direction quantile goes through the observation's inverse CDF (the same one the Monte Carlo
    /// draws use), its speed quantile through the observation's truncated Normal; equal weights.
    pub fn quadrature(wind: &CellWind, o: usize, calm_mps: f64, lattice: &Lattice) -> Draws {
        let speeds = lattice.speeds(wind, o, calm_mps);
        Draws::quadrature_from(&samplers(wind), &speeds, wind, o, lattice)
    }

    /// [`Draws::quadrature`] with the cell's [`samplers`] and the observation's node speeds
    /// ([`Lattice::speeds`]), made once for the states that share them.
    pub(crate) fn quadrature_from(
        samplers: &[SectorSampler<'_>],
        speeds: &[f64],
        wind: &CellWind,
        o: usize,
        lattice: &Lattice,
    ) -> Draws {
        let sampler = Direction::new(wind, samplers, o);
        let m = lattice.direction_u.len();
        assert_eq!(speeds.len(), m, "one speed a node");
        let (mut east, mut north) = (Vec::with_capacity(m), Vec::with_capacity(m));
        let mut sum = Vector2::zeros();
        for (&u, &speed) in lattice.direction_u.iter().zip(speeds) {
            let w = sampler.unit_at(u) * speed;
            sum += w;
            east.push(w.x as f32);
            north.push(w.y as f32);
        }
        Draws { east, north, mean_mps: sum / m as f64, sector: fallback_sector(wind, o) }
    }
}
