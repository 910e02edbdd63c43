//! Grid geometry: projection of GNSS latitude/longitude into the local frame, and quantisation of
//! a local position and altitude into cell and layer indices (docs/architecture.md §2).
//!
//! The host's simulators and the flight runtime must quantise identically, or the policy would be
//! evaluated on different states than it is flown on. So the host calls these same methods, and
//! [`Policy::decide`](crate::Policy::decide) runs the same code on constants it caches at load
//! (`Quantiser`): one formula, one rounding, on both sides.
//!
//! Precision: latitude and longitude arrive as `f64` (a GNSS fix needs ~1e-7° resolution, more
//! than `f32` holds at 100°). The grid centre is subtracted in `f64`; the small difference is then
//! converted to `f32`, where the ~7 significant digits give centimetres over a few hundred
//! kilometres. Everything after that is `f32`, which the Cortex-M4F FPU does in hardware.

use serde::{Deserialize, Serialize};

use crate::error::{DecideError, Rule, TableError};
use crate::limits::{
    EARTH_RADIUS_M, MAX_ALT_M, MAX_CELL_M, MAX_CENTER_LAT_DEG, MAX_CENTER_LON_DEG, MAX_LAYER_SPACING_M, MIN_ALT_M,
    MIN_CELL_M, MIN_LAYER_SPACING_M, OBSERVATIONS, SECTORS,
};

/// Grid geometry (docs/architecture.md §2): `nx × ny` square cells of `cell_m` centred on
/// (`center_lat_deg`, `center_lon_deg`), `ix` growing east and `iy` north; `nz` layers, layer `iz`
/// at `lowest_layer_alt_m + iz · layer_spacing_m` (metres above sea level).
///
/// With `nz = 1` (the 2D mode) `layer_spacing_m` still matters: it is the width of the accepted
/// altitude band around the single layer (see [`Grid::layer_of`]).
///
/// Field order is the wire order; see `table-format.md`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Latitude of the grid centre, degrees north (|lat| ≤ 89).
    #[serde(with = "crate::wire::f64_le")]
    pub center_lat_deg: f64,
    /// Longitude of the grid centre, degrees east (|lon| ≤ 180).
    #[serde(with = "crate::wire::f64_le")]
    pub center_lon_deg: f64,
    /// Number of cells west → east (≥ 1).
    pub nx: u16,
    /// Number of cells south → north (≥ 1).
    pub ny: u16,
    /// Number of altitude layers (≥ 1).
    pub nz: u16,
    /// Side of one square cell, metres (1 m … 1000 km).
    #[serde(with = "crate::wire::f32_le")]
    pub cell_m: f32,
    /// Altitude of layer 0, metres above sea level (the band must lie within −1 000 … 100 000 m).
    #[serde(with = "crate::wire::f32_le")]
    pub lowest_layer_alt_m: f32,
    /// Altitude step between layers (Δz), metres (1 m … 101 km).
    #[serde(with = "crate::wire::f32_le")]
    pub layer_spacing_m: f32,
    /// Number of wind sectors; must be [`SECTORS`] (8).
    pub sectors: u8,
}

impl Grid {
    /// Local metres per degree of longitude and of latitude, `(east, north)`.
    ///
    /// `north = R·π/180`, `east = north · cos(lat0)`, computed in `f64` and rounded once to `f32`.
    /// [`Policy`](crate::Policy) caches these two numbers, so the flight path never calls `cos`;
    /// [`Grid::project`] computes them the same way, so both give bit-identical results.
    pub fn metres_per_deg(&self) -> (f32, f32) {
        let north = EARTH_RADIUS_M * (core::f64::consts::PI / 180.0);
        let east = north * libm::cos(self.center_lat_deg.to_radians());
        (east as f32, north as f32)
    }

    /// Projects a GNSS fix to local `(east_m, north_m)` about the grid centre (equirectangular:
    /// `east = R·cos(lat0)·Δlon`, `north = R·Δlat`, R = 6 371 008.8 m, Δ in radians).
    ///
    /// Δlon is wrapped into [−180°, 180°] (any number of turns) so a grid may straddle the antimeridian. The centre is
    /// subtracted in `f64` before converting to `f32`. Non-finite input gives non-finite output
    /// (which [`Grid::cell_of`] then reports as [`DecideError::NotFinite`]).
    pub fn project(&self, lat_deg: f64, lon_deg: f64) -> (f32, f32) {
        let (east_per_deg, north_per_deg) = self.metres_per_deg();
        self.project_scaled(lat_deg, lon_deg, east_per_deg, north_per_deg)
    }

