//! Validation of a parsed scenario: every impossible value is rejected with the key that holds it.

use super::{Convergence, Scenario, SoundingHeights, WindFormat};
use std::fmt;

/// A scenario that cannot be used. Displays as one line: `origin: key: what is wrong`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file (or `<default scenario>`), once known.
    pub origin: Option<String>,
    /// The key at fault, dotted (`grid.nz`), or empty when the file as a whole is at fault.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(origin) = &self.origin {
            write!(f, "{origin}: ")?;
        }
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

impl ScenarioError {
    fn new(key: &str, message: impl Into<String>) -> ScenarioError {
        ScenarioError { origin: None, key: key.to_string(), message: message.into() }
    }

    pub(super) fn in_file(mut self, origin: &str) -> ScenarioError {
        self.origin = Some(origin.to_string());
        self
    }

    pub(super) fn io(origin: &str, e: &std::io::Error) -> ScenarioError {
        ScenarioError { origin: Some(origin.to_string()), key: String::new(), message: format!("cannot read: {e}") }
    }

    /// TOML allows no control characters but tab, LF and CR, and the parser's message for one in a
    /// comment is empty: name the character and where it is instead.
    pub(super) fn control_characters(origin: &str, text: &str) -> Result<(), ScenarioError> {
        for (n, line) in text.split('\n').enumerate() {
            if let Some((col, c)) =
                line.chars().enumerate().find(|&(_, c)| c.is_ascii_control() && c != '\t' && c != '\r')
            {
                return Err(ScenarioError {
                    origin: Some(origin.to_string()),
                    key: String::new(),
                    message: format!(
                        "line {}, column {}: control character U+{:04X} is not allowed in TOML",
                        n + 1,
                        col + 1,
                        u32::from(c)
                    ),
                });
            }
        }
        Ok(())
    }

    /// A TOML syntax or schema error, on one line with its line number.
    pub(super) fn parse(origin: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
        let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let message = match e.message().trim() {
            "" => "not valid TOML here".to_string(),
            m if m.contains("number too large") => format!(
                "{}: TOML integers are at most 9223372036854775807; write a larger seed as a string of digits, \
                 e.g. seed = \"18446744073709551615\"",
                m.replace('\n', " ")
            ),
            m => m.replace('\n', " "),
        };
        let message = match line {
            Some(line) => format!("line {line}: {message}"),
            None => message,
        };
        ScenarioError { origin: Some(origin.to_string()), key: String::new(), message }
    }
}

fn check(ok: bool, key: &str, message: &str) -> Result<(), ScenarioError> {
    if ok {
        Ok(())
    } else {
        Err(ScenarioError::new(key, message))
    }
}

fn positive(value: f64, key: &str) -> Result<(), ScenarioError> {
    check(value.is_finite() && value > 0.0, key, &format!("must be a finite number > 0 (got {value})"))
}

fn non_negative(value: f64, key: &str) -> Result<(), ScenarioError> {
    check(value.is_finite() && value >= 0.0, key, &format!("must be a finite number ≥ 0 (got {value})"))
}

fn convergence(c: &Convergence, table: &str) -> Result<(), ScenarioError> {
    check(
        c.gamma.is_finite() && c.gamma > 0.0 && c.gamma <= 1.0,
        &format!("{table}.gamma"),
        &format!("must be in (0, 1] (got {})", c.gamma),
    )?;
    positive(c.epsilon, &format!("{table}.epsilon"))?;
    check(c.max_sweeps >= 1, &format!("{table}.max_sweeps"), "must be at least 1")
}

