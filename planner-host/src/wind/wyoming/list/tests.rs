use super::*;
use crate::wind::sounding::from_direction_deg;

const TABLE: &str = include_str!("../../../../tests/data/wyoming-boi-2010-12-09-12z-list.txt");
const REPLY: &str = include_str!("../../../../tests/data/wyoming-boi-2010-12-09-12z.csv");
const FILE: &str = "boi-list.txt";

fn boi() -> ListStation<'static> {
    ListStation { id: "KBOI", time: "2010-12-09T12:00:00Z".parse().unwrap(), lat_deg: 43.56, lon_deg: -116.21 }
}

fn table(text: &str) -> Result<Soundings, StationError> {
    parse_list(FILE, text.to_string(), &boi())
}

/// The same Boise sounding in the `TEXT:CSV` reply: every level of the table is one of the reply's, with
/// the same geopotential height and direction (whole metres and degrees in both), and the same speed to
/// the table's precision: whole knots (±0.5 kt = ±0.2572 m/s) against the reply's 0.1 m/s (±0.05).
#[test]
fn the_table_matches_the_csv_reply_of_the_same_sounding() {
    let list = table(TABLE).unwrap();
    let csv = super::super::parse_csv("boi.csv", REPLY.to_string(), "KBOI", None).unwrap();
    let (a, b) = (&list.stations[0], &csv.stations[0]);
    assert_eq!((a.id.as_str(), a.lat_deg, a.lon_deg), ("KBOI", 43.56, -116.21));
    // 134 rows: 1000 and 925 hPa (below the station, no wind) and 7.5 hPa (no wind) have none, so 131
    // levels — as many as the reply's rows with a wind.
    assert_eq!((a.levels.len(), b.levels.len()), (131, 131));
    let mut worst_mps: f64 = 0.0;
    for (x, y) in a.levels.iter().zip(&b.levels) {
        assert_eq!(x.height_m, y.height_m);
        let (dx, dy) = (from_direction_deg(x.wind_mps), from_direction_deg(y.wind_mps));
        let calm = x.wind_mps.norm() == 0.0 || y.wind_mps.norm() == 0.0;
        assert!(calm || (dx - dy).abs() < 1e-9, "at {} m: {dx}° vs {dy}°", x.height_m);
        let gap = (x.wind_mps.norm() - y.wind_mps.norm()).abs();
        assert!(gap <= 0.5 * KNOT_MPS + 0.05 + 1e-12, "at {} m: {gap} m/s", x.height_m);
        worst_mps = worst_mps.max(gap);
    }
    // The largest difference (python over both files' rows): at 15 348 m, 64 kt = 32.924 m/s against the
    // reply's 33.2 m/s, 0.2756 m/s, within the two roundings (a knot read as m/s would be off by 31 m/s).
    assert!((worst_mps - 0.275556).abs() < 1e-5, "{worst_mps}");
}

#[test]
fn levels_match_the_raw_rows() {
    let s = table(TABLE).unwrap();
    let first = s.stations[0].levels[0];
    // Line 7: `  919.0    874   -0.1   -0.2     99   4.12    240      3  279.7  291.3  280.4`: 874 m,
    // FROM 240°, 3 kt = 1.543333 m/s; east = −1.543333·sin 240° = 1.336566, north = −1.543333·cos 240° = 0.771667.
    assert_eq!(first.height_m, 874.0);
    assert!(
        (first.wind_mps.x - 1.336566).abs() < 1e-6 && (first.wind_mps.y - 0.771667).abs() < 1e-6,
        "{}",
        first.wind_mps
    );
    // The last with a wind, line 137: `    7.7  32309  -56.1                         310     20  871.6         871.6`.
    let last = s.stations[0].levels.last().unwrap();
    assert_eq!(last.height_m, 32309.0);
    assert!((last.wind_mps.norm() - 20.0 * 1852.0 / 3600.0).abs() < 1e-12);
    assert!((from_direction_deg(last.wind_mps) - 310.0).abs() < 1e-9);
}

#[test]
fn damaged_tables_are_one_error_naming_the_line() {
    let cases: Vec<(String, &str)> = vec![
        (
            TABLE.replacen("-----", "=====", 1),
            "boi-list.txt:1: expected a rule of dashes (the TEXT:LIST table starts with one)",
        ),
        (TABLE.replacen("SKNT", "SPED", 1), "boi-list.txt:2: the header has no column \"SKNT\""),
        (TABLE.replacen("knot", " m/s", 1), "boi-list.txt:3: expected the unit knot under SKNT"),
        (TABLE.replacen("  919.0    874", "  919.0    8x4", 1), "boi-list.txt:7: HGHT is not a number: \"8x4\""),
        (format!("{TABLE}</PRE><H3>Station information</H3>\n"), "boi-list.txt:140: PRES is not a number"),
        (TABLE.trim_end().to_string(), "boi-list.txt:138: the last record has no line end: the file is cut"),
        // Cut inside line 100's temperature (`-5` of `-59.7`), which alone would read as a number.
        (
            TABLE[..TABLE.match_indices('\n').nth(98).unwrap().0 + 18].to_string(),
            "boi-list.txt:100: the last record has no line end",
        ),
        (TABLE.lines().take(4).map(|l| format!("{l}\n")).collect(), "boi-list.txt: no sounding in the file"),
    ];
    for (text, expected) in cases {
        let err = table(&text).unwrap_err().to_string();
        assert!(err.starts_with(expected), "{expected}\n  got {err}");
    }
}
