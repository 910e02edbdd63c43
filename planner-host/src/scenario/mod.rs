//! The scenario file: grid, goal, start points, wind source and uncertainty, platform limits, solver and
//! evaluation settings (TOML, read with serde).
//!
//! The embedded default ([`DEFAULT_TOML`], docs/architecture.md §5) is the single source of the defaults: there is no
//! second copy in Rust. Every table rejects unknown keys, and [`Scenario::validate`] rejects impossible
//! values with one line that names the key (`grid.nz: ...`).

mod exact;
mod validate;

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use validate::{ScenarioError, Setting};

/// The embedded default scenario, as printed by `planner-host scenario`.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Grid geometry and goal.
    pub grid: GridSpec,
    /// Named start points (at the station altitude).
    #[serde(rename = "start", default)]
    pub starts: Vec<StartPoint>,
    /// Wind source and its uncertainty.
    pub wind: WindSpec,
    /// Platform limits.
    pub platform: Platform,
    /// Solver settings.
    pub solver: SolverSpec,
    /// Evaluation settings (`reach`, `paths`, `evaluate`).
    pub evaluation: Evaluation,
    /// Time-aware planning (`[time]`, docs/architecture.md §12): absent, the plan is the stationary one.
    /// Not written when absent, so the canonical text of a scenario without it is unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<TimeSpec>,
    /// Folder that relative paths in the file are resolved against (not part of the file).
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// `[grid]`: `nx × ny` square cells centred on the grid centre; `nz` layers over `station_alt_m ± band_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Grid centre latitude, degrees north.
    pub center_lat_deg: f64,
    /// Grid centre longitude, degrees east.
    pub center_lon_deg: f64,
    /// Cells west→east.
    pub nx: u16,
    /// Cells south→north.
    pub ny: u16,
    /// Cell side, metres.
    pub cell_m: f64,
    /// Station-keeping altitude, metres above sea level.
    pub station_alt_m: f64,
    /// Half-width of the altitude band, metres.
    pub band_m: f64,
    /// Layers across the band in 3D mode (odd).
    pub nz: u16,
    /// Goal cell `(ix, iy)`.
    #[serde(deserialize_with = "exact::cell")]
    pub goal: [u16; 2],
}

/// `[[start]]`: a named launch point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPoint {
    /// Name shown in reports (e.g. `SP1`).
    pub name: String,
    /// Cell `(ix, iy)`; the start layer is the station altitude.
    #[serde(deserialize_with = "exact::cell")]
    pub cell: [u16; 2],
}

/// `[wind]`: where the soundings come from and how uncertain the forecast is (paper §3.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// `builtin:<name>` or a file path relative to the scenario file.
    pub soundings: String,
    /// What the file is; CSV soundings when absent (and then not written, so the canonical text and the
    /// fingerprint of a scenario without it are what they were before the key existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<WindFormat>,
    /// The valid time to use from a forecast file, RFC 3339 UTC (`2011-10-11T00:00:00Z`); needed when
    /// the file holds several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// The ensemble member (perturbation number) to use from a forecast file; needed when it holds several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub member: Option<u32>,
    /// Stations to use; empty means all stations in the file. For `wyoming-csv`, the one station's id.
    #[serde(default)]
    pub stations: Vec<String>,
    /// `[lat_deg, lon_deg]` of the station of an `igra2-derived` file (whose headers carry no position).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::position")]
    pub station_position_deg: Option<[f64; 2]>,
    /// Where κ and ρ come from: the fixed `kappa` and `rho` (when absent, and then not written, so the
    /// canonical text of a scenario without it is unchanged), or estimated per cell from an ensemble.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
    /// von Mises concentration κ of the wind direction (Eq. 6), rad⁻².
    pub kappa: f64,
    /// Speed standard deviation as a fraction of the mean speed, ρ (Eq. 7).
    pub rho: f64,
    /// What the soundings' `height_m` column is (radiosondes report geopotential height). Files written
    /// before this key existed all used radiosonde soundings, so it defaults to geopotential.
    #[serde(default)]
    pub heights: SoundingHeights,
}

