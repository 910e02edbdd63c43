//! Flight-side runtime for compiled aerostat policies: the table wire format, its validation, and
//! the per-observation decision.
//!
//! The host planner (`planner-host`) solves an MDP whose state is the grid cell, the altitude
//! layer and the observation of the wind measured on board (its sector, or calm below the table's
//! threshold; [`OBSERVATIONS`]), and compiles the optimal action of every
//! state into a compact table. This crate is what flies: it defines the table format **once**
//! (the host encodes with these same types, so the two sides cannot drift), decodes and validates
//! an image, and maps an observation to the thruster and ballonet [`Command`].
//!
//! # Why it looks like this
//! - `#![no_std]`, no allocator: a flight computer (Cortex-M4F) has neither a heap we want to
//!   trust nor an OS. All sizes are constants in [`limits`](crate#constants).
//! - Zero copy: [`Policy`] borrows the image (typically `include_bytes!` in flash); the packed
//!   entries are read in place.
//! - Validate once, then never panic: [`Policy::from_bytes`] checks magic, version, CRC-32 and
//!   every size and index ([`Table::check`]); after that [`Policy::decide`] only forms indices the
//!   check proved in bounds, and still uses `get` instead of `[]`. No public function panics.
//! - `f32` physics (the M4F has a single-precision FPU); lat/lon are `f64` until the grid centre is
//!   subtracted.
//! - Cheap decisions: no `atan2` ([`sector_of`] classifies by signs and comparisons), no `cos` or
//!   `sqrt` per call (cached in [`Policy`]). See the crate README for the measured cost.
//!
//! # Use
//! ```
//! use policy_runtime::{Observation, Policy, Position, DecideError};
//!
//! fn command(image: &[u8]) -> Result<(), policy_runtime::TableError> {
//!     let policy = Policy::from_bytes(image)?;
//!     let obs = Observation {
//!         position: Position::LatLon { lat_deg: 35.6, lon_deg: -96.3 },
//!         alt_m: 19_400.0,
//!         wind_east_mps: -3.0,
//!         wind_north_mps: 1.0,
//!     };
//!     match policy.decide(&obs) {
//!         Ok(cmd) => { let _ = (cmd.throttle, cmd.ballonet); }
//!         Err(DecideError::OutsideGrid | DecideError::OutsideBand) => { /* off the plan */ }
//!         Err(_) => { /* a sensor fault */ }
//!     }
//!     Ok(())
//! }
//! ```
//!
//! A **time-sliced** table (format version 3, [`SlicedTable`]) holds one policy per time bin,
//! compressed by blocks of states (per block a palette-coded slice 0 and a bit-packed timeline of its
//! states' changes); load it with
//! [`SlicedPolicy::from_bytes`] and decide with [`SlicedPolicy::decide_at`]`(time_unix_s, obs)`,
//! which is [`DecideError::BeforeEpoch`] / [`DecideError::AfterHorizon`] outside its bins. Flight
//! software that must fly either kind uses [`AnyPolicy`]; a static table's
//! [`Policy::decide_at`] ignores the time.
//!
//! The byte layout is specified in `table-format.md` beside this crate; the signed envelope that can
//! wrap a table (key id, sequence number, Ed25519 signature) in `signed-envelope.md`, parsed by
//! [`envelope`].
//!
//! # Constants
//! [`MAGIC`], [`FORMAT_VERSION`], [`SECTORS`], [`OBSERVATIONS`], [`CALM`], [`MDP_ACTIONS`], [`MAX_ALPHABET`], [`NO_ACTION`],
//! [`MAX_BITS_PER_ENTRY`], [`EARTH_RADIUS_M`], [`MAX_CENTER_LAT_DEG`], [`MAX_CENTER_LON_DEG`],
//! [`MIN_CELL_M`], [`MAX_CELL_M`], [`MIN_LAYER_SPACING_M`], [`MAX_LAYER_SPACING_M`], [`MIN_ALT_M`],
//! [`MAX_ALT_M`].

#![cfg_attr(not(test), no_std)]
#![deny(missing_docs, unsafe_code)]
// Outside tests, make any indexing, unwrap or explicit panic in the library a lint error under
// `clippy -D warnings`: the "never panics" promise is checked by the linter, not only by review.
#![cfg_attr(
    not(test),
    warn(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::arithmetic_side_effects
    )
)]

mod command;
pub mod envelope;
mod error;
mod grid;
mod header;
mod limits;
mod pack;
mod policy;
mod sector;
mod sliced;
mod sliced_policy;
mod table;
mod wire;

pub use command::{Ballonet, Command, DIAGONAL_THROTTLE, VERTICAL_RATES};
pub use error::{DecideError, Rule, TableError};
pub use grid::Grid;
pub use limits::{
    BLOCK_RECORD_BYTES, CALM, EARTH_RADIUS_M, FORMAT_VERSION, MAGIC, MAX_ALPHABET, MAX_ALT_M, MAX_BITS_PER_ENTRY,
    MAX_CELL_M, MAX_CENTER_LAT_DEG, MAX_CENTER_LON_DEG, MAX_IMAGE_BYTES, MAX_LAYER_SPACING_M, MDP_ACTIONS, MIN_ALT_M,
    MIN_CELL_M, MIN_LAYER_SPACING_M, NO_ACTION, OBSERVATIONS, SECTORS, SLICED_FORMAT_VERSION,
};
pub use pack::{
    bits_for, pack_bits, pack_entries, packed_bits_len, packed_len, unpack_bits, unpack_entry, MAX_PACKED_BITS,
};
pub use policy::{Observation, Policy, Position, Quantised};
pub use sector::{sector_key, sector_of, sector_of_key};
pub use sliced::{block_bits, full_block_len, SlicedTable};
pub use sliced_policy::{AnyPolicy, SlicedPolicy};
pub use table::{check_min_wind, crc32, Table, CRC_LEN};

/// Re-export of the `heapless` version used by [`Table::alphabet`], so the host builds the
/// alphabet with the exact same type.
pub use heapless;
