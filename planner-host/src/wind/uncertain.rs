//! The uncertain wind of one cell (paper §3.2.2): direction ~ von Mises(mean, κ) (Eq. 6), speed ~
//! Normal(mean, (ρ·mean)²) truncated at 0 (Eq. 7), independent.
//!
//! Directions here are bearings the air moves **toward**, clockwise from north, in radians.
//! * Sector masses `P(k | cell)` (Eq. 13) are integrated numerically with Simpson's rule,
//!   [`SIMPSON_PANELS`] panels per 45° sector, and normalised so they sum to 1.
//! * Sampling conditioned on an observed sector `k` (Eq. 14–15 with the sector in the state) uses the
//!   inverse CDF of the von Mises density restricted to the sector: the density is tabulated on
//!   [`SAMPLER_BINS`] bins (piecewise constant within a bin), its inverse CDF at `SAMPLER_BINS + 1`
//!   equally spaced levels, and a draw interpolates linearly between those knots. Unconditional sampling first draws the sector from its
//!   mass, then the direction within it, which is the same distribution. No well-kept crate offers a
//!   von Mises sampler (rand_distr has none), and none offers the sector-truncated one we need.
//! * Truncation of the speed at 0 is by rejection (redraw), so the speed law is the truncated Normal.
//! * A cell with an exactly calm mean wind has no mean direction: all sectors get mass 1/8.
//! * **The observation** (docs/architecture.md §3) is one of nine classes of the measured wind: its
//!   sector `k`, or calm when the speed is below the calm threshold `c` (`platform.calm_wind_mps`) or
//!   zero. Direction and speed are independent, so `P(calm) = P(speed < c)` under the truncated Normal
//!   ([`CellWind::calm_mass`]) and `P(k, not calm) = P(k)·(1 − P(calm))`
//!   ([`CellWind::observation_mass`]). Draws conditioned on sector `k` take the direction in `k` and
//!   the speed from the Normal truncated to `[c, ∞)`; draws conditioned on calm take the direction
//!   unconditioned and the speed truncated to `[0, c)` ([`SpeedLaw`]).

use nalgebra::Vector2;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::{FRAC_PI_4, FRAC_PI_8, TAU};

/// Simpson panels per sector for the sector masses.
pub const SIMPSON_PANELS: usize = 64;
/// Inverse-CDF bins per sector for conditional sampling (a power of two: draws read the knot index
/// off the random bits, [`SectorSampler::unit_at_bits`]).
pub const SAMPLER_BINS: usize = 128;

/// Rejection tries of [`CellWind::sample_speed`] before it draws from the inverse CDF instead.
pub const MAX_SPEED_REJECTIONS: usize = 64;
const _: () = assert!(SAMPLER_BINS.is_power_of_two());

/// First bearing (radians) of sector `k`: `k·45° − 22.5°`.
pub fn sector_start_rad(k: usize) -> f64 {
    k as f64 * FRAC_PI_4 - FRAC_PI_8
}

/// The observations of the measured wind: the 8 sectors and calm (`policy_runtime::OBSERVATIONS`).
pub const OBSERVATIONS: usize = policy_runtime::OBSERVATIONS as usize;
/// The calm observation's index (`policy_runtime::CALM`).
pub const CALM: usize = policy_runtime::CALM as usize;

