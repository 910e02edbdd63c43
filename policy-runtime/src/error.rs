//! The error types: [`TableError`] when a table image is loaded, encoded or packed (with [`Rule`]
//! naming which semantic rule of a well-formed table was broken), and [`DecideError`] when one
//! observation cannot be turned into a command.
//!
//! Both are flat, `Copy` and `#[non_exhaustive]` (new checks may add variants without breaking
//! firmware that matches with a `_` arm), and both have a hand-written [`Display`] over
//! `core::fmt`, so the flight software can log them without `std`. Both implement
//! [`core::error::Error`], so a host program can keep them as the typed `source()` of its own errors
//! instead of turning them into strings.

use core::fmt::{self, Display, Formatter};

/// Why a table image (or a table about to be encoded) was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TableError {
    /// The first four bytes are not [`MAGIC`](crate::MAGIC): this is not a policy table.
    BadMagic,
    /// The format version is not [`FORMAT_VERSION`](crate::FORMAT_VERSION); carries the version found.
    BadVersion(u16),
    /// The CRC-32 stored after the data does not match the data.
    BadCrc,
    /// The image ends before the table (or its CRC) is complete.
    Truncated,
    /// The bytes do not decode as a table (bad varint, enum discriminant, too long a sequence, ...).
    Decode,
    /// Encoding failed for another reason than a short buffer (should not happen on a checked table).
    Encode,
    /// The output buffer given to [`Table::encode`](crate::Table::encode) is too small.
    BufferTooSmall,
    /// Bytes follow the CRC: the image was extended or concatenated.
    TrailingBytes,
    /// The image (or the table's encoding) is longer than [`MAX_IMAGE_BYTES`](crate::MAX_IMAGE_BYTES).
    TooLarge,
    /// Grid shape is unusable: a zero size, a sector count other than 8, or a state count that
    /// overflows `usize`. (Physical ranges of the geometry are [`Rule`]s.)
    BadGeometry,
    /// The goal cell lies outside the grid.
    BadGoal,
    /// `min_wind_mps` is negative, not finite, or its square overflows `f32`.
    BadMinWind,
    /// The alphabet is empty or longer than [`MAX_ALPHABET`](crate::MAX_ALPHABET).
    BadAlphabet,
    /// A command's action is neither an MDP action index (< 45) nor [`NO_ACTION`](crate::NO_ACTION).
    BadAction,
    /// A command's throttles are not finite, outside [0, 1], more than two non-zero, or opposite.
    BadThrottle,
    /// `bits_per_entry` is not the canonical width [`bits_for`](crate::bits_for)`(alphabet.len())`,
    /// or is outside 1..=8.
    BadBits,
    /// The packed entries (or a packing buffer) do not have the length the state count implies.
    SizeMismatch,
    /// The unused high bits of the last entry byte are not zero.
    NonZeroPadding,
    /// An entry is not a valid alphabet index (or a value to pack does not fit in `bits`).
    EntryOutOfRange,
    /// The table decodes, its CRC matches and every size is consistent, but it breaks a semantic
    /// rule of `table-format.md` ("Valid tables"): one variant for all of them, so that new rules
    /// extend [`Rule`] instead of this enum.
    Invalid(Rule),
}

/// A semantic rule of a valid table (`table-format.md`, "Valid tables"). A CRC only proves that
/// the bytes are the ones the sender computed it over; these rules catch a table that is intact but
/// wrong (a buggy or foreign encoder, an edited image with a recomputed CRC).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Rule {
    /// The image is longer than the canonical encoding of the table it decodes to (an overlong
    /// varint): every table has exactly one image.
    NonCanonical,
    /// The grid centre is not finite, or |lat| > [`MAX_CENTER_LAT_DEG`](crate::MAX_CENTER_LAT_DEG)
    /// or |lon| > [`MAX_CENTER_LON_DEG`](crate::MAX_CENTER_LON_DEG).
    Centre,
    /// `cell_m` is not within [`MIN_CELL_M`](crate::MIN_CELL_M)..=[`MAX_CELL_M`](crate::MAX_CELL_M).
    CellSize,
    /// `layer_spacing_m` is not within
    /// [`MIN_LAYER_SPACING_M`](crate::MIN_LAYER_SPACING_M)..=[`MAX_LAYER_SPACING_M`](crate::MAX_LAYER_SPACING_M).
    LayerSpacing,
    /// The accepted altitude band `[lowest − Δz/2, highest + Δz/2]` is not within
    /// [`MIN_ALT_M`](crate::MIN_ALT_M)..=[`MAX_ALT_M`](crate::MAX_ALT_M).
    AltitudeBand,
    /// The grid's north or south edge lies beyond a pole (|latitude| > 90°).
    PoleCrossing,
    /// The grid is wider than 360° of longitude at its centre latitude (it would overlap itself).
    LongitudeWrap,
    /// A command is not exactly (bit for bit) the canonical command of its action index
    /// ([`Command::from_action`](crate::Command::from_action), or
    /// [`Command::STATION_KEEPING`](crate::Command::STATION_KEEPING) for `NO_ACTION`).
    CommandMismatch,
    /// Alphabet entry 0 is not station keeping.
    StationKeepingFirst,
    /// Two alphabet commands have the same action index.
    DuplicateCommand,
    /// An entry of the goal cell (some layer or observation) is not alphabet index 0, station keeping.
    /// In a time-sliced table: in some slice.
    GoalNotStationKeeping,
    /// Time-sliced table: no slice, a bin of 0 s, or a horizon `epoch + slices·bin_s` beyond `i64`.
    Horizon,
    /// Time-sliced table: `block_states` is 0.
    BlockSize,
    /// Time-sliced table: a block's base does not start where the previous block's base ends (the
    /// first at 0), or the final block record's offset is not where the last base ends and the data
    /// ends (bases are stored in block order, without gaps).
    BlockOffset,
    /// Time-sliced table: the first block's first timeline entry is not 0, or a block's first entry
    /// is beyond the next block's or beyond the entry count (entry indices must not decrease and
    /// end at the final record's count).
    BlockEntries,
    /// Time-sliced table: a block's palette is empty, longer than the alphabet, not strictly
    /// ascending, names a command outside the alphabet, or has an entry no state of the block uses.
    Palette,
    /// Time-sliced table: a block's timeline keys are not strictly increasing.
    EntryOrder,
    /// Time-sliced table: a timeline key's position (`key / slices`) is not a state of its block.
    EntryPosition,
    /// Time-sliced table: a timeline key's slice (`key mod slices`) is 0 (slice 0 is the base).
    EntrySlice,
    /// Time-sliced table: a timeline entry's value is the state's action just before it (its
    /// previous entry's, or the base's): only changes are stored, so one table has one image.
    UnchangedEntry,
}

