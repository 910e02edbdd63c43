//! GRIB2 forecasts (NCEP GFS and GEFS): the u, v and gh (geopotential height, gpm) fields on isobaric
//! levels, read with the pure-Rust `grib` crate (complex, simple, JPEG2000, PNG and CCSDS packing).
//!
//! A file is read one message at a time: [`Inventory::scan`] reads each message into one reused buffer,
//! notes what it holds (variable, level, reference and valid time, ensemble member, grid) and where it
//! is, and drops it; [`Inventory::decode`] later reads back only the messages a plan needs. Memory is
//! the index (about a hundred bytes a message) plus the fields decoded, never the whole file.
//!
//! Fields are grouped by forecast — reference time, valid time and ensemble member
//! ([`ForecastKey`]) — and [`Inventory::select`] picks the one the scenario names (`wind.time`,
//! `wind.member`; neither is needed when the file holds one). A field found twice in the selected
//! forecast (GEFS files repeat some in a second packing) is used from its first message, and every
//! repeat is decoded and must agree exactly, or it is an error.
//!
//! GRIB u and v are the (east, north) components the air moves along, the code's own convention
//! (docs/architecture.md §2); gh is geopotential metres, converted to geometric height by the gridded
//! interpolation (`wind::gridded`).

use super::gridded::{GriddedError, GriddedSource, LatLonGrid, LevelHeights};
use chrono::{DateTime, Utc};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use thiserror::Error;

crate::names::named_enum! {
    /// A field the planner reads.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
    pub enum Variable {
        /// Geopotential height, gpm (discipline 0, category 3, number 5).
        Gh = "gh",
        /// Eastward wind, m/s (0, 2, 2).
        U = "u",
        /// Northward wind, m/s (0, 2, 3).
        V = "v",
    }
}

/// Why a GRIB2 file cannot be used. Each names the file, and the message (1-based, as `grib_ls`
/// counts) and its byte offset where one is at fault.
#[derive(Debug, Error, PartialEq)]
pub enum ForecastError {
    /// The file could not be opened or read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File.
        file: String,
        /// OS error text.
        reason: String,
    },
    /// The file ends inside a message.
    #[error("{file}: message {message} at byte {offset}: truncated (the message needs {needed} bytes, the file has {available} left)")]
    Truncated {
        /// File.
        file: String,
        /// 1-based message number.
        message: usize,
        /// Byte offset of the message.
        offset: u64,
        /// Bytes the message says it has.
        needed: u64,
        /// Bytes left in the file.
        available: u64,
    },
    /// A message that is not well-formed GRIB2, or that the decoder rejects.
    #[error("{file}: message {message} at byte {offset}: {reason}")]
    Corrupt {
        /// File.
        file: String,
        /// 1-based message number.
        message: usize,
        /// Byte offset of the message.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// No u, v and gh on isobaric levels in the file.
    #[error("{file}: no u, v and gh fields on isobaric levels")]
    NoFields {
        /// File.
        file: String,
    },
    /// The selection matches no forecast, or several.
    #[error("{file}: {reason}")]
    Selection {
        /// File.
        file: String,
        /// What was asked and what the file holds.
        reason: String,
    },
    /// The same field twice in the selected forecast, with different values.
    #[error("{file}: messages {first} and {second} both hold {variable} at {level_hpa} hPa and their values differ")]
    Conflict {
        /// File.
        file: String,
        /// The first message.
        first: usize,
        /// The repeat.
        second: usize,
        /// Variable.
        variable: Variable,
        /// Level, hPa.
        level_hpa: f64,
    },
}

/// Reference time, valid time and ensemble member: one forecast.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ForecastKey {
    /// Start of the model run.
    pub reference: DateTime<Utc>,
    /// The time the fields are valid at (reference time + forecast step).
    pub valid: DateTime<Utc>,
    /// Ensemble member (perturbation number, product template 4.1); `None` for a deterministic run.
    pub member: Option<u32>,
}

