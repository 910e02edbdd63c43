//! Decoding a table image into a [`Policy`], and the per-observation decision.
//!
//! [`Policy::from_bytes`] is the only way to make a `Policy`, and it runs [`Table::check`], so
//! every `Policy` holds a table whose indices are proven in bounds. The lookups below still use
//! `get` rather than indexing: the proof lives in `check()`, and a second, local guard costs a
//! compare and keeps the "never panics" promise independent of it.

use crate::error::{DecideError, Rule, TableError};
use crate::grid::Quantiser;
use crate::limits::{CALM, FORMAT_VERSION, MAGIC, MAX_IMAGE_BYTES, OBSERVATIONS};
use crate::pack::unpack_entry;
use crate::sector::sector_of_finite;
use crate::table::{Table, CRC32, CRC_LEN};
use crate::{Command, Grid};

/// Where the vehicle is: in the grid's local frame, or as a GNSS fix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Position {
    /// Local frame about the grid centre, metres east and north (docs/architecture.md §2).
    Local {
        /// Metres east of the grid centre.
        east_m: f32,
        /// Metres north of the grid centre.
        north_m: f32,
    },
    /// GNSS fix, projected with [`Grid::project`](crate::Grid::project).
    LatLon {
        /// Latitude, degrees north.
        lat_deg: f64,
        /// Longitude, degrees east.
        lon_deg: f64,
    },
}

/// One observation: position, altitude and the wind measured on board.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Horizontal position.
    pub position: Position,
    /// Altitude, metres above sea level.
    pub alt_m: f32,
    /// Measured wind toward east, m/s (the way the air moves, docs/architecture.md §2).
    pub wind_east_mps: f32,
    /// Measured wind toward north, m/s.
    pub wind_north_mps: f32,
}

/// An observation quantised to a state of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantised {
    /// Cell index, west → east.
    pub ix: u16,
    /// Cell index, south → north.
    pub iy: u16,
    /// Layer index, bottom → top.
    pub iz: u16,
    /// The observation: the sector of the measured wind (the direction it blows toward, `0..8`), or
    /// [`CALM`] (8) when it is slower than the table's `min_wind_mps` or exactly zero.
    pub observation: u8,
    /// State index `((iz·ny + iy)·nx + ix)·9 + observation`.
    pub state: usize,
}

/// A validated table, borrowing the caller's bytes (no copy of the entries).
///
/// Besides the table it caches what every decision would otherwise recompute: the projection's
/// metres per degree (so a lat/lon decision calls no `cos`) and the squared calm-wind threshold
/// (so the calm test needs no `sqrt`).
#[derive(Clone, Debug)]
pub struct Policy<'a> {
    table: Table<'a>,
    crc32: u32,
    states: usize,
    frame: Frame,
}

/// What a decision needs besides the entries, cached at load for every format version: the grid,
/// the projection's metres per degree (so a lat/lon decision calls no `cos`), the squared calm-wind
/// threshold (so the calm test needs no `sqrt`) and the quantiser's constants. One copy of the
/// quantisation, used by [`Policy`] and [`SlicedPolicy`](crate::SlicedPolicy).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Frame {
    grid: Grid,
    east_m_per_deg: f32,
    north_m_per_deg: f32,
    min_wind_sq_mps2: f32,
    quantiser: Quantiser,
}

