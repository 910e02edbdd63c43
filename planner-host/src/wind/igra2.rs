//! IGRA2 (NOAA NCEI's Integrated Global Radiosonde Archive, version 2) station files as soundings:
//! the raw sounding format ("data", `…-data.txt`) and the derived-parameters format (`…-drvd.txt`).
//!
//! Our reading of the two fixed-width formats (NCEI's `igra2-data-format.txt` and
//! `igra2-derived-format.txt`; columns 1-based and inclusive). A file is a sequence of soundings, each a
//! header record starting with `#` followed by NUMLEV level records.
//!
//! - **Header, both formats**: ID 2–12, YEAR 14–17, MONTH 19–20, DAY 22–23, HOUR 25–26 (the nominal
//!   hour, UTC; 99 = missing), RELTIME 28–31 (launch HHMM), NUMLEV 33–36. Data format only: P_SRC 38–45,
//!   NP_SRC 47–54, LAT 56–62 and LON 64–71 (degrees × 10⁴): 71 characters. The derived header carries
//!   no position (PW 38–43 … CIN 152–157, twenty 6-wide integers: 157 characters), so the caller gives
//!   the station's position ([`Igra2Kind::Derived`]).
//! - **Data level**: LVLTYP1 1, LVLTYP2 2, ETIME 4–8, PRESS 10–15 (Pa), PFLAG 16, GPH 17–21
//!   (geopotential m), ZFLAG 22, TEMP 23–27, TFLAG 28, RH 29–33, DPDP 35–39, WDIR 41–45 (degrees, FROM),
//!   WSPD 47–51 (m/s × 10): 51 characters. -9999 is missing and -8888 removed by quality control; a flag
//!   is blank, `A` or `B` (which checks the value passed). Pressure levels come first, then the
//!   height-only wind levels (LVLTYP1 = 3), so the file order is not the height order.
//! - **Derived level**: nineteen 7-wide integers, one blank apart: PRESS 1–7, REPGPH 9–15 and CALCGPH
//!   17–23 (reported and calculated geopotential m), TEMP … RHGRAD, UWND 113–119, UWDGRAD, VWND
//!   129–135 (m/s × 10, the way the air moves: east and north), VWNDGRAD, N 145–151: 151 characters;
//!   -99999 is missing.
//!
//! What we take: the sounding's time is YEAR-MONTH-DAY HOUR:00 UTC (the nominal time). The height is GPH
//! (data) or REPGPH, else CALCGPH (derived), geopotential metres as in the project's CSV. The wind is
//! WSPD/10 from WDIR through [`wind_from_report`] (data) or (UWND, VWND)/10 as it is (derived). A level
//! without a height or a wind is skipped; the rest are ordered as `station_source` says (equal heights:
//! the first in the file is kept). Every record of the file is read and checked, not only the chosen
//! sounding's: a cut record, a non-integer in any numeric column, an unknown flag, or a header whose
//! NUMLEV does not match the records that follow is one error naming the file and line. One exception:
//! the end of the file may cut its **last** sounding (fewer records than NUMLEV, or a last record cut
//! short), as downloads and archive extracts are cut; that sounding is still listed, and choosing it is
//! that error. Both real files of `planner-host/tests/data` end so: their third header has no records.

use super::sounding::{wind_from_report, Level, Soundings};
use super::station_source::{
    check_height_m, check_position, check_speed_mps, select, times, within, Fault, RawSounding, StationError, UtcTime,
};
use nalgebra::Vector2;

/// Which of the two IGRA2 formats a file is in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Igra2Kind {
    /// The raw sounding format; the station position is in every header.
    Data,
    /// The derived-parameters format, whose headers carry no position: the station's is given here.
    Derived {
        /// Station latitude, degrees north.
        lat_deg: f64,
        /// Station longitude, degrees east.
        lon_deg: f64,
    },
}