crate::names::named_enum! {
    /// The kind of file `wind.soundings` names (one line per format).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum WindFormat {
        /// Station soundings, `station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg`
        /// (`wind/sounding.rs`; Eq. 4–5).
        #[default]
        Csv = "csv",
        /// A gridded GRIB2 forecast with u, v and gh on isobaric levels (`wind/grib2.rs`, `wind/gridded.rs`).
        Grib2 = "grib2",
        /// A gridded NetCDF forecast (classic or NetCDF-4; ERA5's `u`, `v`, `z` on `pressure_level`, or
        /// `U`, `V` on `lev`) (`wind/netcdf.rs`, `wind/gridded.rs`); needs the `netcdf` cargo feature.
        Netcdf = "netcdf",
        /// An IGRA2 sounding file, raw "data" format (`wind/igra2.rs`); one station, `wind.time` picks
        /// the sounding.
        Igra2 = "igra2",
        /// An IGRA2 "derived parameters" file (`wind/igra2.rs`); its headers carry no position, so
        /// `wind.station_position_deg` gives it.
        Igra2Derived = "igra2-derived",
        /// A University of Wyoming `TEXT:CSV` reply (`wind/wyoming.rs`); it names no station, so
        /// `wind.stations` gives its one id.
        WyomingCsv = "wyoming-csv",
        /// A University of Wyoming `TEXT:LIST` table (`wind/wyoming/list.rs`); it names no station, time
        /// or position, so `wind.stations`, `wind.time` and `wind.station_position_deg` give them.
        WyomingList = "wyoming-list",
    }
}

crate::names::named_enum! {
    /// `wind.uncertainty`: where the κ and ρ of each cell come from.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum Uncertainty {
        /// `wind.kappa` and `wind.rho` everywhere (the paper's).
        #[default]
        Fixed = "fixed",
        /// Per cell from the spread of a forecast file's ensemble members at the valid time
        /// (`wind/ensemble.rs`); `wind.kappa` and `wind.rho` are then unused.
        Ensemble = "ensemble",
    }
}

impl WindSpec {
    /// The format of `wind.soundings` (CSV when `wind.format` is absent).
    pub fn format(&self) -> WindFormat {
        self.format.unwrap_or_default()
    }

    /// `wind.time` parsed: RFC 3339 in UTC (`Z` or `+00:00`); `None` when absent.
    pub fn valid_time(&self) -> Result<Option<chrono::DateTime<chrono::Utc>>, String> {
        self.time.as_deref().map(parse_utc).transpose()
    }
}

/// What the `height_m` column of a soundings file measures. The grid's altitudes are geometric metres
/// above sea level (docs/architecture.md §2), the flight computer's too; radiosonde archives give geopotential
/// metres, 35–98 m less between 15 and 25 km.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SoundingHeights {
    /// Geopotential metres `H` (radiosondes): converted to geometric height `z = R·H/(R − H)`,
    /// `R` = [`crate::wind::sounding::EARTH_RADIUS_M`], before the height interpolation (Eq. 4).
    #[default]
    Geopotential,
    /// Geometric metres above sea level (e.g. an empirical model such as HWM93): used as they are.
    Geometric,
}

/// `[platform]`: what the aerostat can do.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Platform {
    /// Horizontal airspeed from thrust, m/s (paper: "wind resistance capability").
    pub umax_mps: f64,
    /// Thrust units on at once (1 or 2): diagonals need 2.
    pub thrust_units_max: u8,
    /// Normal climb/descent rate, m/s.
    pub rate_normal_mps: f64,
    /// Rapid climb/descent rate, m/s.
    pub rate_rapid_mps: f64,
    /// Floor on the ground speed used in the hop time δt̂ (Eq. 17), m/s.
    pub min_ground_speed_mps: f64,
    /// The calm-wind threshold of the on-board wind estimate, m/s: a measured wind slower than this
    /// is the observation "calm" (no usable direction; docs/architecture.md §3). It changes the plan
    /// (the MDP's observations and their draws), so it is part of the fingerprint, and the compiled
    /// table stores it for the flight code. Optional in a file (default 0.5).
    #[serde(default = "default_calm_wind_mps")]
    pub calm_wind_mps: f64,
}

fn default_calm_wind_mps() -> f64 {
    0.5
}

crate::names::named_enum! {
    /// What the MDP rewards.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Objective {
        /// The paper's reward, Eq. 16–22.
        Paper = "paper",
        /// Expected hop time in hours as a cost (a stochastic shortest path; values read as hours).
        Time = "time",
    }
}

