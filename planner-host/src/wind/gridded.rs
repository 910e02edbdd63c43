//! The mean wind of every cell from a gridded forecast (station soundings use Eq. 4–5 in `field.rs`), from
//! any reader that offers its fields as a [`GriddedSource`] (GRIB2: `grib2.rs`; NetCDF: `netcdf.rs`):
//!
//! 1. at each cell centre, bilinear interpolation in latitude/longitude on the file's regular grid
//!    (longitudes in either convention, 0…360 or −180…180, across the 0° meridian and, on a global
//!    grid, between the last and the first column; latitudes in either order) of gh, u and v on every
//!    pressure level (a file without geopotential gives every point of a level the US Standard
//!    Atmosphere 1976 height of its pressure, [`super::standard_atmosphere`]);
//! 2. per column, the geopotential heights converted to geometric metres
//!    ([`geometric_from_geopotential_m`]), and u, v linear in height between the two levels that
//!    bracket each layer altitude (the station profile's Eq. 4 rule, [`super::sounding::profile_at`]).
//!
//! A cell outside the grid, a layer outside the levels, heights that do not increase with decreasing
//! pressure, or a missing value at a grid point used is an error; nothing is extrapolated.

use super::grib2::{ForecastError, Variable};
use super::sounding::{geometric_from_geopotential_m, profile_at, Level};
use crate::grid::Geometry;
use nalgebra::Vector2;
use thiserror::Error;

/// A latitude/longitude grid (GRIB2 template 3.0, or a NetCDF file's `lat`/`lon` coordinates), values
/// stored row by row: point `(i, j)` at index `j·ni + i`, longitude `lon_first + i·di`, latitude
/// `lat_first + j·dj` — or `lats_deg[j]` when the rows are not evenly spaced (a Gaussian grid).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LatLonGrid {
    /// Points along a parallel.
    pub ni: usize,
    /// Points along a meridian.
    pub nj: usize,
    /// Latitude of the first point, degrees north.
    pub lat_first_deg: f64,
    /// Longitude of the first point, degrees east (any convention).
    pub lon_first_deg: f64,
    /// Longitude step between consecutive `i`, degrees (negative when `i` runs west).
    pub di_deg: f64,
    /// Latitude step between consecutive `j`, degrees (negative when `j` runs south); the mean step
    /// when `lats_deg` is given.
    pub dj_deg: f64,
    /// The latitude of every row, degrees north, when they are not evenly spaced (strictly monotonic);
    /// `None` for a regular grid (and then not written).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lats_deg: Option<Vec<f64>>,
}

