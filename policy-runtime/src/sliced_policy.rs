//! Loading a time-sliced table ([`SlicedPolicy`]) and deciding with the time, and [`AnyPolicy`],
//! which loads either kind of table by its version.
//!
//! The quantisation is the static table's ([`Policy::quantise`]: one copy, the shared `Frame`);
//! only the lookup differs: the time picks the slice, the slice and the state pick the entry
//! ([`SlicedTable::entry`]).

use crate::error::{DecideError, TableError};
use crate::limits::{FORMAT_VERSION, OBSERVATIONS, SLICED_FORMAT_VERSION};
use crate::policy::{decode_image, read_version, Frame, Image, Observation, Policy, Quantised};
use crate::sliced::SlicedTable;
use crate::{Command, Grid};

impl<'a> Image<'a> for SlicedTable<'a> {
    const VERSION: u16 = SLICED_FORMAT_VERSION;
    fn canonical_len(&self) -> usize {
        self.encoded_len()
    }
    fn validate(&self) -> Result<(), TableError> {
        self.check()
    }
}

/// A validated time-sliced table, borrowing the caller's bytes.
#[derive(Clone, Debug)]
pub struct SlicedPolicy<'a> {
    table: SlicedTable<'a>,
    crc32: u32,
    states: usize,
    /// `slices · bin_s`, seconds: a time `t` is inside the horizon when `0 ≤ t − epoch < span_s`.
    span_s: u64,
    frame: Frame,
}

impl<'a> SlicedPolicy<'a> {
    /// Decodes and validates a time-sliced (version 3) image, in the order of
    /// [`Policy::from_bytes`]: size, magic, version ([`TableError::BadVersion`] unless
    /// [`SLICED_FORMAT_VERSION`]), postcard decoding and CRC, no trailing bytes, the canonical length
    /// ([`Rule::NonCanonical`](crate::Rule::NonCanonical)), then [`SlicedTable::check`].
    pub fn from_bytes(bytes: &'a [u8]) -> Result<SlicedPolicy<'a>, TableError> {
        let (table, crc32) = decode_image::<SlicedTable<'a>>(bytes)?;
        let states = table.grid.state_count();
        let span_s = u64::from(table.slices).saturating_mul(u64::from(table.bin_s));
        let frame = Frame::new(&table.grid, table.min_wind_mps);
        Ok(SlicedPolicy { table, crc32, states, span_s, frame })
    }

    /// The validated table.
    pub fn table(&self) -> &SlicedTable<'a> {
        &self.table
    }

    /// The CRC-32 stored in the image's last four bytes.
    pub fn crc32(&self) -> u32 {
        self.crc32
    }

    /// Number of states per slice (`nx·ny·nz·9`).
    pub fn state_count(&self) -> usize {
        self.states
    }

    /// Number of slices.
    pub fn slice_count(&self) -> u16 {
        self.table.slices
    }

    /// The command of the goal cell, alphabet entry 0 (station keeping, in every slice).
    pub fn goal_command(&self) -> Command {
        self.table.alphabet.first().copied().unwrap_or(Command::STATION_KEEPING)
    }

    /// The slice of a time (UTC, seconds since 1970-01-01): `k = floor((t − epoch) / bin_s)`, so
    /// `t = epoch + k·bin_s` exactly is slice `k`. [`DecideError::BeforeEpoch`] for `t < epoch`,
    /// [`DecideError::AfterHorizon`] for `t ≥ epoch + slices·bin_s`.
    #[inline]
    pub fn slice_at(&self, time_unix_s: i64) -> Result<u16, DecideError> {
        if time_unix_s < self.table.epoch_unix_s {
            return Err(DecideError::BeforeEpoch);
        }
        // t ≥ epoch, so the difference fits in u64 exactly.
        let since_s = time_unix_s.abs_diff(self.table.epoch_unix_s);
        if since_s >= self.span_s {
            return Err(DecideError::AfterHorizon);
        }
        let k = since_s.checked_div(u64::from(self.table.bin_s)).ok_or(DecideError::AfterHorizon)?;
        u16::try_from(k).map_err(|_| DecideError::AfterHorizon)
    }

    /// Alphabet index stored for `state` in `slice`; [`DecideError::IndexOutOfRange`] if
    /// `slice ≥ slice_count()` or `state ≥ state_count()`.
    #[inline]
    pub fn entry_at(&self, slice: u16, state: usize) -> Result<u8, DecideError> {
        if slice >= self.table.slices || state >= self.states {
            return Err(DecideError::IndexOutOfRange);
        }
        self.table.entry(slice, state).ok_or(DecideError::IndexOutOfRange)
    }

    /// Command stored for `state` in `slice`.
    #[inline]
    fn command_for(&self, slice: u16, state: usize) -> Result<Command, DecideError> {
        let index = self.entry_at(slice, state)?;
        self.table.alphabet.get(usize::from(index)).copied().ok_or(DecideError::IndexOutOfRange)
    }

