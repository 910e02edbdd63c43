//! What the station-sounding readers of other archives (`igra2.rs`, `wyoming.rs`) share: the UTC time of
//! a sounding and the choice of one sounding by time, the errors, and the turning of a sounding's levels
//! into a [`Station`] profile.
//!
//! **Profiles.** A level is kept when it has both a height and a wind. The levels are then ordered by
//! height (a stable sort: archives list pressure levels first and append height-only wind levels, so the
//! file order is not the height order), and of levels at the same height the first in the file is kept
//! (the later ones are dropped). Heights stay as the archive gives them, geopotential metres, as in the
//! project's CSV; the scenario's `wind.heights` converts them.

use super::sounding::{Level, Soundings, Station, MAX_HEIGHT_M, MAX_WIND_SPEED_MPS};
use chrono::{NaiveDate, NaiveDateTime, NaiveTime};
use std::fmt;
use thiserror::Error;

/// A UTC timestamp to the second, e.g. the nominal time of a sounding. Written and read as RFC 3339,
/// `2010-12-09T12:00:00Z` (an input with another offset is converted to UTC).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct UtcTime(NaiveDateTime);

impl UtcTime {
    /// The time `year-month-day hour:minute:second` UTC, or `None` when it is not a calendar time.
    pub fn from_parts(year: i32, month: u8, day: u8, hour: u8, minute: u8, second: u8) -> Option<UtcTime> {
        let date = NaiveDate::from_ymd_opt(year, u32::from(month), u32::from(day))?;
        let time = NaiveTime::from_hms_opt(u32::from(hour), u32::from(minute), u32::from(second))?;
        Some(UtcTime(NaiveDateTime::new(date, time)))
    }

    /// The same instant as a chrono UTC time (the forecasts' time type).
    pub fn to_chrono(self) -> chrono::DateTime<chrono::Utc> {
        self.0.and_utc()
    }

    /// `YYYY-MM-DD HH:MM:SS` (UTC), as the Wyoming reply writes it.
    pub(crate) fn parse_plain(text: &str) -> Option<UtcTime> {
        NaiveDateTime::parse_from_str(text, "%Y-%m-%d %H:%M:%S").ok().map(UtcTime)
    }
}

/// An RFC 3339 text that is not a time.
#[derive(Debug, Error, PartialEq)]
#[error("{text:?} is not an RFC 3339 time such as \"2010-12-09T12:00:00Z\"")]
pub struct UtcTimeParseError {
    /// The text given.
    pub text: String,
}

impl std::str::FromStr for UtcTime {
    type Err = UtcTimeParseError;
    fn from_str(text: &str) -> Result<UtcTime, UtcTimeParseError> {
        let t = chrono::DateTime::parse_from_rfc3339(text.trim())
            .map_err(|_| UtcTimeParseError { text: text.to_string() })?
            .naive_utc();
        Ok(UtcTime(t))
    }
}

impl fmt::Display for UtcTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0.format("%Y-%m-%dT%H:%M:%SZ"))
    }
}

impl<'de> serde::Deserialize<'de> for UtcTime {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<UtcTime, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// The times of the soundings in a file, in file order; shown as a comma-separated list.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeList(pub Vec<UtcTime>);

impl fmt::Display for TimeList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, t) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{t}")?;
        }
        Ok(())
    }
}

