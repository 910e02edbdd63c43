//! The header every table format version starts with — magic, version, fingerprint, grid, goal,
//! calm threshold and command alphabet, in that order on the wire — and its one set of rules.
//!
//! [`Table`](crate::Table) (version 2) and [`SlicedTable`](crate::SlicedTable) (version 3) declare
//! these fields themselves rather than nesting a shared struct: postcard would write a nested struct
//! with the same bytes, but its decoder then builds the header (with its 46-command alphabet) in a
//! frame of its own and copies it into the table, which cost the firmware 2.2 KB of stack at its
//! peak (21 044 → 23 204 bytes of the 24 KiB the flight tests allow, `cargo fw`, 2026-12-23). So
//! each table lends its header fields to a [`Header`] view, and the rules and the byte count live
//! here once.

use crate::command::Command;
use crate::error::{Rule, TableError};
use crate::grid::Grid;
use crate::limits::{MAGIC, MAX_ALPHABET, MAX_IMAGE_BYTES, MDP_ACTIONS, NO_ACTION};
use crate::table::{check_min_wind, varint_len};

/// The [`Header`] of a table struct that declares the header fields (both versions do): one place
/// that names them, so a field added to the header cannot be left out of one version's rules.
macro_rules! header_of {
    ($table:expr) => {
        $crate::header::Header {
            magic: $table.magic,
            version: $table.version,
            grid: &$table.grid,
            goal: $table.goal,
            min_wind_mps: $table.min_wind_mps,
            alphabet: &$table.alphabet,
        }
    };
}
pub(crate) use header_of;

/// A table's header fields, borrowed (see the module doc).
pub(crate) struct Header<'t> {
    pub(crate) magic: [u8; 4],
    pub(crate) version: u16,
    pub(crate) grid: &'t Grid,
    pub(crate) goal: (u16, u16),
    pub(crate) min_wind_mps: f32,
    pub(crate) alphabet: &'t [Command],
}

impl Header<'_> {
    /// The header's rules, for a table of format `version` whose variable-length arrays hold
    /// `stored` bytes in all; returns the grid's state count. In order: magic
    /// ([`TableError::BadMagic`]), version ([`TableError::BadVersion`]), grid ([`Grid::check`]:
    /// [`TableError::BadGeometry`] and the geometry [`Rule`]s), the size bound
    /// ([`TableError::TooLarge`]), the goal inside the grid ([`TableError::BadGoal`]),
    /// `min_wind_mps` ([`check_min_wind`]), an alphabet of 1..=46 commands
    /// ([`TableError::BadAlphabet`]), each valid and canonical for its action ([`Command::check`]),
    /// no action twice ([`Rule::DuplicateCommand`]) and entry 0 station keeping
    /// ([`Rule::StationKeepingFirst`]).
    ///
    /// Commands are canonical for their action, so "the same action" and "the same command"
    /// coincide; one bit per action (bit 45 for `NO_ACTION`) finds a repeat in one pass.
    pub(crate) fn check(&self, version: u16, stored: usize) -> Result<usize, TableError> {
        if self.magic != MAGIC {
            return Err(TableError::BadMagic);
        }
        if self.version != version {
            return Err(TableError::BadVersion(self.version));
        }
        self.grid.check()?;
        let states = self.grid.checked_state_count().ok_or(TableError::BadGeometry)?;
        if stored > MAX_IMAGE_BYTES {
            return Err(TableError::TooLarge);
        }
        if self.goal.0 >= self.grid.nx || self.goal.1 >= self.grid.ny {
            return Err(TableError::BadGoal);
        }
        check_min_wind(self.min_wind_mps)?;
        if self.alphabet.is_empty() || self.alphabet.len() > MAX_ALPHABET {
            return Err(TableError::BadAlphabet);
        }
        let mut seen: u64 = 0;
        for command in self.alphabet {
            command.check()?;
            let bit = if command.action == NO_ACTION { MDP_ACTIONS } else { command.action };
            let mask = 1u64.checked_shl(u32::from(bit)).unwrap_or(0);
            if seen & mask != 0 {
                return Err(TableError::Invalid(Rule::DuplicateCommand));
            }
            seen |= mask;
        }
        match self.alphabet.first() {
            Some(first) if first.action == NO_ACTION => Ok(states),
            _ => Err(TableError::Invalid(Rule::StationKeepingFirst)),
        }
    }

    /// Bytes of the header's canonical encoding. Counted field by field, not by running postcard's
    /// serializer, whose varint writer keeps a bounds-check panic path the flight image must not
    /// link; the count follows the declaration order of the header fields, [`Grid`] and [`Command`]
    /// (`table-format.md`, "Layout"), and the tests compare each table's whole count with the
    /// encoder's output on every table they build.
    pub(crate) fn encoded_len(&self) -> usize {
        /// magic, fingerprint; the grid's centre (two f64), cell, lowest layer, spacing (three f32)
        /// and sectors (u8); `min_wind_mps`.
        const FIXED: usize = 4 + 32 + (2 * 8 + 3 * 4 + 1) + 4;
        /// action (u8), four f32 throttles, and the ballonet discriminant: a varint of a value
        /// below 5, always one byte.
        const COMMAND: usize = 1 + 4 * 4 + 1;
        let g = self.grid;
        let varints = [
            u64::from(self.version),
            u64::from(g.nx),
            u64::from(g.ny),
            u64::from(g.nz),
            u64::from(self.goal.0),
            u64::from(self.goal.1),
            self.alphabet.len() as u64,
        ];
        FIXED
            .saturating_add(varints.iter().map(|v| varint_len(*v)).fold(0, usize::saturating_add))
            .saturating_add(self.alphabet.len().saturating_mul(COMMAND))
    }
}
