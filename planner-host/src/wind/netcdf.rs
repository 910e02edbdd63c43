//! NetCDF forecasts and reanalyses (classic, 64-bit offset and NetCDF-4), read with the `netcdf` crate
//! (the system libnetcdf; cargo feature `netcdf`).
//!
//! Two spellings are recognised, each variable by the first name found:
//!
//! | what | ERA5 (Copernicus data store) | classic | also |
//! | --- | --- | --- | --- |
//! | eastward wind, m/s | `u` | `U` | |
//! | northward wind, m/s | `v` | `V` | |
//! | geopotential, m² s⁻² (÷ g₀ = 9.80665 → gpm) | `z` | `Z` | |
//! | pressure levels (hPa, or Pa by `units`) | `pressure_level` | `lev` | `level`, `plev`, `isobaricInhPa` |
//! | valid time (CF `UNIT since DATE`) | `valid_time` | `time` | |
//! | ensemble member | `number` | | `member`, `realization` |
//! | latitude, longitude (degrees) | `latitude`, `longitude` | `lat`, `lon` | |
//!
//! Without a geopotential variable every point of a level gets the US Standard Atmosphere 1976 height
//! of its pressure ([`super::standard_atmosphere`]), and the provenance says so. u and v are the
//! (east, north) components the air moves along, as in the code (docs/architecture.md §2). `_FillValue`
//! and `missing_value` become missing values; `scale_factor` and `add_offset` are applied. A field is
//! read one level at a time, only when the gridded interpolation asks for it (`wind::gridded`).
//!
//! The fingerprint hashes the values read, as little-endian f32 in the order read, after the
//! file's coordinates (levels, latitudes, longitudes).

use super::gridded::{GriddedError, GriddedSource, LatLonGrid, LevelHeights};
use super::standard_atmosphere::{geopotential_m_from_pressure_hpa, G0_MPS2};
use chrono::{DateTime, NaiveDate, NaiveDateTime, TimeDelta, Utc};
use std::path::Path;
use thiserror::Error;

/// Why a NetCDF file cannot be used; each names the file, and the variable where one is at fault.
#[derive(Debug, Error, PartialEq)]
pub enum NetcdfError {
    /// libnetcdf cannot open the file (missing, truncated header, not NetCDF).
    #[error("{file}: cannot open as NetCDF: {reason}")]
    Open {
        /// File.
        file: String,
        /// libnetcdf's message.
        reason: String,
    },
    /// A variable the planner needs is absent.
    #[error("{file}: no {what} variable (looked for {names})")]
    Missing {
        /// File.
        file: String,
        /// What it is.
        what: &'static str,
        /// The names tried.
        names: String,
    },
    /// A variable that cannot be used or read (wrong dimensions, truncated data, bad values).
    #[error("{file}: variable {variable}: {reason}")]
    Variable {
        /// File.
        file: String,
        /// Variable.
        variable: String,
        /// What is wrong.
        reason: String,
    },
    /// The selection (`wind.time`, `wind.member`) matches nothing, or is ambiguous.
    #[error("{file}: {reason}")]
    Selection {
        /// File.
        file: String,
        /// What was asked and what the file holds.
        reason: String,
    },
}

const U_NAMES: &[&str] = &["u", "U"];
const V_NAMES: &[&str] = &["v", "V"];
const Z_NAMES: &[&str] = &["z", "Z"];
const LEVEL_NAMES: &[&str] = &["pressure_level", "lev", "level", "plev", "isobaricInhPa"];
const TIME_NAMES: &[&str] = &["valid_time", "time"];
const MEMBER_NAMES: &[&str] = &["number", "member", "realization"];
const LAT_NAMES: &[&str] = &["latitude", "lat"];
const LON_NAMES: &[&str] = &["longitude", "lon"];

/// Where the heights of the levels come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HeightSource {
    /// The file's geopotential, divided by g₀.
    Geopotential,
    /// The levels' pressure, by the US Standard Atmosphere 1976 (the file has no geopotential).
    #[serde(rename = "us-standard-atmosphere-1976")]
    UsStandardAtmosphere1976,
}

