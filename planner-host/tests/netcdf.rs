//! NetCDF on real data (NCAR's January 1988 u, v, T, classic and NetCDF-4): values against `ncdump`,
//! the two formats against each other, heights from the US Standard Atmosphere (the file has no
//! geopotential), damaged files through the binary, and the ensemble estimate of κ and ρ on a file this
//! test writes from the real fields.
#![cfg(feature = "netcdf")]

use planner_host::grid::Geometry;
use planner_host::scenario::{Mode, Scenario};
use planner_host::wind::gridded::GriddedSource;
use planner_host::wind::netcdf::{HeightSource, NetcdfFile};
use planner_host::wind::{WindModel, WindSource};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
const CLASSIC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/uvt.nc");
const NC4: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nc4uvt.nc");

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aerostat-netcdf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// The default scenario reading `file` as NetCDF, with `extra` lines added to `[wind]`.
fn scenario_file(dir: &Path, file: &str, extra: &str) -> PathBuf {
    let text = Scenario::default_scenario().to_toml().unwrap();
    let mut scenario: toml::Table = toml::from_str(&text).unwrap();
    let wind = scenario["wind"].as_table_mut().unwrap();
    wind.remove("stations");
    wind.insert("soundings".into(), file.into());
    wind.insert("format".into(), "netcdf".into());
    let extra: toml::Table = toml::from_str(extra).unwrap();
    wind.extend(extra);
    let path = dir.join("scenario.toml");
    std::fs::write(&path, toml::to_string(&scenario).unwrap()).unwrap();
    path
}

/// Index of `U(0, lev, 44, 93)`: latitude 34.88252 N, longitude 81.5625 E (`ncdump -v lat,lon -f c`).
const POINT: usize = 44 * 128 + 93;

#[test]
fn classic_values_match_ncdump_and_netcdf4_holds_the_same() {
    let classic = NetcdfFile::open(Path::new(CLASSIC)).unwrap();
    let nc4 = NetcdfFile::open(Path::new(NC4)).unwrap();
    // `ncdump -v lev uvt.nc`: lev = 1000, 850, 700, 500, 400, 300, 250, 200, 150, 100, 70, 50, 30, 10 ;
    assert_eq!(classic.levels_hpa, [1000., 850., 700., 500., 400., 300., 250., 200., 150., 100., 70., 50., 30., 10.]);
    assert_eq!(classic.height_source(), HeightSource::UsStandardAtmosphere1976);
    assert_eq!((classic.grid.ni, classic.grid.nj), (128, 64));
    assert_eq!(classic.grid, nc4.grid);
    let (mut a, mut b) = (classic.source(0, None), nc4.source(0, None));
    for level in 0..14 {
        let [ua, va] = a.wind(level).unwrap();
        let [ub, vb] = b.wind(level).unwrap();
        assert!(ua.iter().zip(&ub).all(|(x, y)| x.to_bits() == y.to_bits()), "U at level {level}");
        assert!(va.iter().zip(&vb).all(|(x, y)| x.to_bits() == y.to_bits()), "V at level {level}");
    }
    // `ncdump -v U -f c uvt.nc | grep -F '// U(0,11,44,93)'` →     13.99867,   // U(0,11,44,93)
    // `ncdump -v V -f c uvt.nc | grep -F '// V(0,11,44,93)'` →     -1.281148,   // V(0,11,44,93)
    // `ncdump -v U -f c uvt.nc | grep -F '// U(0,10,44,93)'` →     21.20346,   // U(0,10,44,93)
    // `ncdump -v V -f c uvt.nc | grep -F '// V(0,12,44,93)'` →     -2.181572,   // V(0,12,44,93)
    let [u50, v50] = a.wind(11).unwrap();
    assert!((u50[POINT] - 13.99867).abs() < 1e-5 && (v50[POINT] + 1.281148).abs() < 1e-6);
    assert!((a.wind(10).unwrap()[0][POINT] - 21.20346).abs() < 1e-5);
    assert!((a.wind(12).unwrap()[1][POINT] + 2.181572).abs() < 1e-6);
}

