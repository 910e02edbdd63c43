//! Policy → table bytes: the solved policy, encoded through policy-runtime's own types
//! ([`policy_runtime::Table`], [`policy_runtime::pack_entries`], [`Table::encode`]), so the host has no
//! second copy of the wire format (docs/architecture.md §4, `policy-runtime/table-format.md`).
//!
//! [`compile`] does, in order:
//! 1. checks the policy against the geometry: one entry per state, `None` exactly in the goal cell (at
//!    every layer and sector), an MDP action index (< 45) everywhere else;
//! 2. builds the command alphabet: index 0 is [`Command::STATION_KEEPING`] (stored at the goal), then
//!    [`Command::from_action`] of every action the policy uses, in ascending action index; so the
//!    alphabet, and with it the table, depends only on the policy, never on iteration order;
//! 3. packs one alphabet index per state in state order with the canonical width
//!    [`bits_for`]`(alphabet length)`;
//! 4. computes the input [`fingerprint`] (SHA-256, see that module for the exact bytes);
//! 5. encodes with [`Table::encode`] (which runs [`Table::check`]) and appends the CRC-32;
//! 6. decodes the bytes again with [`Policy::from_bytes`], the flight side's loader, and compares every
//!    entry with the policy: a table that would not load, or would fly differently, is never returned.
//!
//! The output is a pure function of the plan: the same plan gives byte-identical tables.

pub mod canonical;
pub mod fingerprint;
pub mod sign;
pub mod sliced;

use crate::grid::Geometry;
use crate::pipeline::Plan;
use canonical::CanonicalError;
use policy_runtime::{
    bits_for, heapless, pack_entries, packed_len, Command, Policy, Table, TableError, FORMAT_VERSION, MAGIC,
    MAX_ALPHABET, MDP_ACTIONS,
};
use std::fmt;

/// The table's `min_wind_mps` is the scenario's `platform.calm_wind_mps` (as `f32`): the one threshold
/// the plan was solved with (a measured wind slower than it is the observation "calm", whose states
/// have commands of their own) and the one the flight code applies. There is no second setting for it.
///
/// Why 0.5 m/s by default: the wind on board is estimated as the GNSS ground velocity minus the
/// air-relative velocity, each good to a few tenths of a m/s; below about 0.5 m/s the direction of the
/// difference is mostly that error, so a sector would be a guess. A team whose estimator is better (or
/// worse) sets its own in the scenario (or with `planner-host compile --min-wind-mps`, an override of
/// it); the plan, and so the fingerprint, changes with it.
pub fn min_wind_mps(plan: &Plan) -> f32 {
    plan.scenario.platform.calm_wind_mps as f32
}

/// A compiled table and the facts about it that the commands print.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompiledTable {
    /// The whole image: postcard encoding of the [`Table`] followed by its CRC-32 (little-endian).
    pub bytes: Vec<u8>,
    /// Number of states (`nx·ny·nz·9`), one entry each.
    pub states: usize,
    /// Bits per packed entry, `bits_for(alphabet_len)`.
    pub bits_per_entry: u8,
    /// Number of commands in the alphabet (station keeping + the distinct actions used).
    pub alphabet_len: usize,
    /// The CRC-32/ISO-HDLC stored in the image's last four bytes.
    pub crc32: u32,
    /// SHA-256 of the inputs (see [`fingerprint`]).
    pub fingerprint: [u8; 32],
}

/// A state of the table, for error messages: `state 1234 (cell (3, 4), layer 0, sector 2)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateAt {
    /// State index `((iz·ny + iy)·nx + ix)·9 + observation`.
    pub state: usize,
    /// Cell, west → east.
    pub ix: u16,
    /// Cell, south → north.
    pub iy: u16,
    /// Layer.
    pub iz: u16,
    /// Observation: the wind sector, or 8 for calm.
    pub observation: u8,
}