/// The grid a message's field is on: a regular latitude/longitude grid, or the template it uses instead.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldGrid {
    /// Template 3.0, or a regular Gaussian grid (3.40: its rows' latitudes in `lats_deg`).
    LatLon(LatLonGrid),
    /// Any other grid: the reason it cannot be used.
    Unsupported(String),
}

/// One u, v or gh field on an isobaric level, and where its message is in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldInfo {
    /// 1-based message number.
    pub message: usize,
    /// Index of the field among the message's submessages (0 for NCEP files).
    pub submessage: usize,
    /// Byte offset of the message.
    pub offset: u64,
    /// Bytes of the message.
    pub length: u64,
    /// Variable.
    pub variable: Variable,
    /// Pressure level, hPa.
    pub level_hpa: f64,
    /// The forecast it belongs to.
    pub key: ForecastKey,
    /// Its grid.
    pub grid: FieldGrid,
    /// Data representation template number (5.x: 0 simple, 3 complex, 40 JPEG2000, ...).
    pub packing: u16,
}

/// What a GRIB2 file holds: every usable field, in file order, and the count of the other messages.
#[derive(Clone, Debug)]
pub struct Inventory {
    /// The file as named in messages.
    pub file: String,
    /// Path to read fields back from.
    path: std::path::PathBuf,
    /// Messages in the file.
    pub messages: usize,
    /// Size of the file, bytes.
    pub bytes: u64,
    /// The u, v and gh fields on isobaric levels.
    pub fields: Vec<FieldInfo>,
    /// Submessages that are something else (other variables or level types).
    pub other: usize,
}

/// The fields of one forecast per level: the first message of each (variable, level), and its repeats.
#[derive(Clone, Debug)]
pub struct Forecast<'a> {
    /// The file.
    pub inventory: &'a Inventory,
    /// The forecast.
    pub key: ForecastKey,
    /// Levels holding all of u, v and gh, from the highest pressure (lowest) up, with the fields.
    pub levels: Vec<ForecastLevel<'a>>,
}

/// u, v and gh at one level of a [`Forecast`]: `[gh, u, v]`, each the first message and its repeats.
#[derive(Clone, Debug)]
pub struct ForecastLevel<'a> {
    /// Pressure, hPa.
    pub level_hpa: f64,
    /// Indexed by `Variable as usize` order `[gh, u, v]`.
    pub fields: [Vec<&'a FieldInfo>; 3],
}

/// A decoded field: values in the message's scanning order, and the message's bytes (the fingerprint
/// hashes them).
#[derive(Clone, Debug)]
pub struct Decoded {
    /// Grid-point values.
    pub values: Vec<f32>,
    /// The message as stored in the file.
    pub bytes: Vec<u8>,
}

const SECTION0_BYTES: usize = 16;

fn variable_of(discipline: u8, category: u8, number: u8) -> Option<Variable> {
    match (discipline, category, number) {
        (0, 3, 5) => Some(Variable::Gh),
        (0, 2, 2) => Some(Variable::U),
        (0, 2, 3) => Some(Variable::V),
        _ => None,
    }
}

/// Code table 4.5: isobaric surface (Pa).
const ISOBARIC_SURFACE: u8 = 100;

impl Inventory {
    /// Reads every message of `path` once and lists its u, v and gh fields; `file` names it in errors.
    pub fn scan(path: &Path) -> Result<Inventory, ForecastError> {
        let file = path.display().to_string();
        let io = |e: std::io::Error| ForecastError::Io { file: file.clone(), reason: e.to_string() };
        let handle = std::fs::File::open(path).map_err(io)?;
        let bytes = handle.metadata().map_err(io)?.len();
        let mut reader = std::io::BufReader::new(handle);
        let mut inventory = Inventory {
            file: file.clone(),
            path: path.to_path_buf(),
            messages: 0,
            bytes,
            fields: Vec::new(),
            other: 0,
        };
        let mut buffer = Vec::new();
        let mut offset = 0u64;
        while offset < bytes {
            let message = inventory.messages + 1;
            read_message(&mut reader, &file, message, offset, bytes - offset, &mut buffer)?;
            inventory.index_message(&buffer, message, offset)?;
            inventory.messages = message;
            offset += buffer.len() as u64;
        }
        if inventory.fields.is_empty() {
            return Err(ForecastError::NoFields { file });
        }
        Ok(inventory)
    }