/// What a NetCDF file holds, and the open file to read fields from.
pub struct NetcdfFile {
    /// The file as named in messages.
    pub file: String,
    nc: netcdf::File,
    /// Names of the u, v and (if any) geopotential variables.
    u: String,
    v: String,
    z: Option<String>,
    level_dim: String,
    time_dim: Option<String>,
    member_dim: Option<String>,
    lat_dim: String,
    lon_dim: String,
    /// Pressure levels, hPa, from the highest pressure up, and each one's index in the file.
    pub levels_hpa: Vec<f64>,
    level_index: Vec<usize>,
    /// Valid times, in file order (`None` where the time's units are not CF `UNIT since DATE`).
    pub times: Vec<Option<DateTime<Utc>>>,
    /// The time variable's units, for messages.
    pub time_units: String,
    /// Ensemble member numbers, in file order (empty when the file has no member dimension).
    pub members: Vec<i64>,
    /// The grid.
    pub grid: LatLonGrid,
    /// The longitude dimension comes before the latitude one (values are transposed when read).
    lon_major: bool,
    /// Every variable in the file, in file order.
    pub variables: Vec<String>,
    /// Coordinate values (levels, latitudes, longitudes) as f32 LE, hashed first.
    coordinate_bytes: Vec<u8>,
}

/// One (time, member) of a file: a [`GriddedSource`].
pub struct NetcdfSource<'f> {
    nc: &'f NetcdfFile,
    time: Option<usize>,
    member: Option<usize>,
    bytes: Vec<u8>,
}

fn first_name(nc: &netcdf::File, names: &[&str]) -> Option<String> {
    names.iter().find(|n| nc.variable(n).is_some() || nc.dimension(n).is_some()).map(|n| n.to_string())
}

fn attr_f64(var: &netcdf::Variable, name: &str) -> Option<f64> {
    use netcdf::AttributeValue as A;
    match var.attribute_value(name)?.ok()? {
        A::Double(x) => Some(x),
        A::Float(x) => Some(f64::from(x)),
        A::Int(x) => Some(f64::from(x)),
        A::Short(x) => Some(f64::from(x)),
        A::Doubles(x) => x.first().copied(),
        A::Floats(x) => x.first().map(|x| f64::from(*x)),
        _ => None,
    }
}

fn attr_str(var: &netcdf::Variable, name: &str) -> Option<String> {
    match var.attribute_value(name)?.ok()? {
        netcdf::AttributeValue::Str(s) => Some(s),
        netcdf::AttributeValue::Strs(s) => s.first().cloned(),
        _ => None,
    }
}

/// A CF time `UNIT since DATE` (seconds, minutes, hours, days) at `value`; `None` for other units.
pub fn cf_time(units: &str, value: f64) -> Option<DateTime<Utc>> {
    let (unit, since) = units.split_once(" since ")?;
    let seconds = match unit.trim() {
        "seconds" | "second" | "s" => 1.0,
        "minutes" | "minute" | "min" => 60.0,
        "hours" | "hour" | "h" => 3600.0,
        "days" | "day" | "d" => 86_400.0,
        _ => return None,
    };
    let since = since.trim().trim_end_matches(" UTC").trim_end_matches('Z');
    let epoch = ["%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S", "%Y-%m-%d %H:%M", "%Y-%m-%dT%H:%M"]
        .iter()
        .find_map(|f| NaiveDateTime::parse_from_str(since, f).ok())
        .or_else(|| NaiveDate::parse_from_str(since, "%Y-%m-%d").ok().and_then(|d| d.and_hms_opt(0, 0, 0)))?;
    let offset = value * seconds;
    if !offset.is_finite() || offset.abs() > 1e13 {
        return None;
    }
    Some(epoch.and_utc() + TimeDelta::milliseconds((offset * 1000.0).round() as i64))
}

