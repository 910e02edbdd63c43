//! Wind source → gridded mean wind → uncertain wind per cell (Eq. 6–7, 13).
//!
//! Two sources, named by `wind.format`: station soundings (CSV; Eq. 4 in height per station, then Eq. 5
//! inverse-distance weighting: `sounding.rs`, `field.rs`) and gridded GRIB2 forecasts (`grib2.rs` reads
//! the file, `gridded.rs` interpolates bilinearly at each cell centre, then in height). Both give the
//! mean (east, north) wind per cell and layer; everything downstream is the same.

pub mod field;
pub mod grib2;
pub mod gridded;
pub mod igra2;
pub mod normal;
pub mod sounding;
pub mod standard_atmosphere;
pub mod station_source;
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
    /// Start of the model run, RFC 3339.
    pub reference_time: String,
    /// The time the fields are valid at, RFC 3339.
    pub valid_time: String,
    /// Ensemble member, if the forecast is one.
    pub member: Option<u32>,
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
            WindFormat::Csv | WindFormat::Igra2 | WindFormat::Igra2Derived | WindFormat::WyomingCsv => {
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
                let forecast = inventory.select(valid, w.member)?;
                let wind = gridded::mean_wind(geometry, &mut grib2::GribSource::new(&forecast))?;
                let provenance = ForecastProvenance {
                    file: inventory.file.clone(),
                    format: WindFormat::Grib2,
                    reference_time: grib2::rfc3339(forecast.key.reference),
                    valid_time: grib2::rfc3339(forecast.key.valid),
                    member: forecast.key.member,
                    levels_used_hpa: wind.levels_used_hpa,
                    grid: wind.grid,
                    message_bytes: wind.message_bytes,
                };
                Ok(WindModel::from_means(WindSource::Forecast(provenance), wind.means, w.kappa, w.rho))
            }
        }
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

impl From<grib2::ForecastError> for SoundingError {
    fn from(e: grib2::ForecastError) -> SoundingError {
        SoundingError::Gridded(e.into())
    }
}