/// The speed law of one cell restricted to `[lo, hi)`: Normal(mean, σ²) with σ = ρ·mean, truncated to
/// the interval (and at 0), for draws conditioned on an observation.
///
/// A draw rejects Normal draws outside the interval when the interval holds at least half of the
/// Normal's mass (at most [`MAX_SPEED_REJECTIONS`] tries, then the inverse CDF), and otherwise uses the
/// inverse CDF of the truncated law directly (an interval deep in a tail would make rejection slow).
/// The inverse CDF works in the upper tail's complement when the interval lies above the mean, so it
/// keeps its relative accuracy there. With σ = 0 (a calm mean or ρ = 0) the speed is the mean clamped
/// into the interval: then the law is a point, and an observation it cannot produce has mass 0.
#[derive(Clone, Copy, Debug)]
pub struct SpeedLaw {
    mean: f64,
    sigma: f64,
    lo: f64,
    hi: f64,
    /// Standardised lower bound `(lo − mean)/σ`.
    a: f64,
    /// The inverse CDF's ends: `(Φ(−a), Φ(−b))` when `a ≥ 0` (upper tail), else `(Φ(a), Φ(b))`.
    ends: (f64, f64),
    /// Whether rejection is used.
    reject: bool,
}

impl SpeedLaw {
    /// The law of a Normal(mean, σ²) speed restricted to `[lo, hi)`, `0 ≤ lo < hi ≤ ∞`.
    pub fn new(mean: f64, sigma: f64, lo: f64, hi: f64) -> SpeedLaw {
        use super::normal::normal_cdf;
        let (a, b) = if sigma > 0.0 { ((lo - mean) / sigma, (hi - mean) / sigma) } else { (0.0, 0.0) };
        let ends = if a >= 0.0 { (normal_cdf(-a), normal_cdf(-b)) } else { (normal_cdf(a), normal_cdf(b)) };
        let reject = sigma > 0.0 && ends_mass(a, ends) >= 0.5;
        SpeedLaw { mean, sigma, lo, hi, a, ends, reject }
    }

    /// The Normal's mass in `[lo, hi)` (1 or 0 for σ = 0: whether the mean lies in it).
    pub fn mass(&self) -> f64 {
        if self.sigma > 0.0 {
            ends_mass(self.a, self.ends)
        } else {
            f64::from(u8::from(self.lo <= self.mean && self.mean < self.hi))
        }
    }

    /// A speed drawn from the law, m/s.
    #[inline]
    pub fn sample<R: Rng>(&self, rng: &mut R) -> f64 {
        if self.sigma == 0.0 || self.sigma.is_nan() {
            return self.point();
        }
        if self.reject {
            for _ in 0..MAX_SPEED_REJECTIONS {
                let z: f64 = StandardNormal.sample(rng);
                let w = self.mean + self.sigma * z;
                if w >= self.lo && w < self.hi {
                    return w;
                }
            }
        }
        self.quantile(rng.random())
    }

    /// The law's quantile at `u ∈ [0, 1)`, m/s.
    pub fn quantile(&self, u: f64) -> f64 {
        if self.sigma.is_nan() || self.sigma <= 0.0 {
            return self.point();
        }
        use super::normal::normal_quantile;
        let (p, q) = self.ends;
        let z = if self.a >= 0.0 {
            // Both bounds above the mean: invert the upper tail Q(x) = Φ(−x), accurate there.
            -normal_quantile(p - u * (p - q))
        } else {
            normal_quantile(p + u * (q - p))
        };
        (self.mean + self.sigma * z).clamp(self.lo, self.top())
    }

    /// The largest speed of the half-open interval `[lo, hi)`: the float just below `hi` (`f64::MAX` for
    /// an unbounded one), so that a draw conditioned on calm is calm for the runtime's `<` test too.
    fn top(&self) -> f64 {
        if self.hi.is_nan() || self.hi <= self.lo {
            self.lo // an empty interval (a calm threshold of 0): the law has no mass there
        } else if self.hi.is_finite() {
            f64::from_bits(self.hi.to_bits() - 1).max(self.lo)
        } else {
            f64::MAX
        }
    }

    /// The speed of a point law (σ = 0): the mean clamped into the interval.
    fn point(&self) -> f64 {
        if self.mean.is_nan() {
            return self.lo;
        }
        self.mean.clamp(self.lo, self.top())
    }
}