impl Display for Rule {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonCanonical => "image is not the canonical encoding (overlong varint)",
            Self::Centre => "grid centre latitude or longitude out of range",
            Self::CellSize => "cell size outside 1 m to 1000 km",
            Self::LayerSpacing => "layer spacing outside 1 m to 101 km",
            Self::AltitudeBand => "altitude band outside -1000 m to 100 000 m",
            Self::PoleCrossing => "grid extends beyond a pole",
            Self::LongitudeWrap => "grid wider than 360 degrees of longitude",
            Self::CommandMismatch => "command differs from the canonical command of its action",
            Self::StationKeepingFirst => "alphabet entry 0 is not station keeping",
            Self::DuplicateCommand => "two alphabet commands have the same action",
            Self::GoalNotStationKeeping => "a goal-cell entry is not station keeping",
            Self::Horizon => "no slices, a zero bin length, or a horizon beyond the time range",
            Self::BlockSize => "zero states per block",
            Self::BlockOffset => "a block's base does not start where the previous one ends, or data follows the last",
            Self::BlockEntries => "block timeline entries do not start at 0 or decrease",
            Self::Palette => "a block palette is empty, unsorted, outside the alphabet or has an unused entry",
            Self::EntryOrder => "a block's timeline keys are not strictly increasing",
            Self::EntryPosition => "a timeline key names a position outside its block",
            Self::EntrySlice => "a timeline key names slice 0",
            Self::UnchangedEntry => "a timeline entry repeats the action just before it",
        })
    }
}

impl Display for TableError {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadMagic => f.write_str("not a policy table (bad magic)"),
            Self::BadVersion(v) => {
                write!(
                    f,
                    "table format version {v}, not the one this loader reads (version {} static, {} time-sliced)",
                    crate::FORMAT_VERSION,
                    crate::SLICED_FORMAT_VERSION
                )
            }
            Self::BadCrc => f.write_str("table CRC-32 mismatch"),
            Self::Truncated => f.write_str("table image is truncated"),
            Self::Decode => f.write_str("table image does not decode"),
            Self::Encode => f.write_str("table could not be encoded"),
            Self::BufferTooSmall => f.write_str("output buffer too small for the table"),
            Self::TrailingBytes => f.write_str("bytes follow the table's CRC"),
            Self::TooLarge => f.write_str("the image is larger than the format's 64 MiB maximum"),
            Self::BadGeometry => f.write_str("invalid grid geometry"),
            Self::BadGoal => f.write_str("goal cell outside the grid"),
            Self::BadMinWind => f.write_str("invalid minimum wind speed"),
            Self::BadAlphabet => f.write_str("command alphabet empty or too long"),
            Self::BadAction => f.write_str("command with an invalid action index"),
            Self::BadThrottle => f.write_str("command with invalid throttles"),
            Self::BadBits => f.write_str("bits per entry is not the canonical width"),
            Self::SizeMismatch => f.write_str("packed entries have the wrong length"),
            Self::NonZeroPadding => f.write_str("padding bits of the last entry byte are not zero"),
            Self::EntryOutOfRange => f.write_str("entry outside the command alphabet"),
            Self::Invalid(rule) => write!(f, "invalid table: {rule}"),
        }
    }
}

impl core::error::Error for TableError {}

/// Why one observation could not be turned into a command. The flight software chooses its own
/// fallback for each (hold the last command, station-keep, ...): the runtime never guesses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecideError {
    /// A position, altitude or wind component is NaN or infinite.
    NotFinite,
    /// The position lies outside the grid's `nx × ny` cells.
    OutsideGrid,
    /// The altitude lies outside the layer band `[lowest − Δz/2, highest + Δz/2)`.
    OutsideBand,
    /// A cell, layer, observation or state index passed in directly is out of range.
    IndexOutOfRange,
    /// Time-sliced table: the time is before the table's epoch (the start of slice 0).
    BeforeEpoch,
    /// Time-sliced table: the time is at or after the end of the last slice, `epoch + slices·bin_s`.
    AfterHorizon,
}

impl Display for DecideError {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NotFinite => "observation is not finite",
            Self::OutsideGrid => "position outside the grid",
            Self::OutsideBand => "altitude outside the layer band",
            Self::IndexOutOfRange => "state index out of range",
            Self::BeforeEpoch => "time before the table's first slice",
            Self::AfterHorizon => "time after the table's last slice",
        })
    }
}

impl core::error::Error for DecideError {}