    /// [`Grid::project`] with the scale factors of [`Grid::metres_per_deg`] already computed.
    #[inline]
    pub(crate) fn project_scaled(
        &self,
        lat_deg: f64,
        lon_deg: f64,
        east_per_deg: f32,
        north_per_deg: f32,
    ) -> (f32, f32) {
        let dlat_deg = (lat_deg - self.center_lat_deg) as f32;
        let mut dlon_deg = lon_deg - self.center_lon_deg;
        if !(-180.0..=180.0).contains(&dlon_deg) {
            // Any number of turns (a longitude of 623.7° is −96.3°); off the common path, so the
            // usual fix costs nothing extra. NaN stays NaN.
            dlon_deg -= 360.0 * libm::round(dlon_deg / 360.0);
        }
        (dlon_deg as f32 * east_per_deg, dlat_deg * north_per_deg)
    }

    /// Cell `(ix, iy)` holding the local point `(east_m, north_m)`:
    /// `ix = floor((east + nx·cell/2) / cell)`, likewise `iy`.
    ///
    /// A point on a cell edge belongs to the cell east (north) of it; the grid covers
    /// `[−nx·cell/2, +nx·cell/2)` east and likewise north, so the east and north outer edges are
    /// outside. Edges are exact up to `f32` rounding (one ulp of the distance from the west or
    /// south edge, ~2 cm across a 420 km grid).
    ///
    /// Errors: [`DecideError::NotFinite`] for NaN/inf, [`DecideError::OutsideGrid`] otherwise out
    /// of range.
    #[inline]
    pub fn cell_of(&self, east_m: f32, north_m: f32) -> Result<(u16, u16), DecideError> {
        if !(east_m.is_finite() && north_m.is_finite()) {
            return Err(DecideError::NotFinite);
        }
        Quantiser::new(self).cell(east_m, north_m).ok_or(DecideError::OutsideGrid)
    }

    /// Nearest layer to `alt_m`: `iz = floor((alt − lowest)/Δz + 1/2)`, so a point exactly half-way
    /// between two layers belongs to the upper one.
    ///
    /// The accepted band is `[lowest − Δz/2, highest + Δz/2)` (for `nz = 1`: the single layer
    /// ± Δz/2). Errors: [`DecideError::NotFinite`], [`DecideError::OutsideBand`].
    #[inline]
    pub fn layer_of(&self, alt_m: f32) -> Result<u16, DecideError> {
        if !alt_m.is_finite() {
            return Err(DecideError::NotFinite);
        }
        Quantiser::new(self).layer(alt_m).ok_or(DecideError::OutsideBand)
    }

    /// Local `(east_m, north_m)` of the centre of cell `(ix, iy)`:
    /// `east = (ix + 0.5 − nx/2)·cell_m`, likewise north.
    pub fn cell_centre_m(&self, ix: u16, iy: u16) -> (f32, f32) {
        let centre = |i: u16, n: u16| (f32::from(i) + 0.5 - f32::from(n) * 0.5) * self.cell_m;
        (centre(ix, self.nx), centre(iy, self.ny))
    }

    /// The inverse of [`Grid::project`]: latitude and longitude, degrees, of the local point
    /// `(east_m, north_m)`: `lat = lat0 + north/(R·π/180)`, `lon = lon0 + east/(R·cos(lat0)·π/180)`
    /// with the scale factors of [`Grid::metres_per_deg`], longitude wrapped into [−180°, 180°].
    /// Projecting the result again gives the point back to `f32` rounding, so it quantises to the
    /// same cell. No allocation, no panic; non-finite input gives non-finite output.
    pub fn unproject(&self, east_m: f32, north_m: f32) -> (f64, f64) {
        let (east_per_deg, north_per_deg) = self.metres_per_deg();
        let lat_deg = self.center_lat_deg + f64::from(north_m) / f64::from(north_per_deg);
        let mut lon_deg = self.center_lon_deg + f64::from(east_m) / f64::from(east_per_deg);
        if lon_deg > 180.0 {
            lon_deg -= 360.0;
        } else if lon_deg < -180.0 {
            lon_deg += 360.0;
        }
        (lat_deg, lon_deg)
    }

