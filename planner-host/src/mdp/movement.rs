//! Counting the draws of one state into movement sectors (paper Eq. 15): `P(d | s, h)` is the share of
//! the ground velocities `v_n = w_n + u_h` whose sector (`policy_runtime::sector_of`, the flight code's
//! own rule) is `d`. A sample with zero ground velocity counts in the sector of its drawn wind direction,
//! which is the observed sector.
//!
//! This is the hot loop of the transition build (38.8 M draws × 9 actions on the default scenario); it
//! is compiled once per vector instruction set ([`Simd`]) and the widest the CPU has runs. The bench
//! `cargo bench -p planner-host --bench mdp` times each variant (`movement/*`), and the test
//! `movement_counts_equal_the_per_draw_sector_rule` compares each with the per-draw rule.

use super::sampling::Draws;
use super::simd::{with_simd, with_simd_at, Simd};
use nalgebra::Vector2;

impl Draws {
    /// Probability of each movement sector under thrust `thrust` (Eq. 15).
    ///
    /// The flight code's rule is applied as its two halves: `sector_key` for a block of draws (a
    /// branch-free loop the compiler vectorises), then a count of keys, then `sector_of_key` once per
    /// key. The count finds the few distinct keys of a block first and counts each with a vectorised
    /// compare (faster than a histogram, whose increments of the same key wait on each other).
    ///
    /// On x86-64 the same code is also compiled for AVX2 and AVX-512 and the widest the CPU has is chosen
    /// at run time ([`Simd::best`]); IEEE arithmetic without fused multiply-adds gives the same keys.
    pub fn movement(&self, thrust: Vector2<f64>) -> [f64; 8] {
        self.movement_with(thrust, &mut MovementBuffers::default())
    }

    /// [`Self::movement`] in `buffers`, reused from call to call (the transition build keeps one a task).
    pub(crate) fn movement_with(&self, thrust: Vector2<f64>, buffers: &mut MovementBuffers) -> [f64; 8] {
        with_simd(
            #[inline(always)]
            || self.count::<false>(thrust, 1.0, buffers).0,
        )
    }

    /// [`Self::movement`] and, per movement sector `d`, `(1/N)·Σ_{n: d_n = d} 1 / max(|v_n|, floor)`
    /// (s/m): the hop-time rule `solver.hop_time = "mean-of-draws"` is `δt̂ = Σ_d dist_d · that[d]`, the
    /// mean over the draws of each one's own hop time (docs/architecture.md §3). The speeds are `f32`,
    /// like the ground velocities the sector rule classifies.
    pub fn movement_and_hops(&self, thrust: Vector2<f64>, floor_mps: f64) -> ([f64; 8], [f64; 8]) {
        self.movement_and_hops_with(thrust, floor_mps, &mut MovementBuffers::default())
    }

    /// [`Self::movement_and_hops`] in `buffers`, reused from call to call.
    pub(crate) fn movement_and_hops_with(
        &self,
        thrust: Vector2<f64>,
        floor_mps: f64,
        buffers: &mut MovementBuffers,
    ) -> ([f64; 8], [f64; 8]) {
        with_simd(
            #[inline(always)]
            || self.count::<true>(thrust, floor_mps, buffers),
        )
    }

    /// [`Self::movement`] compiled for `level`, or `None` if this CPU lacks it (never a silent fallback
    /// to another variant, so a test or bench of `level` measures `level`).
    pub fn movement_at(&self, level: Simd, thrust: Vector2<f64>) -> Option<[f64; 8]> {
        with_simd_at(
            level,
            #[inline(always)]
            || self.count::<false>(thrust, 1.0, &mut MovementBuffers::default()).0,
        )
    }

