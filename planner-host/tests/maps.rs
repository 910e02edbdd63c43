//! `paths` and `reach` with `--geojson` / `--kml`, end to end: the files are parsed back (georust's
//! geojson parser; quick-xml's reader for KML) and every position is checked against the flight code's
//! own geometry, `policy_runtime::Grid`, built here from the scenario's numbers.

use policy_runtime::Grid;
use quick_xml::events::Event;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;
use std::str::FromStr;

fn planner(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_planner-host")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

/// A 9 × 9 version of the default scenario (the real soundings), 3 layers, with its folder.
fn scenario(name: &str) -> (PathBuf, PathBuf) {
    let text = planner_host::scenario::DEFAULT_TOML
        .replace("nx = 21 ", "nx = 9 ")
        .replace("ny = 21 ", "ny = 9 ")
        .replace("nz = 11 ", "nz = 3 ")
        .replace("goal = [10, 10]", "goal = [4, 4]")
        .replace("samples = 1000", "samples = 200")
        .replace("cell = [3, 15]", "cell = [3, 6]")
        .replace("cell = [16, 6]", "cell = [7, 6]")
        .replace("cell = [17, 14]", "cell = [8, 5]");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("maps-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("small.toml");
    std::fs::write(&file, text).unwrap();
    (file, dir)
}

/// The flight side's grid of that scenario in 3D (three layers over 19 400 ± 1000 m) or 2D.
fn grid(nz: u16) -> Grid {
    let (lowest, spacing) = (18_400.0, 1000.0);
    Grid {
        center_lat_deg: 35.6,
        center_lon_deg: -96.3,
        nx: 9,
        ny: 9,
        nz,
        cell_m: 20_000.0,
        lowest_layer_alt_m: if nz == 1 { 19_400.0 } else { lowest },
        layer_spacing_m: spacing,
        sectors: 8,
    }
}

fn cell_of(v: &Value) -> [u16; 2] {
    [v[0].as_u64().unwrap() as u16, v[1].as_u64().unwrap() as u16]
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Twice the signed area of a ring `(lon, lat)`: positive when counter-clockwise.
fn signed_area(ring: &[[f64; 2]]) -> f64 {
    ring.windows(2).map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1]).sum()
}

/// Checks a cell's ring against the flight grid: closed, counter-clockwise, its corners the cell's
/// corners in local metres (projected back by the flight code) and its middle the cell centre.
fn check_ring(ring: &[[f64; 2]], g: &Grid, cell: [u16; 2]) {
    assert_eq!(ring.len(), 5, "{ring:?}");
    assert_eq!(ring[0], ring[4], "closed");
    assert!(signed_area(ring) > 0.0, "counter-clockwise: {ring:?}");
    let (ce, cn) = g.cell_centre_m(cell[0], cell[1]);
    let half = g.cell_m / 2.0;
    let want = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    for (p, (de, dn)) in ring.iter().zip(want) {
        let (e, n) = g.project(p[1], p[0]);
        assert!(close(f64::from(e), f64::from(ce + de * half), 0.1), "{cell:?} corner east {e}");
        assert!(close(f64::from(n), f64::from(cn + dn * half), 0.1), "{cell:?} corner north {n}");
    }
    let (lat, lon) = g.cell_centre_latlon(cell[0], cell[1]);
    let mid = [(ring[0][0] + ring[2][0]) / 2.0, (ring[0][1] + ring[2][1]) / 2.0];
    assert!(close(mid[0], lon, 1e-9) && close(mid[1], lat, 1e-9), "{cell:?}: {mid:?} vs ({lon}, {lat})");
}

/// The same positions to the last few bits (JSON's and Rust's decimal parsers may round the last digit
/// apart).
fn assert_same(a: &[Vec<f64>], b: &[Vec<f64>]) {
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (p, q) in a.iter().zip(b) {
        assert!(p.len() == q.len() && p.iter().zip(q).all(|(x, y)| close(*x, *y, 1e-12)), "{a:?} vs {b:?}");
    }
}

fn features(path: &std::path::Path) -> Vec<geojson::Feature> {
    let text = std::fs::read_to_string(path).unwrap();
    geojson::FeatureCollection::from_str(&text).expect("valid GeoJSON").features
}

fn prop<'a>(f: &'a geojson::Feature, key: &str) -> &'a Value {
    f.properties.as_ref().and_then(|p| p.get(key)).unwrap_or(&Value::Null)
}