impl StateAt {
    fn new(geometry: &Geometry, state: usize) -> StateAt {
        let (cell, observation) = geometry.state_parts(state);
        let (column, iz) = geometry.cell_parts(cell);
        let (ix, iy) = geometry.column_xy(column);
        StateAt { state, ix, iy, iz: iz as u16, observation: observation as u8 }
    }
}

impl fmt::Display for StateAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (s, o) = (self.state, self.observation);
        write!(f, "state {s} (cell ({}, {}), layer {}, observation {o})", self.ix, self.iy, self.iz)
    }
}

/// Why a plan could not be compiled. Every variant is a defect of the plan handed in (or of the
/// planner), not of user input: a plan built by [`Plan::run`] always compiles. A cause from elsewhere
/// (policy-runtime's [`TableError`], the canonical encoding) is kept as the typed `source()`, not
/// copied into the message, so a caller can match on it and a reporter prints it once.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CompileError {
    /// The policy does not have one entry per state of the grid.
    #[error("the policy has {found} entries but the grid has {expected} states")]
    PolicyLength {
        /// States of the grid.
        expected: usize,
        /// Entries of the policy.
        found: usize,
    },
    /// A goal state has an action: the goal is absorbing and must carry station keeping.
    #[error("{at} is in the goal cell but the policy gives it action {action}")]
    ActionAtGoal {
        /// The state.
        at: StateAt,
        /// Its action.
        action: u8,
    },
    /// A state outside the goal has no action.
    #[error("{at} is not in the goal cell but the policy gives it no action")]
    MissingAction {
        /// The state.
        at: StateAt,
    },
    /// An action index is not an MDP action (< 45).
    #[error("{at} has action {action}, which is not an MDP action index (< {MDP_ACTIONS})")]
    BadAction {
        /// The state.
        at: StateAt,
        /// Its action.
        action: u8,
    },
    /// The calm-wind threshold is negative or not finite (the scenario's validation refuses it first).
    #[error("platform.calm_wind_mps: the calm-wind threshold must be a finite number ≥ 0 m/s (got {0})")]
    MinWind(f32),
    /// The scenario has no canonical text for the input fingerprint.
    #[error("the scenario cannot be encoded for the input fingerprint")]
    Fingerprint(#[source] CanonicalError),
    /// policy-runtime rejected the table while packing or encoding it.
    #[error("policy-runtime rejected the table")]
    Table(#[source] TableError),
    /// The encoded bytes do not load with policy-runtime's loader.
    #[error("the encoded table does not load with policy-runtime")]
    Reload(#[source] TableError),
    /// The encoded bytes load, but to a different table than the one encoded.
    #[error("the encoded table does not read back as the policy: the decoded table differs from the one encoded")]
    Differs,
    /// A state's entry of the loaded table cannot be read.
    #[error("the encoded table does not read back as the policy: state {state} cannot be read")]
    Entry {
        /// The state.
        state: usize,
        /// policy-runtime's reason.
        #[source]
        source: policy_runtime::DecideError,
    },
    /// A time-sliced table was asked for with no slice.
    #[error("a time-sliced table needs at least one slice")]
    NoSlices,
    /// More slices than the format's 65 535.
    #[error("{0} slices, more than a time-sliced table holds (65535)")]
    TooManySlices(usize),
    /// The time bins are impossible: a bin of 0 s, or a horizon beyond the `i64` seconds.
    #[error("epoch {epoch_unix_s} s, bins of {bin_s} s: the bin must be ≥ 1 s and the horizon end within i64 seconds")]
    Horizon {
        /// Epoch, UTC seconds.
        epoch_unix_s: i64,
        /// Bin length, s.
        bin_s: u32,
    },
    /// A time-aware plan's epoch or bin is not a whole number of seconds (the table stores the epoch as
    /// i64 and the bin as u32 seconds).
    #[error("epoch {epoch}, bins of {bin_s} s: a time-sliced table needs a whole-second epoch and a whole number of seconds per bin (1 … 4294967295); choose time.epoch and time.bin_h accordingly")]
    TimeAxis {
        /// The epoch, RFC 3339.
        epoch: String,
        /// The bin length, s.
        bin_s: f64,
    },
    /// One slice's policy is inconsistent (the cause says how).
    #[error("slice {slice}")]
    InSlice {
        /// The slice (time bin) number.
        slice: usize,
        /// What is wrong with its policy.
        #[source]
        source: Box<CompileError>,
    },
    /// The table is larger than the slot it is meant for.
    #[error("the table is {bytes} bytes, larger than the {limit}-byte limit (--max-bytes)")]
    TooLarge {
        /// The image's size, bytes.
        bytes: usize,
        /// The limit, bytes.
        limit: usize,
    },
    /// A (slice, state) of the loaded time-sliced table is not the policy's command.
    #[error("the encoded table does not read back as the policy: slice {slice}, state {state} differs")]
    SliceReadback {
        /// The slice.
        slice: usize,
        /// The state.
        state: usize,
    },
    /// A state's entry of the loaded table is not the policy's command.
    #[error(
        "the encoded table does not read back as the policy: state {state} reads back as entry {entry}, not {action:?}"
    )]
    Readback {
        /// The state.
        state: usize,
        /// The alphabet index read.
        entry: u8,
        /// The policy's action (`None`: station keeping at the goal).
        action: Option<u8>,
    },
}

