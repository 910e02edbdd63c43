//! The wire struct [`Table`], its full validation [`Table::check`], and encoding.
//!
//! This is the one definition of the format: the host builds a `Table` from its solved policy and
//! calls [`Table::encode`]; the flight side decodes the same struct with
//! [`Policy::from_bytes`](crate::Policy::from_bytes). `table-format.md` describes the bytes.
//!
//! Like smoltcp's `Packet::new_checked`, a `Table` that passed [`Table::check`] is safe to index
//! with anything [`Policy::decide`](crate::Policy::decide) can form; a `Table` built by hand or
//! decoded without the check is just data.

use serde::{Deserialize, Serialize};

use crate::command::Command;
use crate::error::TableError;
use crate::grid::Grid;
use crate::limits::{FORMAT_VERSION, MAGIC, MAX_ALPHABET};
use crate::pack::{bits_for, packed_len, unpack_entry};

/// CRC-32 used for table images: CRC-32/ISO-HDLC (the zlib / Ethernet / PNG CRC-32: reflected
/// polynomial 0x04C11DB7, init and xorout 0xFFFFFFFF; check value of `"123456789"` is
/// 0xCBF43926), so any host tool (`zlib.crc32`, `crc32(1)`) can verify an image. Postcard's own
/// examples use CRC-32/ISCSI but postcard accepts any 32-bit algorithm; this one is the format's
/// choice. The 1 KiB lookup table is built at compile time and lives in flash.
pub(crate) static CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Bytes of the CRC-32 that follows the postcard data.
pub const CRC_LEN: usize = 4;

/// The wire format: postcard-encoded in this field order (magic and version first, because
/// postcard is not self-describing), followed by the CRC-32 of all preceding bytes, little-endian.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table<'a> {
    /// Must be [`MAGIC`].
    pub magic: [u8; 4],
    /// Must be [`FORMAT_VERSION`].
    pub version: u16,
    /// SHA-256 of the planner's inputs (scenario and wind), computed by the host; opaque here, kept
    /// so a flight log can name the exact plan it flew.
    pub fingerprint: [u8; 32],
    /// Grid geometry.
    pub grid: Grid,
    /// Goal cell `(ix, iy)`; the goal is reached at any layer.
    pub goal: (u16, u16),
    /// A measured wind slower than this (m/s) has no usable direction: decide() reports
    /// [`DecideError::CalmWind`](crate::DecideError::CalmWind).
    #[serde(with = "crate::wire::f32_le")]
    pub min_wind_mps: f32,
    /// Command alphabet; each entry is an index into it. A fixed-capacity `heapless::Vec` keeps
    /// decoding allocation-free and the length bound explicit (postcard writes it like any
    /// sequence: a length varint and the items).
    pub alphabet: heapless::Vec<Command, MAX_ALPHABET>,
    /// Bits per packed entry; always [`bits_for`]`(alphabet.len())`.
    pub bits_per_entry: u8,
    /// Packed alphabet indices, one per state in state order, borrowed from the image on decode
    /// (no copy). LSB-first bit stream: entry `i` is bits `[i·b, (i+1)·b)`, where bit `n` is
    /// `(byte[n / 8] >> (n % 8)) & 1`; `len = ceil(states·b / 8)`; unused high bits of the last
    /// byte are 0. See [`pack_entries`](crate::pack_entries).
    #[serde(borrow)]
    pub entries: &'a [u8],
}

/// The rule for a table's `min_wind_mps` (m/s): finite, ≥ 0, and with a finite square (the decision
/// compares squared speeds), else [`TableError::BadMinWind`]. Public so that the planner checks a
/// user's threshold by the flight code's own rule before it solves anything.
pub fn check_min_wind(min_wind_mps: f32) -> Result<(), TableError> {
    let w = min_wind_mps;
    if w.is_finite() && w >= 0.0 && (w * w).is_finite() {
        Ok(())
    } else {
        Err(TableError::BadMinWind)
    }
}