    /// Command stored for state `(ix, iy, iz, observation)` of `slice`;
    /// [`DecideError::IndexOutOfRange`] if any index is out of range.
    pub fn command_at(&self, slice: u16, ix: u16, iy: u16, iz: u16, observation: u8) -> Result<Command, DecideError> {
        let grid = &self.table.grid;
        if ix >= grid.nx || iy >= grid.ny || iz >= grid.nz || observation >= OBSERVATIONS {
            return Err(DecideError::IndexOutOfRange);
        }
        self.command_for(slice, grid.state_index(ix, iy, iz, observation))
    }

    /// Quantises an observation exactly as [`Policy::quantise`] (same code).
    #[inline]
    pub fn quantise(&self, obs: &Observation) -> Result<Quantised, DecideError> {
        self.frame.quantise(obs)
    }

    /// The command for an observation at a time (UTC, seconds since 1970-01-01): the time's slice
    /// ([`SlicedPolicy::slice_at`]: `BeforeEpoch`, `AfterHorizon`), then [`SlicedPolicy::quantise`]
    /// (its errors), then the lookup, which cannot fail on a checked table.
    #[inline]
    pub fn decide_at(&self, time_unix_s: i64, obs: &Observation) -> Result<Command, DecideError> {
        let slice = self.slice_at(time_unix_s)?;
        let q = self.quantise(obs)?;
        self.command_for(slice, q.state)
    }
}

/// A validated table of either kind, chosen by the image's version: a static (version 2)
/// [`Policy`] or a time-sliced (version 3) [`SlicedPolicy`]. `#[non_exhaustive]`: a later format
/// version may add a kind.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum AnyPolicy<'a> {
    /// Format version 2: one policy for all times.
    Static(Policy<'a>),
    /// Format version 3: one policy per time bin.
    Sliced(SlicedPolicy<'a>),
}

impl<'a> AnyPolicy<'a> {
    /// Reads the magic and version, then loads the image with [`Policy::from_bytes`] (version 2) or
    /// [`SlicedPolicy::from_bytes`] (version 3); any other version is [`TableError::BadVersion`].
    pub fn from_bytes(bytes: &'a [u8]) -> Result<AnyPolicy<'a>, TableError> {
        match read_version(bytes)? {
            FORMAT_VERSION => Policy::from_bytes(bytes).map(AnyPolicy::Static),
            SLICED_FORMAT_VERSION => SlicedPolicy::from_bytes(bytes).map(AnyPolicy::Sliced),
            other => Err(TableError::BadVersion(other)),
        }
    }

    /// The command at a time: [`Policy::decide_at`] (time ignored) or [`SlicedPolicy::decide_at`].
    #[inline]
    pub fn decide_at(&self, time_unix_s: i64, obs: &Observation) -> Result<Command, DecideError> {
        match self {
            AnyPolicy::Static(p) => p.decide_at(time_unix_s, obs),
            AnyPolicy::Sliced(p) => p.decide_at(time_unix_s, obs),
        }
    }

    /// The CRC-32 stored in the image.
    pub fn crc32(&self) -> u32 {
        match self {
            AnyPolicy::Static(p) => p.crc32(),
            AnyPolicy::Sliced(p) => p.crc32(),
        }
    }

    /// The table's grid (the same fields in both versions).
    pub fn grid(&self) -> &Grid {
        match self {
            AnyPolicy::Static(p) => &p.table().grid,
            AnyPolicy::Sliced(p) => &p.table().grid,
        }
    }

    /// The goal cell `(ix, iy)`.
    pub fn goal(&self) -> (u16, u16) {
        match self {
            AnyPolicy::Static(p) => p.table().goal,
            AnyPolicy::Sliced(p) => p.table().goal,
        }
    }

    /// Number of states (of each slice, for a time-sliced table): `nx·ny·nz·9`.
    pub fn state_count(&self) -> usize {
        match self {
            AnyPolicy::Static(p) => p.state_count(),
            AnyPolicy::Sliced(p) => p.state_count(),
        }
    }

    /// Quantises an observation ([`Policy::quantise`], the same code for both versions).
    #[inline]
    pub fn quantise(&self, obs: &Observation) -> Result<Quantised, DecideError> {
        match self {
            AnyPolicy::Static(p) => p.quantise(obs),
            AnyPolicy::Sliced(p) => p.quantise(obs),
        }
    }

    /// The time-sliced policy, or `None` for a static table (which has no time axis): for flight
    /// software that logs the slice a time falls in ([`SlicedPolicy::slice_at`]) or the horizon.
    pub fn sliced(&self) -> Option<&SlicedPolicy<'a>> {
        match self {
            AnyPolicy::Static(_) => None,
            AnyPolicy::Sliced(p) => Some(p),
        }
    }
}
