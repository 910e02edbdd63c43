//! `evaluate` on a scenario with a `[time]` section, through the binary, on the IGRA2 soundings of
//! Utqiagvik of 2010-06-01 00 and 12 UTC (`scenarios/igra2-utqiagvik-2010-06-01.toml`, 12 bins of 1 h):
//! the static, time-aware and re-planned policies on the same seeded winds.

use serde_json::{json, Value};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/igra2-utqiagvik-2010-06-01.toml");

fn evaluate(extra: &[&str]) -> Output {
    Command::new(BIN).args(["evaluate", "--scenario", SCENARIO]).args(extra).output().unwrap()
}

fn json(extra: &[&str]) -> Value {
    let out = evaluate(extra);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The time-aware policy is never worse than the static one on mean cost beyond the standard error, in
/// a world whose wind changes (the requirement, tested on simulated means: it can fail); the re-plans go
/// through the firmware slots, where the factory table has sequence 0 and a re-plan equal to the active
/// table is not sent; the same inputs give the same numbers.
#[test]
fn time_aware_is_never_worse_than_static_and_replans_go_through_the_firmware_slots() {
    let args = ["--json", "--replan-every", "4", "--trials", "200"];
    let a = json(&args);
    assert_eq!(a["time_aware"], true);
    assert_eq!((a["bins"].as_u64(), f(&a["bin_h"]), f(&a["horizon_h"])), (Some(12), 1.0, 12.0));
    assert_eq!(a["static_planned_at"], "2010-06-01T00:00:00Z");
    // Re-plans at 0, 4 and 8 h (k·4 < 12); the newest sounding launched by then is always 00 UTC.
    let uplinks = a["uplinks"].as_array().unwrap();
    let at: Vec<f64> = uplinks.iter().map(|u| f(&u["at_h"])).collect();
    assert_eq!(at, [0.0, 4.0, 8.0]);
    // All three plan on the 00 UTC sounding, so the two re-plans are the factory table byte for byte:
    // neither is sent, and the firmware flies the factory table (sequence 0) throughout.
    for u in uplinks {
        assert_eq!(u["forecast"], "2010-06-01T00:00:00Z", "{u}");
        assert_eq!((&u["sent"], &u["packets"], &u["accepted_seq"]), (&json!(false), &json!(0), &json!(0)), "{u}");
        assert_eq!(u["crc32"], uplinks[0]["crc32"], "{u}");
    }
    let rows = a["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 15, "5 start points × static, time-aware, replan");
    for start in ["SP1", "SP2", "SP3", "SP4", "SP5"] {
        let of = |policy: &str| rows.iter().find(|r| r["start"] == start && r["policy"] == policy).unwrap();
        let (st, ta, re) = (of("static"), of("time-aware"), of("replan"));
        assert_eq!(st["trials"], 200);
        // Paired on the same winds: mean(cost_time-aware − cost_static) ≤ 2 standard errors of it, and the
        // unpaired means within 2 standard errors of their difference.
        let (d, d_se) = (f(&ta["cost_minus_static_h"]), f(&ta["cost_minus_static_se_h"]));
        assert!(d <= 2.0 * d_se, "{start}: time-aware worse than static by {d} h ± {d_se}");
        let unpaired = (f(&ta["mean_cost_se_h"]).powi(2) + f(&st["mean_cost_se_h"]).powi(2)).sqrt();
        assert!(f(&ta["mean_cost_h"]) <= f(&st["mean_cost_h"]) + 2.0 * unpaired, "{start}: {ta} vs {st}");
        // The paired difference by hand from the two means (the mean of differences is the difference of
        // the means).
        assert!((d - (f(&ta["mean_cost_h"]) - f(&st["mean_cost_h"]))).abs() < 1e-9, "{start}");
        // The re-plans all use the 00 UTC sounding, the static plan's wind (the epoch is a valid time):
        // the same table, so the same flights.
        assert_eq!(re["mean_cost_h"], st["mean_cost_h"], "{start}");
        assert_eq!(f(&re["cost_minus_static_h"]), 0.0, "{start}");
        assert_eq!(f(&st["cost_minus_static_se_h"]), 0.0);
    }
    // Seeded: the same inputs give the same numbers.
    let b = json(&args);
    assert_eq!(a["rows"], b["rows"]);
    assert_eq!(a["uplinks"], b["uplinks"]);
}

/// The same property on 48 start points (`scenarios/igra2-utqiagvik-2010-06-01-lattice.toml`: every third
/// cell of the same scenario), in the grid simulator, where the time-aware plan is optimal for the
/// model: never worse than the static one beyond two standard errors of the paired difference at any
/// start, and better beyond two at most of them (35 of 48 measured at 200 flights). In continuous flight
/// the property fails at five of them (README, "Evaluation in time"), so it is not asserted there.
#[test]
fn on_48_start_points_the_time_aware_policy_is_never_worse_in_the_grid_simulator() {
    let lattice = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/igra2-utqiagvik-2010-06-01-lattice.toml");
    // The lattice is a copy of the scenario but for its starts: it must not drift from it.
    let read = |p: &str| planner_host::scenario::Scenario::from_file(std::path::Path::new(p)).unwrap();
    let (mut base, mut copy) = (read(SCENARIO), read(lattice));
    assert_eq!(copy.starts.len(), 48);
    base.starts.clear();
    copy.starts.clear();
    assert_eq!(base, copy, "the lattice scenario differs from {SCENARIO} in more than its starts");
    let out = Command::new(BIN)
        .args(["evaluate", "--scenario", lattice, "--trials", "200", "--sim", "grid", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows: Vec<&Value> = a["rows"].as_array().unwrap().iter().filter(|r| r["policy"] == "time-aware").collect();
    assert_eq!(rows.len(), 48);
    let mut better = 0;
    for r in &rows {
        let (d, d_se) = (f(&r["cost_minus_static_h"]), f(&r["cost_minus_static_se_h"]));
        assert!(d <= 2.0 * d_se, "{}: time-aware worse than static by {d} h ± {d_se}", r["start"]);
        better += usize::from(d < -2.0 * d_se);
    }
    assert!(better >= 30, "the time-aware policy pays at only {better} of 48 starts");
}

#[test]
fn the_text_report_has_one_row_per_start_and_policy() {
    let out = evaluate(&["--trials", "10", "--sim", "continuous", "--dt", "60"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("10 flights per start point and policy, continuous simulator (step 60 s), wind in time from 2010-06-01T00:00:00Z: 12 bins of 1 h (horizon 12 h)"), "{text}");
    assert!(text.contains("| start | policy | AFT (h) | ± SE | SR (%) |"), "{text}");
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("| SP")).collect();
    assert_eq!(rows.len(), 10, "static and time-aware for 5 starts, no replan without the flag: {text}");
    assert!(rows[0].starts_with("| SP1 | static |") && rows[1].starts_with("| SP1 | time-aware |"), "{text}");
    assert!(!text.contains("Re-planning"), "{text}");
}

#[test]
fn bad_replan_periods_and_methods_are_refused_in_one_line_naming_the_flag() {
    for bad in ["0", "-2", "NaN", "inf"] {
        let out = evaluate(&["--replan-every", bad]);
        assert_eq!(out.status.code(), Some(1), "{bad}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("--replan-every: must be a finite number of hours > 0"), "{err}");
        assert!(out.stdout.is_empty());
    }
    let out = evaluate(&["--methods", "greedy"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--methods: a [time] scenario") && err.lines().count() == 1, "{err}");
    // Without [time] (the default scenario) there is nothing to re-plan in time.
    let out = Command::new(BIN).args(["evaluate", "--replan-every", "2", "--trials", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--replan-every: applies to a scenario with a [time] section"), "{err}");
    // The methods of Table 5 fix their own objectives.
    let out = Command::new(BIN).args(["evaluate", "--objective", "time", "--trials", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("--objective: applies to a scenario with a [time] section or --fly-in"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn fly_in_needs_a_truth_in_time_on_the_same_grid() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/");
    let run = |forecast: &str, truth: &str| {
        let out = Command::new(BIN)
            .args(["evaluate", "--scenario", &format!("{dir}{forecast}"), "--fly-in", &format!("{dir}{truth}")])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1));
        assert!(out.stdout.is_empty());
        String::from_utf8(out.stderr).unwrap()
    };
    let err = run("hwm93-37n86e-2023-07-15-06z.toml", "igra2-utqiagvik-2010-06-01.toml");
    assert!(err.contains("--fly-in: the truth scenario's grid or goal differs") && err.lines().count() == 1, "{err}");
    let err = run("igra2-utqiagvik-2010-06-01.toml", "hwm93-plains-1999-05-04-00z.toml");
    assert!(err.contains("--fly-in: ") && err.contains("needs a [time] section") && err.lines().count() == 1, "{err}");
}

const FORECAST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/hwm93-plains-1999-05-04-00z.toml");
const TRUTH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/iem-plains-1999-05-04-00z-time.toml");

/// `planner-host compile ARGS --objective time` into a temporary file; its bytes.
fn compiled_time_table(name: &str, args: &[&str]) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!("planner-host-replan-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("table.bin");
    let out = Command::new(BIN)
        .arg("compile")
        .args(args)
        .args(["--objective", "time", "-o", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

/// Whether two JSON values are equal, numbers to within 1e-12 relative.
fn close(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(_), Value::Number(_)) => {
            let (x, y) = (f(a), f(b));
            (x - y).abs() <= 1e-12 * x.abs().max(y.abs())
        }
        (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| close(p, q)),
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| close(v, w)))
        }
        _ => a == b,
    }
}

/// The flight team's re-planning when the launch forecast is wrong, on real data: the HWM93 climatology of
/// the Southern Plains 1999-05-04 00 UTC (the forecast) flown in the real IEM soundings of the same place
/// and time (the truth: one sounding, held over 30 h), re-planning every 3 h, objective `time` (the cost
/// the evaluation measures, so a plan on the truth is the best the ground can uplink).
///
/// Checks, with the expected tables made by `planner-host compile` (a separate path from the evaluation's):
/// * the table at launch is the forecast's plan byte for byte (`compile --scenario FORECAST`), accepted
///   as the factory table, and every later uplink is the truth's plan (`compile` of the default
///   scenario, which is the truth's scenario without its `[time]` section);
/// * the command line's report is the library's, and in it re-planning's mean cost is not above the
///   forecast's beyond two standard errors of the paired difference at any start, and is far below it
///   where the forecast error costs most.
#[test]
fn under_fly_in_the_replan_starts_from_the_forecast_then_uses_the_truth_and_pays_where_the_forecast_costs_most() {
    use planner_host::analysis::simulate::{SimMode, SimSettings};
    use planner_host::analysis::timed_eval::{evaluate_timed, PlannedOn, TimedSetup};
    use planner_host::pipeline::Progress;
    use planner_host::scenario::{Objective, Scenario};

    let forecast = Scenario::from_file(std::path::Path::new(FORECAST)).unwrap();
    let truth = Scenario::from_file(std::path::Path::new(TRUTH)).unwrap();
    let setup = TimedSetup::new(&truth, Objective::Time, Some(3.0), Some(&forecast), Progress::Hidden).unwrap();
    let forecast_plan = compiled_time_table("forecast", &["--scenario", FORECAST]);
    let truth_plan = compiled_time_table("truth", &[]);
    assert_ne!(forecast_plan, truth_plan);
    let (every_h, uplinks, flown) = setup.replan.as_ref().unwrap();
    assert_eq!(*every_h, 3.0);
    // Re-plans at 0, 3, …, 27 h (k·3 < 30).
    assert_eq!(flown.len(), 10);
    assert!(flown[0] == forecast_plan, "the factory table is not the forecast's plan");
    assert_eq!(setup.forecast_table.as_ref(), Some(&forecast_plan));
    for (k, table) in flown.iter().enumerate().skip(1) {
        assert!(*table == truth_plan, "uplink {k} is not the truth's plan");
    }
    assert_eq!(setup.static_table, truth_plan, "the truth's static plan is the default scenario's");
    let planned_on: Vec<PlannedOn> = uplinks.iter().map(|u| u.planned_on).collect();
    assert_eq!(planned_on[0], PlannedOn::Forecast);
    assert!(planned_on[1..].iter().all(|p| *p == PlannedOn::World), "{planned_on:?}");
    // The truth has one valid time: the re-plan at 3 h sends its plan (sequence 1), and the later ones,
    // the same table, are not sent.
    let seqs: Vec<u32> = uplinks.iter().map(|u| u.accepted_seq).collect();
    assert_eq!(seqs, [0, 1, 1, 1, 1, 1, 1, 1, 1, 1]);
    let sent: Vec<bool> = uplinks.iter().map(|u| u.sent).collect();
    assert_eq!(sent, [false, true, false, false, false, false, false, false, false, false]);
    assert_eq!(uplinks[1].packets, truth_plan.len().div_ceil(64));
    assert!(uplinks[2..].iter().all(|u| u.packets == 0 && u.crc32 == uplinks[1].crc32), "{uplinks:?}");

    let trials = 200;
    let rows = evaluate_timed(&setup, trials, &SimSettings::from_scenario(&truth, SimMode::Grid)).unwrap();
    // The same through the command line (its seed and trials applied to the truth).
    let out = Command::new(BIN)
        .args(["evaluate", "--scenario", FORECAST, "--fly-in", TRUTH, "--objective", "time"])
        .args(["--replan-every", "3", "--trials", "200", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Equal up to the last digit of the JSON text (serde_json's parser does not round-trip every float).
    assert!(close(&cli["rows"], &serde_json::to_value(&rows).unwrap()), "{}", cli["rows"]);
    assert_eq!(cli["objective"], "time");
    assert_eq!(cli["uplinks"][0]["planned_on"], "forecast");
    assert_eq!(cli["uplinks"][1]["planned_on"], "world");
    assert_eq!(cli["uplinks"][0]["bytes"], forecast_plan.len());

    let rows = cli["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 20, "5 start points × static, time-aware, replan, forecast");
    for start in ["SP1", "SP2", "SP3", "SP4", "SP5"] {
        let of = |policy: &str| rows.iter().find(|r| r["start"] == start && r["policy"] == policy).unwrap();
        let (re, fc) = (of("replan"), of("forecast"));
        let (d, d_se) = (f(&re["cost_minus_forecast_h"]), f(&re["cost_minus_forecast_se_h"]));
        assert!(d <= 2.0 * d_se, "{start}: re-planning worse than the forecast by {d} h ± {d_se}");
        assert!((d - (f(&re["mean_cost_h"]) - f(&fc["mean_cost_h"]))).abs() < 1e-9, "{start}");
        assert_eq!(f(&fc["cost_minus_forecast_h"]), 0.0, "{start}");
        // Strictly better where the forecast error costs most (forecast − truth's static plan, measured
        // with these 200 flights: SP1 28.6 h, SP4 7.7 h, SP5 5.4 h, SP2 and SP3 under 1.1 h). Measured
        // replan − forecast: SP1 −25.3 ± 4.3 h, SP4 −6.1 ± 1.9 h, SP5 −5.1 ± 1.6 h; the thresholds leave
        // margin (SP1: −10 h is 3.5 standard errors above the measured value; SP4, SP5: the bound
        // d + 2·SE < 0 is met by about 1.2 standard errors).
        if start == "SP1" {
            assert!(d < -10.0, "{start}: re-planning wins only {d} h ± {d_se}");
        }
        if ["SP1", "SP4", "SP5"].contains(&start) {
            assert!(d + 2.0 * d_se < 0.0, "{start}: re-planning not better beyond 2 SE: {d} h ± {d_se}");
        }
    }
}
