//! The time-sliced table (format version 3): one policy per time bin, as a base and a timeline.
//!
//! The states (in the static table's order, docs/architecture.md §2) are cut into blocks of
//! `block_states` consecutive states. Each block stores its **base**, its actions at slice 0 (a
//! palette of the block's distinct alphabet indices, ascending, and one bit-packed palette index per
//! state, 0 bits when the palette has one entry), and its **timeline**: one entry per (state,
//! slice ≥ 1) whose action differs from the slice before, with the key `position·slices + slice`
//! and the alphabet index from that slice on. Keys and values are two bit-packed arrays over all
//! blocks; a block's record gives its base's offset and its first entry, so a lookup of (slice,
//! state) binary-searches the block's keys for the last one at or before `position·slices + slice`
//! — O(log entries of the block), no scan. A change costs its key and value bits (20 bits on the
//! default grid), not a copy of its block. `table-format.md` ("Version 3") specifies the bytes.
//!
//! Like [`Table`](crate::Table), a `SlicedTable` that passed [`SlicedTable::check`] is safe to index
//! with anything [`SlicedPolicy`](crate::SlicedPolicy) forms; one built by hand is just data.

use serde::{Deserialize, Serialize};

use crate::command::Command;
use crate::error::{Rule, TableError};
use crate::grid::Grid;
use crate::header::{header_of, Header};
use crate::limits::{BLOCK_RECORD_BYTES, MAX_ALPHABET, OBSERVATIONS, SLICED_FORMAT_VERSION};
use crate::pack::{bits_for, packed_bits_len, packed_len, padding_is_zero, unpack_bits, unpack_entry};
use crate::table::{varint_len, CRC32, CRC_LEN};

/// The wire format of a time-sliced table: postcard-encoded in this field order, followed by the
/// CRC-32 of all preceding bytes, little-endian (as in version 2). The header up to `alphabet` is
/// that of [`Table`](crate::Table), field for field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlicedTable<'a> {
    /// Must be [`MAGIC`](crate::MAGIC).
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
    /// `blocks + 1` records of [`BLOCK_RECORD_BYTES`]: the offset of block `b`'s base in `data`
    /// (`u32` LE) and the index of its first timeline entry (`u32` LE); the final record holds the
    /// data length and the entry count, so block `b`'s entries are `first[b] .. first[b + 1]`.
    #[serde(borrow)]
    pub blocks: &'a [u8],
    /// The bases, one per block in block order without gaps: palette length `k` (1 byte), `k`
    /// alphabet indices (ascending), then the block's palette indices at slice 0 packed LSB-first
    /// with [`block_bits`]`(k)` bits each.
    #[serde(borrow)]
    pub data: &'a [u8],
    /// The timeline keys `position·slices + slice` of every entry of every block, in block order,
    /// packed LSB-first with [`SlicedTable::key_bits`] bits each.
    #[serde(borrow)]
    pub keys: &'a [u8],
    /// The timeline values (alphabet indices), one per key, packed LSB-first with
    /// [`SlicedTable::value_bits`] bits each.
    #[serde(borrow)]
    pub values: &'a [u8],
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
fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..)?.first_chunk::<4>().map(|c| u32::from_le_bytes(*c))
}

/// Block record `b`: `(base offset in data, first timeline entry)`.
#[inline]
fn record(blocks: &[u8], b: usize) -> Option<(usize, usize)> {
    let at = b.checked_mul(BLOCK_RECORD_BYTES)?;
    let offset = read_u32(blocks, at)?;
    let first = read_u32(blocks, at.checked_add(4)?)?;
    Some((offset as usize, first as usize))
}

/// Length in bytes of a base of `count` states whose palette has `k` entries:
/// `1 + k + ceil(count·block_bits(k)/8)`.
pub const fn full_block_len(count: usize, k: usize) -> usize {
    let bits = block_bits(k) as usize;
    1usize.saturating_add(k).saturating_add(count.saturating_mul(bits).div_ceil(8))
}

/// The alphabet index of state `i` of the base at `offset` (palette length `k ≥ 1` first).
#[inline]
fn full_value(data: &[u8], offset: usize, i: usize) -> Option<u8> {
    let block = data.get(offset..)?;
    let (&k, rest) = block.split_first()?;
    let bits = block_bits(usize::from(k));
    let index = if bits == 0 { 0 } else { unpack_entry(rest.get(usize::from(k)..)?, bits, i)? };
    rest.get(usize::from(index)).copied()
}