/// The Normal's mass between the ends of a [`SpeedLaw`]: `Φ(−a) − Φ(−b)` in the upper tail, else
/// `Φ(b) − Φ(a)`.
fn ends_mass(a: f64, ends: (f64, f64)) -> f64 {
    if a >= 0.0 {
        ends.0 - ends.1
    } else {
        ends.1 - ends.0
    }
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
}

/// The direction law of one cell conditioned on one sector, tabulated for inverse-CDF draws. Built on
/// demand (≈1 KiB), so a wind model of a large grid holds only the masses.
#[derive(Clone, Debug)]
pub struct SectorSampler<'a> {
    wind: &'a CellWind,
    sector: usize,
    /// The inverse CDF at the `SAMPLER_BINS + 1` levels `j/SAMPLER_BINS`, as bearings from the sector's
    /// start (radians, 0 … π/4); draws interpolate linearly between these knots, so a draw costs no
    /// search and no division.
    knots: [f64; SAMPLER_BINS + 1],
    /// `[sin, cos]` of the lower edge of each of the sector's bins (shared, built once).
    edges: &'static [[f64; 2]; SAMPLER_BINS],
}

impl CellWind {
    /// The uncertain wind around `mean_mps` with concentration `kappa` and relative speed spread `rho`.
    pub fn new(mean_mps: Vector2<f64>, kappa: f64, rho: f64) -> CellWind {
        let speed_mps = mean_mps.norm();
        let calm = speed_mps == 0.0;
        let toward_rad = if calm { 0.0 } else { mean_mps.x.atan2(mean_mps.y) };
        let (sin_mu, cos_mu) = toward_rad.sin_cos();
        let nodes = simpson_nodes();
        let mut sector_mass = [0.0; 8];
        for (k, mass) in sector_mass.iter_mut().enumerate() {
            // Simpson's rule of exp(κ(cos(θ − μ) − 1)) ≤ 1 (no overflow for any κ; far sectors underflow to
            // 0 mass, as they should), with cos(θ − μ) = cos θ cos μ + sin θ sin μ on tabulated nodes.
            let mut sum = 0.0;
            for (i, &(sin_t, cos_t)) in nodes[k].iter().enumerate() {
                let f = if calm { 1.0 } else { (kappa * (cos_t * cos_mu + sin_t * sin_mu - 1.0)).exp() };
                let w = if i == 0 || i == SIMPSON_PANELS {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                sum += w * f;
            }
            *mass = sum * (FRAC_PI_4 / SIMPSON_PANELS as f64) / 3.0;
        }
        let total: f64 = sector_mass.iter().sum();
        sector_mass.iter_mut().for_each(|m| *m /= total);
        CellWind { mean_mps, speed_mps, toward_rad, kappa, rho, sector_mass }
    }

    /// The direction law conditioned on sector `k`, ready for draws.
    pub fn sampler(&self, k: usize) -> SectorSampler<'_> {
        let calm = self.speed_mps == 0.0;
        let (sin_mu, cos_mu) = self.toward_rad.sin_cos();
        let mids = &bin_tables().mids[k];
        let cos_rel: [f64; SAMPLER_BINS] = std::array::from_fn(|b| mids[b].1 * cos_mu + mids[b].0 * sin_mu);
        // Relative to the sector's own peak, so even a sector of negligible mass can be sampled.
        let peak = cos_rel.iter().copied().fold(f64::MIN, f64::max);
        let weights: [f64; SAMPLER_BINS] =
            std::array::from_fn(|b| if calm { 1.0 } else { (self.kappa * (cos_rel[b] - peak)).exp() });
        let total: f64 = weights.iter().sum();
        // Inverse CDF of the piecewise-constant density at the levels j/SAMPLER_BINS (a merge walk).
        let mut knots = [0.0; SAMPLER_BINS + 1];
        let (mut b, mut below) = (0usize, 0.0f64);
        for (j, knot) in knots.iter_mut().enumerate().take(SAMPLER_BINS) {
            let level = j as f64 / SAMPLER_BINS as f64 * total;
            while b < SAMPLER_BINS - 1 && below + weights[b] <= level {
                below += weights[b];
                b += 1;
            }
            let frac = if weights[b] > 0.0 { ((level - below) / weights[b]).clamp(0.0, 1.0) } else { 0.5 };
            *knot = (b as f64 + frac) * BIN_WIDTH_RAD;
        }
        // The top knot is the end of the last bin with weight (a spike leaves the rest of the sector empty).
        let last = weights.iter().rposition(|&w| w > 0.0).unwrap_or(SAMPLER_BINS - 1);
        knots[SAMPLER_BINS] = (last + 1) as f64 * BIN_WIDTH_RAD;
        SectorSampler { wind: self, sector: k, knots, edges: &bin_tables().edges[k] }
    }