impl<'a> Policy<'a> {
    /// Decodes and validates a table image.
    ///
    /// Steps, each with its error: the first four bytes must be [`MAGIC`]
    /// ([`TableError::BadMagic`]; [`TableError::Truncated`] if fewer than four bytes match it so
    /// far); the version varint must be [`FORMAT_VERSION`] ([`TableError::BadVersion`]) — both
    /// read before the rest, since a different version may lay out the rest differently; then
    /// postcard decodes the table, reading the CRC-32 (CRC-32/ISO-HDLC, 4 bytes little-endian)
    /// that follows it ([`TableError::Truncated`], [`TableError::Decode`],
    /// [`TableError::BadCrc`]); nothing may follow the CRC ([`TableError::TrailingBytes`]); the
    /// image is the canonical encoding of the decoded table, i.e. exactly
    /// [`Table::encoded_len`] bytes ([`Rule::NonCanonical`]: postcard accepts overlong varints
    /// such as `95 00` for 21, which would give one table several images); and finally
    /// [`Table::check`].
    ///
    /// Postcard checks the CRC after decoding, so damage can surface as `Decode` or `Truncated`
    /// rather than `BadCrc`: all are rejections.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Policy<'a>, TableError> {
        let (table, crc32) = decode_image::<Table<'a>>(bytes)?;
        let states = table.grid.state_count();
        let frame = Frame::new(&table.grid, table.min_wind_mps);
        Ok(Policy { frame, table, crc32, states })
    }

    /// The validated table.
    pub fn table(&self) -> &Table<'a> {
        &self.table
    }

    /// The CRC-32 stored in the image (its last four bytes, little-endian): a short identifier of
    /// the exact image for logs and telemetry.
    pub fn crc32(&self) -> u32 {
        self.crc32
    }

    /// Number of states (`nx·ny·nz·9`).
    pub fn state_count(&self) -> usize {
        self.states
    }

    /// Whether cell `(ix, iy)` is the goal cell (at any layer the goal is reached).
    pub fn is_goal(&self, ix: u16, iy: u16) -> bool {
        (ix, iy) == self.table.goal
    }

    /// The command stored at the goal cell, the same at every layer and for every observation:
    /// alphabet entry 0, which validation proved is [`Command::STATION_KEEPING`]
    /// ([`Rule::StationKeepingFirst`], [`Rule::GoalNotStationKeeping`]). Read from the table, so a
    /// tool that describes a table (e.g. the host's `inspect`) reports what the flight computer
    /// will do rather than what the format promises.
    pub fn goal_command(&self) -> Command {
        // The alphabet of a checked table is never empty; the fallback is the same command.
        self.table.alphabet.first().copied().unwrap_or(Command::STATION_KEEPING)
    }

    /// Alphabet index stored for `state`; [`DecideError::IndexOutOfRange`] if
    /// `state ≥ state_count()`.
    #[inline]
    pub fn entry(&self, state: usize) -> Result<u8, DecideError> {
        if state >= self.states {
            return Err(DecideError::IndexOutOfRange);
        }
        unpack_entry(self.table.entries, self.table.bits_per_entry, state).ok_or(DecideError::IndexOutOfRange)
    }

    /// Command stored for `state`.
    #[inline]
    fn command_for_state(&self, state: usize) -> Result<Command, DecideError> {
        let index = self.entry(state)?;
        self.table.alphabet.get(usize::from(index)).copied().ok_or(DecideError::IndexOutOfRange)
    }

    /// Command stored for state `(ix, iy, iz, observation)` (a sector `0..8` or [`CALM`]);
    /// [`DecideError::IndexOutOfRange`] if any index is out of range.
    pub fn command_at(&self, ix: u16, iy: u16, iz: u16, observation: u8) -> Result<Command, DecideError> {
        let grid = &self.table.grid;
        if ix >= grid.nx || iy >= grid.ny || iz >= grid.nz || observation >= OBSERVATIONS {
            return Err(DecideError::IndexOutOfRange);
        }
        self.command_for_state(grid.state_index(ix, iy, iz, observation))
    }

    /// Quantises an observation to a state. Outcomes, tested in this order:
    ///
    /// 1. [`DecideError::NotFinite`]: any position, altitude or wind component is NaN or ±inf.
    /// 2. [`DecideError::OutsideGrid`]: the position is outside the `nx × ny` cells (a finite
    ///    lat/lon so far away that its projection overflows `f32` is outside too).
    /// 3. [`DecideError::OutsideBand`]: the altitude is outside `[lowest − Δz/2, highest + Δz/2)`.
    /// 4. `Ok`: the cell, the nearest layer, the observation and the state index. The observation is
    ///    [`CALM`] when `wind_east² + wind_north² < min_wind_mps²` or the wind is exactly zero (its
    ///    direction is not usable; the table holds a command for that state too), else the sector of
    ///    the wind.
    #[inline(always)]
    pub fn quantise(&self, obs: &Observation) -> Result<Quantised, DecideError> {
        self.frame.quantise(obs)
    }

    /// The command for an observation: [`Policy::quantise`], then the table lookup. Errors are
    /// those of `quantise` (the lookup itself cannot fail on a checked table).
    ///
    /// At the goal cell the stored entry is returned like any other: the host stores the
    /// station-keeping command ([`Command::STATION_KEEPING`]) there, so no special case is needed.
    /// A calm measured wind is an observation like a sector: its state has its own command.
    #[inline]
    pub fn decide(&self, obs: &Observation) -> Result<Command, DecideError> {
        let q = self.quantise(obs)?;
        self.command_for_state(q.state)
    }

    /// [`Policy::decide`] for a time-aware caller: a static (version 2) table holds one policy for
    /// all times, so `time_unix_s` (UTC, seconds since 1970-01-01) is ignored and never an error.
    /// The same call on a [`SlicedPolicy`](crate::SlicedPolicy) picks the time's slice, so flight
    /// software written against [`AnyPolicy`](crate::AnyPolicy) flies either kind.
    #[inline]
    pub fn decide_at(&self, time_unix_s: i64, obs: &Observation) -> Result<Command, DecideError> {
        let _ = time_unix_s;
        self.decide(obs)
    }
}

/// Maps a postcard decoding error onto the table's error.
/// A table version's image: what [`decode_image`] needs to know of it.
pub(crate) trait Image<'a>: serde::Deserialize<'a> {
    /// The format version this layout is.
    const VERSION: u16;
    /// Bytes of its canonical encoding, CRC included.
    fn canonical_len(&self) -> usize;
    /// Every validity rule of the decoded table.
    fn validate(&self) -> Result<(), TableError>;
}

impl<'a> Image<'a> for Table<'a> {
    const VERSION: u16 = FORMAT_VERSION;
    fn canonical_len(&self) -> usize {
        self.encoded_len()
    }
    fn validate(&self) -> Result<(), TableError> {
        self.check()
    }
}

