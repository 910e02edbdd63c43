//! Per-bin policies → a time-sliced table (format version 3), encoded through policy-runtime's
//! [`SlicedTable`] (the wire format is defined there once; `policy-runtime/table-format.md`,
//! "Version 3").
//!
//! [`compile_sliced`] takes what the static compile takes (the plan's geometry and [`Header`]: calm
//! threshold and fingerprint) plus the epoch, the bin length and one policy per bin in the static
//! table's state order, and:
//! 1. checks every slice as the static compile checks its one policy ([`used_actions`]: length, goal,
//!    actions) and builds one alphabet for all of them ([`Alphabet`]: station keeping, then every action
//!    any slice uses, ascending);
//! 2. for each candidate block size ([`BLOCK_CANDIDATES`]) lays out the blocks (a block's base, its
//!    slice 0 as the ascending palette of its distinct indices and the packed palette indices; its
//!    timeline, one entry per (state, slice ≥ 1) whose index differs from the slice before, keyed
//!    `position·slices + slice`) and keeps the smallest image (ties: the smaller block);
//! 3. encodes with [`SlicedTable::encode`] (which runs the runtime's full check), refuses an image
//!    over `max_bytes` ([`CompileError::TooLarge`]);
//! 4. loads the bytes with [`SlicedPolicy::from_bytes`] and compares every (slice, state) with the
//!    input.
//!
//! Deterministic: the bytes are a function of the inputs only.

use super::{used_actions, Alphabet, CompileError, Header};
use crate::grid::Geometry;
use crate::pipeline::Plan;
use crate::timed_plan::TimedPlan;
use policy_runtime::{
    bits_for, block_bits, pack_bits, pack_entries, packed_bits_len, packed_len, Command, SlicedPolicy, SlicedTable,
    TableError, MAGIC, MDP_ACTIONS, SLICED_FORMAT_VERSION,
};

/// Block sizes (states) the encoder tries: multiples of the 9 observations of a cell and layer, from
/// one cell to 256 cells. A smaller block has shorter keys (`bits_for(block_states · slices)`) and
/// a smaller palette, a larger one fewer block records and palettes.
pub const BLOCK_CANDIDATES: [u16; 9] = [9, 18, 36, 72, 144, 288, 576, 1152, 2304];

/// The time axis and the policy of every bin.
#[derive(Clone, Copy, Debug)]
pub struct TimeSlices<'p> {
    /// Start of bin 0, UTC seconds since 1970-01-01.
    pub epoch_unix_s: i64,
    /// Bin length, s.
    pub bin_s: u32,
    /// Per bin, the action of every state in the static table's state order (`None` at the goal), as
    /// the static compile takes `plan.solution.policy`.
    pub policies: &'p [Vec<Option<u8>>],
}

/// A compiled time-sliced table and its facts.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompiledSliced {
    /// The image.
    pub bytes: Vec<u8>,
    /// States per slice.
    pub states: usize,
    /// Number of slices.
    pub slices: usize,
    /// Commands in the shared alphabet.
    pub alphabet_len: usize,
    /// The block size chosen, states.
    pub block_states: u16,
    /// Number of timeline entries: the (state, slice ≥ 1) whose command differs from the slice before.
    pub changes: usize,
    /// What the slices take as static (version 2) entries, `slices · ceil(states · bits_for(alphabet) / 8)`
    /// bytes: the numerator of the compression ratio.
    pub raw_entry_bytes: usize,
    /// The CRC-32 in the image's last four bytes.
    pub crc32: u32,
    /// SHA-256 of the inputs.
    pub fingerprint: [u8; 32],
}

/// [`encode_sliced`] with the plan's geometry and header ([`Header::of`]).
pub fn compile_sliced(
    plan: &Plan,
    slices: &TimeSlices<'_>,
    max_bytes: Option<usize>,
) -> Result<CompiledSliced, CompileError> {
    encode_sliced(&plan.geometry, &Header::of(plan)?, slices, max_bytes)
}

/// The time-sliced table of a time-aware plan ([`TimedPlan::run`]): its epoch, bin length and per-bin
/// policies through [`encode_sliced`], with the header of [`timed_header`].
pub fn compile_timed(plan: &TimedPlan, max_bytes: Option<usize>) -> Result<CompiledSliced, CompileError> {
    let tp = &plan.policy;
    let (epoch_unix_s, bin_s) = time_axis(tp.epoch, tp.bin_s)?;
    let slices = TimeSlices { epoch_unix_s, bin_s, policies: &tp.policy };
    encode_sliced(&plan.geometry, &timed_header(plan)?, &slices, max_bytes)
}