    /// A direction (bearing toward, radians) drawn from the von Mises law conditioned on sector `k`.
    pub fn sample_direction_in<R: Rng>(&self, k: usize, rng: &mut R) -> f64 {
        let sampler = self.sampler(k);
        let (b, offset) = sampler.draw_bin(rng);
        wrap(sector_start_rad(k) + b as f64 * BIN_WIDTH_RAD + offset)
    }

    /// The speed law restricted to `[lo, hi)` (see [`SpeedLaw`]).
    pub fn speed_law(&self, lo: f64, hi: f64) -> SpeedLaw {
        SpeedLaw::new(self.speed_mps, self.rho * self.speed_mps, lo, hi)
    }

    /// `P(calm)`: the probability that the speed (Normal truncated at 0) is below `calm_mps`, or exactly
    /// zero — the runtime's calm rule. A calm mean wind (speed 0, so σ = 0) is calm with probability 1.
    pub fn calm_mass(&self, calm_mps: f64) -> f64 {
        let sigma = self.rho * self.speed_mps;
        if sigma.is_nan() || sigma <= 0.0 {
            return f64::from(u8::from(self.speed_mps < calm_mps || self.speed_mps == 0.0));
        }
        let all = self.speed_law(0.0, f64::INFINITY).mass();
        (self.speed_law(0.0, calm_mps).mass() / all).clamp(0.0, 1.0)
    }

    /// `P(o | cell)` of the nine observations: `P(k)·(1 − P(calm))` for sector `k`, `P(calm)` last.
    pub fn observation_mass(&self, calm_mps: f64) -> [f64; OBSERVATIONS] {
        let calm = self.calm_mass(calm_mps);
        std::array::from_fn(|o| if o == CALM { calm } else { self.sector_mass[o] * (1.0 - calm) })
    }

    /// The speed law of the draws conditioned on observation `o` under threshold `calm_mps`: `[0, c)`
    /// for calm, `[c, ∞)` for a sector.
    pub fn observed_speed_law(&self, o: usize, calm_mps: f64) -> SpeedLaw {
        if o == CALM {
            self.speed_law(0.0, calm_mps)
        } else {
            self.speed_law(calm_mps, f64::INFINITY)
        }
    }