/// How the expected hop time δt̂ of a (state, horizontal action) is computed from its draws (Eq. 17).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HopTime {
    /// The mean over the draws of each draw's own hop, `(1/N)·Σ_n dist_{d_n} / max(|v_n|, floor)`: what a
    /// flight's hop takes on average (by Jensen's inequality longer than the paper's rule).
    #[default]
    MeanOfDraws,
    /// The paper's rule, `Σ_d P(d)·dist_d / max(|v̄|, floor)` with `v̄` the mean ground velocity.
    Paper,
}

/// How the transition probabilities `P(d | s, h)` are estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransitionMethod {
    /// The paper's Monte Carlo (Eq. 14–15): `samples` seeded draws per state.
    #[default]
    MonteCarlo,
    /// Deterministic quadrature of the same wind law on `quadrature_points` lattice nodes per state
    /// (faster for large grids; no sampling noise).
    Quadrature,
}

fn default_quadrature_points() -> u32 {
    89
}

/// Stopping rule of value iteration for one objective.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Convergence {
    /// Discount factor γ, in (0, 1].
    pub gamma: f64,
    /// Stop when max |V_{n+1} − V_n| < ε.
    pub epsilon: f64,
    /// Sweep cap.
    pub max_sweeps: u32,
}

/// `[solver]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Objective used unless `--objective` overrides it.
    pub objective: Objective,
    /// How transition probabilities are estimated (default: the paper's Monte Carlo).
    #[serde(default)]
    pub transitions: TransitionMethod,
    /// Monte Carlo wind samples per (state, horizontal action).
    pub samples: u32,
    /// How the expected hop time is computed (default: the mean of the draws' own hop times).
    #[serde(default)]
    pub hop_time: HopTime,
    /// Quadrature: lattice nodes per state (see `mdp::quadrature`).
    #[serde(default = "default_quadrature_points")]
    pub quadrature_points: u32,
    /// Seed of all randomness: any u64 (TOML integers stop at 2⁶³ − 1, so larger seeds are written as
    /// a string of digits).
    #[serde(with = "exact::seed")]
    pub seed: u64,
    /// Policy-evaluation sweeps after each Bellman sweep (modified policy iteration); 0 is plain value
    /// iteration, the paper's method.
    #[serde(default)]
    pub evaluation_sweeps: u32,
    /// Scale of the paper's vertical ranking rewards (Eq. 20–22); 1 is the paper's.
    pub vertical_reward_scale: f64,
    /// Stopping rule for objective `paper`.
    pub paper: Convergence,
    /// Stopping rule for objective `time`.
    pub time: Convergence,
}

impl SolverSpec {
    /// The stopping rule of `objective`.
    pub fn convergence(&self, objective: Objective) -> &Convergence {
        match objective {
            Objective::Paper => &self.paper,
            Objective::Time => &self.time,
        }
    }
}

/// `[evaluation]` (used by the analysis commands).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// Simulated flights per start point and method.
    pub trials: u32,
    /// Reachability: the goal within this many hours ...
    pub reach_deadline_h: f64,
    /// ... with at least this probability.
    pub reach_probability: f64,
    /// A flight not at the goal after this many hours has failed.
    pub mission_limit_h: f64,
    /// Continuous simulator: seconds between decisions.
    pub decision_period_s: f64,
}

/// `[time]`: the time-aware MDP (docs/architecture.md §12). The wind holds several valid times; the
/// plan has `horizon_h / bin_h` bins of `bin_h` hours from `epoch`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Length of one time bin, hours.
    #[serde(default = "TimeSpec::default_bin_h")]
    pub bin_h: f64,
    /// Planning horizon from the epoch, hours (a whole number of bins).
    #[serde(default = "TimeSpec::default_horizon_h")]
    pub horizon_h: f64,
    /// UTC start of bin 0, RFC 3339; absent: the first valid time used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epoch: Option<String>,
    /// The valid times of the wind file to use, RFC 3339 UTC; empty (the default): every valid time the
    /// file holds (a CSV file holds one, undated).
    #[serde(default)]
    pub valid_times: Vec<String>,
    /// Holding actions across bins (`solve::hold`, docs/architecture.md §12): a state keeps its action
    /// of the bin before while that action's value is within this fraction of the bin's best value's
    /// magnitude (dimensionless; 0.02 = 2 %, the default). 0 only resolves exact ties.
    #[serde(default = "TimeSpec::default_hold_fraction")]
    pub hold_fraction: f64,
    /// What a state is worth when a hop ends after the horizon.
    #[serde(default)]
    pub beyond_horizon: BeyondHorizon,
}

