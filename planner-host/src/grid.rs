//! The discretised space of a scenario in one mode: horizontal cells (columns), layers, and the
//! flight-side [`policy_runtime::Grid`] that quantises positions the same way on the ground and in flight.
//!
//! Indices: a column is `iy·nx + ix`; a cell (column and layer) is `iz·nx·ny + column`; a state is
//! `cell·9 + observation` (the 8 sectors, then calm), the table's order (docs/architecture.md §2).

use crate::scenario::{Mode, Scenario};
use crate::wind::uncertain::OBSERVATIONS;
use nalgebra::Vector2;
use policy_runtime::{Grid, SECTORS};

/// Neighbour offsets `(dx, dy)` of the 8 movement sectors, clockwise from north (docs/architecture.md §2).
pub const NEIGHBOUR: [(i32, i32); 8] = [(0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1)];

/// Unit vector `(east, north)` of movement sector `d` (bearing `d·45°`).
pub fn sector_unit(d: usize) -> Vector2<f64> {
    let bearing = (d as f64 * 45.0).to_radians();
    Vector2::new(bearing.sin(), bearing.cos())
}

/// The discretised space.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// The flight-side grid (the table carries it).
    pub grid: Grid,
    /// 2D or 3D.
    pub mode: Mode,
    /// Goal cell `(ix, iy)`.
    pub goal: (u16, u16),
    /// Altitude of every layer, m.
    pub layer_alt_m: Vec<f64>,
    /// Layer of the station altitude.
    pub station_layer: u16,
}

impl Geometry {
    /// The geometry of `scenario` in `mode`. In 2D the single layer sits at the station altitude, and its
    /// accepted altitude range in flight is one 3D layer spacing (`2·band/(nz−1)`), or the whole band when
    /// the scenario has a single layer.
    pub fn new(scenario: &Scenario, mode: Mode) -> Geometry {
        let g = &scenario.grid;
        let spacing_3d = if g.nz > 1 {
            2.0 * g.band_m / f64::from(g.nz - 1)
        } else if g.band_m > 0.0 {
            2.0 * g.band_m
        } else {
            1.0
        };
        let (nz, lowest) = match mode {
            Mode::ThreeD if g.nz > 1 => (g.nz, g.station_alt_m - g.band_m),
            _ => (1, g.station_alt_m),
        };
        let grid = Grid {
            center_lat_deg: g.center_lat_deg,
            center_lon_deg: g.center_lon_deg,
            nx: g.nx,
            ny: g.ny,
            nz,
            cell_m: g.cell_m as f32,
            lowest_layer_alt_m: lowest as f32,
            layer_spacing_m: spacing_3d as f32,
            sectors: SECTORS,
        };
        let layer_alt_m = (0..nz).map(|iz| lowest + f64::from(iz) * spacing_3d).collect();
        Geometry { grid, mode, goal: (g.goal[0], g.goal[1]), layer_alt_m, station_layer: (nz - 1) / 2 }
    }

    /// Number of columns `nx·ny`.
    pub fn columns(&self) -> usize {
        usize::from(self.grid.nx) * usize::from(self.grid.ny)
    }

    /// Number of layers.
    pub fn layers(&self) -> usize {
        usize::from(self.grid.nz)
    }

    /// Number of cells (columns × layers).
    pub fn cells(&self) -> usize {
        self.columns() * self.layers()
    }

    /// Number of MDP states (cells × 9 observations).
    pub fn states(&self) -> usize {
        self.cells() * OBSERVATIONS
    }

    /// State of observation `o` (a sector `0..8`, or [`CALM`](crate::wind::uncertain::CALM)) in `cell`.
    #[inline]
    pub fn state(&self, cell: usize, o: usize) -> usize {
        cell * OBSERVATIONS + o
    }

    /// `(cell, observation)` of state `s`.
    #[inline]
    pub fn state_parts(&self, s: usize) -> (usize, usize) {
        (s / OBSERVATIONS, s % OBSERVATIONS)
    }

    /// Column index of `(ix, iy)`.
    pub fn column(&self, ix: u16, iy: u16) -> usize {
        usize::from(iy) * usize::from(self.grid.nx) + usize::from(ix)
    }

    /// `(ix, iy)` of a column.
    pub fn column_xy(&self, column: usize) -> (u16, u16) {
        let nx = usize::from(self.grid.nx);
        ((column % nx) as u16, (column / nx) as u16)
    }

    /// Cell index of a column and layer.
    pub fn cell(&self, column: usize, iz: usize) -> usize {
        iz * self.columns() + column
    }

    /// `(column, layer)` of a cell.
    pub fn cell_parts(&self, cell: usize) -> (usize, usize) {
        (cell % self.columns(), cell / self.columns())
    }

    /// The neighbour column in movement sector `d`, or `None` off the grid.
    pub fn neighbour(&self, column: usize, d: usize) -> Option<usize> {
        let (ix, iy) = self.column_xy(column);
        let (dx, dy) = NEIGHBOUR[d];
        let x = i32::from(ix) + dx;
        let y = i32::from(iy) + dy;
        let inside = (0..i32::from(self.grid.nx)).contains(&x) && (0..i32::from(self.grid.ny)).contains(&y);
        inside.then(|| self.column(x as u16, y as u16))
    }

    /// Whether a column is the goal.
    pub fn is_goal(&self, column: usize) -> bool {
        self.column_xy(column) == self.goal
    }

    /// Local `(east, north)` metres of a column's centre, from the flight-side geometry.
    pub fn centre_m(&self, column: usize) -> Vector2<f64> {
        let (ix, iy) = self.column_xy(column);
        let (e, n) = self.grid.cell_centre_m(ix, iy);
        Vector2::new(f64::from(e), f64::from(n))
    }

    /// `(latitude, longitude)` in degrees of a column's centre: [`Geometry::centre_m`] taken back through
    /// the flight-side projection (`policy_runtime::Grid::project`), longitude in [−180, 180).
    pub fn centre_lat_lon_deg(&self, column: usize) -> (f64, f64) {
        let centre = self.centre_m(column);
        let (east_per_deg, north_per_deg) = self.grid.metres_per_deg();
        let lat_deg = self.grid.center_lat_deg + centre.y / f64::from(north_per_deg);
        let lon_deg = self.grid.center_lon_deg + centre.x / f64::from(east_per_deg);
        (lat_deg, (lon_deg + 180.0).rem_euclid(360.0) - 180.0)
    }

    /// Distance between the centres of a column and its neighbour in sector `d`, m.
    pub fn hop_m(&self, d: usize) -> f64 {
        let cell = f64::from(self.grid.cell_m);
        if d.is_multiple_of(2) {
            cell
        } else {
            cell * std::f64::consts::SQRT_2
        }
    }
}