    /// The unconditioned direction's unit vector at quantile `u ∈ [0, 1)` (the inverse CDF over the whole
    /// circle: the sector by its cumulative mass, then the quantile within it), given the 8 sectors'
    /// samplers: the direction of the draws conditioned on calm.
    pub fn unit_at_any(&self, samplers: &[SectorSampler<'_>], u: f64) -> Vector2<f64> {
        let mut below = 0.0;
        let last = self.sector_mass.iter().rposition(|&m| m > 0.0).unwrap_or(7);
        for (k, &m) in self.sector_mass.iter().enumerate() {
            if k == last || (m > 0.0 && u < below + m) {
                return samplers[k].unit_at(((u - below) / m).clamp(0.0, 1.0 - f64::EPSILON));
            }
            below += m;
        }
        samplers[last].unit_at(0.5)
    }

    /// A speed drawn from Normal(mean, (ρ·mean)²) truncated at 0, m/s.
    ///
    /// By rejection, at most [`MAX_SPEED_REJECTIONS`] tries: a try is accepted with probability
    /// `Φ(1/ρ)`, at least 0.54 for the scenario's ρ ≤ 10, so the bound is never reached in practice
    /// (probability below 1e-17), but no input can make the loop run forever (a NaN mean, say). Past
    /// the bound the speed comes from the inverse CDF of the same truncated law, so the law is exact
    /// either way.
    #[inline]
    pub fn sample_speed<R: Rng>(&self, rng: &mut R) -> f64 {
        self.speed_law(0.0, f64::INFINITY).sample(rng)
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
    /// (Builds the sector's table for one draw: use [`CellWind::sampler`] for many.)
    pub fn sample_in<R: Rng>(&self, k: usize, rng: &mut R) -> (Vector2<f64>, f64) {
        self.sampler(k).sample(rng)
    }
}

impl SectorSampler<'_> {
    /// Bin `b` and the offset within it (radians) of a direction drawn from the conditional law.
    #[inline]
    fn draw_bin<R: Rng>(&self, rng: &mut R) -> (usize, f64) {
        self.bin_at(rng.random::<f64>())
    }

    /// Bin and offset (radians, less than one bin) of the conditional quantile `u ∈ [0, 1)`.
    #[inline]
    fn bin_at(&self, u: f64) -> (usize, f64) {
        let x = u * SAMPLER_BINS as f64;
        let j = (x as usize).min(SAMPLER_BINS - 1);
        self.bin_between(j, x - j as f64)
    }

    /// Bin and offset of the point at fraction `frac ∈ [0, 1)` between knots `j` and `j + 1`.
    #[inline]
    fn bin_between(&self, j: usize, frac: f64) -> (usize, f64) {
        let phi = self.knots[j] + frac * (self.knots[j + 1] - self.knots[j]);
        // φ ∈ [0, π/4], so a 32-bit conversion (cheaper than a 64-bit one) floors it exactly.
        let b = ((phi * (1.0 / BIN_WIDTH_RAD)) as u32).min(SAMPLER_BINS as u32 - 1) as usize;
        (b, (phi - b as f64 * BIN_WIDTH_RAD).clamp(0.0, BIN_WIDTH_RAD))
    }

    /// A wind vector (east, north), m/s, and its bearing (radians, toward).
    ///
    /// The unit vector of the bearing comes from the tabulated sine and cosine of the bin's lower edge
    /// rotated by the offset δ ≤ 0.35° with fourth-order series (error < 1e-13), not from `sin`/`cos`
    /// per draw: this is the inner loop of the transition build.
    #[inline]
    pub fn sample<R: Rng>(&self, rng: &mut R) -> (Vector2<f64>, f64) {
        let (b, delta) = self.draw_bin(rng);
        let (unit, theta) = self.unit(b, delta);
        (unit * self.wind.sample_speed(rng), theta)
    }

    /// The unit vector (east, north) and bearing of the conditional direction quantile `u ∈ [0, 1)`.
    pub fn quantile(&self, u: f64) -> (Vector2<f64>, f64) {
        let (b, delta) = self.bin_at(u);
        self.unit(b, delta)
    }

    /// The unit vector (east, north) of the conditional direction quantile `u ∈ [0, 1)`: [`Self::quantile`]
    /// without the bearing, for the transition build's inner loop.
    #[inline]
    pub fn unit_at(&self, u: f64) -> Vector2<f64> {
        let (b, delta) = self.bin_at(u);
        self.rotate(b, delta)
    }

    /// [`Self::unit_at`] of `u = bits53·2⁻⁵³` for 53 random bits (`bits53 < 2⁵³`), the same value: the
    /// knot index `⌊u·2⁷⌋` is the top 7 bits and the fraction the other 46, read off without a
    /// float-to-integer conversion.
    #[inline]
    pub fn unit_at_bits(&self, bits53: u64) -> Vector2<f64> {
        const FRACTION_BITS: u32 = 53 - SAMPLER_BINS.trailing_zeros();
        let j = ((bits53 >> FRACTION_BITS) as usize).min(SAMPLER_BINS - 1);
        let frac = (bits53 & ((1 << FRACTION_BITS) - 1)) as f64 * (1.0 / (1u64 << FRACTION_BITS) as f64);
        let (b, delta) = self.bin_between(j, frac);
        self.rotate(b, delta)
    }

    /// The inverse CDF's knots and the bins' lower edges ([`Self::unit_at_bits`]'s tables), for the
    /// vector kernel that computes it four draws at a time (`mdp/draws_avx2.rs`).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    pub(crate) fn tables(&self) -> (&[f64; SAMPLER_BINS + 1], &[[f64; 2]; SAMPLER_BINS]) {
        (&self.knots, self.edges)
    }

