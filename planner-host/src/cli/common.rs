//! Flags shared by the subcommands that plan.

use planner_host::scenario::{BeyondHorizon, Mode, Objective, Scenario, Setting};
use std::path::PathBuf;

/// `--scenario FILE`.
#[derive(clap::Args, Debug, Clone)]
pub struct ScenarioArg {
    /// Scenario TOML (default: the embedded one, see `planner-host scenario`).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
}

impl ScenarioArg {
    /// Loads and validates the scenario.
    pub fn load(&self) -> Result<Scenario, super::CliError> {
        Ok(match &self.scenario {
            Some(path) => Scenario::from_file(path)?,
            None => Scenario::default_scenario(),
        })
    }
}

/// `--scenario`, `--mode`, `--objective`, `--umax`, `--evaluation-sweeps`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlanArgs {
    #[command(flatten)]
    pub scenario: ScenarioArg,
    /// 3d: layers across the band; 2d: one layer at the station altitude, no vertical actions.
    #[arg(long, value_enum, default_value = "3d")]
    pub mode: Mode,
    /// Reward: paper (Eq. 16–22) or time (expected hours). Default: the scenario's solver.objective.
    #[arg(long, value_enum)]
    pub objective: Option<Objective>,
    /// Override platform.umax_mps (m/s).
    #[arg(long, value_name = "MPS", allow_hyphen_values = true)]
    pub umax: Option<f64>,
    /// Policy-evaluation sweeps after each Bellman sweep, 0 … 1000 (modified policy iteration; sets
    /// solver.evaluation_sweeps; 0, plain value iteration, is the paper's method and the default).
    #[arg(long, value_name = "M")]
    pub evaluation_sweeps: Option<u32>,
}

/// `--bin-h`, `--horizon-h`, `--epoch`, `--hold-fraction`, `--beyond-horizon`: the `[time]` keys of a
/// plan in time (docs/architecture.md §12). Any of them adds a `[time]` section with the defaults when
/// the scenario has none; a scenario with a `[time]` section is always planned in time.
#[derive(clap::Args, Debug, Clone)]
pub struct TimeArgs {
    /// Plan in time with bins of H hours (sets time.bin_h).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub bin_h: Option<f64>,
    /// Plan in time over H hours from the epoch (sets time.horizon_h).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub horizon_h: Option<f64>,
    /// UTC start of bin 0, RFC 3339 ending in Z, e.g. 2026-01-01T00:00:00Z (sets time.epoch; needed to
    /// plan CSV soundings, which are undated, in time).
    #[arg(long, value_name = "TIME", value_parser = planner_host::scenario::parse_utc)]
    pub epoch: Option<chrono::DateTime<chrono::Utc>>,
    /// Keep a state's action of the bin before while within this fraction of the bin's best value,
    /// 0 … 0.5 (sets time.hold_fraction; default 0.02).
    #[arg(long, value_name = "FRACTION", allow_hyphen_values = true)]
    pub hold_fraction: Option<f64>,
    /// What a state is worth after the horizon: fail (the mission ends there, the default) or continue
    /// (its stationary value under the last bin's wind) (sets time.beyond_horizon).
    #[arg(long, value_enum)]
    pub beyond_horizon: Option<BeyondHorizon>,
}

impl TimeArgs {
    /// Applies the flags given, each checked as in the file.
    pub fn apply(&self, scenario: &mut Scenario) -> Result<(), super::CliError> {
        // The epoch first: a CSV scenario's new [time] section is valid only once it has one.
        let settings = [
            self.epoch.map(|t| ("--epoch", Setting::TimeEpoch(t))),
            self.bin_h.map(|h| ("--bin-h", Setting::TimeBinH(h))),
            self.horizon_h.map(|h| ("--horizon-h", Setting::TimeHorizonH(h))),
            self.hold_fraction.map(|f| ("--hold-fraction", Setting::HoldFraction(f))),
            self.beyond_horizon.map(|b| ("--beyond-horizon", Setting::BeyondHorizon(b))),
        ];
        for (flag, setting) in settings.into_iter().flatten() {
            scenario.set_by_flag(flag, setting)?;
        }
        Ok(())
    }
}

/// A value for the flight computer's 32-bit floats: any number the float can hold, including `-inf`
/// and `NaN` (which the runtime itself answers); a finite number beyond ±3.4e38 is refused here rather
/// than silently becoming infinite.
pub fn f32_value(text: &str) -> Result<f32, String> {
    let value: f64 = text.trim().parse().map_err(|_| format!("{text:?} is not a number"))?;
    if value.is_finite() && value.abs() > f64::from(f32::MAX) {
        return Err(format!("{text} is beyond the range of the flight computer's 32-bit floats (±3.4e38)"));
    }
    Ok(value as f32)
}

impl PlanArgs {
    /// The scenario with overrides applied, the mode and the objective.
    pub fn resolve(&self) -> Result<(Scenario, Mode, Objective), super::CliError> {
        let mut scenario = self.scenario.load()?;
        if let Some(u) = self.umax {
            scenario.set_by_flag("--umax", Setting::UmaxMps(u))?;
        }
        if let Some(m) = self.evaluation_sweeps {
            scenario.set_by_flag("--evaluation-sweeps", Setting::EvaluationSweeps(m))?;
        }
        let objective = self.objective.unwrap_or(scenario.solver.objective);
        Ok((scenario, self.mode, objective))
    }
}

/// `--geojson FILE`, `--kml FILE`: the map files of `paths` and `reach`.
#[derive(clap::Args, Debug, Clone)]
pub struct MapArgs {
    /// Also write the map as GeoJSON (RFC 7946: WGS 84, longitude first) to FILE.
    #[arg(long, value_name = "FILE")]
    pub geojson: Option<PathBuf>,
    /// Also write the map as KML 2.2 (Google Earth) to FILE.
    #[arg(long, value_name = "FILE")]
    pub kml: Option<PathBuf>,
}

impl MapArgs {
    /// Whether any map file is asked for.
    pub fn wanted(&self) -> bool {
        self.geojson.is_some() || self.kml.is_some()
    }

    /// Refuses a path that cannot be written before anything is planned.
    pub fn check(&self) -> Result<(), super::CliError> {
        for path in self.geojson.iter().chain(&self.kml) {
            planner_host::atomic::check_target(path).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
        }
        Ok(())
    }

    /// Writes the files asked for, atomically; returns their paths.
    pub fn write(&self, map: &planner_host::export::map::Map) -> Result<Vec<String>, super::CliError> {
        use planner_host::export::{geojson, kml};
        let mut written = Vec::new();
        type Writer = fn(&std::path::Path, &planner_host::export::map::Map) -> std::io::Result<()>;
        let writers: [(&Option<PathBuf>, Writer); 2] = [(&self.geojson, geojson::write), (&self.kml, kml::write)];
        for (path, write) in writers {
            if let Some(path) = path {
                write(path, map).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
                written.push(path.display().to_string());
            }
        }
        Ok(written)
    }
}
