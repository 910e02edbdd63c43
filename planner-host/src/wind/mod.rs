//! Wind source → gridded mean wind → uncertain wind per cell (Eq. 6–7, 13).
//!
//! Two sources, named by `wind.format`: station soundings (CSV; Eq. 4 in height per station, then Eq. 5
//! inverse-distance weighting: `sounding.rs`, `field.rs`) and gridded GRIB2 forecasts (`grib2.rs` reads
//! the file, `gridded.rs` interpolates bilinearly at each cell centre, then in height). Both give the
//! mean (east, north) wind per cell and layer; everything downstream is the same.

pub mod ensemble;
pub mod field;
pub mod grib2;
pub mod gridded;
pub mod igra2;
#[cfg(feature = "netcdf")]
pub mod netcdf;
pub mod normal;
pub mod sounding;
pub mod standard_atmosphere;
pub mod station_source;
pub mod timed;
pub mod uncertain;
pub mod wyoming;

#[cfg(test)]
mod tests;

use crate::grid::Geometry;
use crate::scenario::{Scenario, WindFormat};
pub use sounding::{SoundingError, Soundings};
pub use uncertain::CellWind;

/// Where a gridded forecast came from and what of it was used (`planner-host wind --json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ForecastProvenance {
    /// The file.
    pub file: String,
    /// Its format (`grib2`).
    pub format: WindFormat,
    /// Start of the model run, RFC 3339 (`null` when the file gives none, as NetCDF files do).
    pub reference_time: Option<String>,
    /// The time the fields are valid at, RFC 3339 (`null` when the file's time is not a CF time).
    pub valid_time: Option<String>,
    /// Ensemble member, if the forecast is one.
    pub member: Option<u32>,
    /// With `wind.uncertainty = "ensemble"`: the members whose spread gave κ and ρ per cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ensemble_members: Option<Vec<i64>>,
    /// Where the levels' heights came from (NetCDF): `geopotential`, or `us-standard-atmosphere-1976`
    /// when the file has no geopotential. Absent for GRIB2 (always its gh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heights: Option<String>,
    /// The pressure levels whose u and v enter some cell, hPa, from the lowest up.
    pub levels_used_hpa: Vec<f64>,
    /// The file's grid.
    pub grid: gridded::LatLonGrid,
    /// The bytes of the GRIB messages the wind was built from, in file order (the fingerprint hashes them).
    #[serde(skip)]
    pub message_bytes: Vec<u8>,
}

/// What the mean wind was built from.
#[derive(Clone, Debug)]
pub enum WindSource {
    /// Station soundings.
    Soundings(Soundings),
    /// A gridded forecast.
    Forecast(ForecastProvenance),
}

impl WindSource {
    /// The file or builtin name.
    pub fn origin(&self) -> &str {
        match self {
            WindSource::Soundings(s) => &s.origin,
            WindSource::Forecast(f) => &f.file,
        }
    }

    /// The exact input bytes the fingerprint hashes: the soundings text, or the forecast's messages.
    pub fn fingerprint_bytes(&self) -> &[u8] {
        match self {
            WindSource::Soundings(s) => s.text.as_bytes(),
            WindSource::Forecast(f) => &f.message_bytes,
        }
    }
}

/// The station soundings a scenario names, in any of the station formats (`wind.format`). IGRA2 and
/// Wyoming files hold one station each; `wind.time` picks the sounding when a file holds several.
fn load_stations(scenario: &Scenario) -> Result<Soundings, SoundingError> {
    let w = &scenario.wind;
    let base = scenario.base_dir.as_deref();
    let time = match &w.time {
        Some(text) => Some(text.parse::<station_source::UtcTime>().map_err(|e| SoundingError::BadTime(e.to_string()))?),
        None => None,
    };
    let format = w.format();
    if format == WindFormat::Csv {
        return Soundings::load(&w.soundings, base, &w.stations);
    }
    let (origin, text) = sounding::read_source(&w.soundings, base)?;
    Ok(match format {
        WindFormat::Igra2 => igra2::parse(&origin, text, igra2::Igra2Kind::Data, time)?,
        WindFormat::Igra2Derived => {
            // `validate` requires the position for this format (its headers carry none).
            let (lat_deg, lon_deg) = w.station_position_deg.map_or((f64::NAN, f64::NAN), |[lat, lon]| (lat, lon));
            igra2::parse(&origin, text, igra2::Igra2Kind::Derived { lat_deg, lon_deg }, time)?
        }
        WindFormat::WyomingList => {
            // `validate` requires the station, the time and the position for this format (the table has none).
            let (lat_deg, lon_deg) = w.station_position_deg.map_or((f64::NAN, f64::NAN), |[lat, lon]| (lat, lon));
            let id = w.stations.first().map_or("", String::as_str);
            let time = time.ok_or_else(|| {
                SoundingError::BadTime("a wyoming-list table carries no time: give the sounding's".into())
            })?;
            wyoming::list::parse_list(&origin, text, &wyoming::list::ListStation { id, time, lat_deg, lon_deg })?
        }
        // `validate` requires exactly one station id for this format (the reply names none).
        _ => wyoming::parse_csv(&origin, text, w.stations.first().map_or("", String::as_str), time)?,
    })
}