    /// The body of [`Self::movement`], inlined into each instruction-set variant: `SIDE` blocks at a time,
    /// or one where the state has at most `BLOCK` draws (the quadrature's 89 nodes: the sums of `SIDE`
    /// blocks of which all but one have no draws cost more than the counting itself, docs/speed.md).
    #[inline(always)]
    fn count<const HOPS: bool>(
        &self,
        thrust: Vector2<f64>,
        floor_mps: f64,
        buffers: &mut MovementBuffers,
    ) -> ([f64; 8], [f64; 8]) {
        let MovementBuffers { keys, inv, wide } = buffers;
        if self.east.len() <= BLOCK {
            if let (Some(keys), Some(inv), Some(wide)) =
                (keys.first_chunk_mut::<1>(), inv.first_chunk_mut::<1>(), wide.first_chunk_mut::<1>())
            {
                return self.count_movement::<HOPS, 1>(thrust, floor_mps, keys, inv, wide);
            }
        }
        self.count_movement::<HOPS, SIDE>(thrust, floor_mps, keys, inv, wide)
    }

    /// [`Self::count`] `S` blocks at a time. With `HOPS`, it also sums the inverse ground speeds per key
    /// (see [`Self::movement_and_hops`]).
    #[inline(always)]
    fn count_movement<const HOPS: bool, const S: usize>(
        &self,
        thrust: Vector2<f64>,
        floor_mps: f64,
        keys: &mut [[u8; BLOCK]; S],
        inv: &mut [[f32; BLOCK]; S],
        wide: &mut [[u32; BLOCK]; S],
    ) -> ([f64; 8], [f64; 8]) {
        let (ue, un) = (thrust.x as f32, thrust.y as f32);
        let floor = floor_mps as f32;
        let mut counts = [0u32; 64];
        let mut inverse = [0f64; 64];
        for (east, north) in self.east.chunks(S * BLOCK).zip(self.north.chunks(S * BLOCK)) {
            let mut present = [0u64; S];
            // The sums run over the first `len` draws of each block: the group's longest block.
            let len = east.len().min(BLOCK);
            for (b, (east, north)) in east.chunks(BLOCK).zip(north.chunks(BLOCK)).enumerate() {
                let keys = &mut keys[b][..east.len()];
                if HOPS {
                    let draws = keys.iter_mut().zip(inv[b].iter_mut()).zip(wide[b].iter_mut());
                    for (((key, x), w), (&e, &n)) in draws.zip(east.iter().zip(north)) {
                        let (ve, vn) = (e + ue, n + un);
                        let k = policy_runtime::sector_key(ve, vn);
                        (*key, *w) = (k, u32::from(k));
                        *x = 1.0 / (ve * ve + vn * vn).sqrt().max(floor);
                    }
                    wide[b][keys.len()..].fill(u32::from(NO_KEY));
                } else {
                    for ((key, &e), &n) in keys.iter_mut().zip(east).zip(north) {
                        *key = policy_runtime::sector_key(e + ue, n + un);
                    }
                }
                // The draws of one state point into a few sectors, so a block holds few distinct keys:
                // find them (an OR of one-hot words), then count each with a vectorised compare.
                present[b] = keys.iter().fold(0u64, |m, &k| m | 1 << (k & 63));
                let mut left = present[b];
                while left != 0 {
                    let key = left.trailing_zeros();
                    left &= left - 1;
                    counts[key as usize] +=
                        u32::from(keys.iter().map(|&k| u16::from(u32::from(k) == key)).sum::<u16>());
                }
            }
            if HOPS {
                let sums = block_sums(wide, inv, present, len);
                // Into the `f64` totals block after block, as one block at a time would add them.
                for (sum, &present) in sums.iter().zip(&present) {
                    let mut left = present;
                    while left != 0 {
                        let key = left.trailing_zeros() as usize;
                        left &= left - 1;
                        inverse[key] += f64::from(sum[key]);
                    }
                }
            }
        }
        let mut sectors = [0u32; 8];
        let mut hops = [0f64; 8];
        for (key, (&c, &x)) in (0..64u8).zip(counts.iter().zip(&inverse)) {
            if c > 0 {
                let d = usize::from(policy_runtime::sector_of_key(key).unwrap_or(self.sector)) & 7;
                sectors[d] += c;
                hops[d] += x;
            }
        }
        let total = self.east.len() as f64;
        (sectors.map(|c| f64::from(c) / total), hops.map(|x| x / total))
    }
}

