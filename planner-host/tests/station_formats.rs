//! The station formats of other archives (IGRA2 raw and derived, the University of Wyoming's CSV reply
//! and TEXT:LIST table)
//! through the scenario and the binary (`wind.format`, `wind.time`, `wind.stations`,
//! `wind.station_position_deg`): the same sounding in the Wyoming reply and in the project's CSV gives
//! the same gridded wind, IGRA2 soundings are chosen by time, and a missing choice is one line naming
//! the key. The readers themselves are checked against the raw lines in their unit tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name).display().to_string()
}

/// The default scenario moved to the station, with its `[wind]` table's first lines replaced by `wind`.
fn scenario(dir: &Path, name: &str, lat_deg: f64, lon_deg: f64, wind: &str) -> PathBuf {
    let default = String::from_utf8(Command::new(BIN).arg("scenario").output().unwrap().stdout).unwrap();
    let text = default.replacen("center_lat_deg = 35.6", &format!("center_lat_deg = {lat_deg}"), 1).replacen(
        "center_lon_deg = -96.3",
        &format!("center_lon_deg = {lon_deg}"),
        1,
    );
    let start = text.find("soundings = ").unwrap();
    let end = start + text[start..].find("kappa").unwrap();
    let text = format!("{}{wind}\n{}", &text[..start], &text[end..]);
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn wind_json(path: &Path) -> serde_json::Value {
    let out = Command::new(BIN).args(["wind", "--mode", "2d", "--json", "--scenario"]).arg(path).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn one_line_error(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    text
}

#[test]
fn the_wyoming_reply_and_the_project_csv_of_one_sounding_give_the_same_wind() {
    let dir = tempfile::tempdir().unwrap();
    let wyoming = scenario(
        dir.path(),
        "wyoming.toml",
        43.56,
        -116.21,
        &format!(
            "soundings = {:?}\nformat = \"wyoming-csv\"\nstations = [\"KBOI\"]\ntime = \"2010-12-09T11:06:00Z\"",
            data("wyoming-boi-2010-12-09-12z.csv")
        ),
    );
    let csv = scenario(
        dir.path(),
        "csv.toml",
        43.56,
        -116.21,
        &format!("soundings = {:?}\nstations = [\"KBOI\"]", data("wyoming-boi-2010-12-09-12z-winds.csv")),
    );
    let (a, b) = (wind_json(&wyoming), wind_json(&csv));
    let (a, b) = (a["cells"].as_array().unwrap(), b["cells"].as_array().unwrap());
    assert_eq!(a.len(), 441);
    for (x, y) in a.iter().zip(b) {
        for key in ["east_mps", "north_mps"] {
            let (p, q) = (x[key].as_f64().unwrap(), y[key].as_f64().unwrap());
            assert!((p - q).abs() < 1e-9, "{key}: {p} vs {q}");
        }
    }
    // The reply names no station: the scenario must.
    let nameless = scenario(
        dir.path(),
        "nameless.toml",
        43.56,
        -116.21,
        &format!("soundings = {:?}\nformat = \"wyoming-csv\"", data("wyoming-boi-2010-12-09-12z.csv")),
    );
    let out = Command::new(BIN).args(["wind", "--mode", "2d", "--scenario"]).arg(&nameless).output().unwrap();
    assert!(one_line_error(&out).contains("wind.stations"));
}

#[test]
fn igra2_soundings_are_chosen_by_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = data("USM00070026-data.txt");
    let at = |name: &str, time: Option<&str>| {
        let time = time.map(|t| format!("\ntime = {t:?}")).unwrap_or_default();
        scenario(dir.path(), name, 71.2889, -156.7833, &format!("soundings = {file:?}\nformat = \"igra2\"{time}"))
    };
    let midnight = wind_json(&at("00.toml", Some("2010-06-01T00:00:00Z")));
    let noon = wind_json(&at("12.toml", Some("2010-06-01T12:00:00Z")));
    let speed = |v: &serde_json::Value| v["cells"][0]["speed_mps"].as_f64().unwrap();
    assert!((speed(&midnight) - speed(&noon)).abs() > 1e-6, "two soundings, two winds");
    // Several soundings and no time: the error lists the times to choose from.
    let out =
        Command::new(BIN).args(["wind", "--mode", "2d", "--scenario"]).arg(at("none.toml", None)).output().unwrap();
    let line = one_line_error(&out);
    assert!(line.contains("2010-06-01T00:00:00Z") && line.contains("2010-06-01T12:00:00Z"), "{line}");
    // A time the file does not hold.
    let out = Command::new(BIN)
        .args(["wind", "--mode", "2d", "--scenario"])
        .arg(at("bad.toml", Some("2010-06-05T00:00:00Z")))
        .output()
        .unwrap();
    assert!(one_line_error(&out).contains("2010-06-05"));
}

#[test]
fn an_igra2_derived_file_needs_the_station_position() {
    let dir = tempfile::tempdir().unwrap();
    let file = data("USM00070026-drvd.txt");
    let wind = format!("soundings = {file:?}\nformat = \"igra2-derived\"\ntime = \"2014-09-10T00:00:00Z\"");
    let without = scenario(dir.path(), "without.toml", 71.2889, -156.7833, &wind);
    let out = Command::new(BIN).args(["wind", "--mode", "2d", "--scenario"]).arg(&without).output().unwrap();
    assert!(one_line_error(&out).contains("wind.station_position_deg"));
    let with = scenario(
        dir.path(),
        "with.toml",
        71.2889,
        -156.7833,
        &format!("{wind}\nstation_position_deg = [71.2889, -156.7833]"),
    );
    let v = wind_json(&with);
    assert_eq!(v["cells"].as_array().unwrap().len(), 441);
    let extra = scenario(
        dir.path(),
        "extra.toml",
        71.2889,
        -156.7833,
        &format!("{wind}\nstation_position_deg = [71.3, -156.8, 9]"),
    );
    let out = Command::new(BIN).args(["wind", "--mode", "2d", "--scenario"]).arg(&extra).output().unwrap();
    assert!(one_line_error(&out).contains("exactly two"));
}

#[test]
fn sources_lists_the_sounding_times_of_a_station_file() {
    // The headers' dates and hours, read off the files: `#USM00070026 2010 06 01 00 …`, `… 2010 06 01 12
    // …`, `… 2010 06 02 00 …` (the last one's records are not in the file); the Wyoming reply's `time`
    // column, `2010-12-09 11:06:00`.
    for (file, format, times) in [
        (
            "USM00070026-data.txt",
            "igra2",
            &["2010-06-01T00:00:00Z", "2010-06-01T12:00:00Z", "2010-06-02T00:00:00Z"][..],
        ),
        (
            "USM00070026-drvd.txt",
            "igra2-derived",
            &["2014-09-10T00:00:00Z", "2014-09-10T12:00:00Z", "2014-09-11T00:00:00Z"][..],
        ),
        ("wyoming-boi-2010-12-09-12z.csv", "wyoming-csv", &["2010-12-09T11:06:00Z"][..]),
        // A TEXT:LIST table carries no time.
        ("wyoming-boi-2010-12-09-12z-list.txt", "wyoming-list", &[][..]),
    ] {
        let out = Command::new(BIN).args(["sources", "--json", &data(file)]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["format"], format, "{file}");
        assert_eq!(v["times"], serde_json::json!(times), "{file}");
    }
}

/// The Wyoming TEXT:LIST table of the Boise sounding through the binary: the table names no station,
/// time or position, so each is required (one line naming the key when absent); with them, its gridded
/// wind is the CSV reply's to the table's precision (whole knots: ±0.5 kt = 0.257 m/s, plus the reply's
/// ±0.05 m/s, interpolated), and `plan` runs on it.
#[test]
fn the_wyoming_table_needs_station_time_and_position_and_gives_the_replys_wind() {
    let dir = tempfile::tempdir().unwrap();
    let file = data("wyoming-boi-2010-12-09-12z-list.txt");
    let keys = [
        ("stations", "stations = [\"KBOI\"]"),
        ("time", "time = \"2010-12-09T12:00:00Z\""),
        ("station_position_deg", "station_position_deg = [43.56, -116.21]"),
    ];
    let with = |name: &str, skip: Option<&str>| {
        let lines: Vec<&str> = keys.iter().filter(|(k, _)| Some(*k) != skip).map(|(_, l)| *l).collect();
        let wind = format!("soundings = {file:?}\nformat = \"wyoming-list\"\n{}", lines.join("\n"));
        scenario(dir.path(), name, 43.56, -116.21, &wind)
    };
    for (key, _) in keys {
        let out =
            Command::new(BIN).args(["wind", "--mode", "2d", "--scenario"]).arg(with(key, Some(key))).output().unwrap();
        let line = one_line_error(&out);
        assert!(line.contains(&format!("wind.{key}")), "{key}: {line}");
    }
    let list = wind_json(&with("list.toml", None));
    let reply = scenario(
        dir.path(),
        "reply.toml",
        43.56,
        -116.21,
        &format!(
            "soundings = {:?}\nformat = \"wyoming-csv\"\nstations = [\"KBOI\"]\ntime = \"2010-12-09T11:06:00Z\"",
            data("wyoming-boi-2010-12-09-12z.csv")
        ),
    );
    let reply = wind_json(&reply);
    let (a, b) = (list["cells"].as_array().unwrap(), reply["cells"].as_array().unwrap());
    assert_eq!(a.len(), 441);
    for (x, y) in a.iter().zip(b) {
        let (p, q) = (x["speed_mps"].as_f64().unwrap(), y["speed_mps"].as_f64().unwrap());
        assert!((p - q).abs() <= 0.5 * 1852.0 / 3600.0 + 0.05, "{p} vs {q}");
    }
    let out =
        Command::new(BIN).args(["plan", "--mode", "2d", "--scenario"]).arg(with("plan.toml", None)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}