/// The wind model of a scenario: the source used, and the uncertain wind of every cell.
#[derive(Clone, Debug)]
pub struct WindModel {
    /// The source (kept for the fingerprint and reports).
    pub source: WindSource,
    /// Uncertain wind per cell, indexed like [`Geometry::cell`].
    pub cells: Vec<CellWind>,
}

impl WindModel {
    /// Loads the scenario's wind source and builds the wind of every cell of `geometry`.
    pub fn build(scenario: &Scenario, geometry: &Geometry) -> Result<WindModel, SoundingError> {
        let w = &scenario.wind;
        match w.format() {
            WindFormat::Csv
            | WindFormat::Igra2
            | WindFormat::Igra2Derived
            | WindFormat::WyomingCsv
            | WindFormat::WyomingList => {
                let soundings = load_stations(scenario)?;
                let soundings = match w.heights {
                    crate::scenario::SoundingHeights::Geopotential => soundings.to_geometric(),
                    crate::scenario::SoundingHeights::Geometric => soundings,
                };
                WindModel::from_soundings(soundings, geometry, w.kappa, w.rho)
            }
            WindFormat::Grib2 => {
                let path = sounding::source_path(&w.soundings, scenario.base_dir.as_deref());
                // `validate` has parsed the time already.
                let valid = w.valid_time().map_err(SoundingError::BadTime)?;
                let inventory = grib2::Inventory::scan(&path)?;
                let ensemble = w.uncertainty == Some(crate::scenario::Uncertainty::Ensemble);
                let members: Vec<Option<u32>> = if ensemble {
                    let mut m: Vec<Option<u32>> = inventory
                        .forecasts()
                        .iter()
                        .filter(|k| valid.is_none_or(|t| k.valid == t) && k.member.is_some())
                        .map(|k| k.member)
                        .collect();
                    m.dedup();
                    m
                } else {
                    vec![w.member]
                };
                let mut winds = Vec::new();
                let mut first = None;
                for member in &members {
                    let forecast = inventory.select(valid, *member)?;
                    winds.push(gridded::mean_wind(geometry, &mut grib2::GribSource::new(&forecast))?);
                    first.get_or_insert(forecast.key);
                }
                let key = first.ok_or_else(|| gridded::GriddedError::Ensemble {
                    file: inventory.file.clone(),
                    reason: "the file holds no ensemble member".into(),
                })?;
                let provenance = ForecastProvenance {
                    file: inventory.file.clone(),
                    format: WindFormat::Grib2,
                    reference_time: Some(grib2::rfc3339(key.reference)),
                    valid_time: Some(grib2::rfc3339(key.valid)),
                    member: if ensemble { None } else { key.member },
                    ensemble_members: ensemble.then(|| members.iter().flatten().map(|m| i64::from(*m)).collect()),
                    heights: None,
                    levels_used_hpa: Vec::new(),
                    grid: winds[0].grid.clone(),
                    message_bytes: Vec::new(),
                };
                WindModel::from_gridded(provenance, winds, ensemble, w.kappa, w.rho)
            }
            #[cfg(feature = "netcdf")]
            WindFormat::Netcdf => {
                let path = sounding::source_path(&w.soundings, scenario.base_dir.as_deref());
                let valid = w.valid_time().map_err(SoundingError::BadTime)?;
                let file = netcdf::NetcdfFile::open(&path).map_err(gridded::GriddedError::from)?;
                let time = file.select_time(valid).map_err(gridded::GriddedError::from)?;
                let ensemble = w.uncertainty == Some(crate::scenario::Uncertainty::Ensemble);
                let members: Vec<Option<usize>> = if ensemble {
                    (0..file.members.len()).map(Some).collect()
                } else {
                    vec![file.select_member(w.member).map_err(gridded::GriddedError::from)?]
                };
                let mut winds = Vec::new();
                for member in &members {
                    winds.push(gridded::mean_wind(geometry, &mut file.source(time, *member))?);
                }
                let provenance = ForecastProvenance {
                    file: file.file.clone(),
                    format: WindFormat::Netcdf,
                    reference_time: None,
                    valid_time: file.times[time].map(grib2::rfc3339),
                    member: match members.as_slice() {
                        [Some(m)] if !ensemble => u32::try_from(file.members[*m]).ok(),
                        _ => None,
                    },
                    ensemble_members: ensemble.then(|| file.members.clone()),
                    heights: Some(
                        match file.height_source() {
                            netcdf::HeightSource::Geopotential => "geopotential",
                            netcdf::HeightSource::UsStandardAtmosphere1976 => "us-standard-atmosphere-1976",
                        }
                        .to_string(),
                    ),
                    levels_used_hpa: Vec::new(),
                    grid: file.grid.clone(),
                    message_bytes: Vec::new(),
                };
                WindModel::from_gridded(provenance, winds, ensemble, w.kappa, w.rho)
            }
            #[cfg(not(feature = "netcdf"))]
            WindFormat::Netcdf => Err(gridded::GriddedError::NoNetcdf.into()),
        }
    }