impl NetcdfFile {
    /// Opens `path` and reads its coordinates; `file` names it in errors.
    pub fn open(path: &Path) -> Result<NetcdfFile, NetcdfError> {
        let file = path.display().to_string();
        let nc = netcdf::open(path).map_err(|e| NetcdfError::Open { file: file.clone(), reason: e.to_string() })?;
        classic_size_check(path, &file)?;
        let missing = |what: &'static str, names: &[&str]| NetcdfError::Missing {
            file: file.clone(),
            what,
            names: names.join(", "),
        };
        let bad = |variable: &str, reason: String| NetcdfError::Variable {
            file: file.clone(),
            variable: variable.to_string(),
            reason,
        };
        let var_name = |names: &[&str]| names.iter().find(|n| nc.variable(n).is_some()).map(|n| n.to_string());
        let u = var_name(U_NAMES).ok_or_else(|| missing("eastward wind", U_NAMES))?;
        let v = var_name(V_NAMES).ok_or_else(|| missing("northward wind", V_NAMES))?;
        let z = var_name(Z_NAMES);
        let level_dim = first_name(&nc, LEVEL_NAMES).ok_or_else(|| missing("pressure level", LEVEL_NAMES))?;
        let lat_dim = first_name(&nc, LAT_NAMES).ok_or_else(|| missing("latitude", LAT_NAMES))?;
        let lon_dim = first_name(&nc, LON_NAMES).ok_or_else(|| missing("longitude", LON_NAMES))?;
        let time_dim = first_name(&nc, TIME_NAMES);
        let member_dim = first_name(&nc, MEMBER_NAMES);
        let coordinate = |name: &str| -> Result<Vec<f64>, NetcdfError> {
            let var =
                nc.variable(name).ok_or_else(|| bad(name, "is a dimension without a coordinate variable".into()))?;
            let values = var.get_values::<f64, _>(..).map_err(|e| bad(name, format!("cannot read: {e}")))?;
            if values.iter().any(|x| !x.is_finite()) {
                return Err(bad(name, "holds a value that is not a finite number".into()));
            }
            Ok(values)
        };
        let mut coordinate_bytes = Vec::new();
        let level_var = nc.variable(&level_dim);
        let scale = match level_var.as_ref().and_then(|v| attr_str(v, "units")).as_deref().map(str::trim) {
            Some("Pa") => 0.01,
            _ => 1.0,
        };
        let raw_levels = coordinate(&level_dim)?;
        let mut order: Vec<usize> = (0..raw_levels.len()).collect();
        order.sort_by(|a, b| raw_levels[*b].total_cmp(&raw_levels[*a]));
        let levels_hpa: Vec<f64> = order.iter().map(|&k| raw_levels[k] * scale).collect();
        if levels_hpa.len() < 2
            || levels_hpa.windows(2).any(|w| w[1] >= w[0])
            || levels_hpa[levels_hpa.len() - 1] <= 0.0
        {
            return Err(bad(&level_dim, format!("needs at least 2 distinct positive pressures (got {raw_levels:?})")));
        }
        let lats = coordinate(&lat_dim)?;
        let lons = coordinate(&lon_dim)?;
        for x in raw_levels.iter().chain(&lats).chain(&lons) {
            coordinate_bytes.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        let grid = grid_of(&lats, &lons).map_err(|reason| bad(&lat_dim, reason))?;
        let (times, time_units) = match &time_dim {
            Some(name) => match nc.variable(name) {
                Some(var) => {
                    let units = attr_str(&var, "units").unwrap_or_default();
                    let values = coordinate(name)?;
                    (values.iter().map(|t| cf_time(&units, *t)).collect(), units)
                }
                None => (vec![None; nc.dimension_len(name).unwrap_or(1)], String::new()),
            },
            None => (vec![None], String::new()),
        };
        let members = match &member_dim {
            Some(name) => coordinate(name)?.iter().map(|m| m.round() as i64).collect(),
            None => Vec::new(),
        };
        let uvar = nc.variable(&u).ok_or_else(|| missing("eastward wind", U_NAMES))?;
        let dims: Vec<String> = uvar.dimensions().iter().map(|d| d.name()).collect();
        let lat_at = dims.iter().position(|d| *d == lat_dim);
        let lon_at = dims.iter().position(|d| *d == lon_dim);
        let (Some(lat_at), Some(lon_at)) = (lat_at, lon_at) else {
            return Err(bad(&u, format!("dimensions ({}) lack {lat_dim} or {lon_dim}", dims.join(", "))));
        };
        let variables = nc.variables().map(|v| v.name()).collect();
        drop(uvar);
        drop(level_var);
        Ok(NetcdfFile {
            file,
            u,
            v,
            z,
            level_dim,
            time_dim,
            member_dim,
            lat_dim,
            lon_dim,
            levels_hpa,
            level_index: order,
            times,
            time_units,
            members,
            grid,
            lon_major: lon_at < lat_at,
            variables,
            coordinate_bytes,
            nc,
        })
    }

