//! Reading a table back for people: the header and alphabet of a loaded [`Policy`] (for `inspect`), and
//! one decision with the state it was quantised to (for `decide`), as plain serialisable structs and
//! their text.
//!
//! This is the opposite direction of [`compile`](crate::compile) (policy → bytes) and needs nothing of
//! it but the fingerprint's hex form: it starts from bytes that policy-runtime has loaded, so it can
//! describe any table, also one compiled elsewhere or received over an uplink. Everything here reads
//! through policy-runtime ([`Policy::from_bytes`] has already validated the image); nothing re-parses
//! the bytes.

use crate::compile::fingerprint::hex;
use policy_runtime::{
    Ballonet, Command, DecideError, Observation, Policy, SlicedPolicy, TableError, FORMAT_VERSION, NO_ACTION,
    VERTICAL_RATES,
};
use serde::Serialize;
use std::fmt;

/// Names of the horizontal choices `h` of an action: none, then thrust toward N … NW.
const HORIZONTAL_NAMES: [&str; 9] =
    ["no thrust", "thrust N", "thrust NE", "thrust E", "thrust SE", "thrust S", "thrust SW", "thrust W", "thrust NW"];
/// Names of the vertical choices `v` of an action.
const VERTICAL_NAMES: [&str; 5] = ["rapid descent", "descent", "level", "climb", "rapid climb"];

/// Names of the wind sectors by the direction the wind blows toward.
pub const SECTOR_NAMES: [&str; 8] = ["N", "NE", "E", "SE", "S", "SW", "W", "NW"];

/// Names of the nine observations of the measured wind: the sectors, then `calm`.
pub const OBSERVATION_NAMES: [&str; policy_runtime::OBSERVATIONS as usize] =
    ["N", "NE", "E", "SE", "S", "SW", "W", "NW", "calm"];

/// Why a table image was rejected, in words, starting with its class: `bad magic`, `unsupported format
/// version`, `CRC mismatch`, `truncated`, `corrupt`, `trailing bytes`, or `inconsistent` (the image
/// decodes and its CRC matches, but a size, index or value is impossible).
pub fn rejection(e: TableError) -> String {
    match e {
        TableError::BadMagic => "bad magic: not a policy table".to_string(),
        TableError::BadVersion(v) => {
            format!(
                "unsupported format version {v} (this build reads version {FORMAT_VERSION}, static, and {}, time-sliced)",
                policy_runtime::SLICED_FORMAT_VERSION
            )
        }
        TableError::BadCrc => "CRC mismatch: the image is damaged".to_string(),
        TableError::Truncated => "truncated: the image ends before the table and its CRC".to_string(),
        TableError::Decode => "corrupt: the image does not decode as a table".to_string(),
        TableError::TrailingBytes => "trailing bytes after the CRC: the image was extended".to_string(),
        TableError::TooLarge => format!("too large: a table is at most {} bytes", policy_runtime::MAX_IMAGE_BYTES),
        other => format!("inconsistent: {other}"),
    }
}

/// The ballonet command as a stable lower-case name (`hold`, `fan_normal`, `fan_rapid`, `valve_normal`,
/// `valve_rapid`), used in JSON.
pub fn ballonet_name(b: Ballonet) -> &'static str {
    match b {
        Ballonet::Hold => "hold",
        Ballonet::FanNormal => "fan_normal",
        Ballonet::FanRapid => "fan_rapid",
        Ballonet::ValveNormal => "valve_normal",
        Ballonet::ValveRapid => "valve_rapid",
    }
}

/// What a ballonet command does, for people.
pub fn ballonet_text(b: Ballonet) -> &'static str {
    match b {
        Ballonet::Hold => "hold (fan and valve off)",
        Ballonet::FanNormal => "fan, normal rate (descend)",
        Ballonet::FanRapid => "fan, rapid rate (descend fast)",
        Ballonet::ValveNormal => "valve, normal rate (climb)",
        Ballonet::ValveRapid => "valve, rapid rate (climb fast)",
    }
}

