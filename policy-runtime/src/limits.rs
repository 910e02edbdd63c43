//! Every fixed number of the wire format and of the runtime, in one place.
//!
//! The flight side has no allocator, so every size is a compile-time constant: a table that
//! would need more (a longer alphabet, another sector count) is rejected by
//! [`Table::check`](crate::Table::check) instead of being truncated or overflowing a buffer.
//! The `const` assertions at the bottom make an inconsistent edit of these numbers a compile
//! error rather than a run-time surprise.

/// First four bytes of every table image. Postcard is not self-describing, so the magic lets the
/// loader say "this is not a policy table" before it tries to read anything else.
pub const MAGIC: [u8; 4] = *b"AERO";

/// Wire-format version, stored right after [`MAGIC`]. Bump it on any change of field order,
/// field type or meaning; a runtime rejects every version but its own.
pub const FORMAT_VERSION: u16 = 2;

/// Format version of a time-sliced table ([`SlicedTable`](crate::SlicedTable)): one policy per time
/// bin, compressed. [`Policy`](crate::Policy) reads only [`FORMAT_VERSION`],
/// [`SlicedPolicy`](crate::SlicedPolicy) only this one, [`AnyPolicy`](crate::AnyPolicy) either.
pub const SLICED_FORMAT_VERSION: u16 = 3;

/// Bytes of one block record of a time-sliced table: the offset of the block's base in `data` and
/// the index of its first timeline entry, both `u32` little-endian.
pub const BLOCK_RECORD_BYTES: usize = 8;

/// Number of wind / movement direction sectors (45° each, clockwise from north, docs/architecture.md §2).
pub const SECTORS: u8 = 8;

/// Number of classes of the measured wind, the observation part of a state: the eight direction
/// sectors `0..8` and [`CALM`]. A table holds `OBSERVATIONS` entries per cell and layer.
pub const OBSERVATIONS: u8 = SECTORS + 1;

/// The observation of a measured wind slower than the table's `min_wind_mps` (or exactly zero): its
/// direction is mostly estimator error, so the policy answers it with a command of its own.
pub const CALM: u8 = SECTORS;

/// Number of MDP actions: 9 horizontal choices (none + 8 sectors) × 5 vertical rates.
pub const MDP_ACTIONS: u8 = 45;

/// Largest command alphabet a table may carry: the 45 MDP actions plus the station-keeping
/// command stored at the goal.
pub const MAX_ALPHABET: usize = 46;

/// [`Command::action`](crate::Command::action) of the station-keeping command at the goal (no
/// MDP action applies there: the goal is absorbing).
pub const NO_ACTION: u8 = 255;

/// Largest `bits_per_entry`: an entry is an alphabet index stored in at most one byte's worth of
/// bits.
pub const MAX_BITS_PER_ENTRY: u8 = 8;

/// Mean Earth radius (IUGG R1) used by the equirectangular projection, in metres.
pub const EARTH_RADIUS_M: f64 = 6_371_008.8;

/// Largest accepted |latitude| of the grid centre, in degrees. Near the poles cos(lat) → 0 and the
/// equirectangular projection degenerates.
pub const MAX_CENTER_LAT_DEG: f64 = 89.0;

/// Largest accepted |longitude| of the grid centre, in degrees.
pub const MAX_CENTER_LON_DEG: f64 = 180.0;

/// Smallest accepted cell side, metres. A GNSS fix is good to a few metres, so a smaller cell
/// could not be told from its neighbours; it also keeps `nx·cell/2` far from `f32` underflow.
pub const MIN_CELL_M: f32 = 1.0;

/// Largest accepted cell side, metres (1000 km). A cell is one hop of the aerostat (hours of
/// drift); anything larger is not a plan but a unit error, and it keeps the grid extent finite.
pub const MAX_CELL_M: f32 = 1_000_000.0;

/// Lowest altitude the accepted band may reach, metres above sea level. The lowest land is the Dead
/// Sea shore at about −430 m; 1000 m leaves room for a barometric altitude's error.
pub const MIN_ALT_M: f32 = -1_000.0;

/// Highest altitude the accepted band may reach, metres above sea level (the Kármán line):
/// aerostats float below 50 km, so a higher layer is a corrupt or mis-scaled table.
pub const MAX_ALT_M: f32 = 100_000.0;

/// Smallest accepted layer spacing, metres: below the altimeter's resolution, layers could not be
/// told apart.
pub const MIN_LAYER_SPACING_M: f32 = 1.0;

/// Largest accepted layer spacing, metres: the whole altitude range [`MIN_ALT_M`]..[`MAX_ALT_M`]
/// (101 km), since even a single layer's band (± Δz/2) must fit in it.
pub const MAX_LAYER_SPACING_M: f32 = MAX_ALT_M - MIN_ALT_M;

/// Largest table image, bytes: 64 MiB. A flight computer's slot is far smaller (the default 3D table
/// is 30 kB, a 101 × 101 × 21 grid 1.3 MB), and the bound lets every reader of a table file stop after
/// a fixed number of bytes (`MAX_IMAGE_BYTES + 1` tells "too large" from "exactly the maximum").
pub const MAX_IMAGE_BYTES: usize = 64 << 20;

// An entry is a `u8` alphabet index, so the alphabet must be indexable by one.
const _: () = assert!(MAX_ALPHABET <= 256);
// The packed entry width for the largest alphabet must fit the format's limit.
const _: () = assert!(crate::pack::bits_for(MAX_ALPHABET) <= MAX_BITS_PER_ENTRY);
// NO_ACTION must not collide with a real MDP action index.
const _: () = assert!((MDP_ACTIONS as usize) < (NO_ACTION as usize));
const _: () = assert!(MAX_ALPHABET == MDP_ACTIONS as usize + 1);
// The duplicate-command rule keeps one bit per action (45 MDP actions and NO_ACTION) in a u64.
const _: () = assert!(MAX_ALPHABET <= 64);