    fn index_message(&mut self, bytes: &[u8], message: usize, offset: u64) -> Result<(), ForecastError> {
        let corrupt = |reason: String| ForecastError::Corrupt { file: self.file.clone(), message, offset, reason };
        let grib = grib::from_bytes(bytes).map_err(|e| corrupt(format!("not readable GRIB2: {e}")))?;
        for (submessage, (_, sub)) in grib.iter().enumerate() {
            let prod = sub.prod_def();
            let variable = match (prod.parameter_category(), prod.parameter_number()) {
                (Some(c), Some(n)) => variable_of(sub.indicator().discipline, c, n),
                _ => None,
            };
            let level = prod.fixed_surfaces().map(|(first, _)| first);
            let (Some(variable), Some(level)) = (variable, level) else {
                self.other += 1;
                continue;
            };
            if level.surface_type != ISOBARIC_SURFACE {
                self.other += 1;
                continue;
            }
            let member = match sub.section4().map(|s| s.payload.template) {
                Ok(grib::def::grib2::ProductDefinitionTemplate::_4_0(_)) => None,
                Ok(grib::def::grib2::ProductDefinitionTemplate::_4_1(t)) => {
                    Some(u32::from(t.emsemble_forecast.perturbation_num))
                }
                // Derived, probability or statistical products are not a forecast of the wind.
                _ => {
                    self.other += 1;
                    continue;
                }
            };
            let (reference, valid) =
                times(&sub.temporal_raw_info()).map_err(|why| corrupt(format!("{variable}: {why}")))?;
            let level_pa = level.value();
            if !(level_pa.is_finite() && level_pa > 0.0) {
                return Err(corrupt(format!("{variable}: isobaric level of {level_pa} Pa")));
            }
            let grid = match grib::GridDefinitionTemplateValues::try_from(sub.grid_def()) {
                Ok(grib::GridDefinitionTemplateValues::Template0(t)) => match LatLonGrid::from_grib(&t.lat_lon) {
                    Ok(g) => FieldGrid::LatLon(g),
                    Err(reason) => FieldGrid::Unsupported(reason),
                },
                Ok(grib::GridDefinitionTemplateValues::Template40(t)) => {
                    match LatLonGrid::from_grib_gaussian(&t.gaussian) {
                        Ok(g) => FieldGrid::LatLon(g),
                        Err(reason) => FieldGrid::Unsupported(format!("Gaussian grid (template 3.40) not supported: {reason}")),
                    }
                }
                // The crate reads a template 3.40 with a list of points per row as an error.
                Err(e) if sub.grid_def().grid_tmpl_num() == 40 => FieldGrid::Unsupported(format!(
                    "reduced Gaussian grid (template 3.40 with a list of points per row) not supported, only regular Gaussian grids are read (the grib crate: {e})"
                )),
                Ok(_) | Err(_) => FieldGrid::Unsupported(format!(
                    "grid template 3.{} is neither a regular latitude/longitude grid (3.0) nor a regular Gaussian one (3.40)",
                    sub.grid_def().grid_tmpl_num()
                )),
            };
            self.fields.push(FieldInfo {
                message,
                submessage,
                offset,
                length: bytes.len() as u64,
                variable,
                level_hpa: level_pa / 100.0,
                key: ForecastKey { reference, valid, member },
                grid,
                packing: sub.repr_def().repr_tmpl_num(),
            });
        }
        Ok(())
    }

    /// The distinct forecasts in the file, in order.
    pub fn forecasts(&self) -> Vec<ForecastKey> {
        let mut keys: Vec<ForecastKey> = self.fields.iter().map(|f| f.key).collect();
        keys.sort();
        keys.dedup();
        keys
    }

