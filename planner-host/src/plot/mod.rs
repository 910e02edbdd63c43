//! SVG figures with plotters (paper Figs. 13–15, and reachability versus thrust).
//!
//! * [`heat_map`]: the expected flight time per cell of one layer (colour, with a colour bar), the
//!   policy's arrows (the direction of the mean ground velocity, mean wind + the policy's thrust, for the
//!   most probable wind sector of the cell) and the mean wind's arrows (length ∝ speed); the goal as a
//!   white box and the start points named (Figs. 13–14).
//! * [`planform`] and [`altitude`]: the most likely paths from every start point, seen from above and
//!   as altitude versus time (Fig. 15).
//! * [`reach_curves`]: the share of reachable cells versus u_max.
//!
//! The drawing functions take plain data ([`HeatMap`], [`Trace`], [`Curve`]); [`figures`] builds that
//! data from solved plans. Each file is rendered to memory and written atomically.

pub mod figures;

use nalgebra::Vector2;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A figure that could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// plotters failed while drawing.
    #[error("drawing {file}: {reason}")]
    Draw {
        /// Output file.
        file: String,
        /// plotters' message.
        reason: String,
    },
    /// The file could not be written.
    #[error("{file}: cannot write: {reason}")]
    Io {
        /// Output file.
        file: String,
        /// OS error text.
        reason: String,
    },
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Renders `draw` on a `size` SVG canvas and writes it to `path` atomically.
fn write_svg(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, Shift>) -> DrawResult,
) -> Result<PathBuf, PlotError> {
    let file = path.display().to_string();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let drawn = root.fill(&WHITE).map_err(|e| e.to_string()).and_then(|()| draw(&root).map_err(|e| e.to_string()));
        drawn
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|reason| PlotError::Draw { file: file.clone(), reason })?;
    }
    crate::atomic::write_atomically(path, |out| std::io::Write::write_all(out, svg.as_bytes()))
        .map_err(|e| PlotError::Io { file, reason: e.to_string() })?;
    Ok(path.to_path_buf())
}

/// Colour stops of the heat map, blue (short) → yellow → red (long).
const STOPS: [(u8, u8, u8); 9] = [
    (49, 54, 149),
    (69, 117, 180),
    (116, 173, 209),
    (171, 217, 233),
    (255, 255, 191),
    (254, 224, 144),
    (253, 174, 97),
    (244, 109, 67),
    (165, 0, 38),
];

/// Colour of `t` in [0, 1] on the heat map's scale.
pub fn colour(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Grey of the cells with no value.
const NO_VALUE: RGBColor = RGBColor(200, 200, 200);

/// The data of one heat map.
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// Cells west → east.
    pub nx: u16,
    /// Cells south → north.
    pub ny: u16,
    /// Cell side, km.
    pub cell_km: f64,
    /// Per column (`iy·nx + ix`): expected flight time, h (`None`: grey, see `no_value_label`).
    pub values_h: Vec<Option<f64>>,
    /// What the colour means, with its unit.
    pub value_label: String,
    /// What a grey (valueless) cell means.
    pub no_value_label: String,
    /// Per column: direction of the policy's mean ground velocity (`None`: no arrow).
    pub policy: Vec<Option<Vector2<f64>>>,
    /// Per column: mean wind (east, north), m/s.
    pub wind_mps: Vec<Vector2<f64>>,
    /// Goal cell.
    pub goal: [u16; 2],
    /// Named start cells.
    pub starts: Vec<(String, [u16; 2])>,
}

impl HeatMap {
    fn centre_km(&self, ix: u16, iy: u16) -> (f64, f64) {
        let c = |i: u16, n: u16| (f64::from(i) + 0.5 - f64::from(n) / 2.0) * self.cell_km;
        (c(ix, self.nx), c(iy, self.ny))
    }
}

/// Line segments of an arrow from `from` along `v` (km), with a two-stroke head.
fn arrow(from: (f64, f64), v: Vector2<f64>) -> Vec<Vec<(f64, f64)>> {
    let to = (from.0 + v.x, from.1 + v.y);
    let len = v.norm();
    if len == 0.0 {
        return Vec::new();
    }
    let u = v / len;
    let head = 0.35 * len;
    let side = |sign: f64| {
        let (c, s) = (0.5_f64.cos(), sign * 0.5_f64.sin());
        let back = Vector2::new(-u.x * c + u.y * s, -u.y * c - u.x * s) * head;
        vec![to, (to.0 + back.x, to.1 + back.y)]
    };
    vec![vec![from, to], side(1.0), side(-1.0)]
}