/// What is wrong with one record (line) of a station file.
#[derive(Debug, Error, PartialEq)]
pub enum Fault {
    /// Not valid text where the format is ASCII.
    #[error("the record is not ASCII text")]
    NotAscii,
    /// A header record was expected.
    #[error("expected a header record (a line starting with `#`)")]
    NotHeader,
    /// The record is shorter than its format: the file was cut.
    #[error("the {record} record is cut: {len} characters where the format has {needed}")]
    Cut {
        /// Which kind of record.
        record: &'static str,
        /// Its length (trailing blanks removed).
        len: usize,
        /// The format's length.
        needed: usize,
    },
    /// A fixed-width integer column holds something else.
    #[error("{column} (columns {first}–{last}) is not an integer: {text:?}")]
    NotInteger {
        /// Column name, as in the format description.
        column: &'static str,
        /// First column, 1-based.
        first: usize,
        /// Last column, 1-based.
        last: usize,
        /// Its text.
        text: String,
    },
    /// A quality-flag column holds an unknown flag.
    #[error("{column} (column {at}) is not a quality flag (blank, A or B): {flag:?}")]
    BadFlag {
        /// Column name.
        column: &'static str,
        /// 1-based column.
        at: usize,
        /// The character found.
        flag: char,
    },
    /// A CSV field that should be a number.
    #[error("{column} is not a number: {text:?}")]
    NotNumber {
        /// Column name, as in the file's header.
        column: String,
        /// Its text.
        text: String,
    },
    /// A value outside what it can be.
    #[error("{column} = {value} is outside {min} … {max}")]
    OutOfRange {
        /// Column name (with the unit of the value shown).
        column: &'static str,
        /// The value, in that unit.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A date and hour that is no UTC time.
    #[error("the date {text} is not a UTC time")]
    BadTime {
        /// The date as the file gives it.
        text: String,
    },
    /// A CSV row with the wrong number of fields.
    #[error("expected {expected} comma-separated fields, found {found}")]
    FieldCount {
        /// Fields of the header.
        expected: usize,
        /// Fields of this row.
        found: usize,
    },
    /// A CSV header without a column the reader needs.
    #[error("the header has no column {column:?}")]
    MissingColumn {
        /// The column name.
        column: &'static str,
    },
    /// A line that is not what the layout has there (a Wyoming TEXT:LIST table's rules and units).
    #[error("expected {expected}")]
    Layout {
        /// What the line should be.
        expected: &'static str,
    },
    /// The file does not end with a line end, so its last record may be cut.
    #[error("the last record has no line end: the file is cut")]
    NoFinalNewline,
}

/// Errors reading a station file of IGRA2 or the University of Wyoming. Each names the file, and the line
/// when one is at fault.
#[derive(Debug, Error, PartialEq)]
pub enum StationError {
    /// One record cannot be read.
    #[error("{file}:{line}: {fault}")]
    Record {
        /// File.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        fault: Fault,
    },
    /// A header promises a number of levels that does not follow it.
    #[error("{file}:{header_line}: the header promises {promised} level records, but {found} follow (up to line {end_line})")]
    LevelCount {
        /// File.
        file: String,
        /// 1-based line of the header.
        header_line: usize,
        /// Levels the header gives.
        promised: usize,
        /// Level records that follow before the next header or the end.
        found: usize,
        /// The last line read for this sounding.
        end_line: usize,
    },
    /// No sounding at all.
    #[error("{file}: no sounding in the file")]
    NoSoundings {
        /// File.
        file: String,
    },
    /// Several soundings and no time chosen.
    #[error("{file}: holds {} soundings ({available}); choose one with `wind.time`", available.0.len())]
    TimeRequired {
        /// File.
        file: String,
        /// Their times.
        available: TimeList,
    },
    /// The chosen time is not in the file.
    #[error("{file}: no sounding at {wanted} (available: {available})")]
    NoSuchTime {
        /// File.
        file: String,
        /// The time asked for.
        wanted: UtcTime,
        /// The times in the file.
        available: TimeList,
    },
    /// Two soundings of the file have the chosen time.
    #[error("{file}: lines {first_line} and {second_line} both start a sounding at {time}")]
    DuplicateTime {
        /// File.
        file: String,
        /// The time.
        time: UtcTime,
        /// Line of the first.
        first_line: usize,
        /// Line of the second.
        second_line: usize,
    },
    /// The chosen sounding has no level with both a height and a wind.
    #[error("{file}:{line}: the sounding at {time} has no level with both a height and a wind")]
    NoLevels {
        /// File.
        file: String,
        /// Line where the sounding starts.
        line: usize,
        /// Its time.
        time: UtcTime,
    },
}

/// One sounding of a station file, read and checked: where it starts, its time, station and levels.
#[derive(Debug)]
pub(crate) struct RawSounding {
    /// 1-based line where it starts (the header, or the first row).
    pub line: usize,
    /// Its time.
    pub time: UtcTime,
    /// Station id.
    pub id: String,
    /// Station latitude, degrees north.
    pub lat_deg: f64,
    /// Station longitude, degrees east.
    pub lon_deg: f64,
    /// Levels with both a height and a wind, in file order.
    pub levels: Vec<Level>,
    /// When the end of the file cuts this sounding: the error to give if it is chosen.
    pub cut: Option<StationError>,
}

/// `value` unless it lies outside `min ..= max`.
pub(crate) fn within(column: &'static str, value: f64, min: f64, max: f64) -> Result<f64, Fault> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(Fault::OutOfRange { column, value, min, max })
    }
}

/// Checks a level's height (m) against [`MAX_HEIGHT_M`].
pub(crate) fn check_height_m(column: &'static str, height_m: f64) -> Result<f64, Fault> {
    within(column, height_m, -MAX_HEIGHT_M, MAX_HEIGHT_M)
}

