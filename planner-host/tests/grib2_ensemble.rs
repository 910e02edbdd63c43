//! GRIB2 ensembles (`wind.uncertainty = "ensemble"`) on files made with ecCodes from the real GEFS
//! control (`tests/data/README.md` gives the commands): the reader groups the members, each cell's κ and ρ
//! equal a hand computation from the values ecCodes prints, `wind` reports them, and `plan` runs on them —
//! also when the members agree so closely that κ reaches its cap.

mod common;

use common::{run, scenario_with, temp_dir};
use planner_host::grid::Geometry;
use planner_host::scenario::{Mode, Scenario};
use planner_host::wind::ensemble::KAPPA_MAX;
use planner_host::wind::grib2::{rfc3339, Inventory};
use planner_host::wind::{WindModel, WindSource};
use std::path::{Path, PathBuf};

/// Members 0 (the control), 1 and 2 (u, v scaled and offset), u, v, gh at 100, 70, 50, 30 hPa.
const THREE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gefs-3members-2p5deg-strat.grib2");
/// Members 0 and 1 (u and v both × 1.2: the same directions to the packing's 0.1 m/s).
const AGREEING: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gefs-2members-agreeing-2p5deg-strat.grib2");

/// The GFS scenario on `file`'s valid time with κ and ρ from the ensemble.
fn ensemble_scenario(name: &str, file: &str) -> PathBuf {
    let dir = temp_dir(name);
    scenario_with(&dir, Path::new(file), &[("time =", "time = \"2004-12-12T12:00:00Z\"\nuncertainty = \"ensemble\"")])
}

#[test]
fn the_reader_groups_the_three_members() {
    let inventory = Inventory::scan(Path::new(THREE)).unwrap();
    // grib_ls -p count,shortName,level,perturbationNumber …3members….grib2 → 36 messages: 1–12 member 0,
    // 13–24 member 1, 25–36 member 2, each gh at 4 levels then u, v per level.
    assert_eq!((inventory.messages, inventory.fields.len()), (36, 36));
    let keys = inventory.forecasts();
    assert_eq!(keys.iter().map(|k| k.member).collect::<Vec<_>>(), [Some(0), Some(1), Some(2)]);
    for (member, key) in keys.iter().enumerate() {
        assert_eq!(
            (rfc3339(key.reference), rfc3339(key.valid)),
            ("2004-12-09T12:00:00Z".into(), "2004-12-12T12:00:00Z".into())
        );
        let forecast = inventory.select(None, Some(member as u32)).unwrap();
        let levels: Vec<f64> = forecast.levels.iter().map(|l| l.level_hpa).collect();
        assert_eq!(levels, [100.0, 70.0, 50.0, 30.0]);
        // Every field of the member is one of its own 12 messages.
        let first = 12 * member + 1;
        assert!(forecast
            .levels
            .iter()
            .flat_map(|l| l.fields.iter().flatten())
            .all(|f| (first..first + 12).contains(&f.message)));
    }
    let err = inventory.select(None, None).unwrap_err().to_string();
    assert!(err.contains("3 forecasts match") && err.contains("set wind.member"), "{err}");
}

#[test]
fn each_cells_kappa_and_rho_are_the_hand_computed_spread_of_the_members() {
    let scenario = Scenario::from_file(&ensemble_scenario("spread", THREE)).unwrap();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let model = WindModel::build(&scenario, &geometry).unwrap();
    // The goal cell (10, 10), 35.6 N 263.7 E, layer 5 at 19 400 m. Values at its four grid corners:
    //   grib_get -F "%.6f" -l LAT,LON,1 -p perturbationNumber,shortName,level -w level=70/50 \
    //     tests/data/gefs-3members-2p5deg-strat.grib2      (LAT,LON = 37.5,262.5 37.5,265 35,262.5 35,265)
    // gh is the control's in every member (70 hPa: 18478.6 18492.6 18504.1 18517.4; 50 hPa: 20541.8
    // 20556.0 20543.9 20557.5), u and v at 70 | 50 hPa:
    //   member 0: u 14.6 14.2 10.4 8.5 | 2.7 3.6 -1.8 -2.4;  v 6.4 6.5 6.4 6.3 | 5.4 6.2 4.7 6.0
    //   member 1: u 19.725 19.225 14.525 12.125 | 4.899995 5.999995 -0.700005 -1.500005;
    //             v 5.099998 5.199998 5.099998 4.999998 | 4.339999 4.939999 3.739999 4.839999
    //   member 2: u 13.129999 12.829999 9.329999 7.629999 | 2.419998 3.219998 -1.580002 -2.180002;
    //             v 9.4 9.5 9.4 9.3 | 8.399998 9.199998 7.699998 8.999998
    // In python (tests/data/hand-ensemble-kappa-rho.py, independently of the planner): bilinear with
    // ti = (263.7 − 262.5)/2.5, tj = (37.5 − 35.6)/2.5,
    // gh → geometric z = R·H/(R − H), R = 6 356 766 m (z70 = 18 558.468 m, z50 = 20 616.642 m), u and v
    // linear in z at 19 400 m: members (east, north) = (5.965124, 5.990438), (8.968052, 4.780388),
    // (5.361984, 8.990437); mean (6.765053, 6.587088); speeds 8.453878, 10.162581, 10.467991;
    // R̄ = |Σ unit vectors|/3 = 0.975479194 ≥ 0.85, so κ = 1/(R̄³ − 4R̄² + 3R̄) = 20.650235; speeds' mean
    // 9.694817, sample standard deviation (n − 1) 1.085486, ρ = 0.111965.
    let cell = &model.cells[geometry.cell(geometry.column(10, 10), 5)];
    let (east, north) = (cell.mean_mps.x, cell.mean_mps.y);
    assert!((east - 6.765053).abs() < 1e-4 && (north - 6.587088).abs() < 1e-4, "{east} {north}");
    assert!((cell.kappa - 20.650235).abs() < 2e-3, "κ = {}", cell.kappa);
    assert!((cell.rho - 0.111965).abs() < 1e-5, "ρ = {}", cell.rho);
    let WindSource::Forecast(p) = &model.source else { panic!("a forecast") };
    assert_eq!((p.member, p.ensemble_members.as_deref()), (None, Some(&[0i64, 1, 2][..])));
    // The fingerprint holds the messages of all three members.
    let one = Inventory::scan(Path::new(THREE)).unwrap();
    let used: u64 = one
        .fields
        .iter()
        .filter(|f| f.variable.name() == "gh" || [100.0, 70.0, 50.0].contains(&f.level_hpa))
        .map(|f| f.length)
        .sum();
    assert_eq!(p.message_bytes.len() as u64, used);
}