    /// The forecast valid at `valid` (any, when `None`) of ensemble member `member` (any, when `None`):
    /// exactly one must match.
    pub fn select(&self, valid: Option<DateTime<Utc>>, member: Option<u32>) -> Result<Forecast<'_>, ForecastError> {
        let selection = |reason: String| ForecastError::Selection { file: self.file.clone(), reason };
        let all = self.forecasts();
        let matching: Vec<ForecastKey> = all
            .iter()
            .copied()
            .filter(|k| valid.is_none_or(|t| k.valid == t) && member.is_none_or(|m| k.member == Some(m)))
            .collect();
        let key = match matching.as_slice() {
            [key] => *key,
            [] => {
                return Err(selection(format!("no forecast {}; the file holds {}", asked(valid, member), list(&all))))
            }
            several => {
                let hint = match (valid, member) {
                    (None, _) if several.iter().any(|k| k.valid != several[0].valid) => "set wind.time",
                    (_, None) if several.iter().any(|k| k.member != several[0].member) => "set wind.member",
                    _ => "the file holds several runs for it",
                };
                return Err(selection(format!("{} forecasts match: {} ({hint})", several.len(), list(several))));
            }
        };
        let mut by_level: BTreeMap<u64, [Vec<&FieldInfo>; 3]> = BTreeMap::new();
        for field in self.fields.iter().filter(|f| f.key == key) {
            let slot = Variable::ALL.iter().position(|v| *v == field.variable).unwrap_or(0);
            by_level.entry(field.level_hpa.to_bits()).or_default()[slot].push(field);
        }
        let mut levels: Vec<ForecastLevel> = by_level
            .into_iter()
            .filter(|(_, fields)| fields.iter().all(|f| !f.is_empty()))
            .map(|(bits, fields)| ForecastLevel { level_hpa: f64::from_bits(bits), fields })
            .collect();
        levels.sort_by(|a, b| b.level_hpa.total_cmp(&a.level_hpa));
        if levels.len() < 2 {
            return Err(selection(format!(
                "forecast {} has u, v and gh together on {} isobaric level(s); at least 2 are needed",
                describe(&key),
                levels.len()
            )));
        }
        Ok(Forecast { inventory: self, key, levels })
    }

    /// Reads back and decodes one field.
    pub fn decode(&self, field: &FieldInfo) -> Result<Decoded, ForecastError> {
        let corrupt = |reason: String| ForecastError::Corrupt {
            file: self.file.clone(),
            message: field.message,
            offset: field.offset,
            reason,
        };
        let io = |e: std::io::Error| ForecastError::Io { file: self.file.clone(), reason: e.to_string() };
        let mut handle = std::fs::File::open(&self.path).map_err(io)?;
        handle.seek(SeekFrom::Start(field.offset)).map_err(io)?;
        let mut bytes = vec![0u8; field.length as usize];
        handle.read_exact(&mut bytes).map_err(io)?;
        let grib = grib::from_bytes(&bytes).map_err(|e| corrupt(format!("not readable GRIB2: {e}")))?;
        let (_, sub) =
            grib.iter().nth(field.submessage).ok_or_else(|| corrupt("the file changed since it was read".into()))?;
        let decoder = grib::Grib2SubmessageDecoder::from(sub)
            .map_err(|e| corrupt(format!("{} at {} hPa: cannot decode: {e}", field.variable, field.level_hpa)))?;
        let values: Vec<f32> = decoder
            .dispatch()
            .map_err(|e| corrupt(format!("{} at {} hPa: cannot decode: {e}", field.variable, field.level_hpa)))?
            .collect();
        drop(grib);
        Ok(Decoded { values, bytes })
    }
}

/// What one forecast of a file holds (`planner-host sources`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ForecastSummary {
    /// Start of the model run, RFC 3339.
    pub reference_time: String,
    /// Valid time, RFC 3339.
    pub valid_time: String,
    /// Ensemble member.
    pub member: Option<u32>,
    /// Variables found (`gh`, `u`, `v`).
    pub variables: Vec<Variable>,
    /// Isobaric levels found, hPa, from the highest pressure up.
    pub levels_hpa: Vec<f64>,
    /// Messages of this forecast.
    pub messages: usize,
    /// The distinct grids of its fields (a usable forecast has one).
    pub grids: Vec<FieldGrid>,
}