impl Scenario {
    /// Rejects impossible values, naming the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let g = &self.grid;
        check(
            g.center_lat_deg.is_finite() && g.center_lat_deg.abs() <= 85.0,
            "grid.center_lat_deg",
            "must be within ±85°",
        )?;
        check(
            g.center_lon_deg.is_finite() && g.center_lon_deg.abs() <= 180.0,
            "grid.center_lon_deg",
            "must be within ±180°",
        )?;
        check(g.nx >= 1, "grid.nx", "the grid is empty (need at least 1 cell)")?;
        check(g.ny >= 1, "grid.ny", "the grid is empty (need at least 1 cell)")?;
        positive(g.cell_m, "grid.cell_m")?;
        check(g.station_alt_m.is_finite(), "grid.station_alt_m", "must be finite")?;
        non_negative(g.band_m, "grid.band_m")?;
        check(g.nz >= 1, "grid.nz", "must be at least 1")?;
        check(
            !g.nz.is_multiple_of(2),
            "grid.nz",
            &format!("must be odd so that the station altitude is a layer (got {})", g.nz),
        )?;
        check(g.nz == 1 || g.band_m > 0.0, "grid.band_m", "must be > 0 when grid.nz > 1")?;
        check(
            g.goal[0] < g.nx && g.goal[1] < g.ny,
            "grid.goal",
            &format!("{:?} is outside the {}×{} grid", g.goal, g.nx, g.ny),
        )?;
        check(!self.starts.is_empty(), "start", "at least one [[start]] point is needed")?;
        // A set, not a scan of the earlier names: 60 000 start points must not take seconds.
        let mut names = std::collections::HashSet::with_capacity(self.starts.len());
        for (i, s) in self.starts.iter().enumerate() {
            let key = format!("start[{i}].cell");
            check(!s.name.trim().is_empty(), &format!("start[{i}].name"), "must not be empty")?;
            check(
                s.cell[0] < g.nx && s.cell[1] < g.ny,
                &key,
                &format!("{:?} ({}) is outside the {}×{} grid", s.cell, s.name, g.nx, g.ny),
            )?;
            check(names.insert(s.name.as_str()), &format!("start[{i}].name"), &format!("{} is used twice", s.name))?;
        }
        let w = &self.wind;
        check(!w.soundings.trim().is_empty(), "wind.soundings", "must name a file or a builtin:")?;
        if let Err(message) = w.valid_time() {
            return Err(ScenarioError::new("wind.time", message));
        }
        let gridded = matches!(w.format(), WindFormat::Grib2 | WindFormat::Netcdf);
        #[cfg(not(feature = "netcdf"))]
        check(
            w.format() != WindFormat::Netcdf,
            "wind.format",
            "this build has no NetCDF support: rebuild with --features netcdf",
        )?;
        let name = w.format();
        check(
            !gridded || !w.soundings.starts_with("builtin:"),
            "wind.soundings",
            &format!("a {name} forecast is a file; builtin: names CSV soundings"),
        )?;
        check(
            !gridded || w.stations.is_empty(),
            "wind.stations",
            &format!("applies to station soundings, not to a {name} forecast"),
        )?;
        check(
            !gridded || w.heights == SoundingHeights::Geopotential,
            "wind.heights",
            &format!("a {name} forecast's heights are geopotential; \"geometric\" applies to CSV soundings"),
        )?;
        check(
            w.uncertainty != Some(crate::scenario::Uncertainty::Ensemble) || (gridded && w.member.is_none()),
            "wind.uncertainty",
            "\"ensemble\" estimates κ and ρ from all members of a forecast file (grib2 or netcdf): leave wind.member unset",
        )?;
        let format = w.format();
        check(
            format != WindFormat::Csv || w.time.is_none(),
            "wind.time",
            "applies to a file with several times (wind.format = \"grib2\", \"netcdf\", \"igra2\", \"igra2-derived\", \"wyoming-csv\" or \"wyoming-list\")",
        )?;
        check(
            format != WindFormat::WyomingList || w.time.is_some(),
            "wind.time",
            "a wyoming-list table carries no time: give the sounding's, e.g. time = \"2010-12-09T12:00:00Z\"",
        )?;
        let station_file = matches!(
            format,
            WindFormat::Igra2 | WindFormat::Igra2Derived | WindFormat::WyomingCsv | WindFormat::WyomingList
        );
        check(
            !station_file || !w.soundings.starts_with("builtin:"),
            "wind.soundings",
            &format!("a {format} sounding is a file; builtin: names CSV soundings"),
        )?;
        check(
            format != WindFormat::WyomingCsv || w.stations.len() == 1,
            "wind.stations",
            "a wyoming-csv reply names no station: give its one id, e.g. stations = [\"KBOI\"]",
        )?;
        check(
            format != WindFormat::WyomingList || w.stations.len() == 1,
            "wind.stations",
            "a wyoming-list table names no station: give its one id, e.g. stations = [\"KBOI\"]",
        )?;
        check(
            !matches!(format, WindFormat::Igra2 | WindFormat::Igra2Derived) || w.stations.is_empty(),
            "wind.stations",
            "an IGRA2 file holds one station, named in its headers",
        )?;
        let position_ok = w.station_position_deg.is_some_and(|[lat, lon]| lat.abs() <= 90.0 && lon.abs() <= 180.0);
        let positionless = matches!(format, WindFormat::Igra2Derived | WindFormat::WyomingList);
        check(
            positionless == w.station_position_deg.is_some() && (!positionless || position_ok),
            "wind.station_position_deg",
            "is [lat_deg, lon_deg] within ±90°, ±180°, given exactly for an igra2-derived file or a wyoming-list table",
        )?;
        check(
            gridded || w.member.is_none(),
            "wind.member",
            "applies to a forecast file (wind.format = \"grib2\" or \"netcdf\")",
        )?;
        check(w.kappa.is_finite() && w.kappa > 0.0, "wind.kappa", &format!("must be > 0 (got {})", w.kappa))?;
        non_negative(w.rho, "wind.rho")?;
        let p = &self.platform;
        non_negative(p.umax_mps, "platform.umax_mps")?;
        check(
            (1..=2).contains(&p.thrust_units_max),
            "platform.thrust_units_max",
            "must be 1 or 2 (at most two units may run at once)",
        )?;
        non_negative(p.rate_normal_mps, "platform.rate_normal_mps")?;
        non_negative(p.rate_rapid_mps, "platform.rate_rapid_mps")?;
        check(
            p.rate_rapid_mps >= p.rate_normal_mps,
            "platform.rate_rapid_mps",
            "must be at least platform.rate_normal_mps",
        )?;
        positive(p.min_ground_speed_mps, "platform.min_ground_speed_mps")?;
        non_negative(p.calm_wind_mps, "platform.calm_wind_mps")?;
        let s = &self.solver;
        check(s.samples >= 1, "solver.samples", "must be at least 1")?;
        check((1..=100_000).contains(&s.quadrature_points), "solver.quadrature_points", "must be in 1..=100000")?;
        check(
            usize::from(g.nz) <= crate::limits::MAX_LAYERS,
            "grid.nz",
            &format!("at most {} layers", crate::limits::MAX_LAYERS),
        )?;
        non_negative(s.vertical_reward_scale, "solver.vertical_reward_scale")?;
        check(
            s.evaluation_sweeps <= MAX_EVALUATION_SWEEPS,
            "solver.evaluation_sweeps",
            &format!(
                "must be at most {MAX_EVALUATION_SWEEPS} (policy-evaluation sweeps after each Bellman sweep; got {})",
                s.evaluation_sweeps
            ),
        )?;
        convergence(&s.paper, "solver.paper")?;
        convergence(&s.time, "solver.time")?;
        let e = &self.evaluation;
        check(e.trials >= 1, "evaluation.trials", "must be at least 1")?;
        positive(e.reach_deadline_h, "evaluation.reach_deadline_h")?;
        check(
            e.reach_probability.is_finite() && e.reach_probability > 0.0 && e.reach_probability <= 1.0,
            "evaluation.reach_probability",
            &format!("must be in (0, 1] (got {})", e.reach_probability),
        )?;
        positive(e.mission_limit_h, "evaluation.mission_limit_h")?;
        positive(e.decision_period_s, "evaluation.decision_period_s")?;
        self.check_ranges()?;
        self.check_time()
    }

    /// The `[time]` section (docs/architecture.md §12): ranges, a whole number of bins, parseable times,
    /// and a wind that can hold several times.
    fn check_time(&self) -> Result<(), ScenarioError> {
        let Some(t) = &self.time else { return Ok(()) };
        for (range, value) in TIME_RANGES.iter().zip([t.bin_h, t.horizon_h, t.hold_fraction]) {
            range.check(value)?;
        }
        let bins = t.horizon_h / t.bin_h;
        check(
            (bins - bins.round()).abs() <= 1e-9 * bins.max(1.0) && bins.round() >= 1.0,
            "time.horizon_h",
            &format!("must be a whole number (≥ 1) of time.bin_h = {} h bins (got {} h)", t.bin_h, t.horizon_h),
        )?;
        check(
            bins.round() <= MAX_TIME_BINS as f64,
            "time.horizon_h",
            &format!("at most {MAX_TIME_BINS} bins of time.bin_h (got {})", bins.round()),
        )?;
        if let Err(message) = t.epoch_time() {
            return Err(ScenarioError::new("time.epoch", message));
        }
        let times = t.valid_time_list().map_err(|m| ScenarioError::new("time.valid_times", m))?;
        check(
            times.windows(2).all(|p| p[0] < p[1]),
            "time.valid_times",
            "must be in increasing order, each time once",
        )?;
        check(
            self.wind.time.is_none(),
            "wind.time",
            "picks one time; with a [time] section list the times in time.valid_times instead",
        )?;
        check(
            self.wind.format() != WindFormat::Csv || times.is_empty(),
            "time.valid_times",
            "a CSV soundings file holds one undated time: leave time.valid_times empty",
        )?;
        check(
            self.wind.format() != WindFormat::Csv || t.epoch.is_some(),
            "time.epoch",
            "is needed with CSV soundings (the file holds no time to start from; on the command line: --epoch)",
        )?;
        check(
            self.wind.uncertainty != Some(crate::scenario::Uncertainty::Ensemble),
            "wind.uncertainty",
            "\"ensemble\" is not available with a [time] section (the time-aware wind interpolates mean winds)",
        )
    }

    /// Changes one setting and checks the result with [`Scenario::validate`], the file's own rules (there
    /// is no second rule for a value that comes from a flag). On error the scenario is left unchanged.
    pub fn set(&mut self, setting: Setting) -> Result<(), ScenarioError> {
        let mut next = self.clone();
        setting.apply(&mut next);
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// The physical and computational range of every number (see [`RANGES`]): values the types can
    /// hold but the planner cannot use — an `f32` grid overflowing to infinity, a grid past a pole, a
    /// deadline whose time bins cannot be counted — are refused here, before any work.
    fn check_ranges(&self) -> Result<(), ScenarioError> {
        let (g, w, p, s, e) = (&self.grid, &self.wind, &self.platform, &self.solver, &self.evaluation);
        let values = [
            g.cell_m,
            g.station_alt_m,
            g.band_m,
            w.kappa,
            w.rho,
            p.umax_mps,
            p.rate_normal_mps,
            p.rate_rapid_mps,
            p.min_ground_speed_mps,
            p.calm_wind_mps,
            f64::from(s.samples),
            s.vertical_reward_scale,
            f64::from(e.trials),
            e.reach_deadline_h,
            e.mission_limit_h,
            e.decision_period_s,
        ];
        for (range, value) in RANGES.iter().zip(values) {
            range.check(value)?;
        }
        let low_m = g.station_alt_m - g.band_m;
        let high_m = g.station_alt_m + g.band_m;
        check(
            low_m >= ALTITUDE_MIN_M && high_m <= ALTITUDE_MAX_M,
            "grid.band_m",
            &format!(
                "the band {low_m} … {high_m} m must lie within {ALTITUDE_MIN_M} … {ALTITUDE_MAX_M} m above sea level"
            ),
        )?;
        // The grid's north and south edges on the sphere (the local frame is equirectangular, §2).
        let half_ns_deg = (f64::from(g.ny) * g.cell_m / 2.0 / EARTH_RADIUS_M).to_degrees();
        let edge_deg = g.center_lat_deg.abs() + half_ns_deg;
        check(
            edge_deg <= MAX_EDGE_LAT_DEG,
            "grid.ny",
            &format!(
                "the grid reaches {edge_deg:.1}° of latitude (centre {}°, {} cells of {} m): its edges must stay \
                 within ±{MAX_EDGE_LAT_DEG}° (no pole in or near the grid)",
                g.center_lat_deg, g.ny, g.cell_m
            ),
        )?;
        let half_ew_deg =
            (f64::from(g.nx) * g.cell_m / 2.0 / (EARTH_RADIUS_M * edge_deg.to_radians().cos())).to_degrees();
        check(
            half_ew_deg < 180.0,
            "grid.nx",
            &format!("the grid spans {:.0}° of longitude at its poleward edge: at most 360°", 2.0 * half_ew_deg),
        )
    }

    /// [`Scenario::set`] for a value given on the command line as `flag`: an error in the setting's key
    /// is reported under the flag (`--deadline: must be a finite number > 0 (got -1)`), the name the
    /// user typed.
    pub fn set_by_flag(&mut self, flag: &str, setting: Setting) -> Result<(), ScenarioError> {
        self.set(setting).map_err(|mut e| {
            if e.key == setting.key() {
                e.key = flag.to_string();
            }
            e
        })
    }

    /// Sets `platform.umax_mps` (checked as in the file), e.g. for each thrust level of a study.
    pub fn set_umax(&mut self, umax_mps: f64) -> Result<(), ScenarioError> {
        self.set(Setting::UmaxMps(umax_mps))
    }
}

