//! Monte Carlo transitions and rewards (paper §4.3.3–4.3.4, Eq. 14–17 and 20–22).
//!
//! For every cell and observed sector `k`, N winds are drawn with the direction conditioned on `k` and
//! the speed from the truncated Normal ([`CellWind::sampler`]). The **same** N winds serve all nine
//! horizontal actions (common random numbers: the actions are compared on the same draws, so their
//! differences are not sampling noise). For action `h` each ground velocity `v_n = w_n + u_h` goes to the
//! neighbour in its sector (`policy_runtime::sector_of`, the flight code's own rule); a sample with zero
//! ground velocity counts in the sector of its drawn wind direction. `P(d | s, h)` is the share of samples
//! in sector `d` (Eq. 15). The hop time (Eq. 17) uses the mean velocity `v̄ = (1/N)Σ v_n`:
//! `δt_d = dist_d / max(|v̄|, min_ground_speed)` and `δt̂ = Σ_d P(d)·δt_d`.
//!
//! Reproducibility: the draws of `(cell, k)` come from the ChaCha8 stream number `cell·8 + k` of
//! `solver.seed`, so the result is bit-identical whatever the number of rayon threads.
//!
//! `solver.transitions = "quadrature"` replaces the N random draws by the deterministic nodes of a
//! [`Lattice`] (same conditional law, same counting); everything downstream is unchanged. The README
//! gives its largest difference from N = 1000 Monte Carlo on the default scenario.

use super::actions::{self, ACTIONS, HORIZONTAL, LEVEL, VERTICAL};
use super::reward::{self, Outcome};
use super::{Mdp, INVALID, OFF_GRID};
use crate::grid::Geometry;
use crate::scenario::{Mode, Objective, Scenario, TransitionMethod};
use crate::wind::{CellWind, WindModel};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Where the results of one state go (slices of the MDP's arrays, pre-filled as "not allowed").
struct Row<'a> {
    prob: &'a mut [[f32; 8]],
    hop_h: &'a mut [f32],
    next_layer: &'a mut [u8],
    reward: &'a mut [f32],
}

/// The random stream of `(cell, k)`.
pub fn stream(seed: u64, cell: usize, k: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream((cell * 8 + k) as u64);
    rng
}

/// The N wind draws of one state, structure-of-arrays in `f32` (the precision of the flight code's
/// sector rule), and their mean in `f64`.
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

    /// Probability of each movement sector under thrust `thrust` (Eq. 15). A zero ground velocity keeps
    /// the sector of its drawn wind direction, which is the observed sector.
    ///
    /// The flight code's rule is applied as its two halves: `sector_key` for a block of draws (a
    /// branch-free loop the compiler vectorises), then a count of keys, then `sector_of_key` once per
    /// key. The count finds the few distinct keys of a block first and counts each with a vectorised
    /// compare (faster than a histogram, whose increments of the same key wait on each other).
    ///
    /// On x86-64 the same code is also compiled for AVX2 and AVX-512 and the widest the CPU has is chosen
    /// at run time ([`Simd`]); IEEE arithmetic without fused multiply-adds gives the same keys.
    pub fn movement(&self, thrust: Vector2<f64>) -> [f64; 8] {
        with_simd(
            #[inline(always)]
            || self.count_movement(thrust),
        )
    }

    /// The body of [`Self::movement`], inlined into each instruction-set variant.
    #[inline(always)]
    pub(crate) fn count_movement(&self, thrust: Vector2<f64>) -> [f64; 8] {
        const BLOCK: usize = 256;
        let (ue, un) = (thrust.x as f32, thrust.y as f32);
        let mut counts = [0u32; 64];
        let mut keys = [0u8; BLOCK];
        for (east, north) in self.east.chunks(BLOCK).zip(self.north.chunks(BLOCK)) {
            let keys = &mut keys[..east.len()];
            for ((key, &e), &n) in keys.iter_mut().zip(east).zip(north) {
                *key = policy_runtime::sector_key(e + ue, n + un);
            }
            // The draws of one state point into a few sectors, so a block holds few distinct keys: find
            // them (an OR of one-hot words), then count each with a vectorised compare.
            let mut present = keys.iter().fold(0u64, |m, &k| m | 1 << (k & 63));
            while present != 0 {
                let key = present.trailing_zeros() as u8;
                present &= present - 1;
                counts[usize::from(key)] += u32::from(keys.iter().map(|&k| u16::from(k == key)).sum::<u16>());
            }
        }
        let mut sectors = [0u32; 8];
        for (key, &c) in (0..64u8).zip(&counts) {
            if c > 0 {
                let d = policy_runtime::sector_of_key(key).unwrap_or(self.sector);
                sectors[usize::from(d) & 7] += c;
            }
        }
        let total = self.east.len() as f64;
        sectors.map(|c| f64::from(c) / total)
    }
}