    /// Where the levels' heights come from.
    pub fn height_source(&self) -> HeightSource {
        if self.z.is_some() {
            HeightSource::Geopotential
        } else {
            HeightSource::UsStandardAtmosphere1976
        }
    }

    /// The index of the time `valid` (the only one when `None`).
    pub fn select_time(&self, valid: Option<DateTime<Utc>>) -> Result<usize, NetcdfError> {
        let selection = |reason: String| NetcdfError::Selection { file: self.file.clone(), reason };
        match valid {
            None if self.times.len() == 1 => Ok(0),
            None => Err(selection(format!("{} times: {} (set wind.time)", self.times.len(), self.list_times()))),
            Some(t) => self.times.iter().position(|x| *x == Some(t)).ok_or_else(|| {
                selection(format!("no time {}; the file holds {}", super::grib2::rfc3339(t), self.list_times()))
            }),
        }
    }

    /// The index of member `member` (the only one, or none, when `None`).
    pub fn select_member(&self, member: Option<u32>) -> Result<Option<usize>, NetcdfError> {
        let selection = |reason: String| NetcdfError::Selection { file: self.file.clone(), reason };
        match (member, self.members.len()) {
            (None, 0) => Ok(None),
            (None, 1) => Ok(Some(0)),
            (None, n) => Err(selection(format!("{n} members {:?} (set wind.member)", self.members))),
            (Some(m), 0) => Err(selection(format!("no member {m}: the file has no member dimension"))),
            (Some(m), _) => self
                .members
                .iter()
                .position(|x| *x == i64::from(m))
                .map(Some)
                .ok_or_else(|| selection(format!("no member {m}; the file holds members {:?}", self.members))),
        }
    }

