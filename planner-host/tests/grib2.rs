//! GRIB2 forecasts on real data: decoded values against ecCodes, the JPEG2000 and complex-packed GEFS
//! twins against each other, the gridded interpolation against a hand computation, and damaged files
//! through the binary (exit 1, one line, nothing on stdout).

mod common;

use common::{one_line_failure, run, scenario_with, temp_dir, GFS_SCENARIO};
use planner_host::grid::Geometry;
use planner_host::scenario::{Mode, Scenario};
use planner_host::wind::grib2::{Inventory, Variable};
use planner_host::wind::WindModel;
use std::path::Path;

const GFS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2");
const GEFS_JPEG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gefs-c00-2p5deg-strat-jpeg2000.grib2");
const GEFS_COMPLEX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gefs-c00-2p5deg-strat-complex.grib2");

/// Index of the grid point (lat, lon) on the files' grid: 144 × 73, first point 90 N 0 E, steps 2.5°
/// east and 2.5° south.
fn point(lat_deg: f64, lon_deg: f64) -> usize {
    let j = ((90.0 - lat_deg) / 2.5).round() as usize;
    let i = (lon_deg / 2.5).round() as usize;
    j * 144 + i
}

/// The value of `variable` at `level_hpa` at every point of the file's one forecast.
fn field(inventory: &Inventory, variable: Variable, level_hpa: f64) -> Vec<f32> {
    let forecast = inventory.select(None, None).unwrap();
    let level = forecast.levels.iter().position(|l| l.level_hpa == level_hpa).unwrap();
    forecast.decode(level, variable).unwrap().values
}

#[test]
fn gfs_inventory_and_values_match_eccodes() {
    let inventory = Inventory::scan(Path::new(GFS)).unwrap();
    // grib_ls -p count data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2 → "27 of 27 messages"
    assert_eq!((inventory.messages, inventory.fields.len(), inventory.other), (27, 27, 0));
    let forecast = inventory.select(None, None).unwrap();
    // grib_get -p dataDate,dataTime,validityDate,validityTime -w count=1 … → 20111008 0 20111011 0
    assert_eq!(planner_host::wind::grib2::rfc3339(forecast.key.reference), "2011-10-08T00:00:00Z");
    assert_eq!(planner_host::wind::grib2::rfc3339(forecast.key.valid), "2011-10-11T00:00:00Z");
    assert_eq!(forecast.key.member, None);
    let levels: Vec<f64> = forecast.levels.iter().map(|l| l.level_hpa).collect();
    assert_eq!(levels, [250.0, 200.0, 150.0, 100.0, 70.0, 50.0, 30.0, 20.0, 10.0]);
    // grib_get -F "%.6f" -l 40,255,1 -p count,shortName,level -w level=50/70 \
    //   data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2
    //   10 gh 50 20708.790000 / 11 u 50 5.490000 / 12 v 50 0.360000
    //   13 gh 70 18620.670000 / 14 u 70 9.040000 / 15 v 70 2.700000
    let at = point(40.0, 255.0);
    let expected = [
        (Variable::Gh, 50.0, 20708.79, 0.01),
        (Variable::U, 50.0, 5.49, 1e-4),
        (Variable::V, 50.0, 0.36, 1e-4),
        (Variable::Gh, 70.0, 18620.67, 0.01),
        (Variable::U, 70.0, 9.04, 1e-4),
        (Variable::V, 70.0, 2.70, 1e-4),
    ];
    for (variable, level, value, tolerance) in expected {
        let got = f64::from(field(&inventory, variable, level)[at]);
        assert!((got - value).abs() < tolerance, "{variable} {level} hPa: {got} ≠ {value}");
    }
}

