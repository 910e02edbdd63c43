//! University of Wyoming upper-air soundings as soundings: the CSV reply of its sounding service
//! (`type=TEXT:CSV`).
//!
//! Our reading of the reply (there is no published format description; this is what the service sends,
//! e.g. `planner-host/tests/data/wyoming-boi-2010-12-09-12z.csv`): a header line of comma-separated
//! column names with their units, `time,longitude,latitude,pressure_hPa,geopotential height_m,…,wind
//! direction_degree,wind speed_m/s`, then one row per level, fields padded with blanks, a missing value
//! left blank. `time` is `YYYY-MM-DD HH:MM:SS` UTC, the balloon's **launch** time (11:06 for the 12 UTC
//! sounding of the example), the same on every row of a sounding; `geopotential height_m` is in
//! geopotential metres, the wind direction in degrees FROM, the speed in m/s. The reply names no station
//! (the station id is in the request), so the caller gives it.
//!
//! What we take: columns are found by name, so extra or reordered columns do not matter. Consecutive
//! rows with the same `time` are one sounding, so a file that concatenates replies holds several; its
//! time is that `time`. The station position is the sounding's first row (the launch site). A row
//! without a height, a direction or a speed is skipped; the rest are ordered as `station_source` says
//! (equal heights: the first in the file is kept). Every row is checked; a row with the wrong number of
//! fields or a field that is not a number is one error naming the file and line. The reply ends with a
//! line end: a file without one was cut, and the sounding of its last row is then cut (choosing it is
//! that error).

use super::sounding::{wind_from_report, Level, Soundings};
use super::station_source::{
    check_height_m, check_position, check_speed_mps, select, times, within, Fault, RawSounding, StationError, UtcTime,
};

/// The columns the reader needs, by their names in the reply's header.
const COLUMNS: [&str; 6] =
    ["time", "longitude", "latitude", "geopotential height_m", "wind direction_degree", "wind speed_m/s"];

/// The number in a field, `None` when blank.
fn number(column: &str, field: &str) -> Result<Option<f64>, Fault> {
    let t = field.trim();
    if t.is_empty() {
        return Ok(None);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(Fault::NotNumber { column: column.to_string(), text: field.to_string() }),
    }
}

/// The number in a field that must not be blank.
fn required(column: &str, field: &str) -> Result<f64, Fault> {
    number(column, field)?.ok_or_else(|| Fault::NotNumber { column: column.to_string(), text: field.to_string() })
}

/// What one row gives: its time, the position (latitude, longitude), and its level when it has a height
/// and a wind.
type Row = (UtcTime, (f64, f64), Option<Level>);

/// One row.
fn row(fields: &[&str], at: &[usize; 6]) -> Result<Row, Fault> {
    let [t, lon, lat, height, dir, speed] = at.map(|i| fields[i]);
    let time = UtcTime::parse_plain(t.trim()).ok_or_else(|| Fault::BadTime { text: t.trim().to_string() })?;
    let position = check_position(required(COLUMNS[2], lat)?, required(COLUMNS[1], lon)?)?;
    let (Some(h), Some(d), Some(s)) =
        (number(COLUMNS[3], height)?, number(COLUMNS[4], dir)?, number(COLUMNS[5], speed)?)
    else {
        return Ok((time, position, None));
    };
    let height_m = check_height_m("geopotential height_m", h)?;
    let from_deg = within("wind direction_degree", d, 0.0, 360.0)?;
    let speed_mps = check_speed_mps("wind speed_m/s", s)?;
    Ok((time, position, Some(Level { height_m, wind_mps: wind_from_report(speed_mps, from_deg) })))
}

/// Every sounding of the reply, read and checked; one the end of the file cuts is kept, marked.
fn read(file: &str, text: &str, station: &str) -> Result<Vec<RawSounding>, StationError> {
    let at = |line: usize| move |fault: Fault| StationError::Record { file: file.to_string(), line, fault };
    let body = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = body.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(StationError::NoSoundings { file: file.to_string() });
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut index = [0usize; 6];
    for (slot, column) in index.iter_mut().zip(COLUMNS) {
        *slot = names.iter().position(|n| *n == column).ok_or_else(|| at(1)(Fault::MissingColumn { column }))?;
    }
    let cut_at_end = !body.ends_with('\n');
    let mut lines = lines.peekable();
    let mut soundings: Vec<RawSounding> = Vec::new();
    while let Some((line, raw)) = lines.next() {
        if cut_at_end && lines.peek().is_none() {
            // The last row has no line end: it may be cut anywhere, so it is not read.
            if let Some(last) = soundings.last_mut() {
                last.cut = Some(at(line)(Fault::NoFinalNewline));
            }
            break;
        }
        let fields: Vec<&str> = raw.split(',').collect();
        if fields.len() != names.len() {
            return Err(at(line)(Fault::FieldCount { expected: names.len(), found: fields.len() }));
        }
        let (time, (lat_deg, lon_deg), level) = row(&fields, &index).map_err(at(line))?;
        if soundings.last().is_none_or(|s| s.time != time) {
            let id = station.to_string();
            soundings.push(RawSounding { line, time, id, lat_deg, lon_deg, levels: Vec::new(), cut: None });
        }
        if let (Some(s), Some(level)) = (soundings.last_mut(), level) {
            s.levels.push(level);
        }
    }
    if soundings.is_empty() {
        return Err(StationError::NoSoundings { file: file.to_string() });
    }
    Ok(soundings)
}

/// The times of the soundings in a Wyoming CSV reply, in file order (the whole file is checked).
pub fn list_times(origin: &str, text: &str) -> Result<Vec<UtcTime>, StationError> {
    Ok(times(&read(origin, text, "")?))
}

/// The sounding at `time` of a Wyoming CSV reply as [`Soundings`] of one station named `station` (the
/// only sounding when `time` is `None`; with several, `None` is an error listing their times). `origin`
/// names the file in errors; `text` is kept whole for the fingerprint.
pub fn parse_csv(origin: &str, text: String, station: &str, time: Option<UtcTime>) -> Result<Soundings, StationError> {
    let soundings = read(origin, &text, station)?;
    select(origin, text, soundings, time)
}

pub mod list;

#[cfg(test)]
mod tests;
