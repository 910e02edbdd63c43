//! The time-sliced table (format version 3): one policy per time bin, compressed by blocks.
//!
//! The states (in the static table's order, docs/architecture.md §2) are cut into blocks of
//! `block_states` consecutive states. For every block the table keeps the list of its **changes**:
//! the slices at which the block's actions differ from the slice before (slice 0 always), each with
//! the offset of the block's data. A block unchanged from the previous slice is not stored again; a
//! lookup of (slice, state) binary-searches the block's change list for the last change at or before
//! the slice — O(log slices), no chain to walk. Block data is a palette (the distinct alphabet
//! indices of the block, ascending) and one bit-packed palette index per state, 0 bits when the
//! palette has one entry. `table-format.md` ("Version 3") specifies the bytes.
//!
//! Like [`Table`](crate::Table), a `SlicedTable` that passed [`SlicedTable::check`] is safe to index
//! with anything [`SlicedPolicy`](crate::SlicedPolicy) forms; one built by hand is just data.

use serde::{Deserialize, Serialize};

use crate::command::Command;
use crate::error::{Rule, TableError};
use crate::grid::Grid;
use crate::limits::{CHANGE_RECORD_BYTES, MAGIC, MAX_ALPHABET, MAX_IMAGE_BYTES, OBSERVATIONS, SLICED_FORMAT_VERSION};
use crate::pack::{bits_for, packed_len, unpack_entry};
use crate::table::{check_goal_wind_alphabet, varint_len, CRC32, CRC_LEN};

/// The wire format of a time-sliced table: postcard-encoded in this field order, followed by the
/// CRC-32 of all preceding bytes, little-endian (as in version 2). The header up to `alphabet` is
/// that of [`Table`](crate::Table), field for field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlicedTable<'a> {
    /// Must be [`MAGIC`].
    pub magic: [u8; 4],
    /// Must be [`SLICED_FORMAT_VERSION`].
    pub version: u16,
    /// SHA-256 of the planner's inputs; opaque here.
    pub fingerprint: [u8; 32],
    /// Grid geometry.
    pub grid: Grid,
    /// Goal cell `(ix, iy)`.
    pub goal: (u16, u16),
    /// The calm-wind threshold, m/s.
    #[serde(with = "crate::wire::f32_le")]
    pub min_wind_mps: f32,
    /// Command alphabet, shared by every slice.
    pub alphabet: heapless::Vec<Command, MAX_ALPHABET>,
    /// Start of slice 0, UTC, seconds since 1970-01-01 (8 bytes little-endian two's complement).
    #[serde(with = "crate::wire::i64_le")]
    pub epoch_unix_s: i64,
    /// Length of one time bin, seconds (≥ 1). Slice `k` covers `[epoch + k·bin_s, epoch + (k+1)·bin_s)`.
    pub bin_s: u32,
    /// Number of slices (≥ 1).
    pub slices: u16,
    /// States per block (≥ 1); the last block may be shorter.
    pub block_states: u16,
    /// `blocks + 1` little-endian `u32`: the changes of block `b` are records
    /// `block_starts[b] .. block_starts[b + 1]` of `changes`.
    #[serde(borrow)]
    pub block_starts: &'a [u8],
    /// Change records of [`CHANGE_RECORD_BYTES`] bytes: slice (`u16` LE), offset of the block data
    /// in `data` (`u32` LE); per block in strictly increasing slice order, the first at slice 0.
    #[serde(borrow)]
    pub changes: &'a [u8],
    /// Block data, one block per change record, in record order and without gaps: palette length
    /// `k` (1 byte), `k` alphabet indices (ascending), then the block's palette indices packed
    /// LSB-first with [`block_bits`]`(k)` bits each.
    #[serde(borrow)]
    pub data: &'a [u8],
}

/// Bits per palette index in a block whose palette has `k` entries: 0 for `k = 1` (the block is
/// uniform, its data is the palette alone), else [`bits_for`]`(k)`.
pub const fn block_bits(k: usize) -> u8 {
    if k <= 1 {
        0
    } else {
        bits_for(k)
    }
}

/// Reads a little-endian `u32` at byte `at` of `bytes`.
#[inline]
pub(crate) fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..)?.first_chunk::<4>().map(|c| u32::from_le_bytes(*c))
}