/// The command alphabet of a policy and the alphabet index of each action.
pub(crate) struct Alphabet {
    pub(crate) commands: heapless::Vec<Command, MAX_ALPHABET>,
    /// Alphabet index of each MDP action, if the policy uses it.
    index_of: [Option<u8>; MDP_ACTIONS as usize],
}

impl Alphabet {
    /// Station keeping, then the used actions in ascending index.
    pub(crate) fn new(used: &[bool; MDP_ACTIONS as usize]) -> Result<Alphabet, CompileError> {
        let full = |_| CompileError::Table(TableError::BadAlphabet);
        let mut commands: heapless::Vec<Command, MAX_ALPHABET> = heapless::Vec::new();
        let mut index_of = [None; MDP_ACTIONS as usize];
        commands.push(Command::STATION_KEEPING).map_err(full)?;
        for action in (0..MDP_ACTIONS).filter(|&a| used[usize::from(a)]) {
            let command = Command::from_action(action).ok_or(CompileError::Table(TableError::BadAction))?;
            index_of[usize::from(action)] = Some(commands.len() as u8);
            commands.push(command).map_err(full)?;
        }
        Ok(Alphabet { commands, index_of })
    }

    /// Alphabet index of a policy entry (`None`, the goal, is station keeping at 0).
    pub(crate) fn index(&self, action: Option<u8>) -> u8 {
        action.and_then(|a| self.index_of.get(usize::from(a)).copied().flatten()).unwrap_or(0)
    }
}

/// Checks the policy against the geometry (step 1 of the module doc) and returns which actions it uses.
pub(crate) fn used_actions(
    geometry: &Geometry,
    policy: &[Option<u8>],
) -> Result<[bool; MDP_ACTIONS as usize], CompileError> {
    let expected = geometry.states();
    if policy.len() != expected {
        return Err(CompileError::PolicyLength { expected, found: policy.len() });
    }
    let mut used = [false; MDP_ACTIONS as usize];
    for (state, entry) in policy.iter().enumerate() {
        let (column, _) = geometry.cell_parts(geometry.state_parts(state).0);
        let at = || StateAt::new(geometry, state);
        match (geometry.is_goal(column), *entry) {
            (true, None) => {}
            (true, Some(action)) => return Err(CompileError::ActionAtGoal { at: at(), action }),
            (false, None) => return Err(CompileError::MissingAction { at: at() }),
            (false, Some(action)) if action >= MDP_ACTIONS => return Err(CompileError::BadAction { at: at(), action }),
            (false, Some(action)) => used[usize::from(action)] = true,
        }
    }
    Ok(used)
}