/// `wind` prints each cell's κ and ρ (text columns and `--json` fields), the same as the model's.
#[test]
fn wind_reports_each_cells_kappa_and_rho() {
    let path = ensemble_scenario("wind-report", THREE);
    let out = run(&["wind", "--scenario", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (json["uncertainty"].as_str(), json["kappa"].is_null(), json["rho"].is_null()),
        (Some("ensemble"), true, true)
    );
    assert_eq!(json["provenance"]["ensemble_members"], serde_json::json!([0, 1, 2]));
    let goal =
        json["cells"].as_array().unwrap().iter().find(|c| c["ix"] == 10 && c["iy"] == 10 && c["iz"] == 5).unwrap();
    // The hand computation of `each_cells_kappa_and_rho_are_the_hand_computed_spread_of_the_members`.
    assert!((goal["kappa"].as_f64().unwrap() - 20.650235).abs() < 2e-3, "{goal}");
    assert!((goal["rho"].as_f64().unwrap() - 0.111965).abs() < 1e-5, "{goal}");
    let text = run(&["wind", "--scenario", path.to_str().unwrap()]);
    assert!(text.status.success());
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.lines().next().unwrap().contains("κ, ρ per cell from the spread of members [0, 1, 2]"), "{text}");
    assert!(text.lines().any(|l| l.ends_with("P(calm)   kappa    rho")), "{text}");
    let row = text.lines().find(|l| l.starts_with("  10  10   5 ")).unwrap();
    let fields: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(&fields[fields.len() - 2..], ["20.650", "0.1120"], "{row}");
    // Without the ensemble the scenario's fixed values are printed once and rows carry none.
    let fixed = run(&["wind", "--scenario", common::GFS_SCENARIO, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&fixed.stdout).unwrap();
    assert_eq!((json["uncertainty"].as_str(), json["kappa"].as_f64()), (Some("fixed"), Some(8.2)));
    assert!(json["cells"][0].get("kappa").is_none());
}

/// Plans through the binary on `file`'s ensemble; returns the `plan --json` report.
fn plan_json(name: &str, file: &str) -> serde_json::Value {
    let path = ensemble_scenario(name, file);
    let out = run(&["plan", "--scenario", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Asserts a finished, finite plan with a path from every start point.
fn assert_planned(json: &serde_json::Value) {
    assert!(json["residual"].as_f64().is_some_and(f64::is_finite), "{json}");
    assert!(json["sweeps"].as_u64().unwrap() > 0);
    let starts = json["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 5);
    for s in starts {
        assert!(s["hours"].as_f64().is_some_and(|h| h.is_finite() && h > 0.0), "{s}");
    }
}

#[test]
fn plan_runs_on_the_three_member_ensemble() {
    let json = plan_json("plan-three", THREE);
    assert_planned(&json);
    assert_eq!(json["converged"], true, "{json}");
}

/// Members that agree in direction to the packing's precision give κ at its cap (1000 rad⁻², a spread
/// of about 1.8°) in every cell; the von Mises masses and draws work relative to their peak, so the plan
/// runs without NaN and converges.
#[test]
fn members_that_agree_give_kappa_at_its_cap_and_plan() {
    let path = ensemble_scenario("agree-wind", AGREEING);
    let scenario = Scenario::from_file(&path).unwrap();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let model = WindModel::build(&scenario, &geometry).unwrap();
    assert_eq!(KAPPA_MAX, 1000.0);
    assert!(
        model.cells.iter().all(|c| c.kappa == KAPPA_MAX),
        "{:?}",
        model.cells.iter().map(|c| c.kappa).fold(f64::MAX, f64::min)
    );
    // Speeds w and 1.2 w: ρ = s/mean = (0.2 w/√2)/(1.1 w) = 0.128565 wherever the rounding to 0.1 m/s
    // is small against the speed (the goal cell: 8.5 m/s).
    let goal = &model.cells[geometry.cell(geometry.column(10, 10), 5)];
    assert!((goal.rho - 0.2 / 2f64.sqrt() / 1.1).abs() < 2e-3, "ρ = {}", goal.rho);
    for c in &model.cells {
        assert!(c.sector_mass.iter().all(|m| m.is_finite()) && (c.sector_mass.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
    let json = plan_json("agree-plan", AGREEING);
    assert_planned(&json);
    assert_eq!(json["converged"], true, "{json}");
}