/// Why the gridded wind cannot be built.
#[derive(Debug, Error, PartialEq)]
pub enum GriddedError {
    /// Reading a field failed.
    #[error(transparent)]
    Forecast(#[from] ForecastError),
    /// Reading a NetCDF file failed.
    #[cfg(feature = "netcdf")]
    #[error(transparent)]
    Netcdf(#[from] super::netcdf::NetcdfError),
    /// The fields are not all on one grid.
    #[error("{file}: {variable} at {level_hpa} hPa (message {message}) is on a different grid than gh at {first_level_hpa} hPa (message {first_message}); u, v and gh must share one grid")]
    DifferentGrids {
        /// File.
        file: String,
        /// The variable on the other grid.
        variable: Variable,
        /// Its level, hPa.
        level_hpa: f64,
        /// Its message.
        message: usize,
        /// The level of the reference field, hPa.
        first_level_hpa: f64,
        /// The reference field's message.
        first_message: usize,
    },
    /// The grid cannot be used.
    #[error("{file}: message {message}: {reason}")]
    Grid {
        /// File.
        file: String,
        /// Message.
        message: usize,
        /// Why.
        reason: String,
    },
    /// `wind.uncertainty = "ensemble"` on a file without several members at the valid time.
    #[error("{file}: wind.uncertainty = \"ensemble\" needs at least 2 ensemble members at the valid time; {reason}")]
    Ensemble {
        /// File.
        file: String,
        /// What the file holds.
        reason: String,
    },
    /// `wind.format = "netcdf"` in a build without the `netcdf` feature.
    #[error("this build has no NetCDF support: rebuild with --features netcdf")]
    NoNetcdf,
    /// A cell centre outside the file's grid.
    #[error("{file}: the grid does not cover cell ({ix},{iy}) at {lat_deg:.3} N {lon_deg:.3} E")]
    NotCovered {
        /// File.
        file: String,
        /// Cell.
        ix: u16,
        /// Cell.
        iy: u16,
        /// Its centre.
        lat_deg: f64,
        /// Its centre.
        lon_deg: f64,
    },
    /// A layer altitude outside the levels at a column.
    #[error("{file}: layer altitude {alt_m} m at cell ({ix},{iy}) is outside the file's levels ({low_m:.0} m at {low_hpa} hPa – {high_m:.0} m at {high_hpa} hPa); no extrapolation")]
    OutsideLevels {
        /// File.
        file: String,
        /// Layer altitude, m.
        alt_m: f64,
        /// Cell.
        ix: u16,
        /// Cell.
        iy: u16,
        /// Lowest level's height there, m.
        low_m: f64,
        /// Its pressure, hPa.
        low_hpa: f64,
        /// Highest level's height there, m.
        high_m: f64,
        /// Its pressure, hPa.
        high_hpa: f64,
    },
    /// Heights that do not increase upward, or a missing value.
    #[error("{file}: cell ({ix},{iy}): {reason}")]
    BadColumn {
        /// File.
        file: String,
        /// Cell.
        ix: u16,
        /// Cell.
        iy: u16,
        /// What is wrong.
        reason: String,
    },
}

/// The four grid points around a location and their bilinear weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    /// Value indices.
    pub index: [usize; 4],
    /// Weights, summing to 1.
    pub weight: [f64; 4],
}

/// Points closer than this fraction of a step to the grid's edge count as on it (rounding of the
/// file's microdegrees).
const EDGE_TOLERANCE: f64 = 1e-9;

/// The largest N of a Gaussian grid read (parallels between a pole and the equator); ECMWF's finest
/// operational grids have N = 1280 (O1280) and N = 2560 is planned.
pub const MAX_GAUSSIAN_N: u32 = 8192;

impl LatLonGrid {
    /// The grid of a GRIB2 template 3.0, or why it cannot be used (scanning modes with `j` consecutive
    /// or alternating rows are refused).
    pub fn from_grib(g: &grib::def::grib2::template::param_set::LatLonGrid) -> Result<LatLonGrid, String> {
        let grid = &g.grid;
        let unit_deg = unit_deg(grid);
        let mode = g.scanning_mode.0;
        if mode & 0x30 != 0 {
            return Err(format!("scanning mode 0x{mode:02x} (j consecutive or alternating rows) is not supported"));
        }
        if grid.ni < 2 || grid.nj < 2 {
            return Err(format!("grid of {} × {} points: at least 2 × 2 are needed", grid.ni, grid.nj));
        }
        let di = f64::from(g.i_direction_inc) * unit_deg;
        let dj = f64::from(g.j_direction_inc) * unit_deg;
        if !(di > 0.0 && dj > 0.0) {
            return Err("the grid increments are not given".into());
        }
        Ok(LatLonGrid {
            ni: grid.ni as usize,
            nj: grid.nj as usize,
            lat_first_deg: f64::from(grid.first_point_lat) * unit_deg,
            lon_first_deg: f64::from(grid.first_point_lon) * unit_deg,
            di_deg: if mode & 0x80 != 0 { -di } else { di },
            dj_deg: if mode & 0x40 != 0 { dj } else { -dj },
            lats_deg: None,
        })
    }

