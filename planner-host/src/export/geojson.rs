//! A [`Map`] as GeoJSON (RFC 7946), written with the georust `geojson` crate: one `FeatureCollection`,
//! positions `[longitude, latitude]` or `[longitude, latitude, altitude m]` in WGS 84 degrees.
//!
//! Every feature has a `kind` property:
//! * `goal`, `start`: a `Point` at the cell centre; `name`, `cell` ([ix, iy]).
//! * `path`: a `LineString` of the node positions with their altitudes, `[lon, lat, alt_m]`; `start`,
//!   `plan`, `end` (`goal`, `off_grid`, `loop`), `hours`, `expected_h` (null when no flight arrives),
//!   `prob_within_deadline`, `prob_within_limit`, `deadline_h`, `limit_h`.
//! * `node`: one `Point` `[lon, lat, alt_m]` per path node, so that a GIS lists and labels them as
//!   rows: `start`, `plan`, `index` (0 at the start), `cell`, `layer`, `alt_m`, `hop_h` (the hop that
//!   leaves the node), `elapsed_h` (since launch).
//! * `cell`: a reachable cell as a `Polygon`, one closed exterior ring, counter-clockwise (RFC 7946
//!   §3.1.6); `plan`, `umax_mps`, `cell`, `prob_within_deadline`, `prob_within_limit`, `expected_h`,
//!   `deadline_h`, `limit_h`.

use super::map::{Map, PointKind};
use geojson::{Feature, FeatureCollection, Geometry, JsonObject};
use serde_json::{json, Value};
use std::path::Path;

fn feature(geometry: geojson::GeometryValue, properties: Value) -> Feature {
    let properties = match properties {
        Value::Object(map) => map,
        _ => JsonObject::new(),
    };
    Feature { geometry: Some(Geometry::new(geometry)), properties: Some(properties), ..Feature::default() }
}

/// The map as a feature collection (see the module doc).
pub fn feature_collection(map: &Map) -> FeatureCollection {
    let mut features = Vec::new();
    for c in &map.cells {
        let ring: Vec<[f64; 2]> = c.ring.iter().map(|&(lon, lat)| [lon, lat]).collect();
        features.push(feature(
            geojson::GeometryValue::new_polygon([ring]),
            json!({
                "kind": "cell", "plan": c.plan, "umax_mps": c.umax_mps, "cell": c.cell,
                "prob_within_deadline": c.prob_within_deadline, "prob_within_limit": c.prob_within_limit,
                "expected_h": c.expected_h, "deadline_h": map.deadline_h, "limit_h": map.limit_h,
            }),
        ));
    }
    for p in &map.paths {
        let line: Vec<[f64; 3]> = p.nodes.iter().map(|n| [n.lon_deg, n.lat_deg, n.alt_m]).collect();
        features.push(feature(
            geojson::GeometryValue::new_line_string(line),
            json!({
                "kind": "path", "start": p.start, "plan": p.plan, "end": p.end, "hours": p.hours,
                "expected_h": p.expected_h, "prob_within_deadline": p.prob_within_deadline,
                "prob_within_limit": p.prob_within_limit, "deadline_h": map.deadline_h, "limit_h": map.limit_h,
            }),
        ));
        for (index, n) in p.nodes.iter().enumerate() {
            features.push(feature(
                geojson::GeometryValue::new_point([n.lon_deg, n.lat_deg, n.alt_m]),
                json!({
                    "kind": "node", "start": p.start, "plan": p.plan, "index": index, "cell": n.cell,
                    "layer": n.layer, "alt_m": n.alt_m, "hop_h": n.hop_h, "elapsed_h": n.elapsed_h,
                }),
            ));
        }
    }
    for p in &map.points {
        let kind = match p.kind {
            PointKind::Goal => "goal",
            PointKind::Start => "start",
        };
        features.push(feature(
            geojson::GeometryValue::new_point([p.lon_deg, p.lat_deg]),
            json!({ "kind": kind, "name": p.name, "cell": p.cell }),
        ));
    }
    FeatureCollection::new(features)
}

/// Writes the map as GeoJSON to `path`, atomically.
pub fn write(path: &Path, map: &Map) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(&feature_collection(map)).map_err(std::io::Error::other)?;
    crate::atomic::write_atomically(path, |out| {
        std::io::Write::write_all(out, text.as_bytes())?;
        std::io::Write::write_all(out, b"\n")
    })
}
