use super::*;
use crate::wind::station_source::{Fault, StationError, TimeList};

const DATA: &str = include_str!("../../../tests/data/USM00070026-data.txt");
const DRVD: &str = include_str!("../../../tests/data/USM00070026-drvd.txt");
const DATA_FILE: &str = "USM00070026-data.txt";
const DRVD_FILE: &str = "USM00070026-drvd.txt";
/// Utqiagvik's position, from the data headers' LAT 712889 and LON -1567833 (degrees × 10⁴).
const DERIVED: Igra2Kind = Igra2Kind::Derived { lat_deg: 71.2889, lon_deg: -156.7833 };

fn t(text: &str) -> UtcTime {
    text.parse().unwrap()
}

fn data(time: &str) -> Soundings {
    parse(DATA_FILE, DATA.to_string(), Igra2Kind::Data, Some(t(time))).unwrap()
}

/// The level of the only station at `height_m` (exactly).
fn level_at(s: &Soundings, height_m: f64) -> Level {
    *s.stations[0].levels.iter().find(|l| l.height_m == height_m).expect("no level at that height")
}

fn close(got: Level, height_m: f64, east_mps: f64, north_mps: f64) {
    assert_eq!(got.height_m, height_m);
    assert!((got.wind_mps.x - east_mps).abs() < 1e-6, "east {} vs {east_mps}", got.wind_mps.x);
    assert!((got.wind_mps.y - north_mps).abs() < 1e-6, "north {} vs {north_mps}", got.wind_mps.y);
}

/// `text` with line `line` (1-based) replaced by `f(old line)`.
fn edit_line(text: &str, line: usize, f: impl Fn(&str) -> String) -> String {
    let mut out: Vec<String> = text.lines().map(str::to_string).collect();
    out[line - 1] = f(&out[line - 1]);
    out.join("\n") + "\n"
}

#[test]
fn data_levels_match_the_raw_lines() {
    let s = data("2010-06-01T00:00:00Z");
    let st = &s.stations[0];
    // Header, line 1: `#USM00070026 2010 06 01 00 2303  158 ncdc6301 ncdc6301  712889 -1567833`.
    assert_eq!((st.id.as_str(), st.lat_deg, st.lon_deg), ("USM00070026", 71.2889, -156.7833));
    // Line 2 (surface): `21     0 100980B   12     0B 1000     0    20    51`: GPH 12 m, FROM 20°,
    // 5.1 m/s; east = −5.1·sin 20° = −5.1·0.3420201 = −1.744303, north = −5.1·cos 20° = −5.1·0.9396926 = −4.792432.
    close(level_at(&s, 12.0), 12.0, -1.744303, -4.792432);
    // Line 51 (70 hPa): `10  6836   7000 18699B -449B   41   242   243    26`: GPH 18699, FROM 243°,
    // 2.6 m/s; east = −2.6·sin 243° = −2.6·(−0.8910065) = 2.316617, north = −2.6·cos 243° = −2.6·(−0.4539905) = 1.180375.
    close(level_at(&s, 18699.0), 18699.0, 2.316617, 1.180375);
    // Line 60, a height-only wind level after the pressure levels: `30   200  -9999   547 -9999 -9999 -9999    40    31`:
    // 547 m, FROM 40°, 3.1 m/s; east = −3.1·0.6427876 = −1.992642, north = −3.1·0.7660444 = −2.374738.
    close(level_at(&s, 547.0), 547.0, -1.992642, -2.374738);
    // Line 3: `10    12 100000    90B   -7B  936     9 -9999 -9999`: no wind, so no level at 90 m; line 59
    // `20 10718    980 31966B -334B   23   300 -9999 -9999` neither.
    assert!(st.levels.iter().all(|l| l.height_m != 90.0 && l.height_m != 31966.0));
    // Heights strictly increasing; 154 levels: counted independently with
    // awk 'substr($0,17,5), substr($0,41,5), substr($0,47,5) none of -9999/-8888' | sort -n | uniq | wc -l.
    assert!(st.levels.windows(2).all(|w| w[0].height_m < w[1].height_m));
    assert_eq!(st.levels.len(), 154);
    assert_eq!(s.text, DATA, "the whole file is kept for the fingerprint");
}

#[test]
fn derived_levels_match_the_raw_lines() {
    let s = parse(DRVD_FILE, DRVD.to_string(), DERIVED, Some(t("2014-09-10T00:00:00Z"))).unwrap();
    let st = &s.stations[0];
    assert_eq!((st.id.as_str(), st.lat_deg, st.lon_deg), ("USM00070026", 71.2889, -156.7833));
    // Line 2: ` 102095      15      15    2749 … UWND -60 … VWND -39 …`: REPGPH 15 m, u = −6.0, v = −3.9 m/s.
    close(level_at(&s, 15.0), 15.0, -6.0, -3.9);
    // Line 104 (50 hPa): `   5000   20700   20700    2205 …      72     -11       8      -4      18`:
    // 20 700 m, u = 7.2, v = 0.8 m/s.
    close(level_at(&s, 20700.0), 20700.0, 7.2, 0.8);
    // All 120 levels (NUMLEV 120) have a height and a wind.
    assert_eq!(st.levels.len(), 120);
    assert!(st.levels.windows(2).all(|w| w[0].height_m < w[1].height_m));
}