/// Checks a wind speed (m/s) against [`MAX_WIND_SPEED_MPS`].
pub(crate) fn check_speed_mps(column: &'static str, speed_mps: f64) -> Result<f64, Fault> {
    within(column, speed_mps, 0.0, MAX_WIND_SPEED_MPS)
}

/// Checks a station position.
pub(crate) fn check_position(lat_deg: f64, lon_deg: f64) -> Result<(f64, f64), Fault> {
    Ok((within("latitude (deg)", lat_deg, -90.0, 90.0)?, within("longitude (deg)", lon_deg, -180.0, 180.0)?))
}

/// The times of `soundings`, in file order.
pub(crate) fn times(soundings: &[RawSounding]) -> Vec<UtcTime> {
    soundings.iter().map(|s| s.time).collect()
}

/// Picks the sounding at `wanted` (or the only one when `wanted` is `None`) and turns it into
/// [`Soundings`] of one station, the levels ordered as the module doc says. `text` is the whole file.
pub(crate) fn select(
    file: &str,
    text: String,
    soundings: Vec<RawSounding>,
    wanted: Option<UtcTime>,
) -> Result<Soundings, StationError> {
    let available = || TimeList(times(&soundings));
    let index = match wanted {
        None if soundings.len() == 1 => 0,
        None if soundings.is_empty() => return Err(StationError::NoSoundings { file: file.to_string() }),
        None => return Err(StationError::TimeRequired { file: file.to_string(), available: available() }),
        Some(t) => {
            let mut at = soundings.iter().enumerate().filter(|(_, s)| s.time == t);
            let (first, _) = at.next().ok_or_else(|| StationError::NoSuchTime {
                file: file.to_string(),
                wanted: t,
                available: available(),
            })?;
            if let Some((_, second)) = at.next() {
                return Err(StationError::DuplicateTime {
                    file: file.to_string(),
                    time: t,
                    first_line: soundings[first].line,
                    second_line: second.line,
                });
            }
            first
        }
    };
    let chosen =
        soundings.into_iter().nth(index).ok_or_else(|| StationError::NoSoundings { file: file.to_string() })?;
    if let Some(cut) = chosen.cut {
        return Err(cut);
    }
    let levels = height_profile(chosen.levels);
    if levels.is_empty() {
        return Err(StationError::NoLevels { file: file.to_string(), line: chosen.line, time: chosen.time });
    }
    let station = Station { id: chosen.id, lat_deg: chosen.lat_deg, lon_deg: chosen.lon_deg, levels };
    Ok(Soundings { origin: file.to_string(), text, stations: vec![station] })
}

/// The levels ordered by height, strictly increasing: a stable sort, then of equal heights the first in
/// file order is kept.
fn height_profile(mut levels: Vec<Level>) -> Vec<Level> {
    levels.sort_by(|a, b| a.height_m.total_cmp(&b.height_m));
    levels.dedup_by(|later, kept| later.height_m == kept.height_m);
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn rfc3339_round_trip_and_offsets() {
        let t: UtcTime = "2010-12-09T12:00:00Z".parse().unwrap();
        assert_eq!(t, UtcTime::from_parts(2010, 12, 9, 12, 0, 0).unwrap());
        assert_eq!(t.to_string(), "2010-12-09T12:00:00Z");
        // 13:30 at +01:30 is 12:00 UTC.
        assert_eq!("2010-12-09T13:30:00+01:30".parse::<UtcTime>().unwrap(), t);
        assert!("2010-12-09 12:00".parse::<UtcTime>().is_err());
        assert!(UtcTime::from_parts(2010, 2, 29, 0, 0, 0).is_none(), "2010 is no leap year");
        assert!(UtcTime::from_parts(2010, 6, 1, 24, 0, 0).is_none());
    }

    #[test]
    fn profile_sorts_and_keeps_the_first_of_equal_heights() {
        let level = |h: f64, e: f64| Level { height_m: h, wind_mps: Vector2::new(e, 0.0) };
        let out = height_profile(vec![level(300.0, 1.0), level(100.0, 2.0), level(300.0, 3.0), level(200.0, 4.0)]);
        let got: Vec<(f64, f64)> = out.iter().map(|l| (l.height_m, l.wind_mps.x)).collect();
        assert_eq!(got, vec![(100.0, 2.0), (200.0, 4.0), (300.0, 1.0)]);
    }
}