/// A scenario setting that a command-line flag may override, with its new value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setting {
    /// `platform.umax_mps`.
    UmaxMps(f64),
    /// `evaluation.reach_deadline_h`.
    ReachDeadlineH(f64),
    /// `evaluation.reach_probability`.
    ReachProbability(f64),
    /// `evaluation.mission_limit_h`.
    MissionLimitH(f64),
    /// `evaluation.trials`.
    Trials(u32),
    /// `platform.calm_wind_mps`.
    CalmWindMps(f64),
    /// `time.bin_h` (adds a default `[time]` section when there is none).
    TimeBinH(f64),
    /// `time.horizon_h` (adds a default `[time]` section when there is none).
    TimeHorizonH(f64),
    /// `time.epoch` (as `TimeBinH`), UTC.
    TimeEpoch(chrono::DateTime<chrono::Utc>),
    /// `time.hold_fraction` (as `TimeBinH`).
    HoldFraction(f64),
    /// `time.beyond_horizon` (as `TimeBinH`).
    BeyondHorizon(super::BeyondHorizon),
    /// `solver.evaluation_sweeps`.
    EvaluationSweeps(u32),
}

impl Setting {
    /// The dotted key of the setting, as in the file and in [`ScenarioError::key`].
    pub fn key(self) -> &'static str {
        match self {
            Setting::UmaxMps(_) => "platform.umax_mps",
            Setting::ReachDeadlineH(_) => "evaluation.reach_deadline_h",
            Setting::ReachProbability(_) => "evaluation.reach_probability",
            Setting::MissionLimitH(_) => "evaluation.mission_limit_h",
            Setting::Trials(_) => "evaluation.trials",
            Setting::CalmWindMps(_) => "platform.calm_wind_mps",
            Setting::TimeBinH(_) => "time.bin_h",
            Setting::TimeHorizonH(_) => "time.horizon_h",
            Setting::TimeEpoch(_) => "time.epoch",
            Setting::HoldFraction(_) => "time.hold_fraction",
            Setting::BeyondHorizon(_) => "time.beyond_horizon",
            Setting::EvaluationSweeps(_) => "solver.evaluation_sweeps",
        }
    }

    fn apply(self, s: &mut Scenario) {
        match self {
            Setting::UmaxMps(v) => s.platform.umax_mps = v,
            Setting::ReachDeadlineH(v) => s.evaluation.reach_deadline_h = v,
            Setting::ReachProbability(v) => s.evaluation.reach_probability = v,
            Setting::MissionLimitH(v) => s.evaluation.mission_limit_h = v,
            Setting::CalmWindMps(v) => s.platform.calm_wind_mps = v,
            Setting::Trials(v) => s.evaluation.trials = v,
            Setting::TimeBinH(v) => s.time.get_or_insert_with(Default::default).bin_h = v,
            Setting::TimeHorizonH(v) => s.time.get_or_insert_with(Default::default).horizon_h = v,
            Setting::TimeEpoch(t) => {
                s.time.get_or_insert_with(Default::default).epoch =
                    Some(t.to_rfc3339_opts(chrono::SecondsFormat::AutoSi, true))
            }
            Setting::HoldFraction(v) => s.time.get_or_insert_with(Default::default).hold_fraction = v,
            Setting::BeyondHorizon(v) => s.time.get_or_insert_with(Default::default).beyond_horizon = v,
            Setting::EvaluationSweeps(v) => s.solver.evaluation_sweeps = v,
        }
    }
}