/// The buffers of the movement count: `SIDE` blocks of draws' keys, inverse speeds and (`HOPS`) the keys
/// again as `u32`, for the sums' lanes (a byte widened per draw there took four instructions), `NO_KEY`
/// past a block's last draw up to the group's longest. Made afresh in every call (10 KiB), they took 2 %
/// of the default's transition build in `memset` (docs/speed.md), so the build keeps one a task. What a
/// call does not write is left from an earlier call and never counted: the keys are read up to each
/// block's last draw, and [`block_sums`] adds an inverse speed only where its key is one the block has
/// (never `NO_KEY`, and none in a block without draws).
pub(crate) struct MovementBuffers {
    keys: [[u8; BLOCK]; SIDE],
    inv: [[f32; BLOCK]; SIDE],
    wide: [[u32; BLOCK]; SIDE],
}

impl Default for MovementBuffers {
    fn default() -> MovementBuffers {
        MovementBuffers {
            keys: [[0; BLOCK]; SIDE],
            inv: [[0.0; BLOCK]; SIDE],
            wide: [[u32::from(NO_KEY); BLOCK]; SIDE],
        }
    }
}

/// Draws per block: each block's inverse speeds are summed per key in `f32`, in draw order.
const BLOCK: usize = 256;
/// Blocks whose sums run side by side ([`block_sums`]).
const SIDE: usize = 4;
/// A key no draw has (keys are below 64): the blocks' padding.
const NO_KEY: u8 = u8::MAX;

/// Per block and sector key, the `f32` sum of the block's inverse speeds `inv` of the draws with that
/// key, in draw order, over the first `len` draws of every block (a shorter block is padded with
/// [`NO_KEY`]; a block with no draws has no keys); `present[b]`: the keys block `b` has (the others'
/// sums are not written).
///
/// Each sum is a chain of dependent additions, one a draw, which the compiler may not reorder (that
/// would change the bits). Up to eight keys of a block run side by side in the lanes of one vector (a
/// lane adds its key's draws and exact zeros for the others: the partial sums are positive, so a zero
/// changes no bit, nor does the padding past a block's last draw, whose key is [`NO_KEY`]); and the
/// `SIDE` blocks' vectors are independent chains in one loop, so the CPU overlaps their additions'
/// latencies instead of waiting for each (docs/speed.md).
#[inline(always)]
fn block_sums<const S: usize>(
    keys: &[[u32; BLOCK]; S],
    inv: &[[f32; BLOCK]; S],
    present: [u64; S],
    len: usize,
) -> [[f32; 64]; S] {
    let mut sums = [[0f32; 64]; S];
    let mut left = present;
    while left.iter().any(|&p| p != 0) {
        // Up to eight keys of each block, one lane each (`u32::MAX`: no key).
        let mut lane = [[u32::MAX; 8]; S];
        for (lane, left) in lane.iter_mut().zip(&mut left) {
            for l in lane.iter_mut() {
                if *left != 0 {
                    *l = left.trailing_zeros();
                    *left &= *left - 1;
                }
            }
        }
        let mut sum = [[0f32; 8]; S];
        for n in 0..len.min(BLOCK) {
            for b in 0..S {
                let (k, x) = (keys[b][n], inv[b][n]);
                for (s, &l) in sum[b].iter_mut().zip(&lane[b]) {
                    *s += if k == l { x } else { 0.0 };
                }
            }
        }
        for b in 0..S {
            for (&key, &s) in lane[b].iter().zip(&sum[b]).filter(|(&k, _)| k != u32::MAX) {
                sums[b][key as usize] = s;
            }
        }
    }
    sums
}