    /// The valid times as text (RFC 3339, or the raw index when the units are not CF).
    pub fn list_times(&self) -> String {
        self.times
            .iter()
            .enumerate()
            .map(|(k, t)| match t {
                Some(t) => super::grib2::rfc3339(*t),
                None => format!("#{k} ({})", if self.time_units.is_empty() { "no CF units" } else { &self.time_units }),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The source of time `time` and member `member` (indices).
    pub fn source(&self, time: usize, member: Option<usize>) -> NetcdfSource<'_> {
        let mut bytes = self.coordinate_bytes.clone();
        bytes.extend_from_slice(&(time as u32).to_le_bytes());
        bytes.extend_from_slice(&(member.map_or(u32::MAX, |m| m as u32)).to_le_bytes());
        NetcdfSource { nc: self, time: Some(time), member, bytes }
    }

    /// Reads `name` at one time, member and (sorted) level, as f32 rows `j·ni + i`, NaN where missing.
    fn read(
        &self,
        name: &str,
        time: Option<usize>,
        member: Option<usize>,
        level: usize,
    ) -> Result<Vec<f32>, NetcdfError> {
        let bad =
            |reason: String| NetcdfError::Variable { file: self.file.clone(), variable: name.to_string(), reason };
        let var = self.nc.variable(name).ok_or_else(|| bad("is not in the file".into()))?;
        let mut extents = Vec::new();
        for dim in var.dimensions() {
            let d = dim.name();
            let e: netcdf::Extent = if d == self.lat_dim || d == self.lon_dim {
                (..).into()
            } else if d == self.level_dim {
                self.level_index[level].into()
            } else if Some(&d) == self.time_dim.as_ref() {
                time.unwrap_or(0).into()
            } else if Some(&d) == self.member_dim.as_ref() {
                member.unwrap_or(0).into()
            } else if dim.len() == 1 {
                0.into()
            } else {
                return Err(bad(format!("has a dimension {d} of length {} the planner does not know", dim.len())));
            };
            extents.push(e);
        }
        if !var.dimensions().iter().any(|d| d.name() == self.level_dim) {
            return Err(bad(format!("has no {} dimension", self.level_dim)));
        }
        let raw = var.get_values::<f64, _>(extents).map_err(|e| bad(format!("cannot read: {e}")))?;
        if raw.len() != self.grid.points() {
            return Err(bad(format!("holds {} values a level, the grid has {}", raw.len(), self.grid.points())));
        }
        let fill = attr_f64(&var, "_FillValue");
        let missing = attr_f64(&var, "missing_value");
        let scale = attr_f64(&var, "scale_factor").unwrap_or(1.0);
        let offset = attr_f64(&var, "add_offset").unwrap_or(0.0);
        let value = |x: f64| {
            if Some(x) == fill || Some(x) == missing || !x.is_finite() {
                f32::NAN
            } else {
                (x * scale + offset) as f32
            }
        };
        let (ni, nj) = (self.grid.ni, self.grid.nj);
        Ok(if self.lon_major {
            (0..ni * nj).map(|k| value(raw[(k % ni) * nj + k / ni])).collect()
        } else {
            raw.into_iter().map(value).collect()
        })
    }
}

/// A classic-format file (`CDF` 1, 2, 5) must hold all of its variables' data: libnetcdf reads past the
/// end of a truncated classic file as if the missing bytes were fill values, so the end of the data is
/// computed here from the header itself ([`classic_data_end`]) and compared with the file's length.
fn classic_size_check(path: &Path, file: &str) -> Result<(), NetcdfError> {
    let open = |reason: String| NetcdfError::Open { file: file.to_string(), reason };
    let bytes = std::fs::read(path).map_err(|e| open(e.to_string()))?;
    if !bytes.starts_with(b"CDF") {
        return Ok(());
    }
    let end = classic_data_end(&bytes).map_err(|reason| open(format!("bad classic header: {reason}")))?;
    if (bytes.len() as u64) < end {
        return Err(open(format!("truncated: the header places data up to byte {end}, the file has {}", bytes.len())));
    }
    Ok(())
}

/// The end of the last variable's data, bytes from the start, read off a classic header (NetCDF Classic
/// and 64-bit Offset / CDF-5 format specification, "The Format in Detail"): the largest `begin + vsize`
/// of the fixed-size variables, and for the record variables `begin + (numrecs − 1)·recsize + vsize`,
/// `recsize` the sum of the record variables' `vsize`.
pub fn classic_data_end(bytes: &[u8]) -> Result<u64, String> {
    struct Reader<'a> {
        bytes: &'a [u8],
        at: usize,
        wide: bool,
    }
    impl Reader<'_> {
        fn take(&mut self, n: usize) -> Result<&[u8], String> {
            let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or("the header ends early")?;
            let slice = &self.bytes[self.at..end];
            self.at = end;
            Ok(slice)
        }
        fn u32(&mut self) -> Result<u64, String> {
            Ok(u64::from(u32::from_be_bytes(self.take(4)?.try_into().map_err(|_| "short")?)))
        }
        fn u64(&mut self) -> Result<u64, String> {
            Ok(u64::from_be_bytes(self.take(8)?.try_into().map_err(|_| "short")?))
        }
        /// NON_NEG: 4 bytes, 8 in CDF-5.
        fn count(&mut self) -> Result<u64, String> {
            if self.wide {
                self.u64()
            } else {
                self.u32()
            }
        }
        fn skip_padded(&mut self, n: u64) -> Result<(), String> {
            // Checked: a count near 2⁶⁴ (CDF-5) must be refused, not wrapped to a short skip.
            let n = n.div_ceil(4).checked_mul(4).and_then(|n| usize::try_from(n).ok()).ok_or("too long")?;
            self.take(n).map(|_| ())
        }
        fn name(&mut self) -> Result<(), String> {
            let n = self.count()?;
            self.skip_padded(n)
        }
        /// `ABSENT` or `tag nelems`: the number of elements of a list with `tag`.
        fn list(&mut self, tag: u64) -> Result<u64, String> {
            let t = self.u32()?;
            let n = self.count()?;
            match t {
                0 if n == 0 => Ok(0),
                t if t == tag => Ok(n),
                t => Err(format!("list tag {t} where {tag} or absent was expected")),
            }
        }
        fn attributes(&mut self) -> Result<(), String> {
            for _ in 0..self.list(0x0C)? {
                self.name()?;
                let size = type_size(self.u32()?)?;
                let n = self.count()?;
                self.skip_padded(n.checked_mul(size).ok_or("too long")?)?;
            }
            Ok(())
        }
    }
    fn type_size(nc_type: u64) -> Result<u64, String> {
        Ok(match nc_type {
            1 | 2 | 7 => 1,
            3 | 8 => 2,
            4 | 5 | 9 => 4,
            6 | 10 | 11 => 8,
            t => return Err(format!("unknown type {t}")),
        })
    }
    let version = *bytes.get(3).ok_or("the header ends early")?;
    if !matches!(version, 1 | 2 | 5) {
        return Err(format!("version {version}"));
    }
    let mut r = Reader { bytes, at: 4, wide: version == 5 };
    let numrecs = r.count()?;
    let mut dims = Vec::new();
    for _ in 0..r.list(0x0A)? {
        r.name()?;
        dims.push(r.count()?);
    }
    r.attributes()?;
    let (mut fixed_end, mut record_begin, mut recsize, mut last_record) = (0u64, None, 0u64, 0u64);
    for _ in 0..r.list(0x0B)? {
        r.name()?;
        let ndims = r.count()?;
        let mut ids = Vec::new();
        for _ in 0..ndims {
            ids.push(r.count()?);
        }
        r.attributes()?;
        let _nc_type = r.u32()?;
        let vsize = r.count()?;
        let begin = if version == 1 { r.u32()? } else { r.u64()? };
        let is_record = match ids.first() {
            Some(&d) => *dims.get(usize::try_from(d).map_err(|_| "dimension id")?).ok_or("dimension id")? == 0,
            None => false,
        };
        if is_record {
            record_begin = Some(record_begin.map_or(begin, |b: u64| b.min(begin)));
            recsize = recsize.saturating_add(vsize);
            last_record = last_record.max(begin.saturating_add(vsize));
        } else {
            fixed_end = fixed_end.max(begin.saturating_add(vsize));
        }
    }
    let record_end = match (record_begin, numrecs) {
        (Some(_), n) if n > 0 && n != u64::from(u32::MAX) => {
            last_record.saturating_add((n - 1).saturating_mul(recsize))
        }
        _ => 0,
    };
    Ok(fixed_end.max(record_end))
}