#[test]
fn gefs_jpeg2000_and_complex_packing_decode_the_same_values_as_eccodes() {
    let jpeg = Inventory::scan(Path::new(GEFS_JPEG)).unwrap();
    let complex = Inventory::scan(Path::new(GEFS_COMPLEX)).unwrap();
    // grib_ls -p packingType …jpeg2000.grib2 | sort | uniq -c → 27 grid_jpeg, 18 grid_simple
    let packings = |i: &Inventory, p: u16| i.fields.iter().filter(|f| f.packing == p).count();
    assert_eq!((jpeg.messages, packings(&jpeg, 40), packings(&jpeg, 0)), (45, 27, 18));
    assert_eq!((complex.messages, packings(&complex, 3)), (27, 27));
    let (a, b) = (jpeg.select(None, Some(0)).unwrap(), complex.select(None, Some(0)).unwrap());
    // grib_get -p perturbationNumber,validityDate,validityTime -w count=1 … → 0 20041212 1200
    assert_eq!((a.key, a.levels.len()), (b.key, 9));
    assert_eq!(planner_host::wind::grib2::rfc3339(a.key.valid), "2004-12-12T12:00:00Z");
    assert_eq!(a.key.member, Some(0));
    for level in 0..9 {
        for variable in Variable::ALL {
            // The JPEG2000 decode (and, for u and v, its simple-packed repeat, checked by `decode`)
            // equals the complex-packing decode at every point.
            let (x, y) = (a.decode(level, variable).unwrap().values, b.decode(level, variable).unwrap().values);
            assert_eq!(x.len(), 144 * 73);
            assert!(x == y, "{variable} at {} hPa differs", a.levels[level].level_hpa);
        }
    }
    // grib_get -F "%.6f" -l 40,255,1 -p count,shortName,level,packingType -w level=70 \
    //   tests/data/gefs-c00-2p5deg-strat-jpeg2000.grib2 tests/data/gefs-c00-2p5deg-strat-complex.grib2
    //   5 gh 70 grid_jpeg 18440.600000 / 18 u 70 grid_jpeg 11.900000 / 19 v 70 grid_jpeg -4.400000
    //   36 u 70 grid_simple 11.900000 / 37 v 70 grid_simple -4.400000
    //   5 gh 70 grid_complex_spatial_differencing 18440.600000 / 18 u 70 … 11.900000 / 19 v 70 … -4.400000
    let at = point(40.0, 255.0);
    for (variable, value, tolerance) in
        [(Variable::Gh, 18440.6, 0.01), (Variable::U, 11.9, 1e-4), (Variable::V, -4.4, 1e-4)]
    {
        let got = f64::from(field(&jpeg, variable, 70.0)[at]);
        assert!((got - value).abs() < tolerance, "{variable}: {got} ≠ {value}");
    }
}

#[test]
fn the_goal_cell_wind_is_the_hand_computed_bilinear_and_height_interpolation() {
    let scenario = Scenario::from_file(Path::new(GFS_SCENARIO)).unwrap();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let model = WindModel::build(&scenario, &geometry).unwrap();
    // The goal cell (10, 10) is the grid centre, 35.6 N, −96.3 E = 263.7 E; its station layer is 19 400 m.
    // Corners on the 2.5° grid: 37.5/35 N, 262.5/265 E. ti = (263.7 − 262.5)/2.5 = 0.48 (east), and from
    // 37.5 N southward tj = (37.5 − 35.6)/2.5 = 0.76. Values (grib_get -F "%.6f" -l LAT,LON,1
    // -p shortName,level -w level=50/70 data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2):
    //   37.5,262.5: gh 50 20727.15 u 50 5.21 v 50 -0.46 gh 70 18649.17 u 70 6.01 v 70 2.76
    //   37.5,265:   gh 50 20733.62 u 50 3.15 v 50 -0.30 gh 70 18653.02 u 70 7.58 v 70 -0.23
    //   35,262.5:   gh 50 20736.95 u 50 4.54 v 50 -2.27 gh 70 18663.72 u 70 7.51 v 70 2.40
    //   35,265:     gh 50 20742.76 u 50 3.43 v 50 -1.04 gh 70 18665.40 u 70 5.56 v 70 -1.59
    let (ti, tj) = (0.48, 0.76);
    let bilinear = |nw: f64, ne: f64, sw: f64, se: f64| {
        (1.0 - ti) * (1.0 - tj) * nw + ti * (1.0 - tj) * ne + (1.0 - ti) * tj * sw + ti * tj * se
    };
    let geometric = |h: f64| 6_356_766.0 * h / (6_356_766.0 - h);
    let z50 = geometric(bilinear(20727.15, 20733.62, 20736.95, 20742.76));
    let z70 = geometric(bilinear(18649.17, 18653.02, 18663.72, 18665.40));
    let u = [bilinear(6.01, 7.58, 7.51, 5.56), bilinear(5.21, 3.15, 4.54, 3.43)];
    let v = [bilinear(2.76, -0.23, 2.40, -1.59), bilinear(-0.46, -0.30, -2.27, -1.04)];
    let t = (19_400.0 - z70) / (z50 - z70);
    let expected = [u[0] + t * (u[1] - u[0]), v[0] + t * (v[1] - v[0])];
    let got = model.cells[geometry.cell(geometry.column(10, 10), 5)].mean_mps;
    // The file's values are the printed ones to within their packing precision (0.01 m/s, 0.01 gpm).
    assert!((got.x - expected[0]).abs() < 1e-3 && (got.y - expected[1]).abs() < 1e-3, "{got:?} vs {expected:?}");
    let planner_host::wind::WindSource::Forecast(f) = &model.source else { panic!("a gridded source") };
    assert_eq!(f.levels_used_hpa, [100.0, 70.0, 50.0]);
    assert_eq!(
        (f.reference_time.as_deref(), f.valid_time.as_deref()),
        (Some("2011-10-08T00:00:00Z"), Some("2011-10-11T00:00:00Z"))
    );
    // The fingerprint covers the messages decoded: gh at all 9 levels, u and v at the 3 used, in file order.
    let total: u64 = Inventory::scan(Path::new(GFS))
        .unwrap()
        .fields
        .iter()
        .filter(|x| x.variable == Variable::Gh || [100.0, 70.0, 50.0].contains(&x.level_hpa))
        .map(|x| x.length)
        .sum();
    assert_eq!(f.message_bytes.len() as u64, total);
}

