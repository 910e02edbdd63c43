//! University of Wyoming upper-air soundings as the service's classic text table (`type=TEXT:LIST`).
//!
//! Our reading of the table (there is no published format description; this is what the service shows,
//! e.g. `planner-host/tests/data/wyoming-boi-2010-12-09-12z-list.txt`): a rule of dashes, a line of column
//! names (`PRES HGHT TEMP DWPT RELH MIXR DRCT SKNT THTA THTE THTV`), a line of their units (`hPa m C C %
//! g/kg deg knot K K K`), a second rule, then one fixed-width row per level, each value right-aligned
//! under its name and blank when missing. HGHT is geopotential metres, DRCT degrees FROM, SKNT **knots**
//! (converted with 1 kt = 1852/3600 m/s).
//!
//! What we take: the bare table. The columns are found by name, each field being the characters after
//! the previous name's end up to its own; the units of HGHT, DRCT and SKNT must be `m`, `deg` and `knot`.
//! Every field of every row must be blank or a number, so anything else (the service's HTML around the
//! table, a second table) is an error naming the file and line. The table names neither its station nor
//! its time nor its position, so all three are given (`wind.stations`, `wind.time`,
//! `wind.station_position_deg`); there is no default. Rows without a height, a direction or a speed are
//! skipped, the rest ordered as `station_source` says. A file without a final line end was cut: refused.

use super::super::sounding::{wind_from_report, Level, Soundings};
use super::super::station_source::{
    check_height_m, check_position, check_speed_mps, select, within, Fault, RawSounding, StationError, UtcTime,
};
use super::number;

/// Metres per second in a knot (the international nautical mile, 1852 m, per hour).
pub const KNOT_MPS: f64 = 1852.0 / 3600.0;

/// The columns the reader needs and the unit each must have.
const COLUMNS: [(&str, &str); 3] = [("HGHT", "m"), ("DRCT", "deg"), ("SKNT", "knot")];

/// Where the sounding of a table is: the station and time the scenario gives, and its position.
#[derive(Clone, Debug)]
pub struct ListStation<'a> {
    /// Station id (`wind.stations`).
    pub id: &'a str,
    /// The sounding's time (`wind.time`).
    pub time: UtcTime,
    /// Launch site, degrees north (`wind.station_position_deg`).
    pub lat_deg: f64,
    /// Launch site, degrees east.
    pub lon_deg: f64,
}

/// The byte span `[start, end)` of every column of the header line: from the previous name's end (0 for
/// the first) to this name's end.
fn spans(header: &str) -> Vec<(&str, usize, usize)> {
    let mut out = Vec::new();
    let mut previous_end = 0;
    let mut at = 0;
    for name in header.split_whitespace() {
        let start = at + header[at..].find(name).unwrap_or(0);
        let end = start + name.len();
        out.push((name, previous_end, end));
        previous_end = end;
        at = end;
    }
    out
}

/// The text of the span `[start, end)` of `line`, blank past its end.
fn field(line: &str, start: usize, end: usize) -> &str {
    line.get(start.min(line.len())..end.min(line.len())).unwrap_or("").trim()
}

fn is_rule(line: &str) -> bool {
    let t = line.trim();
    !t.is_empty() && t.bytes().all(|b| b == b'-')
}

/// The sounding of a TEXT:LIST table as [`Soundings`] of one station, `station` giving what the table
/// does not. `origin` names the file in errors; `text` is kept whole for the fingerprint.
pub fn parse_list(origin: &str, text: String, station: &ListStation<'_>) -> Result<Soundings, StationError> {
    let at = |line: usize| move |fault: Fault| StationError::Record { file: origin.to_string(), line, fault };
    let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = body.lines().enumerate().map(|(i, l)| (i + 1, l)).skip_while(|(_, l)| l.trim().is_empty());
    // The table's four header lines: a rule, the names, the units, a rule.
    let mut next = || lines.next().ok_or_else(|| StationError::NoSoundings { file: origin.to_string() });
    let (first, rule) = next()?;
    if !is_rule(rule) {
        return Err(at(first)(Fault::Layout { expected: "a rule of dashes (the TEXT:LIST table starts with one)" }));
    }
    let (header_line, header) = next()?;
    let columns = spans(header);
    let (units_line, units) = next()?;
    let mut needed = [(0usize, 0usize); 3];
    for (slot, (name, unit)) in needed.iter_mut().zip(COLUMNS) {
        let &(_, start, end) = columns
            .iter()
            .find(|(n, _, _)| *n == name)
            .ok_or_else(|| at(header_line)(Fault::MissingColumn { column: name }))?;
        if field(units, start, end) != unit {
            return Err(at(units_line)(Fault::Layout { expected: unit_fault(name) }));
        }
        *slot = (start, end);
    }
    let (second, rule) = next()?;
    if !is_rule(rule) {
        return Err(at(second)(Fault::Layout { expected: "a rule of dashes below the units" }));
    }
    // Without a final line end the last line may be cut anywhere: it is not read, and the sounding is cut.
    let last_line = body.lines().count();
    let cut = (!body.ends_with('\n')).then(|| at(last_line)(Fault::NoFinalNewline));
    let mut levels = Vec::new();
    let mut first_row = None;
    for (line, raw) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        if cut.is_some() && line == last_line {
            break;
        }
        if !raw.is_ascii() {
            return Err(at(line)(Fault::NotAscii));
        }
        first_row.get_or_insert(line);
        // Every column holds a number or nothing.
        for &(name, start, end) in &columns {
            number(name, field(raw, start, end)).map_err(at(line))?;
        }
        let [h, d, s] = needed.map(|(start, end)| field(raw, start, end));
        let (Some(h), Some(d), Some(s)) = (
            number("HGHT", h).map_err(at(line))?,
            number("DRCT", d).map_err(at(line))?,
            number("SKNT", s).map_err(at(line))?,
        ) else {
            continue;
        };
        let height_m = check_height_m("HGHT (m)", h).map_err(at(line))?;
        let from_deg = within("DRCT (deg)", d, 0.0, 360.0).map_err(at(line))?;
        let speed_mps = check_speed_mps("SKNT (m/s)", s * KNOT_MPS).map_err(at(line))?;
        levels.push(Level { height_m, wind_mps: wind_from_report(speed_mps, from_deg) });
    }
    let Some(line) = first_row else {
        return Err(StationError::NoSoundings { file: origin.to_string() });
    };
    let (lat_deg, lon_deg) = check_position(station.lat_deg, station.lon_deg).map_err(at(line))?;
    let raw = RawSounding { line, time: station.time, id: station.id.to_string(), lat_deg, lon_deg, levels, cut };
    select(origin, text.clone(), vec![raw], Some(station.time))
}

/// The unit fault of a needed column.
fn unit_fault(name: &str) -> &'static str {
    match name {
        "HGHT" => "the unit m under HGHT",
        "DRCT" => "the unit deg under DRCT",
        _ => "the unit knot under SKNT",
    }
}

#[cfg(test)]
mod tests;
