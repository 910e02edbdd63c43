use super::*;
use crate::wind::station_source::{Fault, StationError, TimeList};

const REPLY: &str = include_str!("../../../tests/data/wyoming-boi-2010-12-09-12z.csv");
const WINDS: &str = include_str!("../../../tests/data/wyoming-boi-2010-12-09-12z-winds.csv");
const FILE: &str = "boi.csv";

fn t(text: &str) -> UtcTime {
    text.parse().unwrap()
}

fn reply(text: &str, time: Option<UtcTime>) -> Result<Soundings, StationError> {
    parse_csv(FILE, text.to_string(), "KBOI", time)
}

#[test]
fn the_reply_matches_the_projects_csv_of_the_same_sounding() {
    let ours = reply(REPLY, None).unwrap();
    let csv = Soundings::parse("winds.csv", WINDS.to_string(), &[]).unwrap();
    assert_eq!(ours.stations.len(), 1);
    let (a, b) = (&ours.stations[0], &csv.stations[0]);
    assert_eq!((a.id.as_str(), a.lat_deg, a.lon_deg), (b.id.as_str(), b.lat_deg, b.lon_deg));
    // 132 rows, of which the top one (7.5 hPa, 32 485 m) has no wind: 131 levels, as in winds.csv.
    assert_eq!((a.levels.len(), b.levels.len()), (131, 131));
    for (x, y) in a.levels.iter().zip(&b.levels) {
        // Both carry the same one-decimal speeds and whole degrees, so the vectors agree to rounding
        // of the arithmetic only.
        assert_eq!(x.height_m, y.height_m);
        assert!((x.wind_mps - y.wind_mps).norm() < 1e-12, "at {} m: {} vs {}", x.height_m, x.wind_mps, y.wind_mps);
    }
}

#[test]
fn levels_match_the_raw_rows() {
    let s = reply(REPLY, None).unwrap();
    let levels = &s.stations[0].levels;
    // Line 2: `2010-12-09 11:06:00,-116.2100,43.5600, 919.0,  874, …, 4.10,240, 1.5`: 874 m, FROM 240°,
    // 1.5 m/s; east = −1.5·sin 240° = −1.5·(−0.8660254) = 1.299038, north = −1.5·cos 240° = −1.5·(−0.5) = 0.75.
    let first = levels[0];
    assert_eq!(first.height_m, 874.0);
    assert!((first.wind_mps.x - 1.299038).abs() < 1e-6 && (first.wind_mps.y - 0.75).abs() < 1e-12);
    // Line 132: `…,   7.7,32309,…, 0.02,310,10.3`: FROM 310°, 10.3 m/s; east = −10.3·sin 310° =
    // −10.3·(−0.7660444) = 7.890257, north = −10.3·cos 310° = −10.3·0.6427876 = −6.620712. Line 133
    // (`   7.5,32485,…, 0.02,   ,    `) has no wind, so 32 309 m is the top.
    let top = *levels.last().unwrap();
    assert_eq!(top.height_m, 32309.0);
    assert!((top.wind_mps.x - 7.890257).abs() < 1e-6 && (top.wind_mps.y + 6.620712).abs() < 1e-6);
    // Position from the first row: latitude 43.5600, longitude -116.2100.
    assert_eq!((s.stations[0].lat_deg, s.stations[0].lon_deg), (43.56, -116.21));
}

#[test]
fn the_time_is_the_launch_time_in_the_reply() {
    let launch = t("2010-12-09T11:06:00Z");
    assert_eq!(list_times(FILE, REPLY).unwrap(), vec![launch]);
    assert!(reply(REPLY, Some(launch)).is_ok());
    // The nominal 12 UTC is not in the file: the error says which time is.
    let err = reply(REPLY, Some(t("2010-12-09T12:00:00Z"))).unwrap_err();
    assert_eq!(err.to_string(), "boi.csv: no sounding at 2010-12-09T12:00:00Z (available: 2010-12-09T11:06:00Z)");
    // Two replies one after the other (the second stamped 23:05): two soundings, a time is needed.
    let later = REPLY.lines().skip(1).map(|l| l.replacen("2010-12-09 11:06:00", "2010-12-09 23:05:00", 1) + "\n");
    let both: String = REPLY.to_string() + &later.collect::<String>();
    let times = list_times(FILE, &both).unwrap();
    assert_eq!(times, vec![launch, t("2010-12-09T23:05:00Z")]);
    assert_eq!(
        reply(&both, None).unwrap_err(),
        StationError::TimeRequired { file: FILE.into(), available: TimeList(times.clone()) }
    );
    let second = reply(&both, Some(times[1])).unwrap();
    assert_eq!(second.stations[0].levels.len(), 131);
}

#[test]
fn a_reply_cut_in_the_middle_of_a_row_is_one_error() {
    // Cut inside line 100: the file no longer ends with a line end.
    let cut_at: usize = REPLY.lines().take(99).map(|l| l.len() + 1).sum::<usize>() + 40;
    let err = reply(&REPLY[..cut_at], None).unwrap_err();
    assert_eq!(err, StationError::Record { file: FILE.into(), line: 100, fault: Fault::NoFinalNewline });
    assert_eq!(err.to_string(), "boi.csv:100: the last record has no line end: the file is cut");
}

#[test]
fn garbage_and_missing_fields_are_one_error() {
    // Line 2's speed ` 1.5` becomes ` 1.x`.
    let bad = REPLY.replacen("4.10,240, 1.5\n", "4.10,240, 1.x\n", 1);
    assert_eq!(reply(&bad, None).unwrap_err().to_string(), "boi.csv:2: wind speed_m/s is not a number: \" 1.x\"");
    // Line 3 loses its last field.
    let short = REPLY.replacen("4.49,218, 2.1\n", "4.49,218\n", 1);
    assert_eq!(
        reply(&short, None).unwrap_err(),
        StationError::Record { file: FILE.into(), line: 3, fault: Fault::FieldCount { expected: 13, found: 12 } }
    );
    // A time that is no time on line 2.
    let when = REPLY.replacen("2010-12-09 11:06:00", "2010-12-32 11:06:00", 1);
    assert_eq!(
        reply(&when, None).unwrap_err().to_string(),
        "boi.csv:2: the date 2010-12-32 11:06:00 is not a UTC time"
    );
    // A header without the speed column.
    let header = REPLY.replacen("wind speed_m/s", "speed", 1);
    assert_eq!(reply(&header, None).unwrap_err().to_string(), "boi.csv:1: the header has no column \"wind speed_m/s\"");
    // A direction beyond 360°.
    let dir = REPLY.replacen("4.10,240, 1.5\n", "4.10,400, 1.5\n", 1);
    assert_eq!(reply(&dir, None).unwrap_err().to_string(), "boi.csv:2: wind direction_degree = 400 is outside 0 … 360");
    assert_eq!(reply("", None).unwrap_err(), StationError::NoSoundings { file: FILE.into() });
}