    /// Latitude and longitude, degrees, of the centre of cell `(ix, iy)`: [`Grid::unproject`] of
    /// [`Grid::cell_centre_m`], the point the flight code quantises to that cell.
    pub fn cell_centre_latlon(&self, ix: u16, iy: u16) -> (f64, f64) {
        let (east_m, north_m) = self.cell_centre_m(ix, iy);
        self.unproject(east_m, north_m)
    }

    /// Altitude of layer `iz`, metres above sea level: `lowest_layer_alt_m + iz·layer_spacing_m`.
    pub fn layer_alt_m(&self, iz: u16) -> f32 {
        self.lowest_layer_alt_m + f32::from(iz) * self.layer_spacing_m
    }

    /// Number of states `nx·ny·nz·9` (nine observations per cell and layer, [`OBSERVATIONS`]), or
    /// `None` if it overflows `usize`.
    pub fn checked_state_count(&self) -> Option<usize> {
        usize::from(self.nx)
            .checked_mul(usize::from(self.ny))?
            .checked_mul(usize::from(self.nz))?
            .checked_mul(usize::from(OBSERVATIONS))
    }

    /// Number of states `nx·ny·nz·9`, saturating at `usize::MAX` (never reached by a grid that
    /// passed [`Grid::check`]).
    pub fn state_count(&self) -> usize {
        self.checked_state_count().unwrap_or(usize::MAX)
    }

    /// Index of state `(ix, iy, iz, observation)` in the table's entry order:
    /// `((iz·ny + iy)·nx + ix)·9 + observation` (observation `0..8` a sector, 8 [`CALM`](crate::CALM)).
    ///
    /// Saturating arithmetic, so it cannot panic; for in-range indices on a checked grid the result
    /// is exact and `< state_count()`.
    #[inline]
    pub fn state_index(&self, ix: u16, iy: u16, iz: u16, observation: u8) -> usize {
        let layer = usize::from(iz).saturating_mul(usize::from(self.ny));
        let row = layer.saturating_add(usize::from(iy)).saturating_mul(usize::from(self.nx));
        row.saturating_add(usize::from(ix))
            .saturating_mul(usize::from(OBSERVATIONS))
            .saturating_add(usize::from(observation))
    }

    /// [`Grid::state_index`] for indices known to be in range on a checked grid (`ix < nx`,
    /// `iy < ny`, `iz < nz`, `observation < 9`, and `nx·ny·nz·9` fits `usize` by [`Grid::check`]):
    /// every intermediate is then below the state count, so the wrapping operations never wrap;
    /// they only spare the saturation logic on the per-decision path.
    #[inline(always)]
    pub(crate) fn state_index_in_range(&self, ix: u16, iy: u16, iz: u16, observation: u8) -> usize {
        let (nx, ny) = (usize::from(self.nx), usize::from(self.ny));
        usize::from(iz)
            .wrapping_mul(ny)
            .wrapping_add(usize::from(iy))
            .wrapping_mul(nx)
            .wrapping_add(usize::from(ix))
            .wrapping_mul(usize::from(OBSERVATIONS))
            .wrapping_add(usize::from(observation))
    }