/// A fixed-width column: name and 1-based inclusive bounds.
type Col = (&'static str, usize, usize);

const ID: Col = ("ID", 2, 12);
const YEAR: Col = ("YEAR", 14, 17);
const MONTH: Col = ("MONTH", 19, 20);
const DAY: Col = ("DAY", 22, 23);
const HOUR: Col = ("HOUR", 25, 26);
const RELTIME: Col = ("RELTIME", 28, 31);
const NUMLEV: Col = ("NUMLEV", 33, 36);
const LAT: Col = ("LAT", 56, 62);
const LON: Col = ("LON", 64, 71);
const DATA_HEADER_LEN: usize = 71;
const DERIVED_HEADER_LEN: usize = 157;

const DATA_INTEGERS: [Col; 10] = [
    ("LVLTYP1", 1, 1),
    ("LVLTYP2", 2, 2),
    ("ETIME", 4, 8),
    ("PRESS", 10, 15),
    ("GPH", 17, 21),
    ("TEMP", 23, 27),
    ("RH", 29, 33),
    ("DPDP", 35, 39),
    ("WDIR", 41, 45),
    ("WSPD", 47, 51),
];
const DATA_FLAGS: [(&str, usize); 3] = [("PFLAG", 16), ("ZFLAG", 22), ("TFLAG", 28)];
const DATA_LEVEL_LEN: usize = 51;

const DERIVED_NAMES: [&str; 19] = [
    "PRESS",
    "REPGPH",
    "CALCGPH",
    "TEMP",
    "TEMPGRAD",
    "PTEMP",
    "PTEMPGRAD",
    "VTEMP",
    "VPTEMP",
    "VAPPRESS",
    "SATVAP",
    "REPRH",
    "CALCRH",
    "RHGRAD",
    "UWND",
    "UWDGRAD",
    "VWND",
    "VWNDGRAD",
    "N",
];
const DERIVED_LEVEL_LEN: usize = 151;

/// The missing and removed markers of both formats (no real height or tenth-of-m/s wind takes them).
fn present(v: i64) -> Option<i64> {
    (!matches!(v, -99999 | -9999 | -8888)).then_some(v)
}

/// The text of column `col` of `record` (ASCII, long enough: checked before).
fn text(record: &str, (_, first, last): Col) -> &str {
    &record[first - 1..last]
}

/// The integer in column `col`.
fn int(record: &str, col: Col) -> Result<i64, Fault> {
    let t = text(record, col);
    t.trim().parse::<i64>().map_err(|_| Fault::NotInteger { column: col.0, first: col.1, last: col.2, text: t.into() })
}

/// The record without trailing blanks, if ASCII and at least `needed` long.
fn record<'a>(raw: &'a str, kind: &'static str, needed: usize) -> Result<&'a str, Fault> {
    if !raw.is_ascii() {
        return Err(Fault::NotAscii);
    }
    let r = raw.trim_end();
    if r.len() < needed {
        return Err(Fault::Cut { record: kind, len: r.len(), needed });
    }
    Ok(r)
}

/// `year-month-day hour:00` UTC, if a calendar time.
fn calendar_hour(year: i64, month: i64, day: i64, hour: i64) -> Option<UtcTime> {
    UtcTime::from_parts(
        year.try_into().ok()?,
        month.try_into().ok()?,
        day.try_into().ok()?,
        hour.try_into().ok()?,
        0,
        0,
    )
}

/// A header: the sounding's time, station id, position (data format) and NUMLEV.
fn header(raw: &str, kind: Igra2Kind) -> Result<(UtcTime, String, (f64, f64), usize), Fault> {
    if !raw.starts_with('#') {
        return Err(Fault::NotHeader);
    }
    let needed = match kind {
        Igra2Kind::Data => DATA_HEADER_LEN,
        Igra2Kind::Derived { .. } => DERIVED_HEADER_LEN,
    };
    let r = record(raw, "header", needed)?;
    let [year, month, day, hour] = [YEAR, MONTH, DAY, HOUR].map(|c| int(r, c));
    let (year, month, day, hour) = (year?, month?, day?, hour?);
    int(r, RELTIME)?;
    let numlev = int(r, NUMLEV)?;
    let date = format!("{year:04}-{month:02}-{day:02} {hour:02} h");
    let time = calendar_hour(year, month, day, hour).ok_or(Fault::BadTime { text: date })?;
    let numlev = usize::try_from(numlev).map_err(|_| Fault::OutOfRange {
        column: "NUMLEV",
        value: numlev as f64,
        min: 0.0,
        max: 9999.0,
    })?;
    let position = match kind {
        Igra2Kind::Data => {
            let (lat, lon) = (int(r, LAT)?, int(r, LON)?);
            check_position(lat as f64 / 1e4, lon as f64 / 1e4)?
        }
        Igra2Kind::Derived { lat_deg, lon_deg } => {
            // The derived header's twenty integer columns after NUMLEV, 6 wide from column 38.
            for k in 0..20 {
                int(r, ("derived header value", 38 + 6 * k, 43 + 6 * k))?;
            }
            check_position(lat_deg, lon_deg)?
        }
    };
    Ok((time, text(r, ID).trim().to_string(), position, numlev))
}

/// A data-format level: its level, when it has a height and a wind.
fn data_level(raw: &str) -> Result<Option<Level>, Fault> {
    let r = record(raw, "level", DATA_LEVEL_LEN)?;
    let mut v = [0i64; 10];
    for (slot, col) in v.iter_mut().zip(DATA_INTEGERS) {
        *slot = int(r, col)?;
    }
    for (column, at) in DATA_FLAGS {
        let flag = char::from(r.as_bytes()[at - 1]);
        if !matches!(flag, ' ' | 'A' | 'B') {
            return Err(Fault::BadFlag { column, at, flag });
        }
    }
    let (Some(gph), Some(wdir), Some(wspd)) = (present(v[4]), present(v[8]), present(v[9])) else {
        return Ok(None);
    };
    let height_m = check_height_m("GPH (m)", gph as f64)?;
    let from_deg = within("WDIR (deg)", wdir as f64, 0.0, 360.0)?;
    let speed_mps = check_speed_mps("WSPD (m/s)", wspd as f64 / 10.0)?;
    Ok(Some(Level { height_m, wind_mps: wind_from_report(speed_mps, from_deg) }))
}

/// A derived-format level: its level, when it has a height and a wind.
fn derived_level(raw: &str) -> Result<Option<Level>, Fault> {
    let r = record(raw, "level", DERIVED_LEVEL_LEN)?;
    let mut v = [0i64; 19];
    for (k, slot) in v.iter_mut().enumerate() {
        *slot = int(r, (DERIVED_NAMES[k], 1 + 8 * k, 7 + 8 * k))?;
    }
    let (Some(gph), Some(u), Some(w)) = (present(v[1]).or(present(v[2])), present(v[14]), present(v[16])) else {
        return Ok(None);
    };
    let height_m = check_height_m("REPGPH/CALCGPH (m)", gph as f64)?;
    let wind_mps = Vector2::new(u as f64 / 10.0, w as f64 / 10.0);
    check_speed_mps("|(UWND, VWND)| (m/s)", wind_mps.norm())?;
    Ok(Some(Level { height_m, wind_mps }))
}

/// Every sounding of the file, read and checked; a sounding the end of the file cuts is kept, marked.
fn read(file: &str, text: &str, kind: Igra2Kind) -> Result<Vec<RawSounding>, StationError> {
    let at = |line: usize| move |fault: Fault| StationError::Record { file: file.to_string(), line, fault };
    let level = match kind {
        Igra2Kind::Data => data_level,
        Igra2Kind::Derived { .. } => derived_level,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty()).peekable();
    let mut soundings = Vec::new();
    while let Some((line, raw)) = lines.next() {
        let (time, id, (lat_deg, lon_deg), promised) = header(raw, kind).map_err(at(line))?;
        let mut sounding = RawSounding { line, time, id, lat_deg, lon_deg, levels: Vec::new(), cut: None };
        let (mut found, mut end_line) = (0, line);
        while let Some(&(l, raw)) = lines.peek() {
            if raw.starts_with('#') {
                break;
            }
            lines.next();
            (found, end_line) = (found + 1, l);
            if found > promised {
                continue;
            }
            match level(raw) {
                Ok(kept) => sounding.levels.extend(kept),
                // The file's very last record, cut short: the end of the file cut this sounding.
                Err(fault @ Fault::Cut { .. }) if lines.peek().is_none() => {
                    sounding.cut = Some(at(l)(fault));
                }
                Err(fault) => return Err(at(l)(fault)),
            }
        }
        if found != promised && sounding.cut.is_none() {
            let count =
                StationError::LevelCount { file: file.to_string(), header_line: line, promised, found, end_line };
            if found > promised || lines.peek().is_some() {
                return Err(count);
            }
            sounding.cut = Some(count);
        }
        soundings.push(sounding);
    }
    if soundings.is_empty() {
        return Err(StationError::NoSoundings { file: file.to_string() });
    }
    Ok(soundings)
}

/// The times of the soundings in an IGRA2 file, in file order (the whole file is checked).
pub fn list_times(origin: &str, text: &str, kind: Igra2Kind) -> Result<Vec<UtcTime>, StationError> {
    Ok(times(&read(origin, text, kind)?))
}

/// The sounding at `time` of an IGRA2 file as [`Soundings`] of one station (the only sounding when `time`
/// is `None`; with several, `None` is an error listing their times). `origin` names the file in errors;
/// `text` is kept whole for the fingerprint.
pub fn parse(origin: &str, text: String, kind: Igra2Kind, time: Option<UtcTime>) -> Result<Soundings, StationError> {
    let soundings = read(origin, &text, kind)?;
    select(origin, text, soundings, time)
}

#[cfg(test)]
mod tests;