/// Reads a little-endian `u16` at byte `at` of `bytes`.
#[inline]
fn read_u16(bytes: &[u8], at: usize) -> Option<u16> {
    bytes.get(at..)?.first_chunk::<2>().map(|c| u16::from_le_bytes(*c))
}

/// Change record `j`: `(slice, data offset)`.
#[inline]
pub(crate) fn change(changes: &[u8], j: usize) -> Option<(u16, usize)> {
    let at = j.checked_mul(CHANGE_RECORD_BYTES)?;
    let slice = read_u16(changes, at)?;
    let offset = read_u32(changes, at.checked_add(2)?)?;
    Some((slice, offset as usize))
}

/// Bytes of a patch's header: the tag 0, the base offset (`u32`) and the count (`u16`).
pub const PATCH_HEADER_BYTES: usize = 1 + 4 + 2;

/// Bytes a patch stores per listed state: its position (`u16`) and its alphabet index (`u8`).
pub const PATCH_ENTRY_BYTES: usize = 3;

/// Length in bytes of a full block of `count` states whose palette has `k` entries:
/// `1 + k + ceil(count·block_bits(k)/8)`.
pub const fn full_block_len(count: usize, k: usize) -> usize {
    let bits = block_bits(k) as usize;
    1usize.saturating_add(k).saturating_add(count.saturating_mul(bits).div_ceil(8))
}

/// Length in bytes of a patch listing `c` states: `7 + 3·c`.
pub const fn patch_len(c: usize) -> usize {
    PATCH_HEADER_BYTES.saturating_add(PATCH_ENTRY_BYTES.saturating_mul(c))
}

/// The alphabet index of state `i` of the full block at `offset` (palette length `k ≥ 1` first).
#[inline]
fn full_value(data: &[u8], offset: usize, i: usize) -> Option<u8> {
    let block = data.get(offset..)?;
    let (&k, rest) = block.split_first()?;
    let bits = block_bits(usize::from(k));
    let index = if bits == 0 { 0 } else { unpack_entry(rest.get(usize::from(k)..)?, bits, i)? };
    rest.get(usize::from(index)).copied()
}

/// A patch's parts: base offset, positions (`2·c` bytes) and values (`c` bytes).
#[inline]
fn patch_parts(data: &[u8], offset: usize) -> Option<(usize, &[u8], &[u8])> {
    let block = data.get(offset..)?;
    let base = read_u32(block, 1)? as usize;
    let c = usize::from(read_u16(block, 5)?);
    let body = block.get(PATCH_HEADER_BYTES..)?;
    let (positions, rest) = body.split_at_checked(c.checked_mul(2)?)?;
    Some((base, positions, rest.get(..c)?))
}

/// The alphabet index of state `i` of the block (full, or a patch on a full block) at `offset`.
/// A patch is binary-searched for `i` (O(log c)); a state it does not list is the base's.
#[inline]
pub(crate) fn block_value(data: &[u8], offset: usize, i: usize) -> Option<u8> {
    if *data.get(offset)? != 0 {
        return full_value(data, offset, i);
    }
    let (base, positions, values) = patch_parts(data, offset)?;
    let (mut lo, mut len) = (0usize, values.len());
    while len > 0 {
        let half = len / 2;
        let mid = lo.checked_add(half)?;
        let p = usize::from(read_u16(positions, mid.checked_mul(2)?)?);
        if p == i {
            return values.get(mid).copied();
        }
        if p < i {
            lo = mid.checked_add(1)?;
            len = len.checked_sub(half)?.checked_sub(1)?;
        } else {
            len = half;
        }
    }
    full_value(data, base, i)
}

/// Checks the patch at `offset` for `count` states on the full block at `base` (the block's latest
/// full change) and returns its length in bytes.
fn check_patch(
    data: &[u8],
    offset: usize,
    count: usize,
    alphabet_len: usize,
    base: Option<usize>,
) -> Result<usize, TableError> {
    let (stored_base, positions, values) = patch_parts(data, offset).ok_or(TableError::SizeMismatch)?;
    if base != Some(stored_base) {
        return Err(TableError::Invalid(Rule::PatchBase));
    }
    let mut previous: Option<usize> = None;
    for (j, &v) in values.iter().enumerate() {
        let p = usize::from(read_u16(positions, j.saturating_mul(2)).ok_or(TableError::SizeMismatch)?);
        if p >= count || previous.is_some_and(|q| p <= q) {
            return Err(TableError::Invalid(Rule::Patch));
        }
        if usize::from(v) >= alphabet_len {
            return Err(TableError::EntryOutOfRange);
        }
        if full_value(data, stored_base, p) == Some(v) {
            return Err(TableError::Invalid(Rule::Patch));
        }
        previous = Some(p);
    }
    Ok(patch_len(values.len()))
}

