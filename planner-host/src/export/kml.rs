//! A [`Map`] as KML 2.2 (namespace `http://www.opengis.net/kml/2.2`, for Google Earth and QGIS), written
//! with the georust `kml` crate on quick-xml.
//!
//! One `Document` named after the map, with up to three `Folder`s:
//! * `reachable cells`: a `Placemark` per cell (named `(ix, iy) <plan>`), a `Polygon` whose outer ring is
//!   closed and counter-clockwise, clamped to the ground;
//! * `paths`: per path a `Placemark` (named `<start> <plan>`) with a `LineString` at the layer
//!   altitudes (`altitudeMode` `absolute`, coordinates `lon,lat,alt_m`), followed by a `Point`
//!   `Placemark` per node (named `<start> <index>`);
//! * `points`: the goal and the start points, clamped to the ground.
//!
//! Every `Placemark` carries its figures as `ExtendedData`/`Data` with the names of the GeoJSON
//! properties ([`super::geojson`]): `kind`, `plan`, `cell`, `prob_within_deadline`, `expected_h`,
//! `layer`, `alt_m`, `hop_h`, `elapsed_h`, … (an absent `expected_h` is written as `none`).

use super::map::{Map, PointKind};
use kml::types::{AltitudeMode, Coord, Element, Folder, Geometry, LineString, LinearRing, Placemark, Point, Polygon};
use kml::{Kml, KmlDocument, KmlVersion, KmlWriter};
use std::collections::HashMap;
use std::path::Path;

/// The KML 2.2 namespace.
pub const NAMESPACE: &str = "http://www.opengis.net/kml/2.2";

fn element(name: &str, attrs: &[(&str, &str)], content: Option<String>, children: Vec<Element>) -> Element {
    Element {
        name: name.to_string(),
        attrs: attrs.iter().map(|&(k, v)| (k.to_string(), v.to_string())).collect(),
        content,
        children,
    }
}

/// `<ExtendedData>` with one `<Data name=…><value>…</value></Data>` per pair.
fn extended_data(pairs: &[(&str, String)]) -> Element {
    let data = pairs
        .iter()
        .map(|(name, value)| {
            element("Data", &[("name", name)], None, vec![element("value", &[], Some(value.clone()), vec![])])
        })
        .collect();
    element("ExtendedData", &[], None, data)
}

fn placemark(name: String, data: &[(&str, String)], geometry: Geometry) -> Kml {
    Kml::Placemark(Placemark {
        name: Some(name),
        children: vec![extended_data(data)],
        geometry: Some(geometry),
        ..Placemark::default()
    })
}

fn folder(name: &str, elements: Vec<Kml>) -> Kml {
    Kml::Folder(Folder { name: Some(name.to_string()), elements, ..Folder::default() })
}

fn hours(h: Option<f64>) -> String {
    h.map_or("none".to_string(), |h| h.to_string())
}

fn cell(c: [u16; 2]) -> String {
    format!("{},{}", c[0], c[1])
}

/// The map as a KML document (see the module doc).
pub fn document(map: &Map) -> Kml {
    let mut folders = vec![Kml::Element(element("name", &[], Some(map.title.clone()), vec![]))];
    if !map.cells.is_empty() {
        let cells = map
            .cells
            .iter()
            .map(|c| {
                let ring = c.ring.iter().map(|&(lon, lat)| Coord::new(lon, lat, None)).collect();
                let outer = LinearRing { coords: ring, ..LinearRing::default() };
                let data = [
                    ("kind", "cell".to_string()),
                    ("plan", c.plan.clone()),
                    ("umax_mps", c.umax_mps.to_string()),
                    ("cell", cell(c.cell)),
                    ("prob_within_deadline", c.prob_within_deadline.to_string()),
                    ("prob_within_limit", c.prob_within_limit.to_string()),
                    ("expected_h", hours(c.expected_h)),
                ];
                let polygon = Polygon { outer, ..Polygon::default() };
                placemark(format!("({}, {}) {}", c.cell[0], c.cell[1], c.plan), &data, Geometry::Polygon(polygon))
            })
            .collect();
        folders.push(folder("reachable cells", cells));
    }
    if !map.paths.is_empty() {
        let mut paths = Vec::new();
        for p in &map.paths {
            let coords = p.nodes.iter().map(|n| Coord::new(n.lon_deg, n.lat_deg, Some(n.alt_m))).collect();
            let line = LineString { coords, altitude_mode: AltitudeMode::Absolute, ..LineString::default() };
            let end = serde_json::to_value(p.end).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
            let data = [
                ("kind", "path".to_string()),
                ("start", p.start.clone()),
                ("plan", p.plan.clone()),
                ("end", end),
                ("hours", p.hours.to_string()),
                ("expected_h", hours(p.expected_h)),
                ("prob_within_deadline", p.prob_within_deadline.to_string()),
                ("prob_within_limit", p.prob_within_limit.to_string()),
            ];
            paths.push(placemark(format!("{} {}", p.start, p.plan), &data, Geometry::LineString(line)));
            for (index, n) in p.nodes.iter().enumerate() {
                let point = Point {
                    coord: Coord::new(n.lon_deg, n.lat_deg, Some(n.alt_m)),
                    altitude_mode: AltitudeMode::Absolute,
                    ..Point::default()
                };
                let data = [
                    ("kind", "node".to_string()),
                    ("start", p.start.clone()),
                    ("plan", p.plan.clone()),
                    ("index", index.to_string()),
                    ("cell", cell(n.cell)),
                    ("layer", n.layer.to_string()),
                    ("alt_m", n.alt_m.to_string()),
                    ("hop_h", n.hop_h.to_string()),
                    ("elapsed_h", n.elapsed_h.to_string()),
                ];
                paths.push(placemark(format!("{} {index}", p.start), &data, Geometry::Point(point)));
            }
        }
        folders.push(folder("paths", paths));
    }
    let points = map
        .points
        .iter()
        .map(|p| {
            let kind = match p.kind {
                PointKind::Goal => "goal",
                PointKind::Start => "start",
            };
            let point = Point { coord: Coord::new(p.lon_deg, p.lat_deg, None), ..Point::default() };
            let data = [("kind", kind.to_string()), ("cell", cell(p.cell))];
            placemark(p.name.clone(), &data, Geometry::Point(point))
        })
        .collect();
    folders.push(folder("points", points));
    let document = Kml::Document { attrs: HashMap::new(), elements: folders };
    Kml::KmlDocument(KmlDocument {
        version: KmlVersion::V22,
        attrs: HashMap::from([("xmlns".to_string(), NAMESPACE.to_string())]),
        elements: vec![document],
    })
}

/// The map as KML text: an XML declaration and the document, indented.
pub fn to_string(map: &Map) -> std::io::Result<String> {
    let mut bytes = Vec::new();
    let mut xml = quick_xml::Writer::new_with_indent(&mut bytes, b' ', 1);
    xml.write_event(quick_xml::events::Event::Decl(quick_xml::events::BytesDecl::new("1.0", Some("UTF-8"), None)))
        .map_err(std::io::Error::other)?;
    KmlWriter::<_, f64>::new(xml).write(&document(map)).map_err(|e| std::io::Error::other(e.to_string()))?;
    bytes.push(b'\n');
    String::from_utf8(bytes).map_err(std::io::Error::other)
}

/// Writes the map as KML to `path`, atomically.
pub fn write(path: &Path, map: &Map) -> std::io::Result<()> {
    let text = to_string(map)?;
    crate::atomic::write_atomically(path, |out| std::io::Write::write_all(out, text.as_bytes()))
}