    /// Checks the geometry (`table-format.md`, "Valid tables"), in this order:
    ///
    /// - sizes ≥ 1, `sectors == 8`, a state count that fits `usize`, else
    ///   [`TableError::BadGeometry`] (the shape itself is unusable);
    /// - then the physical ranges, each its own [`TableError::Invalid`] rule: the centre is finite
    ///   with |lat| ≤ 89° and |lon| ≤ 180° ([`Rule::Centre`]); 1 m ≤ `cell_m` ≤ 1000 km
    ///   ([`Rule::CellSize`]); 1 m ≤ `layer_spacing_m` ≤ 101 km ([`Rule::LayerSpacing`]); the
    ///   accepted band `[lowest − Δz/2, highest + Δz/2]` within −1 000 … 100 000 m
    ///   ([`Rule::AltitudeBand`]); the north and south edges within ±90° ([`Rule::PoleCrossing`]);
    ///   the east–west extent at most 360° of longitude at the centre latitude
    ///   ([`Rule::LongitudeWrap`]).
    ///
    /// A NaN fails every range test, so non-finite values need no test of their own. The ranges
    /// also keep every `f32` the quantiser derives (grid extent, band edges) finite and normal.
    pub fn check(&self) -> Result<(), TableError> {
        let shape_ok = self.nx >= 1
            && self.ny >= 1
            && self.nz >= 1
            && self.sectors == SECTORS
            && self.checked_state_count().is_some();
        if !shape_ok {
            return Err(TableError::BadGeometry);
        }
        let (lat, lon) = (self.center_lat_deg, self.center_lon_deg);
        let rule = if !(lat.abs() <= MAX_CENTER_LAT_DEG && lon.abs() <= MAX_CENTER_LON_DEG) {
            Rule::Centre
        } else if !(MIN_CELL_M..=MAX_CELL_M).contains(&self.cell_m) {
            Rule::CellSize
        } else if !(MIN_LAYER_SPACING_M..=MAX_LAYER_SPACING_M).contains(&self.layer_spacing_m) {
            Rule::LayerSpacing
        } else if !self.band_within_altitude_range() {
            Rule::AltitudeBand
        } else if !self.within_the_poles() {
            Rule::PoleCrossing
        } else if !self.within_one_turn_of_longitude() {
            Rule::LongitudeWrap
        } else {
            return Ok(());
        };
        Err(TableError::Invalid(rule))
    }

    /// The accepted band `[lowest − Δz/2, highest + Δz/2]` lies within [`MIN_ALT_M`]..=[`MAX_ALT_M`]
    /// (computed in `f64`, exact for `f32` inputs of these magnitudes; false for NaN).
    fn band_within_altitude_range(&self) -> bool {
        let (lowest, dz) = (f64::from(self.lowest_layer_alt_m), f64::from(self.layer_spacing_m));
        let bottom = lowest - dz / 2.0;
        let top = lowest + f64::from(self.nz.saturating_sub(1)) * dz + dz / 2.0;
        bottom >= f64::from(MIN_ALT_M) && top <= f64::from(MAX_ALT_M)
    }

    /// The north edge is at most 90° N and the south edge at least 90° S: beyond a pole the
    /// equirectangular frame folds over and cells would name places twice.
    fn within_the_poles(&self) -> bool {
        let north_m_per_deg = EARTH_RADIUS_M * (core::f64::consts::PI / 180.0);
        let half_deg = f64::from(self.ny) * f64::from(self.cell_m) / 2.0 / north_m_per_deg;
        self.center_lat_deg.abs() + half_deg <= 90.0
    }

    /// The grid spans at most 360° of longitude at the centre latitude, with the projection's own
    /// metres per degree: [`Grid::project`] wraps Δlon into ±180°, so cells further east or west
    /// could never be reached from a GNSS fix.
    fn within_one_turn_of_longitude(&self) -> bool {
        let (east_m_per_deg, _) = self.metres_per_deg();
        let half_deg = f64::from(self.nx) * f64::from(self.cell_m) / 2.0 / f64::from(east_m_per_deg);
        half_deg <= 180.0
    }
}

/// The quantisation constants of a grid. [`Grid::cell_of`] and [`Grid::layer_of`] build one per
/// call; [`Policy`](crate::Policy) builds one at load time and keeps it. Both then run the same
/// `f32` operations in the same order, so the host's and the flight side's quantisation agree to
/// the bit.
///
/// Division by the cell size and layer spacing is kept (rather than multiplying by a cached
/// inverse) so the result is exactly the documented `floor((x + half)/cell)`: x86-64 and the
/// Cortex-M4F each do it in one instruction (VDIV.F32, 14 cycles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Quantiser {
    nx_f: f32,
    ny_f: f32,
    nz_f: f32,
    half_east_m: f32,
    half_north_m: f32,
    cell_m: f32,
    lowest_layer_alt_m: f32,
    layer_spacing_m: f32,
}

impl Quantiser {
    /// Constants of `grid`.
    #[inline(always)]
    pub(crate) fn new(grid: &Grid) -> Self {
        let nx_f = f32::from(grid.nx);
        let ny_f = f32::from(grid.ny);
        Quantiser {
            nx_f,
            ny_f,
            nz_f: f32::from(grid.nz),
            half_east_m: nx_f * grid.cell_m * 0.5,
            half_north_m: ny_f * grid.cell_m * 0.5,
            cell_m: grid.cell_m,
            lowest_layer_alt_m: grid.lowest_layer_alt_m,
            layer_spacing_m: grid.layer_spacing_m,
        }
    }