/// Checks the block at `offset` of `data` for `count` states (palette and indices, see
/// [`SlicedTable::check`]) and returns its length in bytes.
fn check_block(data: &[u8], offset: usize, count: usize, alphabet_len: usize) -> Result<usize, TableError> {
    let block = data.get(offset..).ok_or(TableError::SizeMismatch)?;
    let (&k, rest) = block.split_first().ok_or(TableError::SizeMismatch)?;
    let k = usize::from(k);
    // k = 0 is a patch, checked by `check_patch`.
    if k == 0 || k > alphabet_len {
        return Err(TableError::Invalid(Rule::Palette));
    }
    let palette = rest.get(..k).ok_or(TableError::SizeMismatch)?;
    let mut previous: Option<u8> = None;
    for &p in palette {
        if usize::from(p) >= alphabet_len || previous.is_some_and(|q| p <= q) {
            return Err(TableError::Invalid(Rule::Palette));
        }
        previous = Some(p);
    }
    let bits = block_bits(k);
    let packed_bytes = if bits == 0 { 0 } else { packed_len(count, bits).ok_or(TableError::SizeMismatch)? };
    let packed = rest.get(k..).and_then(|r| r.get(..packed_bytes)).ok_or(TableError::SizeMismatch)?;
    if bits == 0 {
        // A uniform block: its one palette entry is used by every state.
        return Ok(k.saturating_add(1));
    }
    let used_bits = (count % 8).wrapping_mul(usize::from(bits)) % 8;
    if used_bits != 0 && packed.last().copied().unwrap_or(0) >> used_bits != 0 {
        return Err(TableError::NonZeroPadding);
    }
    let mut used: u64 = 0;
    for i in 0..count {
        match unpack_entry(packed, bits, i) {
            Some(e) if usize::from(e) < k => used |= 1u64.checked_shl(u32::from(e)).unwrap_or(0),
            _ => return Err(TableError::EntryOutOfRange),
        }
    }
    // Every palette entry is used: bits 0..k all set (k ≤ 46 < 64).
    let all = 1u64.checked_shl(k as u32).map_or(u64::MAX, |m| m.wrapping_sub(1));
    if used != all {
        return Err(TableError::Invalid(Rule::Palette));
    }
    Ok(k.saturating_add(1).saturating_add(packed_bytes))
}

impl<'a> SlicedTable<'a> {
    /// Number of blocks, `ceil(states / block_states)`; `None` for a zero block size or an
    /// unusable grid.
    pub fn blocks(&self) -> Option<usize> {
        let states = self.grid.checked_state_count()?;
        if self.block_states == 0 {
            return None;
        }
        Some(states.div_ceil(usize::from(self.block_states)))
    }

    /// End of the horizon, `epoch + slices·bin_s` (UTC seconds), `None` if it overflows `i64`.
    pub fn horizon_end_unix_s(&self) -> Option<i64> {
        let span = i64::from(self.slices).checked_mul(i64::from(self.bin_s))?;
        self.epoch_unix_s.checked_add(span)
    }

