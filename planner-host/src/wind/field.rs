//! The gridded mean wind: every station interpolated to each layer altitude (Eq. 4), then inverse-distance
//! weighting over stations at each cell centre (Eq. 5).
//!
//! Eq. 5 sets `α_i/α_j = d_j/d_i` with `Σα = 1`, i.e. weights ∝ 1/d, with d measured in the local frame
//! between the cell centre and the projected launch site. A station closer than [`SAME_PLACE_M`] gives its
//! own value (the weights would blow up). Station drift during ascent is not in the data and is ignored.

use super::sounding::{SoundingError, Soundings};
use crate::grid::Geometry;
use nalgebra::Vector2;

/// Below this distance, m, a cell centre takes a station's value as is.
pub const SAME_PLACE_M: f64 = 1.0;

/// Inverse-distance weighting (Eq. 5) of `values` at `points`, seen from `at`.
pub fn idw(at: Vector2<f64>, points: &[Vector2<f64>], values: &[Vector2<f64>]) -> Vector2<f64> {
    let mut sum = Vector2::zeros();
    let mut weights = 0.0;
    for (p, v) in points.iter().zip(values) {
        let d = (p - at).norm();
        if d < SAME_PLACE_M {
            return *v;
        }
        sum += v / d;
        weights += 1.0 / d;
    }
    sum / weights
}

/// Mean wind (east, north) in m/s at every cell, indexed like [`Geometry::cell`].
pub fn mean_wind(geometry: &Geometry, soundings: &Soundings) -> Result<Vec<Vector2<f64>>, SoundingError> {
    let sites: Vec<Vector2<f64>> = soundings
        .stations
        .iter()
        .map(|s| {
            let (e, n) = geometry.grid.project(s.lat_deg, s.lon_deg);
            Vector2::new(f64::from(e), f64::from(n))
        })
        .collect();
    let mut field = Vec::with_capacity(geometry.cells());
    for &alt in &geometry.layer_alt_m {
        let at_layer: Vec<Vector2<f64>> =
            soundings.stations.iter().map(|s| s.wind_at(alt)).collect::<Result<_, _>>()?;
        for column in 0..geometry.columns() {
            field.push(idw(geometry.centre_m(column), &sites, &at_layer));
        }
    }
    Ok(field)
}