/// The decoding steps every version's image passes, in order (each version's `from_bytes` documents
/// them): size and magic ([`read_version`]), the version ([`TableError::BadVersion`] unless
/// `T::VERSION`), postcard decoding with the CRC-32, nothing after the CRC, the canonical length
/// ([`Rule::NonCanonical`]), then the table's rules. Returns the table and the stored CRC-32.
pub(crate) fn decode_image<'a, T: Image<'a>>(bytes: &'a [u8]) -> Result<(T, u32), TableError> {
    let version = read_version(bytes)?;
    if version != T::VERSION {
        return Err(TableError::BadVersion(version));
    }
    let (table, rest) = postcard::take_from_bytes_crc32::<T>(bytes, CRC32.digest()).map_err(decode_error)?;
    if !rest.is_empty() {
        return Err(TableError::TrailingBytes);
    }
    if bytes.len() != table.canonical_len() {
        return Err(TableError::Invalid(Rule::NonCanonical));
    }
    table.validate()?;
    // Decoding succeeded with nothing left over, so the image ends with the CRC.
    let crc32 = bytes.split_last_chunk::<CRC_LEN>().map_or(0, |(_, crc)| u32::from_le_bytes(*crc));
    Ok((table, crc32))
}

pub(crate) fn decode_error(e: postcard::Error) -> TableError {
    match e {
        postcard::Error::DeserializeUnexpectedEnd => TableError::Truncated,
        postcard::Error::DeserializeBadCrc => TableError::BadCrc,
        _ => TableError::Decode,
    }
}

/// The image's magic (the first four bytes) and its version varint, read before anything else:
/// [`TableError::BadMagic`] or [`TableError::Truncated`] if fewer than four bytes match the magic so
/// far, [`TableError::TooLarge`] above [`MAX_IMAGE_BYTES`]. Shared by every format version.
pub(crate) fn read_version(bytes: &[u8]) -> Result<u16, TableError> {
    if bytes.len() > MAX_IMAGE_BYTES {
        return Err(TableError::TooLarge);
    }
    let Some((magic, after_magic)) = bytes.split_first_chunk::<4>() else {
        return Err(if MAGIC.starts_with(bytes) { TableError::Truncated } else { TableError::BadMagic });
    };
    if *magic != MAGIC {
        return Err(TableError::BadMagic);
    }
    let (version, _) = postcard::take_from_bytes::<u16>(after_magic).map_err(decode_error)?;
    Ok(version)
}

impl Frame {
    /// The constants of `grid` and the calm threshold `min_wind_mps` (m/s) of a checked table.
    pub(crate) fn new(grid: &Grid, min_wind_mps: f32) -> Frame {
        let (east_m_per_deg, north_m_per_deg) = grid.metres_per_deg();
        Frame {
            grid: *grid,
            east_m_per_deg,
            north_m_per_deg,
            min_wind_sq_mps2: min_wind_mps * min_wind_mps,
            quantiser: Quantiser::new(grid),
        }
    }

    /// [`Policy::quantise`].
    #[inline(always)]
    pub(crate) fn quantise(&self, obs: &Observation) -> Result<Quantised, DecideError> {
        let grid = &self.grid;
        let (wind_e, wind_n) = (obs.wind_east_mps, obs.wind_north_mps);
        if !(obs.alt_m.is_finite() && wind_e.is_finite() && wind_n.is_finite()) {
            return Err(DecideError::NotFinite);
        }
        let (east_m, north_m) = match obs.position {
            Position::Local { east_m, north_m } => (east_m, north_m),
            Position::LatLon { lat_deg, lon_deg } => {
                if !(lat_deg.is_finite() && lon_deg.is_finite()) {
                    return Err(DecideError::NotFinite);
                }
                let (e, n) = grid.project_scaled(lat_deg, lon_deg, self.east_m_per_deg, self.north_m_per_deg);
                if !(e.is_finite() && n.is_finite()) {
                    return Err(DecideError::OutsideGrid);
                }
                (e, n)
            }
        };
        if !(east_m.is_finite() && north_m.is_finite()) {
            return Err(DecideError::NotFinite);
        }
        // Same constants and operations as `Grid::cell_of` / `Grid::layer_of` (see `Quantiser`).
        let (ix, iy) = self.quantiser.cell(east_m, north_m).ok_or(DecideError::OutsideGrid)?;
        let iz = self.quantiser.layer(obs.alt_m).ok_or(DecideError::OutsideBand)?;
        let observation = if wind_e * wind_e + wind_n * wind_n < self.min_wind_sq_mps2 {
            CALM
        } else {
            // The zero vector has no sector: calm as well.
            sector_of_finite(wind_e, wind_n).unwrap_or(CALM)
        };
        Ok(Quantised {
            ix,
            iy,
            iz,
            observation,
            // In range: ix < nx, iy < ny, iz < nz, observation < 9, on a checked grid.
            state: grid.state_index_in_range(ix, iy, iz, observation),
        })
    }
}
