//! Validation of a parsed scenario: every impossible value is rejected with the key that holds it.

use super::{Convergence, Scenario};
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

    /// A TOML syntax or schema error, on one line with its line number.
    pub(super) fn parse(origin: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
        let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let message = e.message().replace('\n', " ");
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
        for (i, s) in self.starts.iter().enumerate() {
            let key = format!("start[{i}].cell");
            check(!s.name.trim().is_empty(), &format!("start[{i}].name"), "must not be empty")?;
            check(
                s.cell[0] < g.nx && s.cell[1] < g.ny,
                &key,
                &format!("{:?} ({}) is outside the {}×{} grid", s.cell, s.name, g.nx, g.ny),
            )?;
            check(
                !self.starts[..i].iter().any(|o| o.name == s.name),
                &format!("start[{i}].name"),
                &format!("{} is used twice", s.name),
            )?;
        }
        let w = &self.wind;
        check(!w.soundings.trim().is_empty(), "wind.soundings", "must name a CSV file or a builtin:")?;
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
        let s = &self.solver;
        check(s.samples >= 1, "solver.samples", "must be at least 1")?;
        check((1..=100_000).contains(&s.quadrature_points), "solver.quadrature_points", "must be in 1..=100000")?;
        check(
            usize::from(g.nz) <= crate::limits::MAX_LAYERS,
            "grid.nz",
            &format!("at most {} layers", crate::limits::MAX_LAYERS),
        )?;
        non_negative(s.vertical_reward_scale, "solver.vertical_reward_scale")?;
        convergence(&s.paper, "solver.paper")?;
        convergence(&s.time, "solver.time")?;
        let e = &self.evaluation;
        check(e.trials >= 1, "evaluation.trials", "must be at least 1")?;
        positive(e.reach_deadline_h, "evaluation.reach_deadline_h")?;
        check(
            e.reach_probability.is_finite() && e.reach_probability > 0.0 && e.reach_probability <= 1.0,
            "evaluation.reach_probability",
            "must be in (0, 1]",
        )?;
        positive(e.mission_limit_h, "evaluation.mission_limit_h")?;
        positive(e.decision_period_s, "evaluation.decision_period_s")?;
        Ok(())
    }

    /// Checks a thrust override such as `--umax` with the same rule as the file.
    pub fn set_umax(&mut self, umax_mps: f64) -> Result<(), ScenarioError> {
        non_negative(umax_mps, "platform.umax_mps")?;
        self.platform.umax_mps = umax_mps;
        Ok(())
    }
}