    #[inline]
    fn unit(&self, b: usize, delta: f64) -> (Vector2<f64>, f64) {
        (self.rotate(b, delta), wrap(sector_start_rad(self.sector) + b as f64 * BIN_WIDTH_RAD + delta))
    }

    /// The unit vector of bin `b`'s lower edge rotated clockwise by `delta` radians.
    #[inline]
    fn rotate(&self, b: usize, delta: f64) -> Vector2<f64> {
        let [sin_a, cos_a] = self.edges[b];
        let d2 = delta * delta;
        let (sin_d, cos_d) = (delta * (1.0 - d2 * (1.0 / 6.0)), 1.0 - d2 * 0.5 + d2 * d2 * (1.0 / 24.0));
        Vector2::new(sin_a * cos_d + cos_a * sin_d, cos_a * cos_d - sin_a * sin_d)
    }
}

/// A bearing in `[−π/8, 2π)` brought into `[0, 2π)`.
#[inline]
fn wrap(theta: f64) -> f64 {
    if theta < 0.0 {
        theta + TAU
    } else {
        theta
    }
}

/// Width of one sampler bin, radians.
pub(crate) const BIN_WIDTH_RAD: f64 = FRAC_PI_4 / SAMPLER_BINS as f64;

/// Fixed bearings shared by all cells: `[sin, cos]` of every sampler bin's lower edge (an array, whose
/// layout the vector kernel of `mdp/draws_avx2.rs` relies on) and `(sin, cos)` of its midpoint.
struct BinTables {
    edges: [[[f64; 2]; SAMPLER_BINS]; 8],
    mids: [[(f64, f64); SAMPLER_BINS]; 8],
}

fn bin_tables() -> &'static BinTables {
    static TABLES: std::sync::OnceLock<Box<BinTables>> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let at = |k: usize, b: f64| (sector_start_rad(k) + b * BIN_WIDTH_RAD).sin_cos();
        Box::new(BinTables {
            edges: std::array::from_fn(|k| std::array::from_fn(|b| at(k, b as f64).into())),
            mids: std::array::from_fn(|k| std::array::from_fn(|b| at(k, b as f64 + 0.5))),
        })
    })
}

/// `(sin, cos)` of the Simpson nodes of every sector.
type SimpsonNodes = [[(f64, f64); SIMPSON_PANELS + 1]; 8];

fn simpson_nodes() -> &'static SimpsonNodes {
    static NODES: std::sync::OnceLock<Box<SimpsonNodes>> = std::sync::OnceLock::new();
    NODES.get_or_init(|| {
        let h = FRAC_PI_4 / SIMPSON_PANELS as f64;
        Box::new(std::array::from_fn(|k| std::array::from_fn(|i| (sector_start_rad(k) + i as f64 * h).sin_cos())))
    })
}