impl Inventory {
    /// One summary per forecast, in order.
    pub fn summary(&self) -> Vec<ForecastSummary> {
        self.forecasts()
            .into_iter()
            .map(|key| {
                let fields: Vec<&FieldInfo> = self.fields.iter().filter(|f| f.key == key).collect();
                let mut variables: Vec<Variable> = fields.iter().map(|f| f.variable).collect();
                variables.sort();
                variables.dedup();
                let mut levels_hpa: Vec<f64> = fields.iter().map(|f| f.level_hpa).collect();
                levels_hpa.sort_by(|a, b| b.total_cmp(a));
                levels_hpa.dedup();
                let mut grids: Vec<FieldGrid> = Vec::new();
                for f in &fields {
                    if !grids.contains(&f.grid) {
                        grids.push(f.grid.clone());
                    }
                }
                ForecastSummary {
                    reference_time: rfc3339(key.reference),
                    valid_time: rfc3339(key.valid),
                    member: key.member,
                    variables,
                    levels_hpa,
                    messages: fields.len(),
                    grids,
                }
            })
            .collect()
    }
}

impl ForecastLevel<'_> {
    /// The first message of `variable` at this level.
    pub fn field(&self, variable: Variable) -> &FieldInfo {
        self.fields[Variable::ALL.iter().position(|v| *v == variable).unwrap_or(0)][0]
    }
}

impl Forecast<'_> {
    /// Decodes `variable` at level `level` (an index of [`Forecast::levels`]); every repeat of it in the
    /// file is decoded too and must hold the same values.
    pub fn decode(&self, level: usize, variable: Variable) -> Result<Decoded, ForecastError> {
        let at = &self.levels[level];
        let fields = &at.fields[Variable::ALL.iter().position(|v| *v == variable).unwrap_or(0)];
        let first = self.inventory.decode(fields[0])?;
        for repeat in &fields[1..] {
            let again = self.inventory.decode(repeat)?;
            let same = again.values.len() == first.values.len()
                && again.values.iter().zip(&first.values).all(|(a, b)| a.to_bits() == b.to_bits() || a == b);
            if !same {
                return Err(ForecastError::Conflict {
                    file: self.inventory.file.clone(),
                    first: fields[0].message,
                    second: repeat.message,
                    variable,
                    level_hpa: at.level_hpa,
                });
            }
        }
        Ok(first)
    }
}

/// Reads the message at `offset` (with `left` bytes to the end of the file) into `buffer`.
fn read_message(
    reader: &mut impl Read,
    file: &str,
    message: usize,
    offset: u64,
    left: u64,
    buffer: &mut Vec<u8>,
) -> Result<(), ForecastError> {
    let corrupt = |reason: String| ForecastError::Corrupt { file: file.to_string(), message, offset, reason };
    let truncated =
        |needed: u64| ForecastError::Truncated { file: file.to_string(), message, offset, needed, available: left };
    let io = |e: std::io::Error| ForecastError::Io { file: file.to_string(), reason: e.to_string() };
    if left < SECTION0_BYTES as u64 {
        return Err(truncated(SECTION0_BYTES as u64));
    }
    buffer.resize(SECTION0_BYTES, 0);
    reader.read_exact(buffer).map_err(io)?;
    if &buffer[..4] != b"GRIB" {
        return Err(corrupt("does not start with `GRIB`".into()));
    }
    if buffer[7] != 2 {
        return Err(corrupt(format!("GRIB edition {} (only edition 2 is read)", buffer[7])));
    }
    let mut length = [0u8; 8];
    length.copy_from_slice(&buffer[8..16]);
    let length = u64::from_be_bytes(length);
    if length < SECTION0_BYTES as u64 + 4 {
        return Err(corrupt(format!("message length {length} is shorter than its sections 0 and 8")));
    }
    if length > left {
        return Err(truncated(length));
    }
    let length = usize::try_from(length).map_err(|_| truncated(length))?;
    buffer.resize(length, 0);
    reader.read_exact(&mut buffer[SECTION0_BYTES..]).map_err(io)?;
    if &buffer[length - 4..] != b"7777" {
        return Err(corrupt("does not end with `7777`".into()));
    }
    check_sections(buffer).map_err(corrupt)
}