    /// The grid of a GRIB2 template 3.40 (a regular Gaussian grid), or why it cannot be used: the rows'
    /// latitudes are the Gaussian latitudes of its `N` (the roots of the Legendre polynomial of degree
    /// 2N, the `grib` crate's `compute_gaussian_latitudes`), those from the first to the last grid point
    /// — the whole globe or a band of it. A reduced Gaussian grid (a different count of points per row,
    /// `Ni` missing) is refused, and so are the scanning modes [`LatLonGrid::from_grib`] refuses.
    pub fn from_grib_gaussian(g: &grib::def::grib2::template::param_set::GaussianGrid) -> Result<LatLonGrid, String> {
        let grid = &g.grid;
        if grid.ni == u32::MAX || g.i_direction_inc == u32::MAX {
            return Err("a reduced Gaussian grid (rows of different lengths) is not supported".into());
        }
        // Bounded before 2N latitudes are computed: a damaged N must not cost minutes or gigabytes.
        if !(1..=MAX_GAUSSIAN_N).contains(&g.n) || grid.nj > 2 * g.n {
            return Err(format!("N = {} with Nj = {} (N is 1 … {MAX_GAUSSIAN_N}, Nj at most 2N)", g.n, grid.nj));
        }
        // The rows' latitudes from the first to the last point, in the order j runs.
        let unit_deg = unit_deg(grid);
        let all: Vec<f64> = grib::utils::compute_gaussian_latitudes(2 * g.n as usize)
            .map(|lat| lat.map(f64::to_degrees))
            .collect::<Option<_>>()
            .ok_or_else(|| format!("the Gaussian latitudes of N = {} cannot be computed", g.n))?;
        let (first, last) = (f64::from(grid.first_point_lat) * unit_deg, f64::from(grid.last_point_lat) * unit_deg);
        // The file gives latitudes to its unit (10⁻⁶ degrees): a row matches within 2 units.
        let row = |lat: f64| all.iter().position(|l| (l - lat).abs() <= 2.0 * unit_deg);
        let (Some(a), Some(b)) = (row(first), row(last)) else {
            return Err(format!(
                "first and last latitudes {first}° and {last}° are not Gaussian latitudes of N = {}",
                g.n
            ));
        };
        let mut lats: Vec<f64> = all[a.min(b)..=a.max(b)].to_vec();
        if a > b {
            lats.reverse(); // the Gaussian latitudes run north to south; this grid's rows south to north
        }
        if lats.len() != grid.nj as usize {
            return Err(format!("{} rows between latitudes {first}° and {last}°, but Nj = {}", lats.len(), grid.nj));
        }
        let regular = grib::def::grib2::template::param_set::LatLonGrid {
            grid: grid.clone(),
            i_direction_inc: g.i_direction_inc,
            // Stands in for the step until the rows are set: nonzero, with the sign of the scanning mode.
            j_direction_inc: 1,
            scanning_mode: g.scanning_mode,
        };
        let mut out = LatLonGrid::from_grib(&regular)?;
        if (out.dj_deg < 0.0) != (last < first) {
            return Err(format!("the scanning mode runs the rows the other way than from {first}° to {last}°"));
        }
        // The columns' step from the first and last longitudes, as ecCodes does: files round Di (ecCodes'
        // own N32 sample gives 2.813° for 360°/128 = 2.8125°), which would drift a column over the grid.
        let span_deg =
            ((f64::from(grid.last_point_lon) - f64::from(grid.first_point_lon)) * unit_deg * out.di_deg.signum())
                .rem_euclid(360.0);
        let di_deg = span_deg / (out.ni - 1) as f64;
        if (di_deg - out.di_deg.abs()).abs() > 1e-3 {
            return Err(format!(
                "Di = {}° but the first and last longitudes are {di_deg}° apart per column",
                out.di_deg.abs()
            ));
        }
        out.di_deg = di_deg.copysign(out.di_deg);
        out.lat_first_deg = lats[0];
        out.dj_deg = (lats[lats.len() - 1] - lats[0]) / (lats.len() - 1) as f64;
        out.lats_deg = Some(lats);
        Ok(out)
    }