/// Most policy-evaluation sweeps after each Bellman sweep (`solver.evaluation_sweeps`): a policy's
/// values settle to ε in a few dozen (γ = 0.95: 0.95¹⁰⁰⁰ ≈ 5·10⁻²³), and a count near `u32::MAX` would
/// run for days between two Bellman sweeps.
pub const MAX_EVALUATION_SWEEPS: u32 = 1_000;

/// Most time bins of a `[time]` section: each bin holds a value and an action per state.
pub const MAX_TIME_BINS: usize = 10_000;

/// The ranges of the `[time]` keys, in the order [`Scenario::check_time`] lists them.
const TIME_RANGES: [Range; 3] = [
    Range { key: "time.bin_h", min: 0.01, max: 1_000.0, why: "hours, from 36 s to about six weeks" },
    Range { key: "time.horizon_h", min: 0.01, max: 10_000.0, why: "hours, at most about 14 months" },
    Range { key: "time.hold_fraction", min: 0.0, max: 0.5, why: "a fraction of the best value's magnitude" },
];

/// Mean Earth radius of the local frame, m (policy-runtime's, docs/architecture.md §2).
const EARTH_RADIUS_M: f64 = policy_runtime::EARTH_RADIUS_M;
/// Lowest and highest altitude of any layer, m above sea level: the Dead Sea shore to the edge of space.
const ALTITUDE_MIN_M: f64 = -1_000.0;
const ALTITUDE_MAX_M: f64 = 100_000.0;
/// How close to a pole a grid edge may come, degrees of latitude: the equirectangular local frame
/// stretches east–west distances by 1/cos(lat), 11.5× at 85°.
const MAX_EDGE_LAT_DEG: f64 = 85.0;