    /// Cell of a point, `None` outside the grid. NaN or infinite input also gives `None` (every
    /// comparison with NaN is false), so this never misbehaves; callers that must tell the two
    /// apart test finiteness first.
    #[inline(always)]
    pub(crate) fn cell(&self, east_m: f32, north_m: f32) -> Option<(u16, u16)> {
        let tx = (east_m + self.half_east_m) / self.cell_m;
        let ty = (north_m + self.half_north_m) / self.cell_m;
        if tx >= 0.0 && tx < self.nx_f && ty >= 0.0 && ty < self.ny_f {
            // 0 ≤ t < n ≤ 65535, so truncation is floor and the casts are exact.
            Some((tx as u16, ty as u16))
        } else {
            None
        }
    }

    /// Nearest layer, `None` outside the band (or for NaN/inf).
    #[inline(always)]
    pub(crate) fn layer(&self, alt_m: f32) -> Option<u16> {
        let t = (alt_m - self.lowest_layer_alt_m) / self.layer_spacing_m + 0.5;
        if t >= 0.0 && t < self.nz_f {
            // 0 ≤ t < nz ≤ 65535, so truncation is floor and the cast is exact.
            Some(t as u16)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longitude_wraps_any_number_of_turns() {
        let g = grid();
        let here = g.project(36.0, -96.3 + 0.5);
        for turns in [-3.0, -2.0, -1.0, 1.0, 2.0, 5.0] {
            let (east, north) = g.project(36.0, -96.3 + 0.5 + 360.0 * turns);
            assert!((east - here.0).abs() < 0.5 && north == here.1, "{turns} turns: {east} vs {}", here.0);
        }
        // 623.7° E is 263.7° E is 96.3° W, the centre.
        assert!(g.project(35.6, 623.7).0.abs() < 1.0);
        assert!(g.project(35.6, f64::NAN).0.is_nan());
    }

    /// The default scenario's grid (docs/architecture.md §5).
    fn grid() -> Grid {
        Grid {
            center_lat_deg: 35.6,
            center_lon_deg: -96.3,
            nx: 21,
            ny: 21,
            nz: 11,
            cell_m: 20_000.0,
            lowest_layer_alt_m: 18_400.0,
            layer_spacing_m: 200.0,
            sectors: 8,
        }
    }

    /// Largest f32 below `x` (x finite, not the smallest value).
    fn below(x: f32) -> f32 {
        if x > 0.0 {
            f32::from_bits(x.to_bits() - 1)
        } else if x == 0.0 {
            -f32::from_bits(1)
        } else {
            f32::from_bits(x.to_bits() + 1)
        }
    }

    fn close(a: f32, b: f64, tol: f64) -> bool {
        (f64::from(a) - b).abs() <= tol
    }

    #[test]
    fn one_degree_of_latitude_is_r_pi_over_180_north() {
        let g = grid();
        let expected = EARTH_RADIUS_M * core::f64::consts::PI / 180.0; // 111 195.08 m
        let (e, n) = g.project(g.center_lat_deg + 1.0, g.center_lon_deg);
        assert_eq!(e, 0.0);
        assert!(close(n, expected, 0.02), "{n} vs {expected}");
        let (_, s) = g.project(g.center_lat_deg - 0.5, g.center_lon_deg);
        assert!(close(s, -expected / 2.0, 0.01), "{s}");
    }

    #[test]
    fn one_degree_of_longitude_is_scaled_by_cos_lat0() {
        let g = grid();
        let expected = EARTH_RADIUS_M * core::f64::consts::PI / 180.0 * 35.6f64.to_radians().cos();
        let (e, n) = g.project(g.center_lat_deg, g.center_lon_deg + 1.0);
        assert_eq!(n, 0.0);
        assert!(close(e, expected, 0.02), "{e} vs {expected}");
        let (w, _) = g.project(g.center_lat_deg, g.center_lon_deg - 2.0);
        assert!(close(w, -2.0 * expected, 0.05), "{w}");
    }

    #[test]
    fn centre_projects_to_origin_and_equator_has_full_scale() {
        let g = grid();
        assert_eq!(g.project(35.6, -96.3), (0.0, 0.0));
        let eq = Grid { center_lat_deg: 0.0, center_lon_deg: 0.0, ..g };
        let r_deg = EARTH_RADIUS_M * core::f64::consts::PI / 180.0;
        let (e, n) = eq.project(0.0, 1.0);
        assert!(close(e, r_deg, 0.02) && n == 0.0);
    }

    #[test]
    fn longitude_wraps_across_the_antimeridian() {
        let g = Grid { center_lat_deg: 0.0, center_lon_deg: 179.5, ..grid() };
        let r_deg = EARTH_RADIUS_M * core::f64::consts::PI / 180.0;
        let (e, _) = g.project(0.0, -179.5); // 1° east of the centre
        assert!(close(e, r_deg, 0.05), "{e}");
        let g = Grid { center_lon_deg: -179.5, ..g };
        let (w, _) = g.project(0.0, 179.5); // 1° west
        assert!(close(w, -r_deg, 0.05), "{w}");
    }

    #[test]
    fn non_finite_projects_to_non_finite() {
        let g = grid();
        assert!(g.project(f64::NAN, 0.0).1.is_nan());
        assert!(!g.project(35.6, f64::INFINITY).0.is_finite());
        assert_eq!(g.cell_of(f32::NAN, 0.0), Err(DecideError::NotFinite));
        assert_eq!(g.cell_of(0.0, f32::NEG_INFINITY), Err(DecideError::NotFinite));
    }

    #[test]
    fn cell_centres_quantise_to_their_cell() {
        let g = grid();
        for ix in 0..g.nx {
            for iy in 0..g.ny {
                let (e, n) = g.cell_centre_m(ix, iy);
                assert_eq!(g.cell_of(e, n), Ok((ix, iy)));
            }
        }
        assert_eq!(g.cell_centre_m(10, 10), (0.0, 0.0));
        assert_eq!(g.cell_centre_m(0, 20), (-200_000.0, 200_000.0));
    }

    #[test]
    fn cell_centre_latlon_is_the_inverse_projection_of_the_cell_centre() {
        let g = grid();
        assert_eq!(g.cell_centre_latlon(10, 10), (35.6, -96.3));
        // One cell north is 20 km over R·π/180 m per degree; one cell east scaled by cos(lat0).
        let deg = EARTH_RADIUS_M * core::f64::consts::PI / 180.0;
        let (lat, lon) = g.cell_centre_latlon(10, 11);
        assert!((lat - (35.6 + 20_000.0 / deg)).abs() < 1e-6 && lon == -96.3, "{lat} {lon}");
        let (lat, lon) = g.cell_centre_latlon(11, 10);
        let east_deg = 20_000.0 / (deg * 35.6f64.to_radians().cos());
        assert!(lat == 35.6 && (lon - (-96.3 + east_deg)).abs() < 1e-6, "{lat} {lon}");
        for ix in 0..g.nx {
            for iy in 0..g.ny {
                let (lat, lon) = g.cell_centre_latlon(ix, iy);
                let (e, n) = g.project(lat, lon);
                let (ce, cn) = g.cell_centre_m(ix, iy);
                assert!((e - ce).abs() < 0.05 && (n - cn).abs() < 0.05, "({ix}, {iy}): {e} {n}");
                assert_eq!(g.cell_of(e, n), Ok((ix, iy)));
            }
        }
        // Across the antimeridian the longitude is wrapped, and projects back east of the centre.
        let g = Grid { center_lat_deg: 0.0, center_lon_deg: 179.9, ..grid() };
        let (_, lon) = g.cell_centre_latlon(20, 10);
        assert!((-179.0..-178.0).contains(&lon), "{lon}");
        assert_eq!(g.cell_of(g.project(0.0, lon).0, 0.0), Ok((20, 10)));
        assert!(g.unproject(f32::NAN, 0.0).1.is_nan());
    }

    #[test]
    fn cell_edges_belong_east_and_north() {
        let g = grid();
        let half = 210_000.0f32;
        // Outer edges: west/south edge inside, east/north edge outside.
        assert_eq!(g.cell_of(-half, -half), Ok((0, 0)));
        assert_eq!(g.cell_of(below(-half), 0.0), Err(DecideError::OutsideGrid));
        assert_eq!(g.cell_of(0.0, below(-half)), Err(DecideError::OutsideGrid));
        // (The last f32 below +half itself rounds onto the edge when half is added: edges are
        // exact only up to one ulp, ~1.6 cm at 210 km.)
        assert_eq!(g.cell_of(half - 0.1, half - 0.1), Ok((20, 20)));
        assert_eq!(g.cell_of(half, 0.0), Err(DecideError::OutsideGrid));
        assert_eq!(g.cell_of(0.0, half), Err(DecideError::OutsideGrid));
        // Just inside / outside by a centimetre.
        assert_eq!(g.cell_of(half - 0.1, -half + 0.01), Ok((20, 0)));
        assert_eq!(g.cell_of(half + 0.01, 0.0), Err(DecideError::OutsideGrid));
        assert_eq!(g.cell_of(0.0, -half - 0.01), Err(DecideError::OutsideGrid));
        // An inner edge: the cell 10 spans [−10 km, +10 km).
        assert_eq!(g.cell_of(10_000.0, 0.0), Ok((11, 10)));
        assert_eq!(g.cell_of(10_000.0 - 0.01, 0.0), Ok((10, 10)));
        assert_eq!(g.cell_of(-10_000.0, -10_000.0), Ok((10, 10)));
        assert_eq!(g.cell_of(-10_000.0 - 0.01, 0.0), Ok((9, 10)));
        // Far away and huge.
        assert_eq!(g.cell_of(f32::MAX, 0.0), Err(DecideError::OutsideGrid));
        assert_eq!(g.cell_of(0.0, f32::MIN), Err(DecideError::OutsideGrid));
    }

    #[test]
    fn layer_of_nearest_with_half_open_band() {
        let g = grid(); // layers 18 400 .. 20 400 every 200 m
        for iz in 0..g.nz {
            assert_eq!(g.layer_of(g.layer_alt_m(iz)), Ok(iz));
        }
        assert_eq!(g.layer_alt_m(10), 20_400.0);
        assert_eq!(g.layer_of(18_300.0), Ok(0));
        assert_eq!(g.layer_of(below(18_300.0)), Err(DecideError::OutsideBand));
        assert_eq!(g.layer_of(18_299.9), Err(DecideError::OutsideBand));
        assert_eq!(g.layer_of(below(20_500.0)), Ok(10));
        assert_eq!(g.layer_of(20_500.0), Err(DecideError::OutsideBand));
        // Half-way between layers 0 and 1 goes up.
        assert_eq!(g.layer_of(18_500.0), Ok(1));
        assert_eq!(g.layer_of(below(18_500.0)), Ok(0));
        assert_eq!(g.layer_of(f32::NAN), Err(DecideError::NotFinite));
        assert_eq!(g.layer_of(f32::MAX), Err(DecideError::OutsideBand));
        assert_eq!(g.layer_of(f32::MIN), Err(DecideError::OutsideBand));
    }

    #[test]
    fn single_layer_band_is_plus_minus_half_spacing() {
        let g = Grid { nz: 1, lowest_layer_alt_m: 19_400.0, ..grid() };
        assert_eq!(g.layer_of(19_300.0), Ok(0));
        assert_eq!(g.layer_of(19_499.99), Ok(0));
        assert_eq!(g.layer_of(19_500.0), Err(DecideError::OutsideBand));
        assert_eq!(g.layer_of(19_299.99), Err(DecideError::OutsideBand));
    }

    #[test]
    fn state_index_order() {
        let g = grid();
        assert_eq!(g.state_count(), 21 * 21 * 11 * 9);
        assert_eq!(g.state_index(0, 0, 0, 0), 0);
        assert_eq!(g.state_index(0, 0, 0, 7), 7);
        assert_eq!(g.state_index(0, 0, 0, 8), 8); // the calm observation
        assert_eq!(g.state_index(1, 0, 0, 0), 9);
        assert_eq!(g.state_index(0, 1, 0, 0), 21 * 9);
        assert_eq!(g.state_index(0, 0, 1, 0), 21 * 21 * 9);
        assert_eq!(g.state_index(20, 20, 10, 8), g.state_count() - 1);
        // Saturates instead of panicking on nonsense.
        let huge = Grid { nx: u16::MAX, ny: u16::MAX, ..g };
        let _ = huge.state_index(u16::MAX, u16::MAX, u16::MAX, u8::MAX);
    }

    #[test]
    fn check_accepts_default_and_rejects_bad_geometry() {
        let g = grid();
        assert_eq!(g.check(), Ok(()));
        let bad_shape = [Grid { nx: 0, ..g }, Grid { ny: 0, ..g }, Grid { nz: 0, ..g }, Grid { sectors: 4, ..g }];
        for b in bad_shape {
            assert_eq!(b.check(), Err(TableError::BadGeometry), "{b:?}");
        }
        let bad_ranges = [
            (Rule::CellSize, Grid { cell_m: 0.0, ..g }),
            (Rule::CellSize, Grid { cell_m: -1.0, ..g }),
            (Rule::CellSize, Grid { cell_m: f32::NAN, ..g }),
            (Rule::CellSize, Grid { cell_m: f32::INFINITY, ..g }),
            (Rule::CellSize, Grid { cell_m: 1e-40, ..g }),
            (Rule::CellSize, Grid { cell_m: 1e38, ..g }),
            (Rule::LayerSpacing, Grid { layer_spacing_m: 0.0, ..g }),
            (Rule::LayerSpacing, Grid { layer_spacing_m: f32::NAN, ..g }),
            (Rule::LayerSpacing, Grid { layer_spacing_m: 1e35, nz: 60_000, ..g }),
            (Rule::AltitudeBand, Grid { lowest_layer_alt_m: f32::INFINITY, ..g }),
            (Rule::AltitudeBand, Grid { lowest_layer_alt_m: f32::NAN, ..g }),
            (Rule::Centre, Grid { center_lat_deg: 89.5, ..g }),
            (Rule::Centre, Grid { center_lat_deg: -90.0, ..g }),
            (Rule::Centre, Grid { center_lat_deg: f64::NAN, ..g }),
            (Rule::Centre, Grid { center_lon_deg: 180.5, ..g }),
            (Rule::Centre, Grid { center_lon_deg: f64::INFINITY, ..g }),
        ];
        for (rule, b) in bad_ranges {
            assert_eq!(b.check(), Err(TableError::Invalid(rule)), "{b:?}");
        }
    }

    #[test]
    fn range_limits_are_inclusive() {
        let g = grid();
        // 1 m and 1000 km cells (a 1-cell grid: 21 cells of 1000 km would cross a pole).
        for cell_m in [MIN_CELL_M, MAX_CELL_M] {
            assert_eq!(Grid { cell_m, nx: 1, ny: 1, center_lat_deg: 0.0, ..g }.check(), Ok(()));
        }
        // A band touching both ends of the altitude range exactly.
        let band = Grid { nz: 1, lowest_layer_alt_m: 49_500.0, layer_spacing_m: MAX_LAYER_SPACING_M, ..g };
        assert_eq!(band.check(), Ok(()));
        assert_eq!(Grid { lowest_layer_alt_m: 49_501.0, ..band }.check(), Err(TableError::Invalid(Rule::AltitudeBand)));
        assert_eq!(Grid { layer_spacing_m: MIN_LAYER_SPACING_M, ..g }.check(), Ok(()));
    }

    #[test]
    fn the_grid_must_stay_between_the_poles_and_within_a_turn_of_longitude() {
        let g = grid();
        // 21 cells of 20 km span 1.89° of latitude each side of the centre.
        let half_deg = 21.0 * 10_000.0 / (EARTH_RADIUS_M * core::f64::consts::PI / 180.0);
        let at_the_edge = 90.0 - half_deg;
        assert_eq!(Grid { center_lat_deg: at_the_edge - 1e-9, ..g }.check(), Ok(()));
        assert_eq!(
            Grid { center_lat_deg: at_the_edge + 1e-6, ..g }.check(),
            Err(TableError::Invalid(Rule::PoleCrossing))
        );
        assert_eq!(
            Grid { center_lat_deg: -at_the_edge - 1e-6, ..g }.check(),
            Err(TableError::Invalid(Rule::PoleCrossing))
        );
        // At 60° N one degree of longitude is ~55.6 km: 360° is ~20 015 km, i.e. ~1000 cells of 20 km.
        let wide = Grid { center_lat_deg: 60.0, nx: 1_000, ny: 1, ..g };
        assert_eq!(wide.check(), Ok(()));
        assert_eq!(Grid { nx: 1_002, ..wide }.check(), Err(TableError::Invalid(Rule::LongitudeWrap)));
    }
}
