//! The data of a map, in latitude and longitude: what [`super::geojson`] and [`super::kml`] write, each
//! in its own format, so that both files show the same places.
//!
//! Every position comes from the flight code's own geometry, [`policy_runtime::Grid`]: a cell centre is
//! [`Grid::cell_centre_latlon`] (the point `decide()` quantises to that cell) and a cell's corners are
//! [`Grid::unproject`] of its corners in local metres. The local frame is equirectangular about the grid
//! centre (docs/architecture.md §2), so a cell is a rectangle in latitude and longitude; the coordinates
//! are read as WGS 84 degrees, as a GNSS fix gives them to the flight computer. Altitudes are the layer
//! altitudes, metres above sea level (the grid's heights; RFC 7946 would have metres above the
//! ellipsoid, a few tens of metres apart — well inside a 200 m layer).
//!
//! * **Paths** ([`Map::add_paths`]): each most likely path ([`crate::analysis::paths`]) with, per node, its
//!   cell, layer, altitude, the hours of the hop that leaves it and the hours elapsed since launch.
//! * **Cells** ([`Map::add_reach`]): the cells counted as reachable by [`crate::analysis::reach`], each a
//!   closed ring of its corners, counter-clockwise (south-west, south-east, north-east, north-west,
//!   south-west again), with the probabilities of arriving within the deadline and the mission limit
//!   and `E[T | T ≤ limit]`.
//! * **Points**: the goal and the start points, at their cell centres at the station altitude.

use crate::analysis::launch::PathRow;
use crate::analysis::paths::PathEnd;
use crate::analysis::reach::ReachMap;
use crate::pipeline::Plan;
use policy_runtime::Grid;
use serde::Serialize;

/// What a point marks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// The goal cell.
    Goal,
    /// A start point of the scenario.
    Start,
}

/// A named point: the goal or a start point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapPoint {
    /// Goal or start.
    pub kind: PointKind,
    /// `goal`, or the start point's name.
    pub name: String,
    /// Cell (ix, iy).
    pub cell: [u16; 2],
    /// Latitude of the cell centre, degrees north.
    pub lat_deg: f64,
    /// Longitude of the cell centre, degrees east.
    pub lon_deg: f64,
    /// Station altitude, m above sea level.
    pub alt_m: f64,
}

/// One node of a path on the map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapNode {
    /// Cell (ix, iy).
    pub cell: [u16; 2],
    /// Layer index.
    pub layer: u16,
    /// Latitude of the cell centre, degrees north.
    pub lat_deg: f64,
    /// Longitude of the cell centre, degrees east.
    pub lon_deg: f64,
    /// Altitude of the layer, m above sea level.
    pub alt_m: f64,
    /// Hours of the hop that leaves this node (0 at the end).
    pub hop_h: f64,
    /// Hours since launch when the node is reached.
    pub elapsed_h: f64,
}

/// A most likely path on the map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapPath {
    /// Start point name.
    pub start: String,
    /// The plan's label, e.g. `3D u_max 5`.
    pub plan: String,
    /// How the path ends.
    pub end: PathEnd,
    /// Sum of the hop times, h.
    pub hours: f64,
    /// `E[T | T ≤ mission limit]` from the start, h.
    pub expected_h: Option<f64>,
    /// Probability of arriving within the deadline.
    pub prob_within_deadline: f64,
    /// Probability of arriving within the mission limit.
    pub prob_within_limit: f64,
    /// The nodes, start to end.
    pub nodes: Vec<MapNode>,
}

/// A reachable cell on the map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapCell {
    /// The plan's label.
    pub plan: String,
    /// u_max of the plan, m/s.
    pub umax_mps: f64,
    /// Cell (ix, iy).
    pub cell: [u16; 2],
    /// Closed exterior ring `(lon, lat)`, degrees, counter-clockwise from the south-west corner.
    pub ring: [(f64, f64); 5],
    /// Probability of arriving within the deadline.
    pub prob_within_deadline: f64,
    /// Probability of arriving within the mission limit.
    pub prob_within_limit: f64,
    /// `E[T | T ≤ mission limit]`, h.
    pub expected_h: Option<f64>,
}