/// The grid of the coordinate values: longitudes evenly spaced, latitudes strictly monotonic (evenly
/// spaced, or listed).
fn grid_of(lats: &[f64], lons: &[f64]) -> Result<LatLonGrid, String> {
    if lats.len() < 2 || lons.len() < 2 {
        return Err(format!("grid of {} × {} points: at least 2 × 2 are needed", lons.len(), lats.len()));
    }
    let step = |x: &[f64]| (x[x.len() - 1] - x[0]) / (x.len() - 1) as f64;
    let even =
        |x: &[f64], d: f64| x.iter().enumerate().all(|(k, v)| (v - (x[0] + k as f64 * d)).abs() <= 1e-4 * d.abs());
    let (di, dj) = (step(lons), step(lats));
    if di == 0.0 || !even(lons, di) {
        return Err("longitudes are not evenly spaced".into());
    }
    if lats.windows(2).any(|w| (w[1] - w[0]) * dj <= 0.0) || lats.iter().any(|l| l.abs() > 90.0) {
        return Err("latitudes are not strictly monotonic within ±90°".into());
    }
    Ok(LatLonGrid {
        ni: lons.len(),
        nj: lats.len(),
        lat_first_deg: lats[0],
        lon_first_deg: lons[0],
        di_deg: di,
        dj_deg: dj,
        lats_deg: if even(lats, dj) { None } else { Some(lats.to_vec()) },
    })
}