impl<'a> Table<'a> {
    /// Full validation; after `Ok`, every index [`Policy`](crate::Policy) can form is in bounds.
    ///
    /// In order: magic ([`TableError::BadMagic`]), version ([`TableError::BadVersion`]), grid
    /// ([`Grid::check`], [`TableError::BadGeometry`]), goal inside the grid
    /// ([`TableError::BadGoal`]), `min_wind_mps` finite, ≥ 0 and with a finite square
    /// ([`TableError::BadMinWind`]), alphabet 1..=46 commands ([`TableError::BadAlphabet`]),
    /// each command valid ([`Command::check`]), `bits_per_entry == bits_for(alphabet.len())`
    /// ([`TableError::BadBits`]), `entries.len() == packed_len(states, bits)`
    /// ([`TableError::SizeMismatch`]), zero padding ([`TableError::NonZeroPadding`]), and every
    /// entry `< alphabet.len()` ([`TableError::EntryOutOfRange`]).
    pub fn check(&self) -> Result<(), TableError> {
        if self.magic != MAGIC {
            return Err(TableError::BadMagic);
        }
        if self.version != FORMAT_VERSION {
            return Err(TableError::BadVersion(self.version));
        }
        self.grid.check()?;
        let states = self.grid.checked_state_count().ok_or(TableError::BadGeometry)?;
        if self.goal.0 >= self.grid.nx || self.goal.1 >= self.grid.ny {
            return Err(TableError::BadGoal);
        }
        check_min_wind(self.min_wind_mps)?;
        if self.alphabet.is_empty() || self.alphabet.len() > MAX_ALPHABET {
            return Err(TableError::BadAlphabet);
        }
        for command in &self.alphabet {
            command.check()?;
        }
        let bits = self.bits_per_entry;
        if bits != bits_for(self.alphabet.len()) {
            return Err(TableError::BadBits);
        }
        let len = packed_len(states, bits).ok_or(TableError::SizeMismatch)?;
        if self.entries.len() != len {
            return Err(TableError::SizeMismatch);
        }
        // Bits used in the last byte: (states·bits) mod 8, computed without overflow.
        let used_bits = (states % 8).wrapping_mul(usize::from(bits)) % 8;
        if used_bits != 0 {
            let last = self.entries.last().copied().unwrap_or(0);
            if last >> used_bits != 0 {
                return Err(TableError::NonZeroPadding);
            }
        }
        let alphabet_len = self.alphabet.len();
        for state in 0..states {
            match unpack_entry(self.entries, bits, state) {
                Some(e) if usize::from(e) < alphabet_len => {}
                _ => return Err(TableError::EntryOutOfRange),
            }
        }
        Ok(())
    }

    /// [`Table::check`], then postcard-encodes the table followed by its CRC-32 into `buf`;
    /// returns the used prefix of `buf` (the whole image).
    ///
    /// Errors: any [`Table::check`] error; [`TableError::BufferTooSmall`] if `buf` is too short
    /// ([`Table::encoded_len_bound`] bytes always suffice).
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], TableError> {
        self.check()?;
        postcard::to_slice_crc32(self, buf, CRC32.digest()).map_err(|e| match e {
            postcard::Error::SerializeBufferFull => TableError::BufferTooSmall,
            _ => TableError::Encode,
        })
    }

    /// A buffer size that always suffices for [`Table::encode`]: every varint at its longest,
    /// plus the entries and the CRC. Exceeds the real size by at most a few tens of bytes.
    pub fn encoded_len_bound(&self) -> usize {
        /// Longest varint of a u16.
        const U16_MAX_LEN: usize = 3;
        /// Longest varint of a usize (u64 on 64-bit hosts).
        const USIZE_MAX_LEN: usize = 10;
        /// Longest encoding of one command: action, four f32 throttles, ballonet discriminant.
        const COMMAND_MAX_LEN: usize = 1 + 4 * 4 + 5;
        /// magic, version, fingerprint.
        const HEADER_LEN: usize = 4 + U16_MAX_LEN + 32;
        /// Two f64, three u16, three f32, one u8.
        const GRID_MAX_LEN: usize = 2 * 8 + 3 * U16_MAX_LEN + 3 * 4 + 1;
        /// goal, min_wind_mps.
        const GOAL_WIND_MAX_LEN: usize = 2 * U16_MAX_LEN + 4;
        const FIXED: usize =
            HEADER_LEN + GRID_MAX_LEN + GOAL_WIND_MAX_LEN + USIZE_MAX_LEN + 1 + USIZE_MAX_LEN + CRC_LEN;
        FIXED.saturating_add(self.alphabet.len().saturating_mul(COMMAND_MAX_LEN)).saturating_add(self.entries.len())
    }
}
