//! Small scenarios for unit tests: a tiny grid over a synthetic uniform wind.

use crate::grid::Geometry;
use crate::scenario::{Mode, Objective, Scenario, DEFAULT_TOML};
use crate::wind::{Soundings, WindModel};

/// The default scenario (real soundings) cut down to `n × n` cells and `nz` layers, with goal `goal` and
/// one start point at `start`.
pub fn small(n: u16, nz: u16, goal: [u16; 2], start: [u16; 2]) -> Scenario {
    let mut s = Scenario::from_toml(DEFAULT_TOML, "default").unwrap();
    s.grid.nx = n;
    s.grid.ny = n;
    s.grid.nz = nz;
    s.grid.goal = goal;
    s.starts.truncate(1);
    s.starts[0].cell = start;
    s.validate().unwrap();
    s
}

/// A `n × n` scenario (goal `goal`, 2D-style single layer unless `nz > 1`) with κ, ρ given; the soundings
/// are replaced by `uniform_wind` (speed m/s, direction FROM) at every height.
pub fn tiny(n: u16, nz: u16, goal: [u16; 2], kappa: f64, rho: f64, umax: f64) -> Scenario {
    let mut s = small(n, nz, goal, [0, goal[1]]);
    s.wind.kappa = kappa;
    s.wind.rho = rho;
    s.platform.umax_mps = umax;
    s.validate().unwrap();
    s
}

/// Soundings of one station at the grid centre with the same wind from 15 to 25 km.
pub fn uniform_soundings(scenario: &Scenario, speed_mps: f64, from_deg: f64) -> Soundings {
    let (lat, lon) = (scenario.grid.center_lat_deg, scenario.grid.center_lon_deg);
    let text = format!(
        "station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg\nU,{lat},{lon},15000,{speed_mps},{from_deg}\nU,{lat},{lon},25000,{speed_mps},{from_deg}\n"
    );
    Soundings::parse("uniform.csv", text, &[]).unwrap()
}

/// Geometry, wind model and MDP of a tiny scenario in `mode`.
pub fn build(
    scenario: &Scenario,
    mode: Mode,
    objective: Objective,
    speed_mps: f64,
    from_deg: f64,
) -> (Geometry, WindModel, crate::mdp::Mdp) {
    let geometry = Geometry::new(scenario, mode);
    let wind = WindModel::from_soundings(
        uniform_soundings(scenario, speed_mps, from_deg),
        &geometry,
        scenario.wind.kappa,
        scenario.wind.rho,
    )
    .unwrap();
    let mdp = crate::mdp::Mdp::build(scenario, &geometry, &wind, objective, None);
    (geometry, wind, mdp)
}
