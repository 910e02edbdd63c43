//! Soundings → gridded mean wind (Eq. 4–5) → uncertain wind per cell (Eq. 6–7, 13).

pub mod field;
pub mod igra2;
pub mod normal;
pub mod sounding;
pub mod station_source;
pub mod uncertain;
pub mod wyoming;

#[cfg(test)]
mod tests;

use crate::grid::Geometry;
use crate::scenario::Scenario;
pub use sounding::{SoundingError, Soundings};
pub use uncertain::CellWind;

/// The wind model of a scenario: the soundings used, and the uncertain wind of every cell.
#[derive(Clone, Debug)]
pub struct WindModel {
    /// The soundings (kept for the fingerprint and reports).
    pub soundings: Soundings,
    /// Uncertain wind per cell, indexed like [`Geometry::cell`].
    pub cells: Vec<CellWind>,
}

impl WindModel {
    /// Loads the scenario's soundings and builds the wind of every cell of `geometry`.
    pub fn build(scenario: &Scenario, geometry: &Geometry) -> Result<WindModel, SoundingError> {
        let w = &scenario.wind;
        let soundings = Soundings::load(&w.soundings, scenario.base_dir.as_deref(), &w.stations)?;
        let soundings = match w.heights {
            crate::scenario::SoundingHeights::Geopotential => soundings.to_geometric(),
            crate::scenario::SoundingHeights::Geometric => soundings,
        };
        WindModel::from_soundings(soundings, geometry, w.kappa, w.rho)
    }

    /// Builds the wind of every cell from soundings already loaded.
    pub fn from_soundings(
        soundings: Soundings,
        geometry: &Geometry,
        kappa: f64,
        rho: f64,
    ) -> Result<WindModel, SoundingError> {
        let means = field::mean_wind(geometry, &soundings)?;
        use rayon::prelude::*;
        let cells = means.into_par_iter().map(|m| CellWind::new(m, kappa, rho)).collect();
        Ok(WindModel { soundings, cells })
    }
}