/// Walks sections 1–7 between section 0 and the `7777` of a whole message: each must be at least its
/// own 5-byte header, numbered 1–7, and end inside the message. The `grib` crate trusts these lengths
/// (a length below 5 underflows its arithmetic: found by fuzzing), so they are checked before it reads.
fn check_sections(message: &[u8]) -> Result<(), String> {
    let end = message.len() - 4;
    let mut at = SECTION0_BYTES;
    while at < end {
        let Some(header) = message.get(at..at + 5).filter(|_| at + 5 <= end) else {
            return Err(format!("a section header at byte {at} runs past the end of the message"));
        };
        let length = u32::from_be_bytes([header[0], header[1], header[2], header[3]]) as usize;
        let number = header[4];
        if !(1..=7).contains(&number) {
            return Err(format!("section number {number} at byte {at} (sections are 1–7)"));
        }
        if length < 5 || length > end - at {
            return Err(format!("section {number} at byte {at} has length {length}, outside 5 … {}", end - at));
        }
        at += length;
    }
    Ok(())
}

/// `2011-10-11T00:00:00Z`, the spelling of `wind.time`.
pub fn rfc3339(time: DateTime<Utc>) -> String {
    time.format("%Y-%m-%dT%H:%M:%SZ").to_string()
}

/// One forecast, for messages: `valid 2011-10-11T00:00:00Z (run 2011-10-08T00:00:00Z +72 h, member 0)`.
pub fn describe(key: &ForecastKey) -> String {
    let step_h = (key.valid - key.reference).num_minutes() as f64 / 60.0;
    let member = key.member.map(|m| format!(", member {m}")).unwrap_or_default();
    format!("valid {} (run {} +{step_h} h{member})", rfc3339(key.valid), rfc3339(key.reference))
}

fn list(keys: &[ForecastKey]) -> String {
    keys.iter().map(describe).collect::<Vec<_>>().join("; ")
}

fn asked(valid: Option<DateTime<Utc>>, member: Option<u32>) -> String {
    let mut parts = Vec::new();
    if let Some(t) = valid {
        parts.push(format!("valid at {}", rfc3339(t)));
    }
    if let Some(m) = member {
        parts.push(format!("of member {m}"));
    }
    parts.join(" ")
}

/// A selected forecast as a [`GriddedSource`]: gh, u and v decoded on demand, their messages kept for
/// the fingerprint.
pub struct GribSource<'f, 'a> {
    forecast: &'f Forecast<'a>,
    decoded: Vec<(usize, Decoded)>,
}

impl<'f, 'a> GribSource<'f, 'a> {
    /// The source of `forecast`.
    pub fn new(forecast: &'f Forecast<'a>) -> Self {
        GribSource { forecast, decoded: Vec::new() }
    }
}

impl GriddedSource for GribSource<'_, '_> {
    fn file(&self) -> &str {
        &self.forecast.inventory.file
    }

    /// The one grid of every field of the forecast.
    fn grid(&self) -> Result<LatLonGrid, GriddedError> {
        let forecast = self.forecast;
        let file = &forecast.inventory.file;
        let first = forecast.levels[0].field(Variable::Gh);
        let grid = match &first.grid {
            FieldGrid::LatLon(g) => g.clone(),
            FieldGrid::Unsupported(reason) => {
                return Err(GriddedError::Grid { file: file.clone(), message: first.message, reason: reason.clone() })
            }
        };
        for level in &forecast.levels {
            for field in level.fields.iter().flatten() {
                if field.grid != FieldGrid::LatLon(grid.clone()) {
                    return Err(GriddedError::DifferentGrids {
                        file: file.clone(),
                        variable: field.variable,
                        level_hpa: field.level_hpa,
                        message: field.message,
                        first_level_hpa: forecast.levels[0].level_hpa,
                        first_message: first.message,
                    });
                }
            }
        }
        Ok(grid)
    }

