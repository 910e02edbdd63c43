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
use crate::error::{Rule, TableError};
use crate::grid::Grid;
use crate::header::{header_of, Header};
use crate::limits::{FORMAT_VERSION, MAX_ALPHABET, OBSERVATIONS};
use crate::pack::{bits_for, packed_len, padding_is_zero, unpack_entry};

/// CRC-32 used for table images: CRC-32/ISO-HDLC (the zlib / Ethernet / PNG CRC-32: reflected
/// polynomial 0x04C11DB7, init and xorout 0xFFFFFFFF; check value of `"123456789"` is
/// 0xCBF43926), so any host tool (`zlib.crc32`, `crc32(1)`) can verify an image. Postcard's own
/// examples use CRC-32/ISCSI but postcard accepts any 32-bit algorithm; this one is the format's
/// choice. The 1 KiB lookup table is built at compile time and lives in flash.
pub(crate) static CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Bytes of the CRC-32 that follows the postcard data.
pub const CRC_LEN: usize = 4;

/// The table format's CRC-32 (CRC-32/ISO-HDLC) of `data`: an image ends with
/// `crc32(image[..len − 4])`, little-endian. Public so that tools and tests that patch an image
/// (e.g. to check that the semantic rules, not the CRC, refuse it) checksum it exactly as the
/// runtime does.
pub fn crc32(data: &[u8]) -> u32 {
    CRC32.checksum(data)
}

/// The wire format: postcard-encoded in this field order (magic and version first, because
/// postcard is not self-describing), followed by the CRC-32 of all preceding bytes, little-endian.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table<'a> {
    /// Must be [`MAGIC`](crate::MAGIC).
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
    /// The calm-wind threshold, m/s: a measured wind slower than this has no usable direction and is
    /// the observation [`CALM`](crate::CALM), whose state has its own entry. The planner's model uses
    /// the same threshold (its scenario's `platform.calm_wind_mps`).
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
    /// The header fields, lent to the rules and the byte count they share with
    /// [`SlicedTable`](crate::SlicedTable) (`header.rs`).
    fn header(&self) -> Header<'_> {
        header_of!(self)
    }

    /// Full validation (`table-format.md`, "Valid tables"); after `Ok`, every index
    /// [`Policy`](crate::Policy) can form is in bounds and the table means what it says.
    ///
    /// In order: magic ([`TableError::BadMagic`]), version ([`TableError::BadVersion`]), grid
    /// ([`Grid::check`]: [`TableError::BadGeometry`] and the geometry [`Rule`]s), goal inside the
    /// grid ([`TableError::BadGoal`]), `min_wind_mps` ([`check_min_wind`]), alphabet 1..=46
    /// commands ([`TableError::BadAlphabet`]), each command valid and canonical for its action
    /// ([`Command::check`]), no action twice ([`Rule::DuplicateCommand`]), entry 0 station
    /// keeping ([`Rule::StationKeepingFirst`]), `bits_per_entry == bits_for(alphabet.len())`
    /// ([`TableError::BadBits`]), `entries.len() == packed_len(states, bits)`
    /// ([`TableError::SizeMismatch`]), zero padding ([`TableError::NonZeroPadding`]), every entry
    /// `< alphabet.len()` ([`TableError::EntryOutOfRange`]), and every entry of the goal cell 0
    /// ([`Rule::GoalNotStationKeeping`]).
    ///
    /// One pass over the entries, O(table size); run once at load, never per decision. The
    /// canonical-encoding rule ([`Rule::NonCanonical`]) is about an image, not a `Table`, so
    /// [`Policy::from_bytes`](crate::Policy::from_bytes) checks it.
    pub fn check(&self) -> Result<(), TableError> {
        let states = self.header().check(FORMAT_VERSION, self.entries.len())?;
        let bits = self.bits_per_entry;
        if bits != bits_for(self.alphabet.len()) {
            return Err(TableError::BadBits);
        }
        let len = packed_len(states, bits).ok_or(TableError::SizeMismatch)?;
        if self.entries.len() != len {
            return Err(TableError::SizeMismatch);
        }
        // With 9 observations a cell, a state count need not be a multiple of 8: padding bits.
        if !padding_is_zero(self.entries, states, bits) {
            return Err(TableError::NonZeroPadding);
        }
        let alphabet_len = self.alphabet.len();
        for state in 0..states {
            match unpack_entry(self.entries, bits, state) {
                Some(e) if usize::from(e) < alphabet_len => {}
                _ => return Err(TableError::EntryOutOfRange),
            }
        }
        self.check_goal_entries()
    }

    /// The goal is absorbing: at the goal cell, at every layer and for every observation (the eight
    /// sectors and calm), the entry must be 0 (station keeping). Called after the sizes are checked,
    /// so every state index formed here is in range; a missing entry would still be an error, not a
    /// panic.
    fn check_goal_entries(&self) -> Result<(), TableError> {
        let (ix, iy) = self.goal;
        for iz in 0..self.grid.nz {
            for observation in 0..OBSERVATIONS {
                let state = self.grid.state_index(ix, iy, iz, observation);
                if unpack_entry(self.entries, self.bits_per_entry, state) != Some(0) {
                    return Err(TableError::Invalid(Rule::GoalNotStationKeeping));
                }
            }
        }
        Ok(())
    }

    /// Length of this table's canonical image in bytes: what [`Table::encode`] writes (data and
    /// CRC). Postcard's decoder also accepts overlong varints (`95 00` for 21), so
    /// [`Policy::from_bytes`](crate::Policy::from_bytes) requires the image to have exactly this
    /// length ([`Rule::NonCanonical`]): every other field is fixed width, so an image is canonical
    /// exactly when it is not longer than this.
    ///
    /// Counted field by field (the header by `Header::encoded_len`, which says why); the tests
    /// compare the count with the encoder's output on every table they build.
    pub fn encoded_len(&self) -> usize {
        /// `bits_per_entry`.
        const BITS: usize = 1;
        self.header()
            .encoded_len()
            .saturating_add(BITS + CRC_LEN)
            .saturating_add(varint_len(self.entries.len() as u64))
            .saturating_add(self.entries.len())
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

    /// A buffer size that always suffices for [`Table::encode`]: the exact image length,
    /// [`Table::encoded_len`] (kept under this name for callers that size a buffer before the
    /// table is checked).
    pub fn encoded_len_bound(&self) -> usize {
        self.encoded_len()
    }
}

/// Bytes of the unsigned LEB128 varint of `v` as postcard writes it: one per started group of 7
/// bits, at least one.
pub(crate) fn varint_len(v: u64) -> usize {
    let bits = u64::BITS.wrapping_sub((v | 1).leading_zeros());
    (bits.wrapping_add(6) / 7) as usize
}