/// What a table's header takes from the plan besides its geometry: the checked calm-wind threshold
/// ([`min_wind_mps`]) and the input [`fingerprint`]. Shared by the static and the time-sliced
/// encoder ([`sliced`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Header {
    /// The table's `min_wind_mps`, m/s.
    pub min_wind_mps: f32,
    /// SHA-256 of the inputs.
    pub fingerprint: [u8; 32],
}

impl Header {
    /// The header of `plan`'s table: [`CompileError::MinWind`], [`CompileError::Fingerprint`].
    pub fn of(plan: &Plan) -> Result<Header, CompileError> {
        let min_wind = min_wind_mps(plan);
        policy_runtime::check_min_wind(min_wind).map_err(|_| CompileError::MinWind(min_wind))?;
        let fingerprint = fingerprint::fingerprint(
            &plan.scenario,
            plan.geometry.mode,
            plan.mdp.objective(),
            plan.wind.source.fingerprint_bytes(),
        )
        .map_err(CompileError::Fingerprint)?;
        Ok(Header { min_wind_mps: min_wind, fingerprint })
    }
}

/// Compiles a solved plan into a policy table image (see the module doc for the steps); the calm-wind
/// threshold is the plan's own ([`min_wind_mps`]).
pub fn compile(plan: &Plan) -> Result<CompiledTable, CompileError> {
    let Header { min_wind_mps: min_wind, fingerprint } = Header::of(plan)?;
    let geometry = &plan.geometry;
    let policy = &plan.solution.policy;
    let used = used_actions(geometry, policy)?;
    let alphabet = Alphabet::new(&used)?;
    let states = geometry.states();
    let bits = bits_for(alphabet.commands.len());
    let len = packed_len(states, bits).ok_or(CompileError::Table(TableError::SizeMismatch))?;
    let mut entries = vec![0u8; len];
    pack_entries(policy.iter().map(|&a| alphabet.index(a)), bits, &mut entries).map_err(CompileError::Table)?;
    let table = Table {
        magic: MAGIC,
        version: FORMAT_VERSION,
        fingerprint,
        grid: geometry.grid,
        goal: geometry.goal,
        min_wind_mps: min_wind,
        alphabet: alphabet.commands.clone(),
        bits_per_entry: bits,
        entries: &entries,
    };
    let mut bytes = vec![0u8; table.encoded_len_bound()];
    let used_len = table.encode(&mut bytes).map_err(CompileError::Table)?.len();
    bytes.truncate(used_len);
    let crc32 = verify(&bytes, &table, policy)?;
    Ok(CompiledTable { states, bits_per_entry: bits, alphabet_len: alphabet.commands.len(), crc32, fingerprint, bytes })
}

/// [`CompileError::TooLarge`] if a table of `bytes` bytes exceeds `max_bytes` (the flight computer's
/// slot); no limit when `None`. The static `compile` command and the time-sliced encoder both use it.
pub fn check_size(bytes: usize, max_bytes: Option<usize>) -> Result<(), CompileError> {
    match max_bytes {
        Some(limit) if bytes > limit => Err(CompileError::TooLarge { bytes, limit }),
        _ => Ok(()),
    }
}

/// Step 6: loads `bytes` as the flight side would and checks that it is `table`, and that every state's
/// stored command is the policy's (the canonical command of its action, or station keeping at the goal);
/// returns the image's CRC-32.
fn verify(bytes: &[u8], table: &Table<'_>, policy: &[Option<u8>]) -> Result<u32, CompileError> {
    let loaded = Policy::from_bytes(bytes).map_err(CompileError::Reload)?;
    if loaded.table() != table {
        return Err(CompileError::Differs);
    }
    let alphabet = &loaded.table().alphabet;
    for (state, &action) in policy.iter().enumerate() {
        let entry = loaded.entry(state).map_err(|source| CompileError::Entry { state, source })?;
        let expected = match action {
            Some(a) => Command::from_action(a),
            None => Some(Command::STATION_KEEPING),
        };
        if alphabet.get(usize::from(entry)) != expected.as_ref() {
            return Err(CompileError::Readback { state, entry, action });
        }
    }
    Ok(loaded.crc32())
}

#[cfg(test)]
mod tests;
