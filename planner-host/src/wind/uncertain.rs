//! The uncertain wind of one cell (paper §3.2.2): direction ~ von Mises(mean, κ) (Eq. 6), speed ~
//! Normal(mean, (ρ·mean)²) truncated at 0 (Eq. 7), independent.
//!
//! Directions here are bearings the air moves **toward**, clockwise from north, in radians.
//! * Sector masses `P(k | cell)` (Eq. 13) are integrated numerically with Simpson's rule,
//!   [`SIMPSON_PANELS`] panels per 45° sector, and normalised so they sum to 1.
//! * Sampling conditioned on an observed sector `k` (Eq. 14–15 with the sector in the state) uses the
//!   inverse CDF of the von Mises density restricted to the sector, tabulated on [`SAMPLER_BINS`] bins
//!   (piecewise-constant density within a bin). Unconditional sampling first draws the sector from its
//!   mass, then the direction within it, which is the same distribution. No well-kept crate offers a
//!   von Mises sampler (rand_distr has none), and none offers the sector-truncated one we need.
//! * Truncation of the speed at 0 is by rejection (redraw), so the speed law is the truncated Normal.
//! * A cell with an exactly calm mean wind has no mean direction: all sectors get mass 1/8.

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::{FRAC_PI_4, FRAC_PI_8, TAU};

/// Simpson panels per sector for the sector masses.
pub const SIMPSON_PANELS: usize = 64;
/// Inverse-CDF bins per sector for conditional sampling.
pub const SAMPLER_BINS: usize = 128;

/// First bearing (radians) of sector `k`: `k·45° − 22.5°`.
pub fn sector_start_rad(k: usize) -> f64 {
    k as f64 * FRAC_PI_4 - FRAC_PI_8
}

/// The uncertain wind of one cell.
#[derive(Clone, Debug)]
pub struct CellWind {
    /// Mean wind (east, north), m/s.
    pub mean_mps: Vector2<f64>,
    /// Mean speed `|mean|`, m/s.
    pub speed_mps: f64,
    /// Mean bearing toward which the air moves, radians.
    pub toward_rad: f64,
    /// κ, rad⁻².
    pub kappa: f64,
    /// ρ.
    pub rho: f64,
    /// `P(k | cell)` for the 8 sectors, summing to 1.
    pub sector_mass: [f64; 8],
    /// Per sector, the cumulative (unnormalised) bin weights of the conditional direction law.
    cdf: Box<[[f64; SAMPLER_BINS]; 8]>,
}

impl CellWind {
    /// The uncertain wind around `mean_mps` with concentration `kappa` and relative speed spread `rho`.
    pub fn new(mean_mps: Vector2<f64>, kappa: f64, rho: f64) -> CellWind {
        let speed_mps = mean_mps.norm();
        let calm = speed_mps == 0.0;
        let toward_rad = if calm { 0.0 } else { mean_mps.x.atan2(mean_mps.y) };
        // exp(κ(cos(θ − μ) − 1)) ≤ 1: no overflow for any κ; far sectors underflow to 0 mass, as they should.
        let density = |theta: f64| if calm { 1.0 } else { (kappa * ((theta - toward_rad).cos() - 1.0)).exp() };
        let mut sector_mass = [0.0; 8];
        for (k, mass) in sector_mass.iter_mut().enumerate() {
            *mass = simpson(density, sector_start_rad(k), FRAC_PI_4, SIMPSON_PANELS);
        }
        let total: f64 = sector_mass.iter().sum();
        sector_mass.iter_mut().for_each(|m| *m /= total);
        let width = FRAC_PI_4 / SAMPLER_BINS as f64;
        let mut cdf = Box::new([[0.0; SAMPLER_BINS]; 8]);
        for (k, row) in cdf.iter_mut().enumerate() {
            let mid = |b: usize| sector_start_rad(k) + (b as f64 + 0.5) * width;
            // Relative to the sector's own peak, so even a sector of negligible mass can be sampled.
            let peak = (0..SAMPLER_BINS).map(|b| (mid(b) - toward_rad).cos()).fold(f64::MIN, f64::max);
            let mut acc = 0.0;
            for (b, slot) in row.iter_mut().enumerate() {
                acc += if calm { 1.0 } else { (kappa * ((mid(b) - toward_rad).cos() - peak)).exp() };
                *slot = acc;
            }
        }
        CellWind { mean_mps, speed_mps, toward_rad, kappa, rho, sector_mass, cdf }
    }

    /// A direction (bearing toward, radians) drawn from the von Mises law conditioned on sector `k`.
    pub fn sample_direction_in<R: Rng>(&self, k: usize, rng: &mut R) -> f64 {
        let row = &self.cdf[k];
        let target = rng.random::<f64>() * row[SAMPLER_BINS - 1];
        let b = row.partition_point(|&c| c <= target).min(SAMPLER_BINS - 1);
        let below = if b == 0 { 0.0 } else { row[b - 1] };
        let weight = row[b] - below;
        let frac = if weight > 0.0 { ((target - below) / weight).clamp(0.0, 1.0) } else { 0.5 };
        let width = FRAC_PI_4 / SAMPLER_BINS as f64;
        (sector_start_rad(k) + (b as f64 + frac) * width).rem_euclid(TAU)
    }

    /// A speed drawn from Normal(mean, (ρ·mean)²) truncated at 0, m/s.
    pub fn sample_speed<R: Rng>(&self, rng: &mut R) -> f64 {
        let sigma = self.rho * self.speed_mps;
        if sigma == 0.0 {
            return self.speed_mps;
        }
        let normal = Normal::new(self.speed_mps, sigma).expect("σ is finite and positive");
        loop {
            let w = normal.sample(rng);
            if w >= 0.0 {
                return w;
            }
        }
    }

    /// A sector drawn from `P(k | cell)`.
    pub fn sample_sector<R: Rng>(&self, rng: &mut R) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (k, m) in self.sector_mass.iter().enumerate() {
            acc += m;
            if u < acc {
                return k;
            }
        }
        // Rounding left u above the last partial sum: the last sector with mass.
        self.sector_mass.iter().rposition(|&m| m > 0.0).unwrap_or(7)
    }

    /// A wind vector (east, north), m/s, drawn conditioned on sector `k`; also returns its bearing.
    pub fn sample_in<R: Rng>(&self, k: usize, rng: &mut R) -> (Vector2<f64>, f64) {
        let theta = self.sample_direction_in(k, rng);
        let w = self.sample_speed(rng);
        (Vector2::new(w * theta.sin(), w * theta.cos()), theta)
    }
}

/// Composite Simpson rule of `f` over `[a, a + width]` with `panels` (even) panels.
pub fn simpson(f: impl Fn(f64) -> f64, a: f64, width: f64, panels: usize) -> f64 {
    let h = width / panels as f64;
    let mut sum = f(a) + f(a + width);
    for i in 1..panels {
        sum += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}
