//! Time-aware planning through the binary on a real radiosonde series: the IGRA2 soundings of
//! Utqiagvik of 2010-06-01 00 and 12 UTC (`scenarios/igra2-utqiagvik-2010-06-01.toml`).

use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/igra2-utqiagvik-2010-06-01.toml");

fn plan(extra: &[&str]) -> Output {
    Command::new(BIN).args(["plan", "--scenario", SCENARIO, "--mode", "2d"]).args(extra).output().unwrap()
}

#[test]
fn the_igra2_series_plans_in_time_with_one_mdp_per_bin_and_reports_every_bin() {
    let out = plan(&["--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["time_aware"], true);
    assert_eq!(json["epoch"], "2010-06-01T00:00:00Z");
    assert_eq!(json["bin_s"], 3600.0);
    assert_eq!(json["bins"], 12);
    // 2D: 21 × 21 cells × 9 observations.
    assert_eq!(json["states_per_bin"], 3969);
    assert_eq!(json["valid_times"], serde_json::json!(["2010-06-01T00:00:00Z", "2010-06-01T12:00:00Z"]));
    // The wind changes between the soundings, so no two bin centres share a wind.
    assert_eq!(json["distinct_mdps"], 12);
    assert_eq!(json["converged"], true);
    let bins = json["per_bin"].as_array().unwrap();
    assert_eq!(bins.len(), 12);
    assert_eq!(bins[0]["start"], "2010-06-01T00:00:00Z");
    assert_eq!(bins[0]["wind_time"], "2010-06-01T00:30:00Z");
    assert_eq!(bins[11]["wind_time"], "2010-06-01T11:30:00Z");
    for b in bins {
        let values = b["start_values"].as_array().unwrap();
        assert_eq!(values.len(), 5);
        // Objective time: minus expected hours, at worst the −200 of failing plus the hours spent.
        for v in values {
            let v = v.as_f64().unwrap();
            assert!(v < 0.0 && v > -200.0 - 12.0 - 20.0, "{b}");
        }
    }
    // In the last bin only a hop that reaches the goal escapes the terminal −200.
    let last = bins[11]["start_values"][0].as_f64().unwrap();
    let first = bins[0]["start_values"][0].as_f64().unwrap();
    assert!(first > last, "more time left is worth more: {first} vs {last}");

    let text = plan(&[]);
    assert!(text.status.success());
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("time-aware: 12 bins of 1 h from 2010-06-01T00:00:00Z"), "{text}");
    let rows: Vec<&str> =
        text.lines().filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<usize>().is_ok())).collect();
    assert_eq!(rows.len(), 12, "{text}");
    assert!(rows[11].trim_start().starts_with("11  2010-06-01T11:00:00Z   11 "), "{text}");
}