crate::names::named_enum! {
    /// `[time] beyond_horizon`: the value of a state after the horizon (docs/architecture.md §12).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub enum BeyondHorizon {
        /// The mission ends at the horizon: every state is worth the failure reward, the goal's too (an
        /// arrival after the horizon fails).
        #[default]
        Fail = "fail",
        /// The flight goes on after the table: every state is worth its stationary value under the
        /// last bin's wind (the last forecast held).
        Continue = "continue",
    }
}

impl TimeSpec {
    fn default_hold_fraction() -> f64 {
        0.02
    }
    fn default_bin_h() -> f64 {
        1.0
    }
    fn default_horizon_h() -> f64 {
        24.0
    }

    /// Number of bins, `horizon_h / bin_h` (validated to be a whole number ≥ 1).
    pub fn bins(&self) -> usize {
        (self.horizon_h / self.bin_h).round() as usize
    }

    /// `epoch` parsed (RFC 3339 in UTC); `None` when absent.
    pub fn epoch_time(&self) -> Result<Option<chrono::DateTime<chrono::Utc>>, String> {
        self.epoch.as_deref().map(parse_utc).transpose()
    }

    /// `valid_times` parsed, in the order given.
    pub fn valid_time_list(&self) -> Result<Vec<chrono::DateTime<chrono::Utc>>, String> {
        self.valid_times.iter().map(|t| parse_utc(t)).collect()
    }
}

impl Default for TimeSpec {
    fn default() -> TimeSpec {
        TimeSpec {
            bin_h: TimeSpec::default_bin_h(),
            horizon_h: TimeSpec::default_horizon_h(),
            epoch: None,
            valid_times: Vec::new(),
            hold_fraction: TimeSpec::default_hold_fraction(),
            beyond_horizon: BeyondHorizon::default(),
        }
    }
}

/// An RFC 3339 time that must be in UTC (`Z` or `+00:00`).
/// An RFC 3339 time in UTC (ending in `Z` or `+00:00`); the one parser of the scenario's times and of
/// the command line's.
pub fn parse_utc(text: &str) -> Result<chrono::DateTime<chrono::Utc>, String> {
    let parsed =
        chrono::DateTime::parse_from_rfc3339(text).map_err(|e| format!("not an RFC 3339 time ({e}): {text:?}"))?;
    if parsed.offset().local_minus_utc() != 0 {
        return Err(format!("must be in UTC, ending in Z: {text:?}"));
    }
    Ok(parsed.with_timezone(&chrono::Utc))
}

crate::names::named_enum! {
    /// 2D (one layer at the station altitude, no vertical actions) or 3D.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Mode {
        /// One layer at the station altitude.
        TwoD = "2d",
        /// `nz` layers across the band.
        ThreeD = "3d",
    }
}

impl Scenario {
    /// The embedded default scenario.
    pub fn default_scenario() -> Scenario {
        // The embedded text is checked by a unit test; failing here is a build defect, not bad input.
        Scenario::from_toml(DEFAULT_TOML, "<default scenario>").expect("embedded default scenario is valid")
    }

    /// Parses and validates a scenario. `origin` names the source in error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        ScenarioError::control_characters(origin, text)?;
        let scenario: Scenario = toml::from_str(text).map_err(|e| ScenarioError::parse(origin, text, &e))?;
        scenario.validate().map_err(|e| e.in_file(origin))?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file; relative paths in it resolve against its folder.
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::io(&origin, &e))?;
        let mut scenario = Scenario::from_toml(&text, &origin)?;
        scenario.base_dir = path.parent().map(Path::to_path_buf);
        Ok(scenario)
    }

    /// The scenario as TOML (the effective settings, without comments). The fingerprint does not use it:
    /// it hashes the project's canonical text (`compile::canonical`), which no `toml` release can change.
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    /// Index of the station-altitude layer in `mode`.
    pub fn station_layer(&self, mode: Mode) -> u16 {
        match mode {
            Mode::TwoD => 0,
            Mode::ThreeD => self.grid.nz / 2,
        }
    }
}

#[cfg(test)]
mod tests;
