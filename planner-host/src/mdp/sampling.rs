//! The Monte Carlo wind draws of one state (paper Eq. 14–15, with the observed sector in the state,
//! docs/architecture.md §3).
//!
//! For every cell and observation `o` (docs/architecture.md §3), N winds are drawn from the cell's law
//! conditioned on `o`: for a sector `k`, the direction in `k` ([`CellWind::sampler`]) and the speed from
//! the Normal truncated to `[c, ∞)`; for calm, the direction unconditioned ([`CellWind::unit_at_any`])
//! and the speed truncated to `[0, c)` ([`CellWind::observed_speed_law`]), `c` the calm threshold
//! `platform.calm_wind_mps`. The **same** N winds serve all nine horizontal actions (common random
//! numbers: the actions are compared on the same draws, so their differences are not sampling noise).
//!
//! Reproducibility: the draws of `(cell, o)` come from the ChaCha8 stream number `cell·9 + o` of
//! `solver.seed` ([`stream`]), so the MDP is bit-identical whatever the number of rayon threads. The order
//! in which [`Draws::new`] consumes a stream is part of that contract: changing it changes every table.

use crate::wind::uncertain::{SectorSampler, CALM, OBSERVATIONS};
use crate::wind::CellWind;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The random stream of `(cell, o)`: number `cell·9 + o` of `seed`.
pub fn stream(seed: u64, cell: usize, o: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream((cell * OBSERVATIONS + o) as u64);
    rng
}

/// The direction law of the draws of observation `o`: the sector's sampler, or for calm the eight
/// sectors' samplers (the unconditioned direction, [`CellWind::unit_at_any`]).
pub(crate) enum Direction<'a> {
    /// Conditioned on one sector.
    Sector(&'a SectorSampler<'a>),
    /// Unconditioned (calm).
    Any(&'a CellWind, &'a [SectorSampler<'a>]),
}

/// The eight sector samplers of a cell's wind ([`CellWind::sampler`]): the direction laws of all nine
/// of its states (each sector's own, and all eight for calm). Made once a cell: made per state, calm's
/// eight doubled the work, most of it `exp` (docs/speed.md).
pub(crate) fn samplers(wind: &CellWind) -> Vec<SectorSampler<'_>> {
    (0..8).map(|k| wind.sampler(k)).collect()
}

impl<'a> Direction<'a> {
    /// The direction law of observation `o` of `wind`, from its [`samplers`].
    pub(crate) fn new(wind: &'a CellWind, samplers: &'a [SectorSampler<'a>], o: usize) -> Direction<'a> {
        match samplers.get(o) {
            Some(sampler) if o != CALM => Direction::Sector(sampler),
            _ => Direction::Any(wind, samplers),
        }
    }

    /// The unit vector at direction quantile `u ∈ [0, 1)`.
    #[inline]
    pub(crate) fn unit_at(&self, u: f64) -> Vector2<f64> {
        match self {
            Direction::Sector(s) => s.unit_at(u),
            Direction::Any(wind, samplers) => wind.unit_at_any(samplers, u),
        }
    }

    /// [`Self::unit_at`] of `u = bits53·2⁻⁵³` (`bits53 < 2⁵³`).
    #[inline]
    pub(crate) fn unit_at_bits(&self, bits53: u64) -> Vector2<f64> {
        match self {
            Direction::Sector(s) => s.unit_at_bits(bits53),
            Direction::Any(wind, samplers) => wind.unit_at_any(samplers, bits53 as f64 * (1.0 / (1u64 << 53) as f64)),
        }
    }
}

/// The movement sector a draw with zero ground velocity counts in: the observed sector, or for calm
/// the most probable direction sector.
pub(crate) fn fallback_sector(wind: &CellWind, o: usize) -> u8 {
    if o == CALM {
        super::most_probable(&wind.sector_mass) as u8
    } else {
        o as u8
    }
}

/// The random bits and speeds [`Draws::new_from`] draws before it makes the winds: kept from state to
/// state (a cell's nine), where allocating and zeroing them for every state took about 1 % of the
/// default's transition build (docs/speed.md). Every call overwrites what it reads.
#[derive(Default)]
pub(crate) struct DrawBuffers {
    bits: Vec<u64>,
    speeds: Vec<f64>,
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
    /// The movement sector of a draw whose ground velocity is exactly zero ([`fallback_sector`]).
    pub sector: u8,
}

impl Draws {
    /// `n` draws of the wind of `wind` conditioned on observation `o` (a sector, or [`CALM`]) under the
    /// calm threshold `calm_mps`.
    pub fn new(wind: &CellWind, o: usize, calm_mps: f64, n: usize, rng: &mut ChaCha8Rng) -> Draws {
        Draws::new_from(&samplers(wind), &mut DrawBuffers::default(), wind, o, calm_mps, n, rng)
    }

    /// [`Draws::new`] with the cell's [`samplers`], made once for its nine states, and the random bits
    /// and speeds in `buffers`, reused from state to state.
    pub(crate) fn new_from(
        samplers: &[SectorSampler<'_>],
        buffers: &mut DrawBuffers,
        wind: &CellWind,
        o: usize,
        calm_mps: f64,
        n: usize,
        rng: &mut ChaCha8Rng,
    ) -> Draws {
        let sampler = Direction::new(wind, samplers, o);
        let speed = wind.observed_speed_law(o, calm_mps);
        // The stream gives the N direction uniforms first, in one block (ChaCha fills a block far faster
        // than it answers one call at a time), then the N speeds, one Normal draw each. The directions
        // are turned into vectors in a second loop that touches no random state.
        let DrawBuffers { bits, speeds } = buffers;
        bits.resize(n, 0);
        rand::Rng::fill(rng, &mut bits[..]);
        speeds.clear();
        speeds.extend((0..n).map(|_| speed.sample(rng)));
        let (mut east, mut north) = (vec![0.0f32; n], vec![0.0f32; n]);
        // A sector's draws four at a time where the CPU has AVX2 (the same bits, `draws_avx2.rs`).
        let vector = match sampler {
            Direction::Sector(sampler) => super::draws_avx2::sector_winds(sampler, bits, speeds, &mut east, &mut north),
            Direction::Any(..) => None,
        };
        let (sum_east, sum_north) =
            vector.unwrap_or_else(|| winds_one_at_a_time(&sampler, bits, speeds, &mut east, &mut north, (0.0, 0.0)));
        let sector = fallback_sector(wind, o);
        Draws { east, north, mean_mps: Vector2::new(sum_east, sum_north) / n as f64, sector }
    }
}

/// The winds (east, north, m/s, as `f32`) of the draws `bits` (random bits) and `speeds` (m/s), and the
/// `f64` sums of their components in draw order from `sums`, one draw after the other: what
/// `draws_avx2.rs` does four at a time (and this for its last 0–3 draws).
pub(crate) fn winds_one_at_a_time(
    sampler: &Direction<'_>,
    bits: &[u64],
    speeds: &[f64],
    east: &mut [f32],
    north: &mut [f32],
    sums: (f64, f64),
) -> (f64, f64) {
    let (mut sum_east, mut sum_north) = sums; // scalars: the sum stays in registers
    for (((&b, &speed), e), nn) in bits.iter().zip(speeds).zip(east).zip(north) {
        let w = sampler.unit_at_bits(b >> 11) * speed; // the direction quantile u = 53 random bits / 2⁵³
        sum_east += w.x;
        sum_north += w.y;
        (*e, *nn) = (w.x as f32, w.y as f32);
    }
    (sum_east, sum_north)
}