#[test]
fn a_horizon_beyond_the_last_sounding_is_refused_in_one_line() {
    let out = plan(&["--horizon-h", "24"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    // Bin 12's centre, 12:30 UTC, is the first outside 00 … 12 UTC.
    assert!(
        err.contains("at 2010-06-01T12:30:00Z, outside its valid times 2010-06-01T00:00:00Z … 2010-06-01T12:00:00Z"),
        "{err}"
    );
    let out = plan(&["--bin-h", "0"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--bin-h: must be within 0.01 … 1000"), "{err}");
}

#[test]
fn a_grib2_file_lists_its_valid_times_and_one_time_holds_in_every_bin() {
    // grib_get -p validityDate,validityTime planner-host/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2
    //   | sort | uniq -c → "27 20111011 0": one valid time, 2011-10-11 00 UTC.
    let gfs = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2");
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml"))
            .unwrap()
            .replace("../planner-host/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2", gfs)
            .replace("time = \"2011-10-11T00:00:00Z\"", "");
    let dir = std::env::temp_dir().join(format!("aerostat-time-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("gfs-time.toml");
    std::fs::write(&path, format!("{text}\n[time]\nbin_h = 2.0\nhorizon_h = 6.0\n")).unwrap();
    let out = Command::new(BIN).args(["plan", "--mode", "2d", "--json", "--scenario"]).arg(&path).output().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["valid_times"], serde_json::json!(["2011-10-11T00:00:00Z"]));
    assert_eq!(json["epoch"], "2011-10-11T00:00:00Z", "the epoch defaults to the first valid time");
    assert_eq!((json["bins"].as_u64(), json["bin_s"].as_f64()), (Some(3), Some(7200.0)));
    assert_eq!(json["distinct_mdps"], 1, "one valid time: the same wind, one shared MDP");
    let bins = json["per_bin"].as_array().unwrap();
    assert_eq!(bins.iter().map(|b| b["mdp"].as_u64().unwrap()).collect::<Vec<_>>(), [0, 0, 0]);
}

/// The scenario file with `[time]` keys appended, as a scratch copy in its own temporary directory
/// (the caller removes it), its soundings' relative path made absolute so that it still resolves.
fn with_time_keys(keys: &str) -> std::path::PathBuf {
    let soundings = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/USM00070026-data.txt");
    let text =
        std::fs::read_to_string(SCENARIO).unwrap().replace("valid_times = [", &format!("{keys}\nvalid_times = ["));
    assert!(text.contains("\"../planner-host/tests/data/USM00070026-data.txt\""), "the soundings' path moved");
    let text = text
        .replace("hold_fraction = 0.02", "")
        .replace("beyond_horizon = \"fail\"", "")
        .replace("../planner-host/tests/data/USM00070026-data.txt", soundings);
    let dir = std::env::temp_dir().join(format!("aerostat-time-keys-{}-{}", std::process::id(), unique()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("igra2-time.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A number no other call in this process has had (tests run in parallel threads).
fn unique() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

#[test]
fn plan_reports_the_states_changed_and_held_per_bin_and_both_horizon_rules() {
    let changed_and_held = |keys: &str| -> (Vec<u64>, Vec<u64>, serde_json::Value) {
        let path = with_time_keys(keys);
        let out = Command::new(BIN)
            .args(["plan", "--scenario", path.to_str().unwrap(), "--mode", "2d", "--json"])
            .output()
            .unwrap();
        std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
        assert!(out.status.success(), "{keys}: {}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let of = |k: &str| json["per_bin"].as_array().unwrap().iter().map(|b| b[k].as_u64().unwrap()).collect();
        (of("changed"), of("held"), json)
    };
    let (free, none_held, json) = changed_and_held("hold_fraction = 0");
    assert_eq!((json["hold_fraction"].as_f64(), json["beyond_horizon"].as_str()), (Some(0.0), Some("fail")));
    assert_eq!(json["terminal_value"], -200.0);
    assert_eq!(free[0], 0, "bin 0 has no bin before");
    assert!(free[1..].iter().all(|&c| c > 0), "the wind turns every hour: {free:?}");
    let (held, holds, _) = changed_and_held("hold_fraction = 0.05");
    assert!(holds.iter().sum::<u64>() > none_held.iter().sum::<u64>());
    assert!(held.iter().sum::<u64>() < free.iter().sum::<u64>(), "{held:?} vs {free:?}");
    let (_, _, json) = changed_and_held("beyond_horizon = \"continue\"");
    assert_eq!(json["beyond_horizon"], "continue");
    assert!(json["terminal_value"].is_null());
    // The last bin's values now include the stationary future: SP1's is far above −200.
    let last = json["per_bin"].as_array().unwrap().last().unwrap()["start_values"][0].as_f64().unwrap();
    assert!(last > -100.0, "{last}");
}

#[test]
fn the_time_keys_are_flags_too_and_a_csv_scenario_plans_in_time_with_an_epoch() {
    let run = |args: &[&str]| Command::new(BIN).args(["plan", "--mode", "2d"]).args(args).output().unwrap();
    let out = run(&[
        "--epoch",
        "2026-01-01T00:00:00Z",
        "--bin-h",
        "0.5",
        "--horizon-h",
        "2",
        "--hold-fraction",
        "0.02",
        "--beyond-horizon",
        "continue",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["epoch"], "2026-01-01T00:00:00Z");
    assert_eq!((json["bin_s"].as_f64(), json["bins"].as_u64()), (Some(1800.0), Some(4)));
    assert_eq!((json["hold_fraction"].as_f64(), json["beyond_horizon"].as_str()), (Some(0.02), Some("continue")));
    // One undated sounding and the stationary future: every bin flies the stationary policy.
    assert!(json["per_bin"].as_array().unwrap().iter().all(|b| b["changed"] == 0), "{}", json["per_bin"]);
    // Without an epoch the undated soundings cannot start a clock; the error says how to give one.
    let out = run(&["--bin-h", "1"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("time.epoch") && err.contains("--epoch") && err.lines().count() == 1, "{err}");
    // A fraction out of range names the flag; a time not in UTC is clap's usage error.
    let out = run(&["--epoch", "2026-01-01T00:00:00Z", "--hold-fraction", "0.7"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(1) && err.contains("--hold-fraction: must be within 0 … 0.5"), "{err}");
    let out = run(&["--epoch", "2026-01-01T00:00:00+02:00"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must be in UTC"));
    assert!(out.stdout.is_empty());
}