fn positions(f: &geojson::Feature) -> Vec<Vec<f64>> {
    match &f.geometry.as_ref().unwrap().value {
        geojson::GeometryValue::Point { coordinates } => vec![coordinates.as_slice().to_vec()],
        geojson::GeometryValue::LineString { coordinates } => {
            coordinates.iter().map(|p| p.as_slice().to_vec()).collect()
        }
        geojson::GeometryValue::Polygon { coordinates } => {
            assert_eq!(coordinates.len(), 1, "one exterior ring, no holes");
            coordinates[0].iter().map(|p| p.as_slice().to_vec()).collect()
        }
        other => panic!("unexpected geometry {}", other.type_name()),
    }
}

/// A KML Placemark as read back: name, its Data pairs, its geometry tag and coordinate tuples.
#[derive(Debug, Default)]
struct Placemark {
    name: String,
    data: BTreeMap<String, String>,
    geometry: String,
    altitude_mode: String,
    coords: Vec<Vec<f64>>,
}

/// Reads a KML file with quick-xml: the root's namespace and every Placemark.
fn read_kml(path: &std::path::Path) -> (String, Vec<Placemark>) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"), "{}", &text[..60]);
    let mut reader = quick_xml::Reader::from_str(&text);
    let (mut ns, mut marks, mut stack) = (String::new(), Vec::new(), Vec::<String>::new());
    let mut current: Option<Placemark> = None;
    let mut data_name = String::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => {
                let tag = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                for a in e.attributes() {
                    let a = a.unwrap();
                    let value = String::from_utf8(a.value.to_vec()).unwrap(); // no entities in these values
                    match (tag.as_str(), a.key.as_ref()) {
                        ("kml", b"xmlns") => ns = value,
                        ("Data", b"name") => data_name = value,
                        _ => {}
                    }
                }
                if tag == "Placemark" {
                    current = Some(Placemark::default());
                }
                if let (Some(p), "Point" | "LineString" | "Polygon") = (current.as_mut(), tag.as_str()) {
                    if p.geometry.is_empty() {
                        p.geometry = tag.clone();
                    }
                }
                stack.push(tag);
            }
            Event::End(_) => {
                let closed = stack.pop();
                if closed.as_deref() == Some("Placemark") {
                    marks.push(current.take().unwrap());
                }
            }
            Event::Text(t) => {
                let text = t.decode().unwrap().to_string();
                let (Some(p), Some(tag)) = (current.as_mut(), stack.last()) else { continue };
                let parent = stack.len().checked_sub(2).map(|i| stack[i].as_str());
                match (tag.as_str(), parent) {
                    ("name", Some("Placemark")) => p.name = text,
                    ("value", Some("Data")) => {
                        p.data.insert(data_name.clone(), text);
                    }
                    ("altitudeMode", _) => p.altitude_mode = text,
                    ("coordinates", _) => {
                        p.coords = text
                            .split_whitespace()
                            .map(|t| t.split(',').map(|x| x.parse().unwrap()).collect())
                            .collect();
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    (ns, marks)
}

#[test]
fn paths_maps_put_every_node_at_the_flight_codes_cell_centre_with_its_altitude_and_times() {
    let (file, dir) = scenario("paths");
    let (gj, kml) = (dir.join("paths.geojson"), dir.join("paths.kml"));
    let args = ["paths", "--scenario", file.to_str().unwrap(), "--umax-2d", "2", "--json"];
    let (code, out, err) =
        planner(&[&args[..], &["--geojson", gj.to_str().unwrap(), "--kml", kml.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 5, "5 starts × (2D u_max 2, 3D u_max 5)");
    assert_eq!(v["map_files"].as_array().unwrap().len(), 2);

    let features = features(&gj);
    let (kml_ns, marks) = read_kml(&kml);
    assert_eq!(kml_ns, "http://www.opengis.net/kml/2.2");
    let mut checked_nodes = 0;
    for row in rows {
        let (start, plan) = (row["start"].as_str().unwrap(), row["config"].as_str().unwrap());
        let g = grid(if plan.starts_with("3D") { 3 } else { 1 });
        let nodes = row["path"]["nodes"].as_array().unwrap();
        // The expected positions, altitudes and times, from the flight grid and the path's own hops.
        let mut elapsed = 0.0;
        let mut want = Vec::new();
        for n in nodes {
            let cell = cell_of(&n["cell"]);
            let (lat, lon) = g.cell_centre_latlon(cell[0], cell[1]);
            let layer = n["layer"].as_u64().unwrap() as u16;
            let hop = n["hop_h"].as_f64().unwrap();
            want.push((cell, lon, lat, f64::from(g.layer_alt_m(layer)), layer, hop, elapsed));
            elapsed += hop;
        }
        let is = |f: &&geojson::Feature, kind: &str| {
            prop(f, "kind") == kind && prop(f, "start") == start && prop(f, "plan") == plan
        };
        let line: Vec<_> = features.iter().filter(|f| is(f, "path")).collect();
        assert_eq!(line.len(), 1, "{start} {plan}");
        let coords = positions(line[0]);
        assert_eq!(coords.len(), want.len());
        for (c, w) in coords.iter().zip(&want) {
            assert_eq!(c.len(), 3, "[lon, lat, alt]");
            assert!(close(c[0], w.1, 1e-9) && close(c[1], w.2, 1e-9), "{start} {plan}: {c:?} vs {w:?}");
            assert!(close(c[2], w.3, 0.01), "{start} {plan}: altitude {} vs {}", c[2], w.3);
        }
        assert_eq!(prop(line[0], "expected_h"), &row["expected_h"]);
        let mut points: Vec<_> = features.iter().filter(|f| is(f, "node")).collect();
        points.sort_by_key(|f| prop(f, "index").as_u64());
        assert_eq!(points.len(), want.len());
        for (f, w) in points.iter().zip(&want) {
            let p = &positions(f)[0];
            assert!(close(p[0], w.1, 1e-9) && close(p[1], w.2, 1e-9) && close(p[2], w.3, 0.01), "{p:?} {w:?}");
            assert_eq!(cell_of(prop(f, "cell")), w.0);
            assert_eq!(prop(f, "layer").as_u64(), Some(u64::from(w.4)));
            assert!(close(prop(f, "hop_h").as_f64().unwrap(), w.5, 1e-12));
            assert!(close(prop(f, "elapsed_h").as_f64().unwrap(), w.6, 1e-9), "{start} {plan}");
            checked_nodes += 1;
        }
        // The same line in the KML, at absolute altitudes, and one Point placemark per node.
        let name = format!("{start} {plan}");
        let mark = marks.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no placemark {name}"));
        assert_eq!((mark.geometry.as_str(), mark.altitude_mode.as_str()), ("LineString", "absolute"));
        assert_eq!(mark.data["kind"], "path");
        assert_same(&mark.coords, &coords);
        let kml_nodes: Vec<_> = marks
            .iter()
            .filter(|m| {
                m.data.get("kind").map(String::as_str) == Some("node")
                    && m.data["start"] == start
                    && m.data["plan"] == plan
            })
            .collect();
        assert_eq!(kml_nodes.len(), want.len());
        for m in kml_nodes {
            let w = &want[m.data["index"].parse::<usize>().unwrap()];
            assert_eq!(m.geometry, "Point");
            assert!(
                close(m.coords[0][0], w.1, 1e-9)
                    && close(m.coords[0][1], w.2, 1e-9)
                    && close(m.coords[0][2], w.3, 0.01)
            );
            assert!(close(m.data["elapsed_h"].parse().unwrap(), w.6, 1e-9));
        }
    }
    assert!(checked_nodes > 20, "{checked_nodes}");
    // The goal and the five start points, at their cell centres, in both files.
    let g = grid(3);
    let named: Vec<(&str, [u16; 2])> =
        vec![("goal", [4, 4]), ("SP1", [3, 6]), ("SP2", [5, 4]), ("SP3", [7, 6]), ("SP4", [8, 5]), ("SP5", [1, 2])];
    for (name, cell) in named {
        let (lat, lon) = g.cell_centre_latlon(cell[0], cell[1]);
        let f = features.iter().find(|f| prop(f, "name") == name).unwrap_or_else(|| panic!("{name}"));
        assert_eq!(prop(f, "kind"), if name == "goal" { "goal" } else { "start" });
        assert_same(&positions(f), &[vec![lon, lat]]);
        let m = marks.iter().find(|m| m.name == name).unwrap();
        assert_same(&m.coords, &[vec![lon, lat]]);
    }
}

#[test]
fn reach_maps_are_the_reachable_cells_as_closed_counter_clockwise_cells_of_the_flight_grid() {
    let (file, dir) = scenario("reach");
    let (gj, kml) = (dir.join("reach.geojson"), dir.join("reach.kml"));
    let args = ["reach", "--scenario", file.to_str().unwrap(), "--umax", "2,5", "--json"];
    let (code, out, err) =
        planner(&[&args[..], &["--geojson", gj.to_str().unwrap(), "--kml", kml.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let g = grid(3);
    let features = features(&gj);
    let (_, marks) = read_kml(&kml);
    let mut total = 0;
    for m in v["maps"].as_array().unwrap() {
        let umax = m["umax_mps"].as_f64().unwrap();
        let plan = format!("3D u_max {umax}");
        let reachable: Vec<usize> = (0..81).filter(|&c| m["reachable"][c].as_bool().unwrap()).collect();
        assert!(!reachable.is_empty(), "{plan}");
        let cells: Vec<_> =
            features.iter().filter(|f| prop(f, "kind") == "cell" && prop(f, "plan") == plan.as_str()).collect();
        let mut got: Vec<usize> = cells
            .iter()
            .map(|f| {
                let c = cell_of(prop(f, "cell"));
                usize::from(c[1]) * 9 + usize::from(c[0])
            })
            .collect();
        got.sort_unstable();
        assert_eq!(got, reachable, "{plan}: the polygons are the reachable cells");
        for f in &cells {
            let cell = cell_of(prop(f, "cell"));
            let c = usize::from(cell[1]) * 9 + usize::from(cell[0]);
            let ring: Vec<[f64; 2]> = positions(f).iter().map(|p| [p[0], p[1]]).collect();
            check_ring(&ring, &g, cell);
            assert_eq!(prop(f, "prob_within_deadline"), &m["prob_within_deadline"][c]);
            assert_eq!(prop(f, "expected_h"), &m["expected_h"][c]);
            let name = format!("({}, {}) {plan}", cell[0], cell[1]);
            let mark = marks.iter().find(|k| k.name == name).unwrap_or_else(|| panic!("{name}"));
            assert_eq!(mark.geometry, "Polygon");
            assert_same(&mark.coords, &positions(f));
            let p: f64 = mark.data["prob_within_deadline"].parse().unwrap();
            assert!(close(p, m["prob_within_deadline"][c].as_f64().unwrap(), 1e-12), "{name}: {p}");
            total += 1;
        }
    }
    assert!(total > 10, "{total}");
    // `plot --geojson` reads the file back and draws the last plan's cells (u_max 5) and the six points.
    let figs = dir.join("figs");
    let (code, out, err) = planner(&["plot", "--geojson", gj.to_str().unwrap(), "--out", figs.to_str().unwrap()]);
    assert_eq!((code, out.trim()), (0, figs.join("map.svg").to_str().unwrap()), "{err}");
    let svg = std::fs::read_to_string(figs.join("map.svg")).unwrap();
    let last = v["maps"][1]["reachable"].as_array().unwrap().iter().filter(|r| r.as_bool().unwrap()).count();
    assert_eq!(svg.matches("<polygon").count(), last, "one polygon per reachable cell of u_max 5");
    for name in ["goal", "SP1", "SP5"] {
        assert!(svg.contains(&format!("\n{name}\n</text>")), "{name}");
    }
}

#[test]
fn an_unwritable_map_file_is_an_error_of_one_line_and_a_folder_is_refused_before_planning() {
    let (file, dir) = scenario("refused");
    let file = file.to_str().unwrap();
    for (cmd, flag) in [("paths", "--geojson"), ("reach", "--kml")] {
        // A folder cannot be replaced: refused before anything is planned (nothing printed).
        let (code, out, err) = planner(&[cmd, "--scenario", file, flag, dir.to_str().unwrap()]);
        assert_eq!(code, 1, "{cmd}: {out}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("planner-host: error: ") && err.contains("cannot write: not a regular file"), "{err}");
        assert!(out.is_empty(), "{out}");
        // A file in a missing folder fails when written, also in one line, and leaves nothing behind.
        let bad = dir.join("no-such-folder").join("m.map");
        let few = if cmd == "paths" { "--umax-2d" } else { "--umax" };
        let (code, out, err) = planner(&[cmd, "--scenario", file, few, "5", flag, bad.to_str().unwrap()]);
        assert_eq!(code, 1, "{cmd}: {out}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("m.map: cannot write"), "{err}");
        assert!(!bad.parent().unwrap().exists());
    }
}