#[test]
fn the_binary_builds_the_same_wind_from_both_formats_with_standard_atmosphere_heights() {
    let dir = temp_dir("formats");
    let mut cells = Vec::new();
    for file in [CLASSIC, NC4] {
        let path = scenario_file(&dir, file, "");
        let out = run(&["wind", "--scenario", path.to_str().unwrap(), "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["provenance"]["heights"], "us-standard-atmosphere-1976");
        assert_eq!(json["provenance"]["format"], "netcdf");
        // 18.4–20.4 km lie between 100 hPa (16 180 gpm) and 50 hPa (20 576 gpm).
        assert_eq!(json["provenance"]["levels_used_hpa"], serde_json::json!([100.0, 70.0, 50.0]));
        cells.push(json["cells"].clone());
    }
    assert_eq!(cells[0], cells[1]);
}

#[test]
fn truncated_or_corrupted_files_exit_1_with_one_line_and_no_output() {
    let dir = temp_dir("damaged");
    let classic = std::fs::read(CLASSIC).unwrap();
    let nc4 = std::fs::read(NC4).unwrap();
    let mut corrupt = classic.clone();
    corrupt[4..40].fill(0xff);
    // `tail.nc` lacks only its last 100 bytes: libnetcdf would read them as fill values.
    let cases = [
        ("short.nc", classic[..600_000].to_vec()),
        ("tail.nc", classic[..classic.len() - 100].to_vec()),
        ("short4.nc", nc4[..1_000_000].to_vec()),
        ("bad.nc", corrupt),
    ];
    for (name, bytes) in cases {
        let file = dir.join(name);
        std::fs::write(&file, bytes).unwrap();
        let path = scenario_file(&dir, file.to_str().unwrap(), "");
        for args in [vec!["wind", "--scenario", path.to_str().unwrap()], vec!["sources", file.to_str().unwrap()]] {
            let out = run(&args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{name} {args:?}: {stderr}");
            assert!(out.stdout.is_empty(), "{name}: partial output");
            assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
            assert!(stderr.contains(name), "{name}: {stderr}");
        }
    }
}

/// The classic file's data end, read off its header, is the file's length: 1 379 116 bytes
/// (`stat -c %s uvt.nc`), as a classic file written by libnetcdf ends with its last variable.
#[test]
fn the_classic_header_places_the_data_end_at_the_end_of_the_file() {
    let classic = std::fs::read(CLASSIC).unwrap();
    assert_eq!(classic.len(), 1_379_116);
    assert_eq!(planner_host::wind::netcdf::classic_data_end(&classic), Ok(1_379_116));
    assert!(planner_host::wind::netcdf::classic_data_end(&classic[..1000]).is_err(), "a cut header");
}

/// Files with a record (unlimited) dimension, two records, in each classic variant, written by `ncgen -k
/// 1|2|5 -o ncgen-record-cdfK.nc ncgen-record.cdl` (netCDF 4.9): the last record ends the file, so the
/// data end is the file's length (`stat -c %s`: 892, 920 and 1172 bytes).
#[test]
fn record_variables_end_where_ncgen_ends_the_file_in_all_three_variants() {
    for (file, len) in [("ncgen-record-cdf1.nc", 892), ("ncgen-record-cdf2.nc", 920), ("ncgen-record-cdf5.nc", 1172)] {
        let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(file)).unwrap();
        assert_eq!(bytes.len(), len, "{file}");
        assert_eq!(planner_host::wind::netcdf::classic_data_end(&bytes), Ok(len as u64), "{file}");
    }
}

/// Found by `fuzz/run netcdf_classic` (mutating `ncgen-record-cdf5.nc`): a CDF-5 header whose third
/// dimension name is 2⁶⁴ − 1 bytes long (`xxd`: the second name is 5 bytes `leve\xff` at 0x34, its
/// length 0xffff_ffff_ffff_ffff at 0x3C, then the third name's length, bytes 0x44–0x4B, all `ff`). Rounding that up to a multiple of 4 overflowed (a panic with overflow checks,
/// a 0-byte skip without); it is refused as too long.
#[test]
fn a_name_length_near_2_pow_64_is_refused_not_wrapped() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz/netcdf-cdf5-name-length-near-2-64.nc");
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(planner_host::wind::netcdf::classic_data_end(&bytes), Err("too long".to_string()));
    // The same fault, built by hand: `CDF` 5, numrecs 0, a dimension list of one, its name u64::MAX long.
    let mut header = b"CDF\x05".to_vec();
    header.extend_from_slice(&0u64.to_be_bytes());
    header.extend_from_slice(&0x0Au32.to_be_bytes());
    header.extend_from_slice(&1u64.to_be_bytes());
    header.extend_from_slice(&u64::MAX.to_be_bytes());
    assert_eq!(planner_host::wind::netcdf::classic_data_end(&header), Err("too long".to_string()));
}

#[test]
fn sources_lists_times_levels_variables_and_grid() {
    let out = run(&["sources", CLASSIC, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let s = &json["summary"];
    assert_eq!(s["wind_variables"], serde_json::json!(["U", "V"]));
    assert_eq!(s["heights"], "us-standard-atmosphere-1976");
    assert_eq!(s["levels_hpa"].as_array().unwrap().len(), 14);
    assert_eq!(s["variables"], serde_json::json!(["lat", "lon", "gw", "lev", "time", "date", "U", "V", "T"]));
    assert_eq!(s["grid"]["ni"], 128);
}

/// The real (U, V) at 34.88 N 81.56 E at 70, 50 and 30 hPa (`ncdump -v U,V -f c uvt.nc`, indices
/// (0,10,44,93), (0,11,44,93), (0,12,44,93)):
///     21.20346,   // U(0,10,44,93)      0.2574995,   // V(0,10,44,93)
///     13.99867,   // U(0,11,44,93)      -1.281148,   // V(0,11,44,93)
///     11.85492,   // U(0,12,44,93)      -2.181572,   // V(0,12,44,93)
const MEMBERS: [[f32; 2]; 3] = [[21.20346, 0.2574995], [13.99867, -1.281148], [11.85492, -2.181572]];

/// Writes an ERA5-style file (`u`, `v`, `z` on `pressure_level`, `valid_time`, `number`) with three
/// members; member m's wind is `MEMBERS[m]` everywhere, on both levels.
fn write_ensemble(path: &Path) {
    let mut f = netcdf::create(path).unwrap();
    f.add_dimension("valid_time", 1).unwrap();
    f.add_dimension("number", 3).unwrap();
    f.add_dimension("pressure_level", 2).unwrap();
    f.add_dimension("latitude", 3).unwrap();
    f.add_dimension("longitude", 5).unwrap();
    let mut t = f.add_variable::<i64>("valid_time", &["valid_time"]).unwrap();
    t.put_attribute("units", "seconds since 1970-01-01").unwrap();
    // 1988-01-01T00:00:00Z = 6574 days after 1970-01-01.
    t.put_values(&[6574i64 * 86_400], ..).unwrap();
    f.add_variable::<i64>("number", &["number"]).unwrap().put_values(&[0i64, 1, 2], ..).unwrap();
    let mut p = f.add_variable::<f64>("pressure_level", &["pressure_level"]).unwrap();
    p.put_attribute("units", "hPa").unwrap();
    p.put_values(&[100.0, 30.0], ..).unwrap();
    f.add_variable::<f64>("latitude", &["latitude"]).unwrap().put_values(&[40.0, 35.0, 30.0], ..).unwrap();
    f.add_variable::<f64>("longitude", &["longitude"])
        .unwrap()
        .put_values(&[-105.0, -100.0, -95.0, -90.0, -85.0], ..)
        .unwrap();
    let dims = ["valid_time", "number", "pressure_level", "latitude", "longitude"];
    let mut u = Vec::new();
    let mut v = Vec::new();
    let mut z = Vec::new();
    for [east, north] in MEMBERS {
        // 100 and 30 hPa at their standard heights, 16 180 and 23 849 gpm, as geopotential.
        for gpm in [16_180.0f32, 23_849.0] {
            for _ in 0..15 {
                u.push(east);
                v.push(north);
                z.push(gpm * 9.80665);
            }
        }
    }
    for (name, values) in [("u", u), ("v", v), ("z", z)] {
        f.add_variable::<f32>(name, &dims).unwrap().put_values(&values, ..).unwrap();
    }
}

#[test]
fn an_ensemble_gives_each_cell_the_members_mean_and_spread() {
    let dir = temp_dir("ensemble");
    let file = dir.join("ensemble.nc");
    write_ensemble(&file);
    let build = |extra: &str| {
        let path = scenario_file(&dir, file.to_str().unwrap(), extra);
        let scenario = Scenario::from_file(&path).unwrap();
        let geometry = Geometry::new(&scenario, Mode::ThreeD);
        WindModel::build(&scenario, &geometry).unwrap()
    };
    let model = build("time = \"1988-01-01T00:00:00Z\"\nuncertainty = \"ensemble\"");
    // By hand from MEMBERS: speeds 21.20502, 14.05717, 12.05398 (mean 15.77206, sample s 4.81051):
    // ρ = 4.81051 / 15.77206 = 0.30500. Unit vectors' resultant / 3: R̄ = 0.996857 ≥ 0.85, so
    // κ = 1/(R̄³ − 4R̄² + 3R̄) = 159.358. Mean vector ((21.20346 + 13.99867 + 11.85492)/3,
    // (0.2574995 − 1.281148 − 2.181572)/3) = (15.685683, −1.068407).
    for cell in &model.cells {
        assert!((cell.rho - 0.30500).abs() < 1e-4, "{}", cell.rho);
        assert!((cell.kappa - 159.358).abs() < 0.05, "{}", cell.kappa);
        assert!((cell.mean_mps.x - 15.685683).abs() < 1e-4 && (cell.mean_mps.y + 1.068407).abs() < 1e-4);
    }
    let WindSource::Forecast(p) = &model.source else { panic!("a forecast") };
    assert_eq!(p.ensemble_members, Some(vec![0, 1, 2]));
    assert_eq!(p.heights.as_deref(), Some("geopotential"));
    assert_eq!(p.valid_time.as_deref(), Some("1988-01-01T00:00:00Z"));
    // One member, fixed κ and ρ: that member's wind.
    let one = build("member = 1");
    assert!(one.cells.iter().all(|c| c.kappa == 8.2 && c.rho == 0.2));
    assert!((one.cells[0].mean_mps.x - 13.99867).abs() < 1e-4);
    // Several members without wind.member or the ensemble option: an error naming the file.
    let path = scenario_file(&dir, file.to_str().unwrap(), "");
    let out = run(&["wind", "--scenario", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("ensemble.nc") && stderr.contains("set wind.member"), "{stderr}");
}