/// The table's time axis, `(epoch_unix_s, bin_s)`, of an epoch and a bin length in seconds: both must
/// be whole seconds (the table stores an i64 and a u32), else [`CompileError::TimeAxis`]. The CLI
/// checks a scenario's axis with it before planning.
pub fn time_axis(epoch: chrono::DateTime<chrono::Utc>, bin_s: f64) -> Result<(i64, u32), CompileError> {
    let whole = bin_s.round();
    if (bin_s - whole).abs() > 1e-6
        || !(1.0..=f64::from(u32::MAX)).contains(&whole)
        || epoch.timestamp_subsec_nanos() != 0
    {
        return Err(CompileError::TimeAxis { epoch: epoch.to_rfc3339(), bin_s });
    }
    Ok((epoch.timestamp(), whole as u32))
}

/// The header of a time-aware plan's table: the calm threshold, and the fingerprint of the scenario
/// (with its `[time]` section), the mode, the objective and the wind input of every valid time —
/// per valid time its source's bytes, each preceded by its length as a u64 LE (one undated source:
/// its bytes so prefixed).
pub fn timed_header(plan: &TimedPlan) -> Result<Header, CompileError> {
    let min_wind = plan.scenario.platform.calm_wind_mps as f32;
    policy_runtime::check_min_wind(min_wind).map_err(|_| CompileError::MinWind(min_wind))?;
    let mut wind_input = Vec::new();
    for source in &plan.wind.sources {
        let bytes = source.fingerprint_bytes();
        wind_input.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        wind_input.extend_from_slice(bytes);
    }
    let objective = plan.mdp.mdp(0).objective();
    let fingerprint = super::fingerprint::fingerprint(&plan.scenario, plan.geometry.mode, objective, &wind_input)
        .map_err(CompileError::Fingerprint)?;
    Ok(Header { min_wind_mps: min_wind, fingerprint })
}

/// The layout of one block size: the four arrays of [`SlicedTable`].
struct Layout {
    block_states: u16,
    blocks: Vec<u8>,
    data: Vec<u8>,
    keys: Vec<u8>,
    values: Vec<u8>,
    entries: usize,
}

impl Layout {
    fn stored_bytes(&self) -> usize {
        self.blocks.len() + self.data.len() + self.keys.len() + self.values.len()
    }
}

/// Appends one block's base (palette length, ascending palette, packed palette indices).
fn push_block(data: &mut Vec<u8>, values: &[u8]) -> Result<(), CompileError> {
    let mut present = [false; 256];
    for &v in values {
        present[usize::from(v)] = true;
    }
    let palette: Vec<u8> = (0..=255u8).filter(|&v| present[usize::from(v)]).collect();
    let mut slot = [0u8; 256];
    for (i, &p) in palette.iter().enumerate() {
        slot[usize::from(p)] = i as u8;
    }
    data.push(palette.len() as u8);
    data.extend_from_slice(&palette);
    let bits = block_bits(palette.len());
    if bits > 0 {
        let len = packed_len(values.len(), bits).ok_or(CompileError::Table(TableError::SizeMismatch))?;
        let start = data.len();
        data.resize(start + len, 0);
        pack_entries(values.iter().map(|&v| slot[usize::from(v)]), bits, &mut data[start..])
            .map_err(CompileError::Table)?;
    }
    Ok(())
}

/// `bits`-bit fields packed into a new array ([`pack_bits`]).
fn packed(values: &[u32], bits: u8) -> Result<Vec<u8>, CompileError> {
    let len = packed_bits_len(values.len(), bits).ok_or(CompileError::Table(TableError::TooLarge))?;
    let mut out = vec![0u8; len];
    pack_bits(values.iter().copied(), bits, &mut out).map_err(CompileError::Table)?;
    Ok(out)
}

/// Lays out the blocks of `indices` (alphabet indices per slice) for one block size: per block its
/// slice 0 as the base and, state by state and slice by slice, an entry wherever a state's index
/// differs from the slice before (so the keys of a block come out strictly increasing).
fn layout(indices: &[Vec<u8>], states: usize, block_states: u16, alphabet_len: usize) -> Result<Layout, CompileError> {
    let size = usize::from(block_states);
    let slices = indices.len();
    let too_big = || CompileError::Table(TableError::TooLarge);
    let (mut blocks, mut data) = (Vec::new(), Vec::new());
    let (mut keys, mut values): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    let record = |blocks: &mut Vec<u8>, offset: usize, first: usize| -> Result<(), CompileError> {
        blocks.extend_from_slice(&u32::try_from(offset).map_err(|_| too_big())?.to_le_bytes());
        blocks.extend_from_slice(&u32::try_from(first).map_err(|_| too_big())?.to_le_bytes());
        Ok(())
    };
    for first in (0..states).step_by(size) {
        record(&mut blocks, data.len(), keys.len())?;
        let range = first..(first + size).min(states);
        push_block(&mut data, &indices[0][range.clone()])?;
        for (position, state) in range.enumerate() {
            for slice in 1..slices {
                let value = indices[slice][state];
                if value != indices[slice - 1][state] {
                    keys.push(u32::try_from(position * slices + slice).map_err(|_| too_big())?);
                    values.push(u32::from(value));
                }
            }
        }
    }
    record(&mut blocks, data.len(), keys.len())?;
    let key_bits = bits_for(size * slices);
    let entries = keys.len();
    Ok(Layout {
        block_states,
        blocks,
        data,
        keys: packed(&keys, key_bits)?,
        values: packed(&values, bits_for(alphabet_len))?,
        entries,
    })
}