#[test]
fn every_sounding_is_listed_and_selectable() {
    let all = ["2010-06-01T00:00:00Z", "2010-06-01T12:00:00Z", "2010-06-02T00:00:00Z"].map(t);
    assert_eq!(list_times(DATA_FILE, DATA, Igra2Kind::Data).unwrap(), all.to_vec());
    // Line 161, the surface of 2010-06-01 12 UTC: `21     0 100840B   12   -17B 1000     0    20    72`:
    // 7.2 m/s FROM 20°: east = −7.2·0.3420201 = −2.462545, north = −7.2·0.9396926 = −6.765787.
    close(level_at(&data("2010-06-01T12:00:00Z"), 12.0), 12.0, -2.462545, -6.765787);
    close(level_at(&data("2010-06-01T00:00:00Z"), 12.0), 12.0, -1.744303, -4.792432);
    // Line 318, the file's last line, is the header of 2010-06-02 00 UTC promising 147 levels that the
    // file does not hold: listed, and choosing it is that error.
    let err = parse(DATA_FILE, DATA.to_string(), Igra2Kind::Data, Some(all[2])).unwrap_err();
    assert_eq!(
        err,
        StationError::LevelCount { file: DATA_FILE.into(), header_line: 318, promised: 147, found: 0, end_line: 318 }
    );
    let derived = list_times(DRVD_FILE, DRVD, DERIVED).unwrap();
    assert_eq!(derived, ["2014-09-10T00:00:00Z", "2014-09-10T12:00:00Z", "2014-09-11T00:00:00Z"].map(t).to_vec());
    // Line 123, the surface of 2014-09-10 12 UTC: ` 101890      15 … UWND -64 … VWND -43`.
    let second = parse(DRVD_FILE, DRVD.to_string(), DERIVED, Some(derived[1])).unwrap();
    close(level_at(&second, 15.0), 15.0, -6.4, -4.3);
}

#[test]
fn a_missing_time_lists_the_available_ones() {
    let available = TimeList(list_times(DATA_FILE, DATA, Igra2Kind::Data).unwrap());
    let none = parse(DATA_FILE, DATA.to_string(), Igra2Kind::Data, None).unwrap_err();
    assert_eq!(none, StationError::TimeRequired { file: DATA_FILE.into(), available: available.clone() });
    assert_eq!(
        none.to_string(),
        "USM00070026-data.txt: holds 3 soundings (2010-06-01T00:00:00Z, 2010-06-01T12:00:00Z, \
         2010-06-02T00:00:00Z); choose one with `wind.time`"
    );
    let wanted = t("2010-06-01T06:00:00Z");
    let absent = parse(DATA_FILE, DATA.to_string(), Igra2Kind::Data, Some(wanted)).unwrap_err();
    assert_eq!(absent, StationError::NoSuchTime { file: DATA_FILE.into(), wanted, available });
    assert!(absent.to_string().starts_with("USM00070026-data.txt: no sounding at 2010-06-01T06:00:00Z (available: "));
}

#[test]
fn a_single_sounding_needs_no_time() {
    // The first sounding alone: header line 1 and its 158 levels.
    let first: String = DATA.lines().take(159).map(|l| format!("{l}\n")).collect();
    let s = parse("one.txt", first, Igra2Kind::Data, None).unwrap();
    assert_eq!(s.stations[0].levels.len(), 154);
}

#[test]
fn a_record_cut_in_the_middle_is_one_error() {
    // The file cut inside line 250, a record of the second sounding (header line 160).
    let cut_at: usize = DATA.lines().take(249).map(|l| l.len() + 1).sum::<usize>() + 30;
    let cut = DATA[..cut_at].to_string();
    // The end of the file cuts only the second sounding: the first is whole and can be used.
    parse(DATA_FILE, cut.clone(), Igra2Kind::Data, Some(t("2010-06-01T00:00:00Z"))).unwrap();
    let err = parse(DATA_FILE, cut, Igra2Kind::Data, Some(t("2010-06-01T12:00:00Z"))).unwrap_err();
    assert_eq!(
        err,
        StationError::Record {
            file: DATA_FILE.into(),
            line: 250,
            fault: Fault::Cut { record: "level", len: 30, needed: 51 }
        }
    );
    assert_eq!(
        err.to_string(),
        "USM00070026-data.txt:250: the level record is cut: 30 characters where the format has 51"
    );
    // A record cut short in the middle of the file is an error whatever the time.
    let short = edit_line(DATA, 100, |l| l[..30].to_string());
    let err = parse(DATA_FILE, short, Igra2Kind::Data, Some(t("2010-06-01T12:00:00Z"))).unwrap_err();
    assert!(matches!(err, StationError::Record { line: 100, fault: Fault::Cut { record: "level", .. }, .. }));
    // So is a header cut short.
    let header_cut = edit_line(DATA, 160, |l| l[..40].to_string());
    let err = parse(DATA_FILE, header_cut, Igra2Kind::Data, Some(t("2010-06-01T00:00:00Z"))).unwrap_err();
    assert!(matches!(err, StationError::Record { line: 160, fault: Fault::Cut { record: "header", .. }, .. }));
}

