//! The Monte Carlo wind draws of one state (paper Eq. 14–15, with the observed sector in the state,
//! docs/architecture.md §3).
//!
//! For every cell and observed sector `k`, N winds are drawn with the direction conditioned on `k` and
//! the speed from the truncated Normal ([`CellWind::sampler`], [`CellWind::sample_speed`]). The **same**
//! N winds serve all nine horizontal actions (common random numbers: the actions are compared on the
//! same draws, so their differences are not sampling noise).
//!
//! Reproducibility: the draws of `(cell, k)` come from the ChaCha8 stream number `cell·8 + k` of
//! `solver.seed` ([`stream`]), so the MDP is bit-identical whatever the number of rayon threads. The order
//! in which [`Draws::new`] consumes a stream is part of that contract: changing it changes every table.

use crate::wind::CellWind;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random stream of `(cell, k)`.
pub fn stream(seed: u64, cell: usize, k: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream((cell * 8 + k) as u64);
    rng
}

/// The N wind draws of one state, structure-of-arrays in `f32` (the precision of the flight code's
/// sector rule), and their mean in `f64`. Made by [`Draws::new`] (Monte Carlo) or
/// [`Draws::quadrature`](super::quadrature) (deterministic nodes); counted by
/// [`Draws::movement`].
pub struct Draws {
    /// East components, m/s.
    pub east: Vec<f32>,
    /// North components, m/s.
    pub north: Vec<f32>,
    /// Mean wind of the draws (east, north), m/s.
    pub mean_mps: Vector2<f64>,
    /// The observed sector they are conditioned on.
    pub sector: u8,
}

impl Draws {
    /// `n` draws of the wind of `wind` conditioned on sector `k`.
    pub fn new(wind: &CellWind, k: usize, n: usize, rng: &mut ChaCha8Rng) -> Draws {
        let sampler = wind.sampler(k);
        // The stream gives the N direction uniforms first, in one block (ChaCha fills a block far faster
        // than it answers one call at a time), then the N speeds, one Normal draw each. The directions
        // are turned into vectors in a second loop that touches no random state.
        let mut bits = vec![0u64; n];
        rand::Rng::fill(rng, &mut bits[..]);
        let speeds: Vec<f64> = (0..n).map(|_| wind.sample_speed(rng)).collect();
        let (mut east, mut north) = (vec![0.0f32; n], vec![0.0f32; n]);
        let (mut sum_east, mut sum_north) = (0.0f64, 0.0f64); // scalars: the sum stays in registers
        for (((&b, &speed), e), nn) in bits.iter().zip(&speeds).zip(&mut east).zip(&mut north) {
            let w = sampler.unit_at_bits(b >> 11) * speed; // the direction quantile u = 53 random bits / 2⁵³
            sum_east += w.x;
            sum_north += w.y;
            (*e, *nn) = (w.x as f32, w.y as f32);
        }
        Draws { east, north, mean_mps: Vector2::new(sum_east, sum_north) / n as f64, sector: k as u8 }
    }
}