/// Draws a heat map (see the module doc) to `path`.
pub fn heat_map(path: &Path, map: &HeatMap) -> Result<PathBuf, PlotError> {
    write_svg(path, (980, 820), |root| {
        let (main, bar) = root.split_horizontally(850);
        let (hx, hy) = (f64::from(map.nx) * map.cell_km / 2.0, f64::from(map.ny) * map.cell_km / 2.0);
        let finite: Vec<f64> = map.values_h.iter().flatten().copied().filter(|v| v.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo, lo + 1.0)
        } else {
            (0.0, 1.0)
        };
        let mut chart = ChartBuilder::on(&main)
            .caption(&map.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-hx..hx, -hy..hy)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .disable_mesh()
            .x_desc("east of the grid centre (km)")
            .y_desc("north of the grid centre (km)")
            .draw()?;
        let half = map.cell_km / 2.0;
        let cells = (0..map.ny).flat_map(|iy| (0..map.nx).map(move |ix| (ix, iy)));
        chart
            .draw_series(cells.clone().map(|(ix, iy)| {
                let (x, y) = map.centre_km(ix, iy);
                let c = usize::from(iy) * usize::from(map.nx) + usize::from(ix);
                let fill = match map.values_h[c] {
                    Some(v) if v.is_finite() => colour((v - lo) / (hi - lo)),
                    _ => NO_VALUE,
                };
                Rectangle::new([(x - half, y - half), (x + half, y + half)], fill.filled())
            }))?
            .label(map.no_value_label.clone())
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], NO_VALUE.filled()));
        let max_wind = map.wind_mps.iter().map(|w| w.norm()).fold(0.0, f64::max);
        let wind_segments: Vec<Vec<(f64, f64)>> = cells
            .clone()
            .flat_map(|(ix, iy)| {
                let c = usize::from(iy) * usize::from(map.nx) + usize::from(ix);
                let scale = if max_wind > 0.0 { 0.45 * map.cell_km / max_wind } else { 0.0 };
                arrow(map.centre_km(ix, iy), map.wind_mps[c] * scale)
            })
            .collect();
        chart
            .draw_series(wind_segments.into_iter().map(|s| PathElement::new(s, RED.stroke_width(1))))?
            .label(format!("mean wind (longest {max_wind:.1} m/s)"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
        let policy_segments: Vec<Vec<(f64, f64)>> = cells
            .flat_map(|(ix, iy)| {
                let c = usize::from(iy) * usize::from(map.nx) + usize::from(ix);
                match map.policy[c] {
                    Some(v) if v.norm() > 0.0 => {
                        let (x, y) = map.centre_km(ix, iy);
                        let d = v / v.norm() * 0.4 * map.cell_km;
                        arrow((x - d.x / 2.0, y - d.y / 2.0), d)
                    }
                    _ => Vec::new(),
                }
            })
            .collect();
        chart
            .draw_series(policy_segments.into_iter().map(|s| PathElement::new(s, BLACK.stroke_width(2))))?
            .label("policy: mean ground velocity direction")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        let (gx, gy) = map.centre_km(map.goal[0], map.goal[1]);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(gx - half, gy - half), (gx + half, gy + half)],
                WHITE.stroke_width(4),
            )))?
            .label("goal")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], BLACK.stroke_width(1)));
        for (name, cell) in &map.starts {
            let (x, y) = map.centre_km(cell[0], cell[1]);
            chart.draw_series(std::iter::once(Circle::new((x, y), 5, BLACK.filled())))?;
            chart.draw_series(std::iter::once(Text::new(
                name.clone(),
                (x + half * 0.3, y + half * 0.3),
                ("sans-serif", 15),
            )))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
        colour_bar(&bar, lo, hi, &map.value_label)
    })
}

/// A vertical colour bar for values `lo..hi`.
fn colour_bar(area: &DrawingArea<SVGBackend, Shift>, lo: f64, hi: f64, label: &str) -> DrawResult {
    let mut cb = ChartBuilder::on(area)
        .margin_top(45)
        .margin_bottom(57)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)?;
    // Whole hours unless the range is short.
    let decimals = if hi - lo >= 10.0 { 0 } else { 1 };
    let ticks = |v: &f64| format!("{v:.decimals$}");
    cb.configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .y_label_formatter(&ticks)
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .draw()?;
    let steps = 100;
    cb.draw_series((0..steps).map(|i| {
        let a = lo + (hi - lo) * i as f64 / steps as f64;
        let b = lo + (hi - lo) * (i + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], colour((i as f64 + 0.5) / steps as f64).filled())
    }))?;
    Ok(())
}

/// One path of Fig. 15.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Legend name.
    pub name: String,
    /// Node positions (east, north), km.
    pub points_km: Vec<(f64, f64)>,
    /// Hours since launch at each node.
    pub times_h: Vec<f64>,
    /// Altitude at each node, m.
    pub alts_m: Vec<f64>,
}