#[test]
fn garbage_in_a_numeric_column_is_one_error() {
    // Line 51's WSPD `   26` (columns 47–51) becomes `  2x6`.
    let bad = edit_line(DATA, 51, |l| format!("{}  2x6 ", &l[..46]));
    let err = parse(DATA_FILE, bad, Igra2Kind::Data, Some(t("2010-06-01T12:00:00Z"))).unwrap_err();
    assert_eq!(err.to_string(), "USM00070026-data.txt:51: WSPD (columns 47–51) is not an integer: \"  2x6\"");
    // An unknown quality flag: line 2's ZFLAG (column 22) becomes `Z`.
    let flag = edit_line(DATA, 2, |l| format!("{}Z{}", &l[..21], &l[22..]));
    let err = parse(DATA_FILE, flag, Igra2Kind::Data, Some(t("2010-06-01T00:00:00Z"))).unwrap_err();
    assert_eq!(
        err,
        StationError::Record {
            file: DATA_FILE.into(),
            line: 2,
            fault: Fault::BadFlag { column: "ZFLAG", at: 22, flag: 'Z' }
        }
    );
    // Derived, line 104's VWND (columns 129–135) `      8` becomes `      ?`.
    let bad = edit_line(DRVD, 104, |l| format!("{}      ?{}", &l[..128], &l[135..]));
    let err = parse(DRVD_FILE, bad, DERIVED, Some(t("2014-09-10T00:00:00Z"))).unwrap_err();
    assert_eq!(err.to_string(), "USM00070026-drvd.txt:104: VWND (columns 129–135) is not an integer: \"      ?\"");
    // A year that is no calendar date: line 160's MONTH (columns 19–20) `06` becomes `13`.
    let month = edit_line(DATA, 160, |l| format!("{}13{}", &l[..18], &l[20..]));
    let err = list_times(DATA_FILE, &month, Igra2Kind::Data).unwrap_err();
    assert_eq!(err.to_string(), "USM00070026-data.txt:160: the date 2010-13-01 12 h is not a UTC time");
}

#[test]
fn a_header_promising_other_counts_is_one_error() {
    // Line 1 promises 159 levels instead of 158: the 159th record read is line 160, a header.
    let more = edit_line(DATA, 1, |l| format!("{} 159{}", &l[..32], &l[36..]));
    let err = list_times(DATA_FILE, &more, Igra2Kind::Data).unwrap_err();
    assert_eq!(
        err.to_string(),
        "USM00070026-data.txt:1: the header promises 159 level records, but 158 follow (up to line 159)"
    );
    // Line 160 promises 156 instead of 157: one record too many before line 318's header.
    let fewer = edit_line(DATA, 160, |l| format!("{} 156{}", &l[..32], &l[36..]));
    let err = parse(DATA_FILE, fewer, Igra2Kind::Data, Some(t("2010-06-01T00:00:00Z"))).unwrap_err();
    assert_eq!(
        err,
        StationError::LevelCount { file: DATA_FILE.into(), header_line: 160, promised: 156, found: 157, end_line: 317 }
    );
    // The file cut after line 250, at a record boundary: the second sounding is cut, the first is whole.
    let cut: String = DATA.lines().take(250).map(|l| format!("{l}\n")).collect();
    assert!(parse(DATA_FILE, cut.clone(), Igra2Kind::Data, Some(t("2010-06-01T00:00:00Z"))).is_ok());
    let err = parse(DATA_FILE, cut, Igra2Kind::Data, Some(t("2010-06-01T12:00:00Z"))).unwrap_err();
    assert_eq!(
        err.to_string(),
        "USM00070026-data.txt:160: the header promises 157 level records, but 90 follow (up to line 250)"
    );
}

#[test]
fn not_igra2_at_all() {
    let err = list_times("x.txt", "station,lat_deg\n", Igra2Kind::Data).unwrap_err();
    assert_eq!(err.to_string(), "x.txt:1: expected a header record (a line starting with `#`)");
    assert_eq!(
        list_times("x.txt", "\n", Igra2Kind::Data).unwrap_err(),
        StationError::NoSoundings { file: "x.txt".into() }
    );
    // The raw reader on a derived file: its header's columns 56–71 are no LAT and LON.
    assert!(list_times(DRVD_FILE, DRVD, Igra2Kind::Data).is_err());
    // The derived reader on a raw file: the 71-character header is cut for a 157-character one.
    let err = list_times(DATA_FILE, DATA, DERIVED).unwrap_err();
    assert!(matches!(
        err,
        StationError::Record { line: 1, fault: Fault::Cut { record: "header", len: 71, needed: 157 }, .. }
    ));
}