/// A number as a person reads it: `1e308`, not its 309 digits.
fn short(value: f64) -> String {
    if value.is_finite() && value != 0.0 && !(1e-4..1e7).contains(&value.abs()) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}

/// The accepted range of one number and why it ends there.
struct Range {
    key: &'static str,
    min: f64,
    max: f64,
    why: &'static str,
}

impl Range {
    fn check(&self, value: f64) -> Result<(), ScenarioError> {
        check(
            value.is_finite() && value >= self.min && value <= self.max,
            self.key,
            &format!("must be within {} … {} ({}; got {})", self.min, self.max, self.why, short(value)),
        )
    }
}

/// The ranges, in the order [`Scenario::check_ranges`] lists the values. Beyond the signs and
/// positivity of `validate`, each bound keeps a value inside what its type and the planner can hold:
/// cell sizes and altitudes are `f32` in the flight table, sample and trial counts size arrays, hours
/// become 0.02 h time bins.
const RANGES: [Range; 16] = [
    Range { key: "grid.cell_m", min: 1.0, max: 1_000_000.0, why: "1 m to 1000 km: the flight table stores f32 metres" },
    Range { key: "grid.station_alt_m", min: ALTITUDE_MIN_M, max: ALTITUDE_MAX_M, why: "metres above sea level" },
    Range { key: "grid.band_m", min: 0.0, max: 50_000.0, why: "half-width of the altitude band" },
    Range {
        key: "wind.kappa",
        min: 0.0,
        max: 1.0e7,
        why: "rad⁻²; beyond it every quadrature node of the sector masses (0.7° apart) underflows to 0",
    },
    Range { key: "wind.rho", min: 0.0, max: 10.0, why: "the speed spread as a fraction of the mean" },
    Range { key: "platform.umax_mps", min: 0.0, max: 100.0, why: "m/s of airspeed" },
    Range { key: "platform.rate_normal_mps", min: 0.0, max: 100.0, why: "m/s" },
    Range { key: "platform.rate_rapid_mps", min: 0.0, max: 100.0, why: "m/s" },
    Range { key: "platform.min_ground_speed_mps", min: 0.0, max: 100.0, why: "m/s" },
    Range { key: "platform.calm_wind_mps", min: 0.0, max: 100.0, why: "m/s of measured wind" },
    Range {
        key: "solver.samples",
        min: 1.0,
        max: 1_000_000.0,
        why: "draws per state: each thread holds 24 bytes a draw, and the paper uses 1000",
    },
    Range { key: "solver.vertical_reward_scale", min: 0.0, max: 1_000.0, why: "a factor on Eq. 20–22" },
    Range { key: "evaluation.trials", min: 1.0, max: 1_000_000.0, why: "flights per start point and method" },
    Range { key: "evaluation.reach_deadline_h", min: 0.0, max: 1_000.0, why: "hours; 0.02 h time bins" },
    Range { key: "evaluation.mission_limit_h", min: 0.0, max: 1_000.0, why: "hours; 0.02 h time bins" },
    Range { key: "evaluation.decision_period_s", min: 0.0, max: 86_400.0, why: "seconds, at most a day" },
];