    /// Full validation (`table-format.md`, "Version 3: valid tables"), in this order: magic,
    /// version, the grid ([`Grid::check`]), the size bound, the goal, calm threshold and alphabet
    /// (as in version 2), the horizon ([`Rule::Horizon`]), the block size ([`Rule::BlockSize`]),
    /// the lengths of `block_starts` and `changes` ([`TableError::SizeMismatch`]), the block starts
    /// ([`Rule::BlockStarts`]), then per block and change: slices ([`Rule::ChangeSlices`]), data
    /// offset ([`Rule::BlockOffset`]), the block data (palette [`Rule::Palette`], padding
    /// [`TableError::NonZeroPadding`], indices [`TableError::EntryOutOfRange`]), a real change
    /// ([`Rule::UnchangedBlock`]); the data ends with the last block ([`TableError::SizeMismatch`]);
    /// and every goal-cell entry of every slice is 0 ([`Rule::GoalNotStationKeeping`]).
    ///
    /// One pass over the data (each change is compared with the block's previous change state by
    /// state), O(table size); run once at load.
    pub fn check(&self) -> Result<(), TableError> {
        if self.magic != MAGIC {
            return Err(TableError::BadMagic);
        }
        if self.version != SLICED_FORMAT_VERSION {
            return Err(TableError::BadVersion(self.version));
        }
        self.grid.check()?;
        let states = self.grid.checked_state_count().ok_or(TableError::BadGeometry)?;
        let stored = self.block_starts.len().saturating_add(self.changes.len()).saturating_add(self.data.len());
        if stored > MAX_IMAGE_BYTES {
            return Err(TableError::TooLarge);
        }
        check_goal_wind_alphabet(&self.grid, self.goal, self.min_wind_mps, &self.alphabet)?;
        if self.slices == 0 || self.bin_s == 0 || self.horizon_end_unix_s().is_none() {
            return Err(TableError::Invalid(Rule::Horizon));
        }
        if self.block_states == 0 {
            return Err(TableError::Invalid(Rule::BlockSize));
        }
        let blocks = self.blocks().ok_or(TableError::Invalid(Rule::BlockSize))?;
        let starts_len = blocks.checked_add(1).and_then(|b| b.checked_mul(4)).ok_or(TableError::SizeMismatch)?;
        if self.block_starts.len() != starts_len || !self.changes.len().is_multiple_of(CHANGE_RECORD_BYTES) {
            return Err(TableError::SizeMismatch);
        }
        let records = self.changes.len() / CHANGE_RECORD_BYTES;
        let start = |b: usize| read_u32(self.block_starts, b.saturating_mul(4)).map(|v| v as usize);
        if start(0) != Some(0) || start(blocks) != Some(records) {
            return Err(TableError::Invalid(Rule::BlockStarts));
        }
        let alphabet_len = self.alphabet.len();
        let block_states = usize::from(self.block_states);
        let mut end: usize = 0;
        for b in 0..blocks {
            let (lo, hi) = match (start(b), start(b.saturating_add(1))) {
                (Some(lo), Some(hi)) if lo < hi => (lo, hi),
                _ => return Err(TableError::Invalid(Rule::BlockStarts)),
            };
            let first_state = b.saturating_mul(block_states);
            let count = states.saturating_sub(first_state).min(block_states);
            let mut previous: Option<(u16, usize)> = None;
            let mut latest_full: Option<usize> = None;
            for j in lo..hi {
                let (slice, offset) = change(self.changes, j).ok_or(TableError::SizeMismatch)?;
                let in_order = match previous {
                    None => slice == 0,
                    Some((p, _)) => slice > p,
                };
                if !in_order || slice >= self.slices {
                    return Err(TableError::Invalid(Rule::ChangeSlices));
                }
                if offset != end {
                    return Err(TableError::Invalid(Rule::BlockOffset));
                }
                let is_patch = self.data.get(offset) == Some(&0);
                let len = if is_patch {
                    check_patch(self.data, offset, count, alphabet_len, latest_full)?
                } else {
                    check_block(self.data, offset, count, alphabet_len)?
                };
                if let Some((_, prev_offset)) = previous {
                    let same =
                        (0..count).all(|i| block_value(self.data, prev_offset, i) == block_value(self.data, offset, i));
                    if same {
                        return Err(TableError::Invalid(Rule::UnchangedBlock));
                    }
                }
                if let Some(base) = latest_full {
                    self.check_form(offset, base, count, is_patch)?;
                }
                if !is_patch {
                    latest_full = Some(offset);
                }
                end = end.saturating_add(len);
                previous = Some((slice, offset));
            }
        }
        if end != self.data.len() {
            return Err(TableError::SizeMismatch);
        }
        self.check_goal_entries(states)
    }

    /// The form rule: the change at `offset` is a patch on the block's latest full change `base`
    /// exactly when the patch would be shorter than the full block of the same actions
    /// ([`Rule::BlockForm`]). Both lengths follow from the actions: the full block's from the number of
    /// distinct indices, the patch's from the number of states that differ from `base`.
    fn check_form(&self, offset: usize, base: usize, count: usize, is_patch: bool) -> Result<(), TableError> {
        let mut distinct: u64 = 0;
        let mut differing: usize = 0;
        for i in 0..count {
            let v = block_value(self.data, offset, i).ok_or(TableError::SizeMismatch)?;
            distinct |= 1u64.checked_shl(u32::from(v)).unwrap_or(0);
            differing = differing.saturating_add(usize::from(full_value(self.data, base, i) != Some(v)));
        }
        let full = full_block_len(count, distinct.count_ones() as usize);
        if is_patch == (patch_len(differing) < full) {
            Ok(())
        } else {
            Err(TableError::Invalid(Rule::BlockForm))
        }
    }