#[test]
fn plan_and_sources_run_on_the_gfs_scenario() {
    let out = run(&["wind", "--scenario", GFS_SCENARIO, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &json["provenance"];
    assert_eq!(p["format"], "grib2");
    assert_eq!(p["valid_time"], "2011-10-11T00:00:00Z");
    assert_eq!(p["reference_time"], "2011-10-08T00:00:00Z");
    assert_eq!(p["member"], serde_json::Value::Null);
    assert_eq!(p["levels_used_hpa"], serde_json::json!([100.0, 70.0, 50.0]));
    assert_eq!(p["grid"]["ni"], 144);
    let out = run(&["sources", GEFS_JPEG, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["messages"], 45);
    assert_eq!(json["forecasts"][0]["member"], 0);
    assert_eq!(json["forecasts"][0]["levels_hpa"].as_array().unwrap().len(), 9);
    assert_eq!(json["forecasts"][0]["variables"], serde_json::json!(["gh", "u", "v"]));
}

#[test]
fn truncated_or_corrupted_files_fail_with_one_line_and_no_output() {
    let dir = temp_dir("damaged");
    let bytes = std::fs::read(GFS).unwrap();
    // Cut inside message 2: message 1 is 16 759 bytes and message 2 is 9 109 (grib_get -p totalLength
    // -w count=1, then count=2, on data/gfs-2011-10-08-00z-f072-2p5deg-strat.grib2).
    let truncated = dir.join("truncated.grib2");
    std::fs::write(&truncated, &bytes[..20_000]).unwrap();
    // Message 1's end marker `7777` overwritten.
    let first_len = u64::from_be_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let mut no_end = bytes.clone();
    no_end[first_len - 4..first_len].copy_from_slice(b"XXXX");
    let no_end_path = dir.join("no-end.grib2");
    std::fs::write(&no_end_path, &no_end).unwrap();
    for (file, needle) in [
        (&truncated, "message 2 at byte 16759: truncated (the message needs 9109 bytes, the file has 3241 left)"),
        (&no_end_path, "message 1 at byte 0: does not end with `7777`"),
    ] {
        for args in [
            vec!["sources", file.to_str().unwrap()],
            vec!["plan", "--scenario", scenario_with(&dir, file, &[]).to_str().unwrap()],
        ] {
            let line = one_line_failure(&run(&args));
            assert!(line.contains(needle) && line.contains(file.to_str().unwrap()), "{args:?}: {line}");
        }
    }
}

/// Found by fuzzing (`fuzz/run grib2`): a message whose section headers were mutated (at byte 143 a
/// section of length 0 and number 0) made the `grib` crate's arithmetic underflow (`size − 5`: a panic
/// with overflow checks, a wrapped length without). The reader now walks every section header before
/// the crate reads the message.
#[test]
fn a_section_shorter_than_its_header_is_refused_before_the_grib_crate_reads_it() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzz/grib2-section-length-below-header.grib2");
    let err = Inventory::scan(Path::new(file)).unwrap_err().to_string();
    assert!(err.contains("message 1 at byte 0: section number 0 at byte 143 (sections are 1–7)"), "{err}");
    let line = one_line_failure(&run(&["sources", file]));
    assert!(line.contains("section number 0 at byte 143"), "{line}");
}

/// Found by fuzzing (`fuzz/ci`): a forecast time so far from the reference time that the valid time
/// leaves chrono's range made the `grib` crate's `temporal_info` panic on its `DateTime + TimeDelta`.
/// The fixture is the first message of `gefs-c00-v-on-shifted-grid.grib2` with Section 4 octet 18 set
/// to 12 (twelve hours) and octets 19–22 to ff ff ff ff; `grib_ls -p
/// indicatorOfUnitOfTimeRange,forecastTime` reads them as 12 and −2147483647 (the top bit is the sign).
#[test]
fn a_valid_time_outside_the_calendar_is_an_error_not_a_panic() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/fuzz/grib2-forecast-time-past-chrono-range.grib2");
    let err = Inventory::scan(Path::new(file)).unwrap_err().to_string();
    assert!(err.contains("forecast time -2147483647 × 43200 s from 2004-12-09 12:00:00 UTC"), "{err}");
    let line = one_line_failure(&run(&["sources", file]));
    assert!(line.contains("outside the years ±262 000"), "{line}");
}

#[test]
fn a_wrong_time_or_member_a_layer_outside_the_levels_are_one_line_errors() {
    let dir = temp_dir("selection");
    let gfs = Path::new(GFS);
    let cases = [
        (vec![("time =", "time = \"2011-10-12T00:00:00Z\"")], "no forecast valid at 2011-10-12T00:00:00Z; the file holds valid 2011-10-11T00:00:00Z (run 2011-10-08T00:00:00Z +72 h)"),
        (vec![("time =", "member = 3")], "no forecast of member 3"),
        (vec![("station_alt_m", "station_alt_m = 40000.0")], "layer altitude 39000 m at cell (0,0) is outside the file's levels"),
        (vec![("time =", "time = \"2011-10-11T00:00:00+02:00\"")], "wind.time: must be in UTC"),
    ];
    for (edits, needle) in cases {
        let scenario = scenario_with(&dir, gfs, &edits);
        let line = one_line_failure(&run(&["plan", "--scenario", scenario.to_str().unwrap()]));
        assert!(line.contains(needle), "{edits:?}: {line}");
    }
}

/// `tests/data/gefs-c00-v-on-shifted-grid.grib2`: the GEFS control's u, v, gh at 70 and 50 hPa with v's
/// grid moved 1.25° east (ecCodes, commands in `tests/data/README.md`). Such a file is refused with one
/// line naming the file, the field and the fault; `compile` writes nothing.
#[test]
fn u_and_v_on_different_grids_are_refused_through_the_binary() {
    let file = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/gefs-c00-v-on-shifted-grid.grib2"));
    // grib_ls -p count,shortName,level,longitudeOfFirstGridPointInDegrees …shifted-grid.grib2
    //   1 gh 70 0 / 2 gh 50 0 / 3 u 70 0 / 4 v 70 1.25 / 5 u 50 0 / 6 v 50 1.25
    let dir = temp_dir("different-grids");
    let scenario = scenario_with(&dir, file, &[("time =", "time = \"2004-12-12T12:00:00Z\"")]);
    let expected = format!(
        "{}: v at 70 hPa (message 4) is on a different grid than gh at 70 hPa (message 1); u, v and gh must share one grid",
        file.display()
    );
    let line = one_line_failure(&run(&["plan", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains(&expected), "{line}");
    let table = dir.join("policy.bin");
    let out = run(&["compile", "--scenario", scenario.to_str().unwrap(), "-o", table.to_str().unwrap()]);
    assert!(one_line_failure(&out).contains(&expected));
    let mut left: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    left.sort();
    assert_eq!(left, ["scenario.toml"], "nothing written beside the scenario");
}

/// `tests/data/uvt-1988-01-n32-gaussian.grib2`: a regular Gaussian grid (template 3.40, N = 32, 128 × 64)
/// holding NCAR's real January 1988 u and v (`uvt.nc`) at 100, 70, 50, 30 hPa and gh = the US Standard
/// Atmosphere height + 2 m per degree of latitude (`tests/data/make-gaussian-grib2.py`, then ecCodes'
/// `grib_filter`; commands in `tests/data/README.md`).
#[test]
fn a_regular_gaussian_grid_is_read_on_its_gaussian_latitudes() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/uvt-1988-01-n32-gaussian.grib2");
    let inventory = Inventory::scan(Path::new(file)).unwrap();
    let planner_host::wind::grib2::FieldGrid::LatLon(grid) = &inventory.fields[0].grid else {
        panic!("{:?}", inventory.fields[0].grid)
    };
    // grib_get_data -L "%.6f %.6f" -w shortName=u,level=70 …n32-gaussian.grib2: rows 87.863799,
    // 85.096527, 82.312913, …, row 18 (0-based) 37.673090, row 19 34.882521, …, the last −87.863799;
    // columns 0 … 357.1875 E (360°/128 = 2.8125°, though the file's Di says 2.813).
    let lats = grid.lats_deg.as_ref().unwrap();
    assert_eq!((grid.ni, grid.nj, lats.len()), (128, 64, 64));
    for (j, lat) in [(0, 87.863799), (1, 85.096527), (2, 82.312913), (18, 37.673090), (19, 34.882521), (63, -87.863799)]
    {
        assert!((lats[j] - lat).abs() < 1e-6, "row {j}: {} ≠ {lat}", lats[j]);
    }
    assert!((grid.di_deg - 2.8125).abs() < 1e-12 && grid.is_global(), "{grid:?}");
    // Values against ecCodes at two corners (grib_get_data … -F "%.6f"): u 70 hPa at (87.863799, 0)
    // −1.700935 and at (37.673090, 264.375) 21.076408.
    let u70 = field(&inventory, Variable::U, 70.0);
    assert!((f64::from(u70[0]) + 1.700935).abs() < 1e-5 && (f64::from(u70[18 * 128 + 94]) - 21.076408).abs() < 1e-5);
    // The goal cell (10, 10) of the GFS scenario, 35.6 N 263.7 E, layer 5 at 19 400 m, by hand (python) from
    // grib_get_data -F "%.6f" -w shortName=…,level=70/50 at rows 37.673090/34.882521, columns 261.5625/264.375:
    //   gh 70: 18517.347656 (north row) 18511.769531 (south row); gh 50: 20651.347656, 20645.769531
    //   u 70: 19.870354 21.076408 / 21.455315 22.584221;  u 50: 14.801697 15.730408 / 15.545837 16.193298
    //   v 70: -1.070013 0.019831 / 0.785456 2.223932;     v 50: -1.137218 -0.378429 / 0.217274 0.965321
    // ti = (263.7 − 261.5625)/2.8125 = 0.76, tj = (37.673090 − 35.6)/(37.673090 − 34.882521) = 0.742892 (the
    // uneven rows), bilinear, z = R·H/(R − H): z70 = 18 567.278 m, z50 = 20 714.486 m, linear in z at 19 400 m:
    // (east, north) = (19.586465, 0.986856) m/s.
    let dir = temp_dir("gaussian");
    let scenario = scenario_with(&dir, Path::new(file), &[("time =", "time = \"1988-01-01T00:00:00Z\"")]);
    let scenario = Scenario::from_file(&scenario).unwrap();
    let geometry = Geometry::new(&scenario, Mode::ThreeD);
    let model = WindModel::build(&scenario, &geometry).unwrap();
    let got = model.cells[geometry.cell(geometry.column(10, 10), 5)].mean_mps;
    assert!((got.x - 19.586465).abs() < 1e-4 && (got.y - 0.986856).abs() < 1e-4, "{got:?}");
}

/// `tests/data/reduced-gg-n32-constant.grib2`: ecCodes' reduced Gaussian N32 sample (template 3.40 with a
/// list of points per row, constant values) as gh, u and v at 70 and 50 hPa (`grib_set -s
/// shortName=…,level=…`, `tests/data/README.md`): listed by `sources`, refused by `plan` with one line.
#[test]
fn a_reduced_gaussian_grid_is_refused_with_one_line() {
    let file = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/reduced-gg-n32-constant.grib2"));
    // grib_ls -p shortName,level,gridType,Ni … → reduced_gg, Ni MISSING, dataDate 20100912, dataTime 1200
    let fault = "message 1: reduced Gaussian grid (template 3.40 with a list of points per row) not supported";
    let out = run(&["sources", file.to_str().unwrap()]);
    assert!(out.status.success() && String::from_utf8_lossy(&out.stdout).contains("reduced Gaussian grid"));
    let dir = temp_dir("reduced-gaussian");
    let scenario = scenario_with(&dir, file, &[("time =", "time = \"2010-09-12T12:00:00Z\"")]);
    let line = one_line_failure(&run(&["plan", "--scenario", scenario.to_str().unwrap()]));
    assert!(line.contains(&format!("{}: {fault}", file.display())), "{line}");
}