    fn levels_hpa(&self) -> Vec<f64> {
        self.forecast.levels.iter().map(|l| l.level_hpa).collect()
    }

    fn heights(&mut self, level: usize) -> Result<LevelHeights, GriddedError> {
        let gh = self.forecast.decode(level, Variable::Gh)?;
        let values = gh.values.clone();
        self.decoded.push((self.forecast.levels[level].field(Variable::Gh).message, gh));
        Ok(LevelHeights::Field(values))
    }

    fn wind(&mut self, level: usize) -> Result<[Vec<f32>; 2], GriddedError> {
        let u = self.forecast.decode(level, Variable::U)?;
        let v = self.forecast.decode(level, Variable::V)?;
        let values = [u.values.clone(), v.values.clone()];
        self.decoded.push((self.forecast.levels[level].field(Variable::U).message, u));
        self.decoded.push((self.forecast.levels[level].field(Variable::V).message, v));
        Ok(values)
    }

    fn input_bytes(&mut self) -> Vec<u8> {
        let mut decoded = std::mem::take(&mut self.decoded);
        decoded.sort_by_key(|(message, _)| *message);
        decoded.into_iter().flat_map(|(_, d)| d.bytes).collect()
    }
}

/// The reference and valid times of a submessage, from its raw Section 1 date and Section 4 forecast
/// time, with checked arithmetic.
///
/// Why not the crate's `temporal_info`: it adds the forecast time to the reference time with chrono's
/// `+`, which panics when the sum leaves chrono's range (±262 000 years) — 2³¹ − 1 twelve-hour steps
/// are 2.9 million years. Found by fuzzing; a hostile file must be an error, not an abort.
fn times(raw: &grib::TemporalRawInfo) -> Result<(DateTime<Utc>, DateTime<Utc>), String> {
    use chrono::{TimeDelta, TimeZone};
    use grib::codetables::grib2::Table4_4;
    let r = &raw.ref_time_unchecked;
    let reference = Utc
        .with_ymd_and_hms(r.year.into(), r.month.into(), r.day.into(), r.hour.into(), r.minute.into(), r.second.into())
        .single()
        .ok_or_else(|| format!("reference time {r} is not a date"))?;
    let forecast = raw.forecast_time_diff.as_ref().ok_or("no forecast time (Section 4 template without one)")?;
    let step_s: i64 = match forecast.unit {
        grib::Code::Name(Table4_4::Second) => 1,
        grib::Code::Name(Table4_4::Minute) => 60,
        grib::Code::Name(Table4_4::Hour) => 3_600,
        grib::Code::Name(Table4_4::ThreeHours) => 3 * 3_600,
        grib::Code::Name(Table4_4::SixHours) => 6 * 3_600,
        grib::Code::Name(Table4_4::TwelveHours) => 12 * 3_600,
        grib::Code::Name(Table4_4::Day) => 86_400,
        ref unit => return Err(format!("forecast time unit {unit:?} (code table 4.4) is not a fixed length of time")),
    };
    // GRIB2 codes negative numbers with the top bit as a sign (WMO Manual on Codes, regulation 92.1.5);
    // the crate hands the four octets over unsigned, ecCodes reads them signed, as here.
    let magnitude = i64::from(forecast.value & 0x7fff_ffff);
    let steps = if forecast.value & 0x8000_0000 != 0 { -magnitude } else { magnitude };
    // At most (2³¹ − 1) × 86 400 s ≈ 1.9 × 10¹⁴ s: the product fits an i64, the sum may leave chrono's range.
    let valid = TimeDelta::try_seconds(steps * step_s)
        .and_then(|delta| reference.checked_add_signed(delta))
        .ok_or_else(|| format!("forecast time {steps} × {step_s} s from {reference} is outside the years ±262 000"))?;
    Ok((reference, valid))
}