/// Unit throttles by the direction each unit pushes, fractions of one unit's maximum.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Throttles {
    /// The unit pushing north.
    pub north: f32,
    /// The unit pushing east.
    pub east: f32,
    /// The unit pushing south.
    pub south: f32,
    /// The unit pushing west.
    pub west: f32,
}

/// One actuator command of the alphabet.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CommandSummary {
    /// MDP action index `h·5 + v`, or 255 for station keeping (as stored in the table).
    pub action: u8,
    /// Whether this is the station-keeping command of the goal.
    pub station_keeping: bool,
    /// The action in words (`thrust NE, climb`, or `station keeping`).
    pub meaning: String,
    /// Unit throttles.
    pub throttle: Throttles,
    /// Ballonet command name (see [`ballonet_name`]).
    pub ballonet: &'static str,
}

impl CommandSummary {
    /// The summary of `command`.
    pub fn new(command: &Command) -> CommandSummary {
        let [north, east, south, west] = command.throttle;
        let meaning = if command.action == NO_ACTION {
            "station keeping".to_string()
        } else {
            let h = usize::from(command.action / VERTICAL_RATES);
            let v = usize::from(command.action % VERTICAL_RATES);
            format!("{}, {}", HORIZONTAL_NAMES.get(h).unwrap_or(&"?"), VERTICAL_NAMES.get(v).unwrap_or(&"?"))
        };
        CommandSummary {
            action: command.action,
            station_keeping: command.action == NO_ACTION,
            meaning,
            throttle: Throttles { north, east, south, west },
            ballonet: ballonet_name(command.ballonet),
        }
    }
}

impl fmt::Display for CommandSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = &self.throttle;
        if self.station_keeping {
            write!(f, "station keeping (action {}): ", self.action)?;
        } else {
            write!(f, "action {} ({}): ", self.action, self.meaning)?;
        }
        write!(
            f,
            "throttle N {:.4} E {:.4} S {:.4} W {:.4}, ballonet {}",
            t.north, t.east, t.south, t.west, self.ballonet
        )
    }
}

/// A command of the alphabet and how many states use it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AlphabetEntry {
    /// Alphabet index (what the packed entries store).
    pub index: usize,
    /// States whose entry is this index.
    pub states: usize,
    /// The command.
    #[serde(flatten)]
    pub command: CommandSummary,
}

/// The table's grid, as stored.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GridSummary {
    /// Grid centre latitude, degrees north.
    pub center_lat_deg: f64,
    /// Grid centre longitude, degrees east.
    pub center_lon_deg: f64,
    /// Cells west → east.
    pub nx: u16,
    /// Cells south → north.
    pub ny: u16,
    /// Layers.
    pub nz: u16,
    /// Cell side, m.
    pub cell_m: f32,
    /// Altitude of layer 0, m above sea level.
    pub lowest_layer_alt_m: f32,
    /// Layer spacing Δz, m (with one layer: the width of the accepted band).
    pub layer_spacing_m: f32,
    /// Wind sectors.
    pub sectors: u8,
}

/// Everything in a table's header, plus the alphabet with its use counts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TableSummary {
    /// Size of the image, bytes.
    pub size_bytes: usize,
    /// Format version.
    pub version: u16,
    /// CRC-32/ISO-HDLC stored in the image (checked on load).
    pub crc32: u32,
    /// The input fingerprint, lower-case hex.
    pub fingerprint: String,
    /// Grid geometry.
    pub grid: GridSummary,
    /// Goal cell `[ix, iy]`.
    pub goal: [u16; 2],
    /// The command every goal-cell state stores, read from the table (validation makes it station
    /// keeping).
    pub goal_command: CommandSummary,
    /// Calm-wind threshold, m/s.
    pub min_wind_mps: f32,
    /// Number of states.
    pub states: usize,
    /// Bits per packed entry.
    pub bits_per_entry: u8,
    /// Bytes of packed entries.
    pub entries_bytes: usize,
    /// Number of commands in the alphabet.
    pub alphabet_len: usize,
    /// The alphabet.
    pub alphabet: Vec<AlphabetEntry>,
}