/// The 2D chart all line figures draw on.
type LineChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Axes with labels in units: `x_decimals` and `y_decimals` digits on the tick labels.
fn axes(chart: &mut LineChart<'_, '_>, x_desc: &str, y_desc: &str, x_decimals: usize, y_decimals: usize) -> DrawResult {
    chart
        .configure_mesh()
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .x_label_formatter(&|v| format!("{v:.x_decimals$}"))
        .y_label_formatter(&|v| format!("{v:.y_decimals$}"))
        .x_labels(11)
        .y_labels(11)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    Ok(())
}

/// One line with dots per named series, each in its own palette colour, and the legend box.
fn named_lines<'a, 'b: 'a, 's>(
    chart: &mut LineChart<'a, 'b>,
    series: impl Iterator<Item = (&'s str, Vec<(f64, f64)>)>,
    dot_px: i32,
    legend_at: SeriesLabelPosition,
) -> DrawResult {
    for (i, (name, points)) in series.enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(points.iter().copied(), colour.stroke_width(2)))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
        chart.draw_series(points.into_iter().map(|p| Circle::new(p, dot_px, colour.filled())))?;
    }
    chart.configure_series_labels().position(legend_at).background_style(WHITE.mix(0.85)).border_style(BLACK).draw()?;
    Ok(())
}

/// The planform of the paths (Fig. 15, left) on a grid of `nx × ny` cells of `cell_km` with the goal.
pub fn planform(
    path: &Path,
    title: &str,
    grid: (u16, u16, f64),
    goal: [u16; 2],
    traces: &[Trace],
) -> Result<PathBuf, PlotError> {
    let (nx, ny, cell_km) = grid;
    write_svg(path, (860, 820), |root| {
        let (hx, hy) = (f64::from(nx) * cell_km / 2.0, f64::from(ny) * cell_km / 2.0);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-hx..hx, -hy..hy)?;
        axes(&mut chart, "east of the grid centre (km)", "north of the grid centre (km)", 0, 0)?;
        let c = |i: u16, n: u16| (f64::from(i) + 0.5 - f64::from(n) / 2.0) * cell_km;
        let (gx, gy) = (c(goal[0], nx), c(goal[1], ny));
        let half = cell_km / 2.0;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(gx - half, gy - half), (gx + half, gy + half)],
                BLACK.stroke_width(3),
            )))?
            .label("goal cell")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], BLACK.stroke_width(2)));
        let series = traces.iter().map(|t| (t.name.as_str(), t.points_km.clone()));
        named_lines(&mut chart, series, 3, SeriesLabelPosition::UpperRight)
    })
}

/// Altitude versus time of the paths (Fig. 15, right), within the band `band_m`.
pub fn altitude(path: &Path, title: &str, band_m: (f64, f64), traces: &[Trace]) -> Result<PathBuf, PlotError> {
    write_svg(path, (900, 520), |root| {
        let t_max = traces.iter().flat_map(|t| t.times_h.iter().copied()).fold(1.0, f64::max);
        let pad = ((band_m.1 - band_m.0) * 0.05).max(50.0);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max * 1.02, (band_m.0 - pad)..(band_m.1 + pad))?;
        axes(&mut chart, "time since launch (h)", "altitude (m above sea level)", 1, 0)?;
        // Each hop flies from one node to the next; the altitude changes over the hop.
        let series =
            traces.iter().map(|t| (t.name.as_str(), t.times_h.iter().copied().zip(t.alts_m.iter().copied()).collect()));
        named_lines(&mut chart, series, 3, SeriesLabelPosition::UpperRight)
    })
}

/// One curve of the reachability figure.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend name.
    pub name: String,
    /// (u_max m/s, reachable share %).
    pub points: Vec<(f64, f64)>,
}

/// Reachable share versus u_max.
pub fn reach_curves(path: &Path, title: &str, curves: &[Curve]) -> Result<PathBuf, PlotError> {
    write_svg(path, (860, 520), |root| {
        let u_max = curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)).fold(1.0, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..u_max * 1.05, 0.0..105.0)?;
        axes(&mut chart, "u_max, thrust airspeed (m/s)", "reachable cells (%)", 1, 0)?;
        let series = curves.iter().map(|c| (c.name.as_str(), c.points.clone()));
        named_lines(&mut chart, series, 4, SeriesLabelPosition::LowerRight)
    })
}

/// A closed ring of (lon, lat) positions.
pub type Ring = Vec<(f64, f64)>;