    /// The wind model of one gridded forecast (`winds` holds one), or, with `ensemble`, of the mean and
    /// spread of its members (`wind/ensemble.rs`; at least 2).
    fn from_gridded(
        mut provenance: ForecastProvenance,
        winds: Vec<gridded::GriddedWind>,
        ensemble: bool,
        kappa: f64,
        rho: f64,
    ) -> Result<WindModel, SoundingError> {
        let mut levels: Vec<f64> = winds.iter().flat_map(|w| w.levels_used_hpa.iter().copied()).collect();
        levels.sort_by(|a, b| b.total_cmp(a));
        levels.dedup();
        provenance.levels_used_hpa = levels;
        if !ensemble {
            let wind = winds.into_iter().next().unwrap_or_else(|| unreachable!("one forecast is selected"));
            provenance.message_bytes = wind.message_bytes;
            return Ok(WindModel::from_means(WindSource::Forecast(provenance), wind.means, kappa, rho));
        }
        if winds.len() < 2 {
            return Err(gridded::GriddedError::Ensemble {
                file: provenance.file.clone(),
                reason: format!("the file holds {}", winds.len()),
            }
            .into());
        }
        let cells = winds[0].means.len();
        let per_cell: Vec<(nalgebra::Vector2<f64>, f64, f64)> =
            (0..cells).map(|c| ensemble::estimate(&winds.iter().map(|w| w.means[c]).collect::<Vec<_>>())).collect();
        provenance.message_bytes = winds.into_iter().flat_map(|w| w.message_bytes).collect();
        Ok(WindModel::from_cells(WindSource::Forecast(provenance), per_cell))
    }

    /// Builds the wind of every cell from soundings already loaded.
    pub fn from_soundings(
        soundings: Soundings,
        geometry: &Geometry,
        kappa: f64,
        rho: f64,
    ) -> Result<WindModel, SoundingError> {
        let means = field::mean_wind(geometry, &soundings)?;
        Ok(WindModel::from_means(WindSource::Soundings(soundings), means, kappa, rho))
    }

    /// The uncertain wind of every cell from its mean wind.
    pub fn from_means(source: WindSource, means: Vec<nalgebra::Vector2<f64>>, kappa: f64, rho: f64) -> WindModel {
        use rayon::prelude::*;
        let cells = means.into_par_iter().map(|m| CellWind::new(m, kappa, rho)).collect();
        WindModel { source, cells }
    }
}

impl WindModel {
    /// The uncertain wind of every cell from its own mean wind, κ and ρ (an ensemble's estimates).
    pub fn from_cells(source: WindSource, cells: Vec<(nalgebra::Vector2<f64>, f64, f64)>) -> WindModel {
        use rayon::prelude::*;
        let cells = cells.into_par_iter().map(|(m, kappa, rho)| CellWind::new(m, kappa, rho)).collect();
        WindModel { source, cells }
    }
}

impl From<grib2::ForecastError> for SoundingError {
    fn from(e: grib2::ForecastError) -> SoundingError {
        SoundingError::Gridded(e.into())
    }
}