/// A vector instruction set the transition build can be compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// As built (SSE2's 4 lanes of `f32` on x86-64).
    Baseline,
    /// AVX2, 8 lanes.
    Avx2,
    /// AVX-512 F and BW, 16 lanes.
    Avx512,
}

impl Simd {
    /// Whether this CPU can run `self` (checked once, then a cached flag).
    pub fn available(self) -> bool {
        match self {
            Simd::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512bw")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest this CPU has.
    pub fn best() -> Simd {
        [Simd::Avx512, Simd::Avx2].into_iter().find(|s| s.available()).unwrap_or(Simd::Baseline)
    }
}

/// Runs `f` compiled for the widest vector unit the CPU has ([`Simd::best`]); see [`with_simd_at`].
#[inline(always)]
fn with_simd<R>(f: impl FnOnce() -> R) -> R {
    with_simd_at(Simd::best(), f)
}

/// Runs `f` compiled for `level` if the CPU has it, else as built. `f` must be `#[inline(always)]` to be
/// compiled into the variants. Only for pure arithmetic: IEEE operations without fused multiply-adds
/// (Rust never fuses on its own) give bit-identical results in every variant, so the MDP does not
/// depend on the CPU (a test compares them all).
#[inline(always)]
pub(crate) fn with_simd_at<R>(level: Simd, f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f,avx512bw")]
        unsafe fn avx512<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if level == Simd::Avx512 && level.available() {
            // SAFETY: `avx512` only needs AVX-512 F and BW, which the CPU was just seen to have.
            return unsafe { avx512(f) };
        }
        if level == Simd::Avx2 && level.available() {
            // SAFETY: `avx2` only needs AVX2, which the CPU was just seen to have.
            return unsafe { avx2(f) };
        }
    }
    let _ = level;
    f()
}

/// The quadrature nodes, shared by every state: a rank-1 Fibonacci-type lattice on the unit square,
/// `(u_i, v_i) = ((i + ½)/M, frac(i·g/M + ½/M))` with `g = round(M/φ)`. A lattice covers the square far
/// more evenly than M random draws, and than a product grid, which matters for the step-shaped functions
/// (which neighbour?) being integrated. `u` is a direction quantile within the observed sector; `v` a
/// speed quantile, stored as the factor `speed/mean`: for Normal(mean, (ρ·mean)²) truncated at 0 it is
/// `1 + ρ·Φ⁻¹(Φ(−1/ρ) + v·(1 − Φ(−1/ρ)))`, the same for every cell since ρ is.
pub struct Lattice {
    /// Direction quantiles.
    pub direction_u: Vec<f64>,
    /// Speed ÷ mean speed at the speed quantiles.
    pub speed_factor: Vec<f64>,
}

impl Lattice {
    /// `points` nodes for relative speed spread `rho`.
    pub fn new(points: usize, rho: f64) -> Lattice {
        use crate::wind::uncertain::{normal_cdf, normal_quantile};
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

/// Builds the whole MDP.
pub fn build(
    scenario: &Scenario,
    geometry: &Geometry,
    wind: &WindModel,
    objective: Objective,
    progress: Option<&indicatif::ProgressBar>,
) -> Mdp {
    assert!(geometry.layers() <= super::MAX_LAYERS, "more layers than the compact layout supports");
    let columns = geometry.columns();
    let neighbour: Vec<[u32; 8]> = (0..columns)
        .map(|c| std::array::from_fn(|d| geometry.neighbour(c, d).map_or(OFF_GRID, |n| n as u32)))
        .collect();
    let goal_column: Vec<bool> = (0..columns).map(|c| geometry.is_goal(c)).collect();
    let lattice = Lattice::new(scenario.solver.quadrature_points as usize, scenario.wind.rho);
    let states = geometry.states();
    let mut prob = vec![[0.0f32; 8]; states * HORIZONTAL];
    let mut hop_h = vec![0.0f32; states * HORIZONTAL];
    let mut next_layer = vec![INVALID; states * ACTIONS];
    let mut reward = vec![0.0f32; states * ACTIONS];
    // One cell (8 states) per task, written in place: no intermediate copy of the whole MDP.
    prob.par_chunks_mut(8 * HORIZONTAL)
        .zip(hop_h.par_chunks_mut(8 * HORIZONTAL))
        .zip(next_layer.par_chunks_mut(8 * ACTIONS))
        .zip(reward.par_chunks_mut(8 * ACTIONS))
        .enumerate()
        .for_each(|(cell, (((prob, hop_h), next_layer), reward))| {
            for k in 0..8 {
                let row = Row {
                    prob: &mut prob[k * HORIZONTAL..(k + 1) * HORIZONTAL],
                    hop_h: &mut hop_h[k * HORIZONTAL..(k + 1) * HORIZONTAL],
                    next_layer: &mut next_layer[k * ACTIONS..(k + 1) * ACTIONS],
                    reward: &mut reward[k * ACTIONS..(k + 1) * ACTIONS],
                };
                state_row(scenario, geometry, wind, objective, &neighbour, &goal_column, &lattice, cell, k, row);
            }
            if let Some(bar) = progress {
                bar.inc(1);
            }
        });
    Mdp {
        geometry: geometry.clone(),
        objective,
        prob,
        hop_h,
        next_layer,
        reward,
        neighbour,
        sector_mass: wind.cells.iter().map(|c| c.sector_mass).collect(),
        goal_column,
    }
}

#[allow(clippy::too_many_arguments)]
fn state_row(
    scenario: &Scenario,
    geometry: &Geometry,
    wind: &WindModel,
    objective: Objective,
    neighbour: &[[u32; 8]],
    goal_column: &[bool],
    lattice: &Lattice,
    cell: usize,
    k: usize,
    row: Row<'_>,
) {
    let (column, iz) = geometry.cell_parts(cell);
    if goal_column[column] {
        return; // absorbing: no action, value 0
    }
    let platform = &scenario.platform;
    let here: &CellWind = &wind.cells[cell];
    let draws = match scenario.solver.transitions {
        TransitionMethod::MonteCarlo => {
            Draws::new(here, k, scenario.solver.samples as usize, &mut stream(scenario.solver.seed, cell, k))
        }
        TransitionMethod::Quadrature => Draws::quadrature(here, k, lattice),
    };

    let (gx, gy) = (f64::from(geometry.goal.0), f64::from(geometry.goal.1));
    let (x, y) = geometry.column_xy(column);
    let (dx, dy) = (gx - f64::from(x), gy - f64::from(y));
    let outcomes: [Outcome; 8] = std::array::from_fn(|d| match neighbour[column][d] {
        OFF_GRID => Outcome::OffGrid,
        n if goal_column[n as usize] => Outcome::Goal,
        n => {
            let (nx, ny) = geometry.column_xy(n as usize);
            let dist2 = |px: f64, py: f64| (gx - px).powi(2) + (gy - py).powi(2);
            if dist2(f64::from(nx), f64::from(ny)) < dist2(f64::from(x), f64::from(y)) {
                Outcome::Closer
            } else {
                Outcome::Away
            }
        }
    });
    let layers = geometry.layers() as i64;
    let spacing_m = f64::from(geometry.grid.layer_spacing_m);

    for h in 0..HORIZONTAL {
        if !actions::horizontal_allowed(platform, h) {
            continue;
        }
        let thrust = actions::thrust_mps(platform, h);
        let prob = draws.movement(thrust);
        let mean_v = draws.mean_mps + thrust;
        let speed = mean_v.norm().max(platform.min_ground_speed_mps);
        let hop_s: f64 = (0..8).map(|d| prob[d] * geometry.hop_m(d) / speed).sum();
        let hop_h = hop_s / 3600.0;
        row.prob[h] = prob.map(|p| p as f32);
        row.hop_h[h] = hop_h as f32;
        let horizontal: f64 = (0..8).map(|d| prob[d] * reward::horizontal(objective, outcomes[d], hop_h)).sum();

        // Layers reached by the five vertical actions (Eq. 10 with the band constraint).
        let mut reached: [Option<usize>; VERTICAL] = [None; VERTICAL];
        for (v, slot) in reached.iter_mut().enumerate() {
            if geometry.mode == Mode::TwoD && v != LEVEL {
                continue;
            }
            let dz = (actions::vertical_rate_mps(platform, v) * hop_s / spacing_m).round() as i64;
            let layer = iz as i64 + dz;
            if v == LEVEL || (0..layers).contains(&layer) {
                *slot = Some(if v == LEVEL { iz } else { layer as usize });
            }
        }
        let vertical = match objective {
            Objective::Paper => {
                let winds = reached.map(|l| {
                    l.map(|l| {
                        let m = wind.cells[geometry.cell(column, l)].mean_mps;
                        (m.x, m.y)
                    })
                });
                reward::vertical(&winds, dx, dy, scenario.solver.vertical_reward_scale)
            }
            Objective::Time => [0.0; VERTICAL],
        };
        for v in 0..VERTICAL {
            if let Some(layer) = reached[v] {
                let a = actions::action(h, v);
                row.next_layer[a] = layer as u8;
                row.reward[a] = (horizontal + vertical[v]) as f32;
            }
        }
    }
}