/// The features of GeoJSON map files ([`crate::export::geojson`]) that [`map`] draws, in (lon, lat).
#[derive(Clone, Debug, Default)]
pub struct GeoLayers {
    /// Reachable cells: exterior ring and `E[T]`, h.
    pub cells: Vec<(Ring, Option<f64>)>,
    /// Paths: name and positions.
    pub paths: Vec<(String, Vec<(f64, f64)>)>,
    /// The goal and the start points: name and position.
    pub points: Vec<(String, (f64, f64))>,
}

impl GeoLayers {
    /// Adds the features of one GeoJSON text (parsed with the geojson crate): its cells and paths of
    /// `plan`, or of the file's last plan when `None` (a `reach` or `paths` map holds several), and its
    /// goal and start points unless already present.
    pub fn add_geojson(&mut self, text: &str, plan: Option<&str>) -> Result<(), geojson::Error> {
        use geojson::GeometryValue;
        let collection: geojson::FeatureCollection = text.parse()?;
        let prop = |f: &geojson::Feature, key: &str| f.properties.as_ref().and_then(|p| p.get(key)).cloned();
        let kind = |f: &geojson::Feature| prop(f, "kind").and_then(|v| v.as_str().map(str::to_string));
        let last_plan = collection.features.iter().rev().find_map(|f| prop(f, "plan"));
        let plan = plan.map(serde_json::Value::from).or(last_plan);
        let xy = |p: &geojson::Position| (p.as_slice()[0], p.as_slice()[1]);
        for f in &collection.features {
            let Some(geometry) = &f.geometry else { continue };
            let of_plan = prop(f, "plan") == plan;
            match (kind(f).as_deref(), &geometry.value) {
                (Some("cell"), GeometryValue::Polygon { coordinates }) if of_plan => {
                    let ring = coordinates.first().map(|r| r.iter().map(xy).collect()).unwrap_or_default();
                    self.cells.push((ring, prop(f, "expected_h").and_then(|v| v.as_f64())));
                }
                (Some("path"), GeometryValue::LineString { coordinates }) if of_plan => {
                    let name = prop(f, "start").and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
                    self.paths.push((name, coordinates.iter().map(xy).collect()));
                }
                (Some("goal" | "start"), GeometryValue::Point { coordinates }) => {
                    let name = prop(f, "name").and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
                    if !self.points.iter().any(|(n, _)| *n == name) {
                        self.points.push((name, xy(coordinates)));
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// Draws a map of [`GeoLayers`] in longitude and latitude (the cells coloured by `E[T]`, the paths, the
/// goal and the start points) to `path`; a degree of longitude is drawn `cos(latitude)` as wide as one
/// of latitude, so the map keeps its shape.
pub fn map(path: &Path, title: &str, layers: &GeoLayers) -> Result<PathBuf, PlotError> {
    let all = layers
        .cells
        .iter()
        .flat_map(|c| c.0.iter().copied())
        .chain(layers.paths.iter().flat_map(|p| p.1.iter().copied()))
        .chain(layers.points.iter().map(|p| p.1));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if !(x0.is_finite() && y0.is_finite()) {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let pad = 0.05 * (x1 - x0).max(y1 - y0).max(0.1);
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let squash = ((y0 + y1) / 2.0).to_radians().cos().max(0.1);
    let height = 760u32;
    let width = ((f64::from(height - 100) * (x1 - x0) * squash / (y1 - y0)) as u32 + 200).clamp(400, 2000);
    write_svg(path, (width + 130, height), |root| {
        let (main, bar) = root.split_horizontally(width);
        let times: Vec<f64> = layers.cells.iter().filter_map(|c| c.1).collect();
        let lo = times.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) };
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        axes(&mut chart, "longitude (° east)", "latitude (° north)", 1, 1)?;
        chart.draw_series(layers.cells.iter().map(|(ring, t)| {
            let fill = t.map_or(NO_VALUE, |t| colour((t - lo) / (hi - lo)));
            Polygon::new(ring.clone(), fill.filled())
        }))?;
        let series = layers.paths.iter().map(|(name, line)| (name.as_str(), line.clone()));
        named_lines(&mut chart, series, 3, SeriesLabelPosition::UpperRight)?;
        for (name, p) in &layers.points {
            let style = if name == "goal" { WHITE.filled() } else { BLACK.filled() };
            chart.draw_series([Circle::new(*p, 6, BLACK.stroke_width(2)), Circle::new(*p, 5, style)])?;
            chart.draw_series(std::iter::once(Text::new(
                name.clone(),
                (p.0 + pad * 0.2, p.1 + pad * 0.2),
                ("sans-serif", 15),
            )))?;
        }
        colour_bar(&bar, lo, hi, "expected flight time of the reachable cells (h)")
    })
}