    /// Every goal-cell entry (every layer and observation) of every slice is 0, station keeping.
    fn check_goal_entries(&self, states: usize) -> Result<(), TableError> {
        let (ix, iy) = self.goal;
        for slice in 0..self.slices {
            for iz in 0..self.grid.nz {
                for observation in 0..OBSERVATIONS {
                    let state = self.grid.state_index(ix, iy, iz, observation);
                    if state >= states || self.entry(slice, state) != Some(0) {
                        return Err(TableError::Invalid(Rule::GoalNotStationKeeping));
                    }
                }
            }
        }
        Ok(())
    }

    /// Alphabet index stored for `state` in `slice`, `None` if an index is out of range or the table
    /// is malformed (never, on a checked table and in-range indices). Binary search of the block's
    /// changes for the last one at or before `slice`, then one palette lookup.
    #[inline]
    pub fn entry(&self, slice: u16, state: usize) -> Option<u8> {
        if slice >= self.slices {
            return None;
        }
        let block_states = usize::from(self.block_states);
        let b = state.checked_div(block_states)?;
        let i = state.checked_rem(block_states)?;
        let lo = read_u32(self.block_starts, b.checked_mul(4)?)? as usize;
        let hi = read_u32(self.block_starts, b.checked_add(1)?.checked_mul(4)?)? as usize;
        // Invariant: change `base` has slice ≤ `slice` (the first change of a block is slice 0);
        // the answer lies in [base, base + len).
        let mut base = lo;
        let mut len = hi.checked_sub(lo)?;
        if len == 0 {
            return None;
        }
        while len > 1 {
            let half = len / 2;
            let mid = base.checked_add(half)?;
            if change(self.changes, mid)?.0 <= slice {
                base = mid;
            }
            len = len.checked_sub(half)?;
        }
        let (first, offset) = change(self.changes, base)?;
        if first > slice {
            return None;
        }
        block_value(self.data, offset, i)
    }

    /// Length of this table's canonical image in bytes (data and CRC), counted field by field as
    /// [`Table::encoded_len`](crate::Table::encoded_len) does; the loader requires an image to have
    /// exactly this length ([`Rule::NonCanonical`]).
    pub fn encoded_len(&self) -> usize {
        /// magic, fingerprint; grid (two f64, three f32, sectors); min_wind_mps; epoch (8 bytes).
        const FIXED: usize = 4 + 32 + (2 * 8 + 3 * 4 + 1) + 4 + 8;
        /// action, four f32 throttles, ballonet discriminant (one byte).
        const COMMAND: usize = 1 + 4 * 4 + 1;
        let g = &self.grid;
        let varints = [
            u64::from(self.version),
            u64::from(g.nx),
            u64::from(g.ny),
            u64::from(g.nz),
            u64::from(self.goal.0),
            u64::from(self.goal.1),
            self.alphabet.len() as u64,
            u64::from(self.bin_s),
            u64::from(self.slices),
            u64::from(self.block_states),
            self.block_starts.len() as u64,
            self.changes.len() as u64,
            self.data.len() as u64,
        ];
        let varint_bytes: usize = varints.iter().map(|v| varint_len(*v)).fold(0, usize::saturating_add);
        (FIXED + CRC_LEN)
            .saturating_add(varint_bytes)
            .saturating_add(self.alphabet.len().saturating_mul(COMMAND))
            .saturating_add(self.block_starts.len())
            .saturating_add(self.changes.len())
            .saturating_add(self.data.len())
    }

    /// [`SlicedTable::check`], then postcard-encodes the table and its CRC-32 into `buf` (at least
    /// [`SlicedTable::encoded_len`] bytes); returns the image. Host side.
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], TableError> {
        self.check()?;
        postcard::to_slice_crc32(self, buf, CRC32.digest()).map_err(|e| match e {
            postcard::Error::SerializeBufferFull => TableError::BufferTooSmall,
            _ => TableError::Encode,
        })
    }
}