/// Encodes per-bin policies on `geometry` with `header` (see the module doc for the steps).
pub fn encode_sliced(
    geometry: &Geometry,
    header: &Header,
    slices: &TimeSlices<'_>,
    max_bytes: Option<usize>,
) -> Result<CompiledSliced, CompileError> {
    let policies = slices.policies;
    if policies.is_empty() {
        return Err(CompileError::NoSlices);
    }
    let slice_count = u16::try_from(policies.len()).map_err(|_| CompileError::TooManySlices(policies.len()))?;
    let horizon = i64::from(slice_count).checked_mul(i64::from(slices.bin_s));
    if slices.bin_s == 0 || horizon.and_then(|h| slices.epoch_unix_s.checked_add(h)).is_none() {
        return Err(CompileError::Horizon { epoch_unix_s: slices.epoch_unix_s, bin_s: slices.bin_s });
    }
    let mut used = [false; MDP_ACTIONS as usize];
    for (slice, policy) in policies.iter().enumerate() {
        let in_slice = |e| CompileError::InSlice { slice, source: Box::new(e) };
        let slice_used = used_actions(geometry, policy).map_err(in_slice)?;
        used.iter_mut().zip(slice_used).for_each(|(u, s)| *u |= s);
    }
    let alphabet = Alphabet::new(&used)?;
    let indices: Vec<Vec<u8>> = policies.iter().map(|p| p.iter().map(|&a| alphabet.index(a)).collect()).collect();
    let states = geometry.states();
    let mut best: Option<Layout> = None;
    for block_states in BLOCK_CANDIDATES {
        let candidate = layout(&indices, states, block_states, alphabet.commands.len())?;
        if best.as_ref().is_none_or(|b| candidate.stored_bytes() < b.stored_bytes()) {
            best = Some(candidate);
        }
    }
    let best = best.ok_or(CompileError::NoSlices)?;
    let table = SlicedTable {
        magic: MAGIC,
        version: SLICED_FORMAT_VERSION,
        fingerprint: header.fingerprint,
        grid: geometry.grid,
        goal: geometry.goal,
        min_wind_mps: header.min_wind_mps,
        alphabet: alphabet.commands.clone(),
        epoch_unix_s: slices.epoch_unix_s,
        bin_s: slices.bin_s,
        slices: slice_count,
        block_states: best.block_states,
        blocks: &best.blocks,
        data: &best.data,
        keys: &best.keys,
        values: &best.values,
    };
    let mut bytes = vec![0u8; table.encoded_len()];
    let used_len = table.encode(&mut bytes).map_err(CompileError::Table)?.len();
    bytes.truncate(used_len);
    super::check_size(bytes.len(), max_bytes)?;
    let crc32 = verify(&bytes, &table, policies)?;
    let bits = bits_for(alphabet.commands.len());
    let raw_entry_bytes = packed_len(states, bits).unwrap_or(usize::MAX).saturating_mul(policies.len());
    Ok(CompiledSliced {
        states,
        slices: policies.len(),
        alphabet_len: alphabet.commands.len(),
        block_states: best.block_states,
        changes: best.entries,
        raw_entry_bytes,
        crc32,
        fingerprint: header.fingerprint,
        bytes,
    })
}

/// Step 4: the flight side's loader reads `bytes` as `table`, and every (slice, state) as the input
/// policy's command (or station keeping at the goal); returns the CRC-32.
fn verify(bytes: &[u8], table: &SlicedTable<'_>, policies: &[Vec<Option<u8>>]) -> Result<u32, CompileError> {
    let loaded = SlicedPolicy::from_bytes(bytes).map_err(CompileError::Reload)?;
    if loaded.table() != table {
        return Err(CompileError::Differs);
    }
    let alphabet = &loaded.table().alphabet;
    for (slice, policy) in policies.iter().enumerate() {
        for (state, &action) in policy.iter().enumerate() {
            let expected = match action {
                Some(a) => Command::from_action(a),
                None => Some(Command::STATION_KEEPING),
            };
            let entry = loaded.entry_at(slice as u16, state).ok();
            if entry.and_then(|e| alphabet.get(usize::from(e))) != expected.as_ref() {
                return Err(CompileError::SliceReadback { slice, state });
            }
        }
    }
    Ok(loaded.crc32())
}

#[cfg(test)]
mod tests;