impl NetcdfSource<'_> {
    fn read(&mut self, name: &str, level: usize) -> Result<Vec<f32>, GriddedError> {
        let values = self.nc.read(name, self.time, self.member, level)?;
        self.bytes.extend(values.iter().flat_map(|x| x.to_le_bytes()));
        Ok(values)
    }
}

impl GriddedSource for NetcdfSource<'_> {
    fn file(&self) -> &str {
        &self.nc.file
    }

    fn grid(&self) -> Result<LatLonGrid, GriddedError> {
        Ok(self.nc.grid.clone())
    }

    fn levels_hpa(&self) -> Vec<f64> {
        self.nc.levels_hpa.clone()
    }

    fn heights(&mut self, level: usize) -> Result<LevelHeights, GriddedError> {
        match self.nc.z.clone() {
            Some(z) => {
                let values = self.read(&z, level)?;
                Ok(LevelHeights::Field(values.iter().map(|g| (f64::from(*g) / G0_MPS2) as f32).collect()))
            }
            None => {
                let hpa = self.nc.levels_hpa[level];
                geopotential_m_from_pressure_hpa(hpa).map(LevelHeights::Uniform).ok_or_else(|| {
                    NetcdfError::Variable {
                        file: self.nc.file.clone(),
                        variable: self.nc.level_dim.clone(),
                        reason: format!("{hpa} hPa is outside the US Standard Atmosphere 1976 (1013.25 hPa to 71 km)"),
                    }
                    .into()
                })
            }
        }
    }

    fn wind(&mut self, level: usize) -> Result<[Vec<f32>; 2], GriddedError> {
        let (u, v) = (self.nc.u.clone(), self.nc.v.clone());
        Ok([self.read(&u, level)?, self.read(&v, level)?])
    }

    fn input_bytes(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.bytes)
    }
}

/// What a NetCDF file holds (`planner-host sources`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NetcdfSummary {
    /// Valid times (RFC 3339, or `#k (units)` when not CF).
    pub times: Vec<String>,
    /// Ensemble members.
    pub members: Vec<i64>,
    /// Pressure levels, hPa, from the highest pressure up.
    pub levels_hpa: Vec<f64>,
    /// Every variable.
    pub variables: Vec<String>,
    /// The wind and height variables used.
    pub wind_variables: [String; 2],
    /// The geopotential variable, if any.
    pub geopotential: Option<String>,
    /// Where heights come from.
    pub heights: HeightSource,
    /// The grid.
    pub grid: LatLonGrid,
}

impl NetcdfFile {
    /// The summary.
    pub fn summary(&self) -> NetcdfSummary {
        NetcdfSummary {
            times: self.list_times().split(", ").map(str::to_string).collect(),
            members: self.members.clone(),
            levels_hpa: self.levels_hpa.clone(),
            variables: self.variables.clone(),
            wind_variables: [self.u.clone(), self.v.clone()],
            geopotential: self.z.clone(),
            heights: self.height_source(),
            grid: self.grid.clone(),
        }
    }
}