impl TableSummary {
    /// Summarises a loaded table whose image is `size_bytes` long.
    pub fn new(policy: &Policy<'_>, size_bytes: usize) -> TableSummary {
        let t = policy.table();
        let g = &t.grid;
        let mut counts = vec![0usize; t.alphabet.len()];
        for state in 0..policy.state_count() {
            if let Some(c) = policy.entry(state).ok().and_then(|e| counts.get_mut(usize::from(e))) {
                *c += 1;
            }
        }
        let alphabet = t
            .alphabet
            .iter()
            .zip(counts)
            .enumerate()
            .map(|(index, (command, states))| AlphabetEntry { index, states, command: CommandSummary::new(command) })
            .collect();
        TableSummary {
            size_bytes,
            version: t.version,
            crc32: policy.crc32(),
            fingerprint: hex(&t.fingerprint),
            grid: GridSummary {
                center_lat_deg: g.center_lat_deg,
                center_lon_deg: g.center_lon_deg,
                nx: g.nx,
                ny: g.ny,
                nz: g.nz,
                cell_m: g.cell_m,
                lowest_layer_alt_m: g.lowest_layer_alt_m,
                layer_spacing_m: g.layer_spacing_m,
                sectors: g.sectors,
            },
            goal: [t.goal.0, t.goal.1],
            goal_command: CommandSummary::new(&policy.goal_command()),
            min_wind_mps: t.min_wind_mps,
            states: policy.state_count(),
            bits_per_entry: t.bits_per_entry,
            entries_bytes: t.entries.len(),
            alphabet_len: t.alphabet.len(),
            alphabet,
        }
    }
}

/// One decision of the runtime: the state the observation was quantised to and the command stored there.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Decision {
    /// Cell `[ix, iy]`.
    pub cell: [u16; 2],
    /// Layer.
    pub layer: u16,
    /// The observation of the measured wind: its sector (0 = toward N, clockwise), or 8 for calm.
    pub observation: u8,
    /// The observation's name (`N`, `NE`, … `NW`: where the wind blows toward; `calm`).
    pub wind_toward: &'static str,
    /// State index.
    pub state: usize,
    /// Whether the cell is the goal.
    pub goal: bool,
    /// Alphabet index stored for the state.
    pub entry: u8,
    /// The command ([`Policy::decide`]'s answer).
    pub command: CommandSummary,
}

impl Decision {
    /// Decides `obs` with the runtime: [`Policy::decide`] for the command, [`Policy::quantise`] for the
    /// state it came from. Errors are the runtime's.
    pub fn new(policy: &Policy<'_>, obs: &Observation) -> Result<Decision, DecideError> {
        let command = policy.decide(obs)?;
        let q = policy.quantise(obs)?;
        Ok(Decision {
            cell: [q.ix, q.iy],
            layer: q.iz,
            observation: q.observation,
            wind_toward: OBSERVATION_NAMES.get(usize::from(q.observation)).copied().unwrap_or("?"),
            state: q.state,
            goal: policy.is_goal(q.ix, q.iy),
            entry: policy.entry(q.state)?,
            command: CommandSummary::new(&command),
        })
    }

    /// Decides `obs` at `time_unix_s` with a time-sliced table: [`SlicedPolicy::decide_at`] for the
    /// command (its errors first: `BeforeEpoch`, `AfterHorizon`, then the quantisation's), and the
    /// slice and state it came from.
    pub fn at(policy: &SlicedPolicy<'_>, time_unix_s: i64, obs: &Observation) -> Result<(u16, Decision), DecideError> {
        let command = policy.decide_at(time_unix_s, obs)?;
        let slice = policy.slice_at(time_unix_s)?;
        let q = policy.quantise(obs)?;
        let decision = Decision {
            cell: [q.ix, q.iy],
            layer: q.iz,
            observation: q.observation,
            wind_toward: OBSERVATION_NAMES.get(usize::from(q.observation)).copied().unwrap_or("?"),
            state: q.state,
            goal: policy.table().goal == (q.ix, q.iy),
            entry: policy.entry_at(slice, q.state)?,
            command: CommandSummary::new(&command),
        };
        Ok((slice, decision))
    }
}