/// A map: points, paths and cells (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Map {
    /// What the map shows (the KML document's name).
    pub title: String,
    /// Reach deadline, h.
    pub deadline_h: f64,
    /// Mission limit, h.
    pub limit_h: f64,
    /// The goal and the start points.
    pub points: Vec<MapPoint>,
    /// Paths, in the order added.
    pub paths: Vec<MapPath>,
    /// Reachable cells, in the order added.
    pub cells: Vec<MapCell>,
}

/// Latitude and longitude of the centre of cell `cell`.
fn centre(grid: &Grid, cell: [u16; 2]) -> (f64, f64) {
    grid.cell_centre_latlon(cell[0], cell[1])
}

impl Map {
    /// An empty map of `plan`'s scenario with its goal and start points.
    pub fn new(plan: &Plan, title: &str, deadline_h: f64) -> Map {
        let g = &plan.geometry;
        let alt_m = plan.scenario.grid.station_alt_m;
        let point = |kind, name: &str, cell: [u16; 2]| {
            let (lat_deg, lon_deg) = centre(&g.grid, cell);
            MapPoint { kind, name: name.to_string(), cell, lat_deg, lon_deg, alt_m }
        };
        let mut points = vec![point(PointKind::Goal, "goal", [g.goal.0, g.goal.1])];
        points.extend(plan.scenario.starts.iter().map(|s| point(PointKind::Start, &s.name, s.cell)));
        Map {
            title: title.to_string(),
            deadline_h,
            limit_h: plan.scenario.evaluation.mission_limit_h,
            points,
            paths: Vec::new(),
            cells: Vec::new(),
        }
    }

    /// Adds the most likely paths of `rows`, all of `plan` (as [`crate::analysis::launch::path_rows`]
    /// gives them).
    pub fn add_paths(&mut self, plan: &Plan, rows: &[PathRow]) {
        let g = &plan.geometry;
        for r in rows {
            let mut elapsed_h = 0.0;
            let nodes = r
                .path
                .nodes
                .iter()
                .map(|n| {
                    let (lat_deg, lon_deg) = centre(&g.grid, n.cell);
                    let node = MapNode {
                        cell: n.cell,
                        layer: n.layer,
                        lat_deg,
                        lon_deg,
                        alt_m: g.layer_alt_m[usize::from(n.layer)],
                        hop_h: n.hop_h,
                        elapsed_h,
                    };
                    elapsed_h += n.hop_h;
                    node
                })
                .collect();
            self.paths.push(MapPath {
                start: r.start.clone(),
                plan: r.config.clone(),
                end: r.end,
                hours: r.path.hours,
                expected_h: r.expected_h,
                prob_within_deadline: r.prob_within_deadline,
                prob_within_limit: r.prob_within_limit,
                nodes,
            });
        }
    }

    /// Adds the reachable cells of `reach`, a map of `plan`.
    pub fn add_reach(&mut self, plan: &Plan, reach: &ReachMap) {
        let g = &plan.geometry;
        let half = g.grid.cell_m * 0.5;
        for column in (0..g.columns()).filter(|&c| reach.reachable[c]) {
            let (ix, iy) = g.column_xy(column);
            let (e, n) = g.grid.cell_centre_m(ix, iy);
            let corner = |de: f32, dn: f32| {
                let (lat, lon) = g.grid.unproject(e + de * half, n + dn * half);
                (lon, lat)
            };
            let sw = corner(-1.0, -1.0);
            self.cells.push(MapCell {
                plan: plan.label(),
                umax_mps: reach.umax_mps,
                cell: [ix, iy],
                ring: [sw, corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0), sw],
                prob_within_deadline: reach.prob_within_deadline[column],
                prob_within_limit: reach.prob_within_limit[column],
                expected_h: reach.expected_h[column],
            });
        }
    }
}