/// Checks the base at `offset` of `data` for `count` states (palette and indices, see
/// [`SlicedTable::check`]) and returns its length in bytes.
fn check_block(data: &[u8], offset: usize, count: usize, alphabet_len: usize) -> Result<usize, TableError> {
    let block = data.get(offset..).ok_or(TableError::SizeMismatch)?;
    let (&k, rest) = block.split_first().ok_or(TableError::SizeMismatch)?;
    let k = usize::from(k);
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
    if bits == 0 {
        // A uniform block: its one palette entry is used by every state.
        return Ok(k.saturating_add(1));
    }
    let packed_bytes = packed_len(count, bits).ok_or(TableError::SizeMismatch)?;
    let packed = rest.get(k..).and_then(|r| r.get(..packed_bytes)).ok_or(TableError::SizeMismatch)?;
    if !padding_is_zero(packed, count, bits) {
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

/// Checks a packed array of `count` fields of `bits` bits: its exact length
/// ([`TableError::SizeMismatch`]) and zero padding ([`TableError::NonZeroPadding`]).
fn check_packed(packed: &[u8], count: usize, bits: u8) -> Result<(), TableError> {
    if packed_bits_len(count, bits) != Some(packed.len()) {
        return Err(TableError::SizeMismatch);
    }
    if !padding_is_zero(packed, count, bits) {
        return Err(TableError::NonZeroPadding);
    }
    Ok(())
}

impl<'a> SlicedTable<'a> {
    /// The header fields, lent to the rules and the byte count they share with
    /// [`Table`](crate::Table) (`header.rs`).
    fn header(&self) -> Header<'_> {
        header_of!(self)
    }

    /// Number of blocks, `ceil(states / block_states)`; `None` for a zero block size or an
    /// unusable grid.
    pub fn blocks(&self) -> Option<usize> {
        let states = self.grid.checked_state_count()?;
        if self.block_states == 0 {
            return None;
        }
        Some(states.div_ceil(usize::from(self.block_states)))
    }

    /// Bits per timeline key, [`bits_for`]`(block_states · slices)`: a key is
    /// `position·slices + slice < block_states · slices`. Derived from the header, not stored.
    #[inline]
    pub fn key_bits(&self) -> u8 {
        bits_for(usize::from(self.block_states).saturating_mul(usize::from(self.slices)))
    }

    /// Bits per timeline value, [`bits_for`]`(alphabet length)` (the static table's entry width).
    #[inline]
    pub fn value_bits(&self) -> u8 {
        bits_for(self.alphabet.len())
    }

    /// Number of timeline entries: the final block record's entry index (`None` if the records are
    /// too short or the block count is unusable).
    pub fn entry_count(&self) -> Option<usize> {
        record(self.blocks, self.blocks()?).map(|(_, n)| n)
    }

    /// Timeline entry `j`: `(key, value)`.
    #[inline]
    pub fn timeline_entry(&self, j: usize) -> Option<(u32, u8)> {
        let key = unpack_bits(self.keys, self.key_bits(), j)?;
        let value = unpack_entry(self.values, self.value_bits(), j)?;
        Some((key, value))
    }

    /// End of the horizon, `epoch + slices·bin_s` (UTC seconds), `None` if it overflows `i64`.
    pub fn horizon_end_unix_s(&self) -> Option<i64> {
        let span = i64::from(self.slices).checked_mul(i64::from(self.bin_s))?;
        self.epoch_unix_s.checked_add(span)
    }

    /// Full validation (`table-format.md`, "Valid tables (version 3)"), in this order: magic,
    /// version, the grid ([`Grid::check`]), the size bound, the goal, calm threshold and alphabet
    /// (as in version 2), the horizon ([`Rule::Horizon`]), the block size ([`Rule::BlockSize`]),
    /// the length of `blocks` ([`TableError::SizeMismatch`]), the lengths and padding of `keys` and
    /// `values` for the final record's entry count ([`TableError::SizeMismatch`],
    /// [`TableError::NonZeroPadding`]); then per block: its base offset where the previous base
    /// ends, the first at 0 and the final record at the data length ([`Rule::BlockOffset`]), its
    /// first entry not below the previous block's and not beyond the entry count, the first 0
    /// ([`Rule::BlockEntries`]), the base
    /// (palette [`Rule::Palette`], padding [`TableError::NonZeroPadding`], indices
    /// [`TableError::EntryOutOfRange`]), and per entry: keys strictly increasing
    /// ([`Rule::EntryOrder`]), position inside the block ([`Rule::EntryPosition`]), slice not 0
    /// ([`Rule::EntrySlice`]), value in the alphabet ([`TableError::EntryOutOfRange`]) and not the
    /// action just before it ([`Rule::UnchangedEntry`]); finally every goal-cell entry of every
    /// slice is 0 ([`Rule::GoalNotStationKeeping`]).
    ///
    /// One pass over the bases and the timeline, O(table size); run once at load.
    pub fn check(&self) -> Result<(), TableError> {
        let stored =
            [self.blocks, self.data, self.keys, self.values].iter().map(|a| a.len()).fold(0, usize::saturating_add);
        let states = self.header().check(SLICED_FORMAT_VERSION, stored)?;
        if self.slices == 0 || self.bin_s == 0 || self.horizon_end_unix_s().is_none() {
            return Err(TableError::Invalid(Rule::Horizon));
        }
        let blocks = self.blocks().ok_or(TableError::Invalid(Rule::BlockSize))?;
        let records_len =
            blocks.checked_add(1).and_then(|b| b.checked_mul(BLOCK_RECORD_BYTES)).ok_or(TableError::SizeMismatch)?;
        if self.blocks.len() != records_len {
            return Err(TableError::SizeMismatch);
        }
        let (data_end, entries) = record(self.blocks, blocks).ok_or(TableError::SizeMismatch)?;
        let (key_bits, value_bits) = (self.key_bits(), self.value_bits());
        check_packed(self.keys, entries, key_bits)?;
        check_packed(self.values, entries, value_bits)?;
        let alphabet_len = self.alphabet.len();
        let block_states = usize::from(self.block_states);
        // Non-zero (the horizon rule above), so dividing by it cannot fail.
        let slices = core::num::NonZeroU32::new(u32::from(self.slices)).ok_or(TableError::Invalid(Rule::Horizon))?;
        let (mut end, mut next_entry) = (0usize, 0usize);
        for b in 0..blocks {
            let ((offset, first), (_, last)) =
                record(self.blocks, b).zip(record(self.blocks, b.saturating_add(1))).ok_or(TableError::SizeMismatch)?;
            if offset != end {
                return Err(TableError::Invalid(Rule::BlockOffset));
            }
            if first != next_entry || last < first || last > entries {
                return Err(TableError::Invalid(Rule::BlockEntries));
            }
            let count = states.saturating_sub(b.saturating_mul(block_states)).min(block_states);
            end = end.saturating_add(check_block(self.data, offset, count, alphabet_len)?);
            let mut previous: Option<u32> = None;
            let mut action_before: u8 = 0;
            for j in first..last {
                let (key, value) = self.timeline_entry(j).ok_or(TableError::SizeMismatch)?;
                if previous.is_some_and(|q| key <= q) {
                    return Err(TableError::Invalid(Rule::EntryOrder));
                }
                let position = (key / slices) as usize;
                if position >= count {
                    return Err(TableError::Invalid(Rule::EntryPosition));
                }
                if key % slices == 0 {
                    return Err(TableError::Invalid(Rule::EntrySlice));
                }
                if usize::from(value) >= alphabet_len {
                    return Err(TableError::EntryOutOfRange);
                }
                // The action just before: the previous entry's, when it is of the same state, else
                // the base's.
                let same_state = previous.is_some_and(|q| q / slices == key / slices);
                if !same_state {
                    action_before = full_value(self.data, offset, position).ok_or(TableError::SizeMismatch)?;
                }
                if value == action_before {
                    return Err(TableError::Invalid(Rule::UnchangedEntry));
                }
                action_before = value;
                previous = Some(key);
            }
            next_entry = last;
        }
        // The final record: the data length (its entry count is the last block's end, checked above).
        if end != data_end || data_end != self.data.len() {
            return Err(TableError::Invalid(Rule::BlockOffset));
        }
        self.check_goal_entries(states)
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
    /// timeline for the last key at or before `position·slices + slice`: that entry's value if it is
    /// of this state, else the base's.
    #[inline]
    pub fn entry(&self, slice: u16, state: usize) -> Option<u8> {
        if slice >= self.slices {
            return None;
        }
        let block_states = usize::from(self.block_states);
        let b = state.checked_div(block_states)?;
        let position = state.checked_rem(block_states)?;
        let (offset, first) = record(self.blocks, b)?;
        let (_, last) = record(self.blocks, b.checked_add(1)?)?;
        // Keys of this state lie in (position·slices, position·slices + slices): slice 0 is never a key.
        let state_start = u64::try_from(position).ok()?.checked_mul(u64::from(self.slices))?;
        let target = state_start.checked_add(u64::from(slice))?;
        let key_bits = self.key_bits();
        // `lo` becomes the first entry whose key is > target.
        let (mut lo, mut len) = (first, last.checked_sub(first)?);
        while len > 0 {
            let half = len / 2;
            let mid = lo.checked_add(half)?;
            if u64::from(unpack_bits(self.keys, key_bits, mid)?) <= target {
                lo = mid.checked_add(1)?;
                len = len.checked_sub(half)?.checked_sub(1)?;
            } else {
                len = half;
            }
        }
        if lo > first {
            let j = lo.checked_sub(1)?;
            if u64::from(unpack_bits(self.keys, key_bits, j)?) > state_start {
                return unpack_entry(self.values, self.value_bits(), j);
            }
        }
        full_value(self.data, offset, position)
    }

    /// Length of this table's canonical image in bytes (data and CRC), counted field by field as
    /// [`Table::encoded_len`](crate::Table::encoded_len) does; the loader requires an image to have
    /// exactly this length ([`Rule::NonCanonical`]).
    pub fn encoded_len(&self) -> usize {
        /// The epoch (8 bytes).
        const EPOCH: usize = 8;
        let arrays = [self.blocks, self.data, self.keys, self.values];
        let varints = [u64::from(self.bin_s), u64::from(self.slices), u64::from(self.block_states)];
        let lengths = arrays.map(|a| a.len() as u64);
        let varint_bytes: usize =
            varints.iter().chain(lengths.iter()).map(|v| varint_len(*v)).fold(0, usize::saturating_add);
        self.header()
            .encoded_len()
            .saturating_add(EPOCH + CRC_LEN)
            .saturating_add(varint_bytes)
            .saturating_add(arrays.iter().map(|a| a.len()).fold(0, usize::saturating_add))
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