    /// Number of points.
    pub fn points(&self) -> usize {
        self.ni * self.nj
    }

    /// Whether the columns go all the way round (the last and first column are neighbours).
    pub fn is_global(&self) -> bool {
        (self.ni as f64 * self.di_deg.abs() - 360.0).abs() < 1e-6
    }

    /// The bilinear stencil at `(lat_deg, lon_deg)`, or `None` outside the grid.
    pub fn stencil(&self, lat_deg: f64, lon_deg: f64) -> Option<Stencil> {
        let fj = match &self.lats_deg {
            None => (lat_deg - self.lat_first_deg) / self.dj_deg,
            Some(lats) => row_position(lats, lat_deg)?,
        };
        let (j0, tj) = along(fj, self.nj)?;
        // Longitude offset from the first column, in the direction i runs, in [0, 360).
        let fi = ((lon_deg - self.lon_first_deg) * self.di_deg.signum()).rem_euclid(360.0) / self.di_deg.abs();
        let (i0, i1, ti) = match along(fi, self.ni) {
            Some((i0, ti)) => (i0, i0 + 1, ti),
            None if self.is_global() => (self.ni - 1, 0, fi - (self.ni - 1) as f64),
            None => {
                // Just below the first column after the wrap (fi close to 360/|di|).
                let back = fi - 360.0 / self.di_deg.abs();
                let (i0, ti) = along(back, self.ni)?;
                (i0, i0 + 1, ti)
            }
        };
        let at = |i: usize, j: usize| j * self.ni + i;
        Some(Stencil {
            index: [at(i0, j0), at(i1, j0), at(i0, j0 + 1), at(i1, j0 + 1)],
            weight: [(1.0 - ti) * (1.0 - tj), ti * (1.0 - tj), (1.0 - ti) * tj, ti * tj],
        })
    }
}

/// The unit of a GRIB2 grid's angles, degrees: 10⁻⁶ unless the basic angle and its subdivisions say
/// otherwise.
fn unit_deg(grid: &grib::def::grib2::template::param_set::Grid) -> f64 {
    match (grid.initial_production_domain_basic_angle, grid.basic_angle_subdivisions) {
        (0, _) | (_, 0) | (_, u32::MAX) => 1e-6,
        (angle, subdivisions) => f64::from(angle) / f64::from(subdivisions),
    }
}

/// The fractional row of `lat_deg` among strictly monotonic row latitudes, or `None` outside them.
fn row_position(lats: &[f64], lat_deg: f64) -> Option<f64> {
    let sign = if lats.last()? >= lats.first()? { 1.0 } else { -1.0 };
    let k = lats.windows(2).position(|w| (lat_deg - w[0]) * sign >= 0.0 && (w[1] - lat_deg) * sign >= 0.0);
    match k {
        Some(k) => Some(k as f64 + (lat_deg - lats[k]) / (lats[k + 1] - lats[k])),
        // Outside: let `along` apply its edge tolerance to the step beyond the nearest row.
        None if (lat_deg - lats[0]) * sign < 0.0 => Some((lat_deg - lats[0]) / (lats[1] - lats[0])),
        None => {
            let n = lats.len();
            Some((n - 1) as f64 + (lat_deg - lats[n - 1]) / (lats[n - 1] - lats[n - 2]))
        }
    }
}

/// `(k0, t)` with `f = k0 + t`, `t ∈ [0, 1]`, `k0 + 1 < n`, or `None` when `f` is outside `[0, n − 1]`.
fn along(f: f64, n: usize) -> Option<(usize, f64)> {
    let last = (n - 1) as f64;
    if !(-EDGE_TOLERANCE..=last + EDGE_TOLERANCE).contains(&f) {
        return None;
    }
    let f = f.clamp(0.0, last);
    let k0 = (f.floor() as usize).min(n - 2);
    Some((k0, f - k0 as f64))
}

impl Stencil {
    /// The interpolated value of `values`, or `None` if a point used is missing (NaN).
    pub fn apply(&self, values: &[f32]) -> Option<f64> {
        let mut sum = 0.0;
        for (i, w) in self.index.iter().zip(self.weight) {
            let v = f64::from(*values.get(*i)?);
            if w != 0.0 {
                if !v.is_finite() {
                    return None;
                }
                sum += w * v;
            }
        }
        Some(sum)
    }
}

/// The gridded mean wind and what it used.
#[derive(Clone, Debug, PartialEq)]
pub struct GriddedWind {
    /// Mean (east, north) per cell, indexed like [`Geometry::cell`].
    pub means: Vec<Vector2<f64>>,
    /// The pressure levels (hPa) whose u and v enter some cell, from the lowest up.
    pub levels_used_hpa: Vec<f64>,
    /// The grid.
    pub grid: LatLonGrid,
    /// The bytes of every message decoded, in file order (the fingerprint hashes them).
    pub message_bytes: Vec<u8>,
}

/// The heights of one pressure level, geopotential metres.
#[derive(Clone, Debug, PartialEq)]
pub enum LevelHeights {
    /// A geopotential height field on the grid (GRIB2 gh; NetCDF z / g₀), NaN where missing.
    Field(Vec<f32>),
    /// One height for the whole level (from its pressure by the US Standard Atmosphere 1976).
    Uniform(f64),
}

/// A gridded forecast as a reader offers it: one grid, pressure levels, and each level's heights and
/// winds on demand. [`mean_wind`] asks for the heights of every level and for the winds only of the
/// levels that bracket some layer, so a reader can leave the others unread.
pub trait GriddedSource {
    /// The file, for messages.
    fn file(&self) -> &str;
    /// The one grid of every field.
    fn grid(&self) -> Result<LatLonGrid, GriddedError>;
    /// The pressure levels, hPa, from the highest pressure (lowest) up.
    fn levels_hpa(&self) -> Vec<f64>;
    /// The heights of level `level` (an index of [`GriddedSource::levels_hpa`]).
    fn heights(&mut self, level: usize) -> Result<LevelHeights, GriddedError>;
    /// `[u, v]` of level `level`, (east, north) m/s the way the air moves, NaN where missing.
    fn wind(&mut self, level: usize) -> Result<[Vec<f32>; 2], GriddedError>;
    /// The input bytes of every field read, in file order (the fingerprint hashes them).
    fn input_bytes(&mut self) -> Vec<u8>;
}

/// The mean wind at every cell of `geometry` from `source` (module doc).
pub fn mean_wind(geometry: &Geometry, source: &mut impl GriddedSource) -> Result<GriddedWind, GriddedError> {
    let file = source.file().to_string();
    let file = &file;
    let grid = source.grid()?;
    let stencils = cell_stencils(geometry, &grid, file)?;
    let hpa = source.levels_hpa();
    let mut heights_m = vec![Vec::with_capacity(hpa.len()); stencils.len()];
    for level in 0..hpa.len() {
        let heights = source.heights(level)?;
        for (column, stencil) in stencils.iter().enumerate() {
            let h = match &heights {
                LevelHeights::Field(gh) => stencil.apply(gh).ok_or_else(|| {
                    bad_column(file, geometry, column, "missing gh value at a grid point used".into())
                })?,
                LevelHeights::Uniform(h) => *h,
            };
            heights_m[column].push(geometric_from_geopotential_m(h));
        }
    }
    let used = levels_used(geometry, &heights_m, &hpa, file)?;
    let mut winds: Vec<Option<[Vec<f32>; 2]>> = vec![None; hpa.len()];
    for (level, slot) in winds.iter_mut().enumerate().filter(|(level, _)| used[*level]) {
        *slot = Some(source.wind(level)?);
    }
    let mut means = vec![Vector2::zeros(); geometry.cells()];
    for (column, stencil) in stencils.iter().enumerate() {
        let mut profile = Vec::new();
        for (level, wind) in winds.iter().enumerate() {
            let Some([u, v]) = wind else { continue };
            let (Some(east), Some(north)) = (stencil.apply(u), stencil.apply(v)) else {
                return Err(bad_column(file, geometry, column, format!("missing u or v at {} hPa", hpa[level])));
            };
            profile.push(Level { height_m: heights_m[column][level], wind_mps: Vector2::new(east, north) });
        }
        for (iz, &alt) in geometry.layer_alt_m.iter().enumerate() {
            // `levels_used` checked that every layer has a bracket among the used levels.
            means[geometry.cell(column, iz)] = profile_at(&profile, alt).unwrap_or_else(Vector2::zeros);
        }
    }
    let message_bytes = source.input_bytes();
    let levels_used_hpa = hpa.iter().zip(&used).filter(|(_, u)| **u).map(|(h, _)| *h).collect();
    Ok(GriddedWind { means, levels_used_hpa, grid, message_bytes })
}

pub(crate) fn bad_column(file: &str, geometry: &Geometry, column: usize, reason: String) -> GriddedError {
    let (ix, iy) = geometry.column_xy(column);
    GriddedError::BadColumn { file: file.to_string(), ix, iy, reason }
}

/// The bilinear stencil of every column's centre.
pub fn cell_stencils(geometry: &Geometry, grid: &LatLonGrid, file: &str) -> Result<Vec<Stencil>, GriddedError> {
    (0..geometry.columns())
        .map(|column| {
            let (lat_deg, lon_deg) = geometry.centre_lat_lon_deg(column);
            grid.stencil(lat_deg, lon_deg).ok_or_else(|| {
                let (ix, iy) = geometry.column_xy(column);
                GriddedError::NotCovered { file: file.to_string(), ix, iy, lat_deg, lon_deg }
            })
        })
        .collect()
}

/// Which levels (by index) bracket some layer altitude in some column. `heights_m[column][level]`,
/// levels from the highest pressure up; fails on heights that do not increase or a layer outside.
fn levels_used(
    geometry: &Geometry,
    heights_m: &[Vec<f64>],
    hpa: &[f64],
    file: &str,
) -> Result<Vec<bool>, GriddedError> {
    let mut used = vec![false; hpa.len()];
    for (column, heights) in heights_m.iter().enumerate() {
        if let Some(k) = heights.windows(2).position(|w| w[1] <= w[0]) {
            return Err(bad_column(
                file,
                geometry,
                column,
                format!(
                    "heights do not increase upward ({:.0} m at {} hPa, {:.0} m at {} hPa)",
                    heights[k],
                    hpa[k],
                    heights[k + 1],
                    hpa[k + 1]
                ),
            ));
        }
        for &alt in &geometry.layer_alt_m {
            let upper = heights.partition_point(|h| *h < alt);
            let outside = || {
                let (ix, iy) = geometry.column_xy(column);
                GriddedError::OutsideLevels {
                    file: file.to_string(),
                    alt_m: alt,
                    ix,
                    iy,
                    low_m: heights[0],
                    low_hpa: hpa[0],
                    high_m: heights[heights.len() - 1],
                    high_hpa: hpa[hpa.len() - 1],
                }
            };
            if upper == heights.len() {
                return Err(outside());
            }
            if heights[upper] == alt {
                used[upper] = true;
            } else {
                let lower = upper.checked_sub(1).ok_or_else(outside)?;
                used[lower] = true;
                used[upper] = true;
            }
        }
    }
    Ok(used)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The value of a field that is `lon_deg + 1000·lat_deg` at every point of `grid` (longitude taken
    /// in (−180, 180]), so an interpolated value can be checked against the location.
    fn field(grid: &LatLonGrid) -> Vec<f32> {
        let mut values = Vec::new();
        for j in 0..grid.nj {
            for i in 0..grid.ni {
                let lat = grid.lat_first_deg + j as f64 * grid.dj_deg;
                let lon = grid.lon_first_deg + i as f64 * grid.di_deg;
                let lon = -((180.0 - lon).rem_euclid(360.0) - 180.0);
                values.push((lon + 1000.0 * lat) as f32);
            }
        }
        values
    }

    /// A Gaussian grid of N = 32 with 128 columns from 0° E, rows from `first` to `last` (microdegrees).
    fn gaussian(first: i32, last: i32, nj: u32, mode: u8) -> grib::def::grib2::template::param_set::GaussianGrid {
        use grib::def::grib2::template::param_set::{GaussianGrid, Grid, ResolutionAndComponentFlags, ScanningMode};
        GaussianGrid {
            grid: Grid {
                ni: 128,
                nj,
                initial_production_domain_basic_angle: 0,
                basic_angle_subdivisions: u32::MAX,
                first_point_lat: first,
                first_point_lon: 0,
                resolution_and_component_flags: ResolutionAndComponentFlags(0),
                last_point_lat: last,
                last_point_lon: 357_187_500,
            },
            i_direction_inc: 2_812_500,
            n: 32,
            scanning_mode: ScanningMode(mode),
        }
    }

    /// Against ecCodes' N32 latitudes (`grib_get_data -L "%.6f %.6f"` on
    /// `tests/data/uvt-1988-01-n32-gaussian.grib2`: 87.863799, 85.096527, …, 37.673090, 34.882521, …).
    #[test]
    fn gaussian_bands_and_scanning_directions() {
        // A band of two rows, north to south.
        let band = LatLonGrid::from_grib_gaussian(&gaussian(37_673_090, 34_882_521, 2, 0)).unwrap();
        let lats = band.lats_deg.clone().unwrap();
        assert!((lats[0] - 37.673090).abs() < 1e-6 && (lats[1] - 34.882521).abs() < 1e-6, "{lats:?}");
        assert!(band.dj_deg < 0.0 && (band.di_deg - 2.8125).abs() < 1e-12 && band.is_global());
        // The whole globe south to north (j scanning positively, mode 0x40).
        let up = LatLonGrid::from_grib_gaussian(&gaussian(-87_863_799, 87_863_799, 64, 0x40)).unwrap();
        let lats = up.lats_deg.unwrap();
        assert!((lats[0] + 87.863799).abs() < 1e-6 && (lats[63] - 87.863799).abs() < 1e-6 && lats[1] > lats[0]);
        // Refused: rows the wrong way for the scanning mode, a latitude that is not Gaussian, the wrong
        // row count, a damaged N.
        let refused = [
            (gaussian(37_673_090, 34_882_521, 2, 0x40), "the other way"),
            (gaussian(37_000_000, 34_882_521, 2, 0), "are not Gaussian latitudes of N = 32"),
            (gaussian(37_673_090, 34_882_521, 3, 0), "2 rows between"),
            (
                grib::def::grib2::template::param_set::GaussianGrid {
                    n: u32::MAX,
                    ..gaussian(37_673_090, 34_882_521, 2, 0)
                },
                "N = 4294967295",
            ),
        ];
        for (g, needle) in refused {
            let err = LatLonGrid::from_grib_gaussian(&g).unwrap_err();
            assert!(err.contains(needle), "{needle}: {err}");
        }
    }

    fn grid(lat_first_deg: f64, lon_first_deg: f64, di_deg: f64, dj_deg: f64, ni: usize, nj: usize) -> LatLonGrid {
        LatLonGrid { ni, nj, lat_first_deg, lon_first_deg, di_deg, dj_deg, lats_deg: None }
    }

    #[test]
    fn bilinear_weights_by_hand() {
        // 2.5° grid from 40 N 260 E southward; at 38.5 N 261 E: ti = 1/2.5 = 0.4, tj = 1.5/2.5 = 0.6.
        let g = grid(40.0, 260.0, 2.5, -2.5, 4, 4);
        let s = g.stencil(38.5, -99.0).unwrap();
        assert_eq!(s.index, [0, 1, 4, 5]);
        let expected = [0.6 * 0.4, 0.4 * 0.4, 0.6 * 0.6, 0.4 * 0.6];
        for (w, e) in s.weight.iter().zip(expected) {
            assert!((w - e).abs() < 1e-12, "{:?}", s.weight);
        }
        // On values 1, 2, 3, 4 at the corners: 0.24·1 + 0.16·2 + 0.36·3 + 0.24·4 = 2.6.
        let mut values = vec![0.0f32; 16];
        values[..2].copy_from_slice(&[1.0, 2.0]);
        values[4..6].copy_from_slice(&[3.0, 4.0]);
        assert!((s.apply(&values).unwrap() - 2.6).abs() < 1e-6);
        values[5] = f32::NAN;
        assert_eq!(s.apply(&values), None, "a missing corner is no value");
    }

    #[test]
    fn either_longitude_convention_and_latitude_order_give_the_same_value() {
        // The same global 2.5° grid written four ways: 0…357.5 E or −180…177.5 E, north-to-south or
        // south-to-north; a field that is linear in lon and lat between grid points (the location)
        // interpolates to the location itself, away from the antimeridian seam where lon jumps.
        let grids = [
            grid(90.0, 0.0, 2.5, -2.5, 144, 73),
            grid(-90.0, 0.0, 2.5, 2.5, 144, 73),
            grid(90.0, -180.0, 2.5, -2.5, 144, 73),
            grid(-90.0, 180.0, 2.5, 2.5, 144, 73),
        ];
        for (lat, lon) in [(35.6, -96.3), (10.2, 0.4), (-3.3, -0.7), (51.0, 3.75)] {
            for g in &grids {
                let value = g.stencil(lat, lon).unwrap().apply(&field(g)).unwrap();
                assert!((value - (lon + 1000.0 * lat)).abs() < 0.01, "{g:?} at {lat},{lon}: {value}");
            }
        }
    }

    #[test]
    fn a_global_grid_wraps_between_its_last_and_first_column_and_a_regional_one_crosses_the_antimeridian() {
        // Global, 0…357.5 E: 358.75 E = −1.25 lies halfway between column 143 (357.5) and column 0.
        let g = grid(90.0, 0.0, 2.5, -2.5, 144, 73);
        let s = g.stencil(0.0, -1.25).unwrap();
        assert_eq!((s.index[0] % 144, s.index[1] % 144), (143, 0));
        assert!((s.weight[0] - 0.5).abs() < 1e-12 && (s.weight[1] - 0.5).abs() < 1e-12);
        // Regional, 170 E … 190 E (= −170): 179.9 E and −179.9 E are both inside, a wrap apart.
        let r = grid(10.0, 170.0, 2.5, -2.5, 9, 5);
        let east = r.stencil(5.0, 179.9).unwrap();
        let west = r.stencil(5.0, -179.9).unwrap();
        assert_eq!((east.index[0] % 9, west.index[0] % 9), (3, 4));
        assert!((east.weight[0] + east.weight[2] - (1.0 - 9.9 / 2.5 + 3.0)).abs() < 1e-9);
        assert!((west.weight[1] + west.weight[3] - (10.1 / 2.5 - 4.0)).abs() < 1e-9);
        // A grid written westward (i scanning negatively) from 190 E covers the same points.
        let w = grid(10.0, 190.0, -2.5, -2.5, 9, 5);
        assert_eq!(w.stencil(5.0, 179.9).map(|s| s.index[0] % 9), Some(4));
        // Outside the regional grid, and beyond its latitudes: no stencil.
        assert_eq!(r.stencil(5.0, 160.0), None);
        assert_eq!(r.stencil(10.5, 175.0), None);
        assert_eq!(r.stencil(0.0, -170.0).map(|s| s.weight[3]), Some(1.0), "the last point is inside");
    }
}
