//! The planning pipeline in order, with the wall time of each stage: scenario → geometry → wind model →
//! MDP (transitions and rewards) → value iteration.

use crate::grid::Geometry;
use crate::mdp::Mdp;
use crate::memory::Work;
use crate::scenario::{Mode, Objective, Scenario};
use crate::solve::{modified_policy_iteration, Solution};
use crate::wind::{SoundingError, WindModel};
use serde::Serialize;
use std::time::Instant;

/// Why a plan could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The soundings could not be read or do not cover the grid.
    #[error(transparent)]
    Wind(#[from] SoundingError),
    /// The time-varying wind could not be read, or a bin lies outside its valid times.
    #[error(transparent)]
    TimedWind(#[from] crate::wind::timed::TimedWindError),
    /// A scenario with a `[time]` section given to a command that plans the stationary MDP.
    #[error(
        "time: this command plans the stationary MDP; a scenario with a [time] section is planned in time by \
         `plan` only (remove the section to use it here)"
    )]
    TimeAware,
    /// The MDP would not fit in this machine's memory.
    #[error(transparent)]
    TooLarge(#[from] crate::memory::TooLarge),
    /// A u_max of [`Plan::over_umax`] that the scenario rejects.
    #[error("u_max {umax_mps} m/s: {source}")]
    Umax {
        /// The rejected value, m/s.
        umax_mps: f64,
        /// Why.
        source: crate::scenario::ScenarioError,
    },
}

/// Wall time of each stage, seconds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timings {
    /// Soundings read and gridded, uncertain wind per cell.
    pub wind: f64,
    /// Monte Carlo transitions and rewards.
    pub transitions: f64,
    /// Value iteration.
    pub solve: f64,
}

/// A built and solved plan.
pub struct Plan {
    /// The scenario as used (with overrides applied).
    pub scenario: Scenario,
    /// The discretised space.
    pub geometry: Geometry,
    /// The wind model.
    pub wind: WindModel,
    /// The MDP.
    pub mdp: Mdp,
    /// Its solution.
    pub solution: Solution,
    /// Stage times.
    pub seconds: Timings,
}

/// Whether progress bars are drawn (they only ever are when stderr is a terminal).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// Draw bars on stderr if it is a terminal.
    Terminal,
    /// Never.
    Hidden,
}

pub(crate) fn bar(progress: Progress, len: u64, what: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if progress == Progress::Hidden || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(Some(len), indicatif::ProgressDrawTarget::stderr());
    let style = indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {msg}")
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    Some(bar)
}

impl Plan {
    /// Builds the wind model and the MDP of `scenario` in `mode` for `objective`, and solves it; first
    /// checks that it fits in memory ([`crate::memory::check`]).
    pub fn run(scenario: &Scenario, mode: Mode, objective: Objective, progress: Progress) -> Result<Plan, PlanError> {
        Plan::run_for(Work::Plan, scenario, mode, objective, progress)
    }

    /// [`Plan::run`] for a command that computes `work` from the plan: refuses before anything is built
    /// if the plan and that work would not fit in memory ([`crate::memory::check_work`]).
    pub fn run_for(
        work: Work,
        scenario: &Scenario,
        mode: Mode,
        objective: Objective,
        progress: Progress,
    ) -> Result<Plan, PlanError> {
        if scenario.time.is_some() {
            return Err(PlanError::TimeAware);
        }
        let t0 = Instant::now();
        let geometry = Geometry::new(scenario, mode);
        crate::memory::check_work(work, scenario, &geometry, crate::memory::machine_bytes())?;
        let wind = WindModel::build(scenario, &geometry)?;
        // Read before the stages after the wind run (`Plan::on_wind` times those itself).
        let wind_s = (Instant::now() - t0).as_secs_f64();
        let mut plan = Plan::on_wind(scenario, geometry, wind, objective, progress);
        plan.seconds.wind = wind_s;
        Ok(plan)
    }

    /// The stages after the wind: builds the MDP of `scenario` on the given `wind` (a model of
    /// `geometry`'s cells) for `objective` and solves it with the stationary solver. For a wind not read
    /// from the scenario's file (the evaluation's wind at one time of a `[time]` series); the caller has
    /// checked memory. `seconds.wind` is 0.
    pub fn on_wind(
        scenario: &Scenario,
        geometry: Geometry,
        wind: WindModel,
        objective: Objective,
        progress: Progress,
    ) -> Plan {
        let t1 = Instant::now();
        let build_bar = bar(progress, geometry.cells() as u64, "transitions");
        let mdp = Mdp::build(scenario, &geometry, &wind, objective, build_bar.as_ref());
        if let Some(b) = build_bar {
            b.finish_and_clear();
        }
        let t2 = Instant::now();
        let rule = scenario.solver.convergence(objective);
        let solve_bar = bar(progress, u64::from(rule.max_sweeps), "sweeps");
        let solution = modified_policy_iteration(&mdp, rule, scenario.solver.evaluation_sweeps, solve_bar.as_ref());
        if let Some(b) = solve_bar {
            b.finish_and_clear();
        }
        let t3 = Instant::now();
        let seconds = Timings { wind: 0.0, transitions: (t2 - t1).as_secs_f64(), solve: (t3 - t2).as_secs_f64() };
        Plan { scenario: scenario.clone(), geometry, wind, mdp, solution, seconds }
    }

    /// The plan's label in reports and maps: `2D u_max 2`, `3D u_max 5`.
    pub fn label(&self) -> String {
        let mode = match self.geometry.mode {
            Mode::TwoD => "2D",
            Mode::ThreeD => "3D",
        };
        format!("{mode} u_max {}", self.scenario.platform.umax_mps)
    }

    /// One plan per `(mode, u_max)` of `configs`, each `base` with `platform.umax_mps` replaced, solved in
    /// turn (lazily: one plan alive at a time when the caller drops each before the next) and checked
    /// for `work` first ([`Plan::run_for`]). The loop of the studies over u_max (`reach`, `paths`, `plot`).
    pub fn over_umax<'a>(
        work: Work,
        base: &'a Scenario,
        objective: Objective,
        configs: impl IntoIterator<Item = (Mode, f64)> + 'a,
        progress: Progress,
    ) -> impl Iterator<Item = Result<Plan, PlanError>> + 'a {
        configs.into_iter().map(move |(mode, umax_mps)| {
            let mut scenario = base.clone();
            scenario.set_umax(umax_mps).map_err(|source| PlanError::Umax { umax_mps, source })?;
            Plan::run_for(work, &scenario, mode, objective, progress)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_umax_plans_each_mode_and_umax_in_order_and_names_a_rejected_umax() {
        let base = crate::test_support::small(5, 3, [2, 2], [0, 2]);
        let configs = [(Mode::TwoD, 0.0), (Mode::ThreeD, 2.5), (Mode::TwoD, -1.0), (Mode::TwoD, 1.0)];
        let plans: Vec<_> =
            Plan::over_umax(Work::Reach, &base, Objective::Time, configs, Progress::Hidden).take(3).collect();
        let got: Vec<(usize, f64)> = plans[..2]
            .iter()
            .map(|p| p.as_ref().unwrap())
            .map(|p| (p.geometry.layers(), p.scenario.platform.umax_mps))
            .collect();
        assert_eq!(got, [(1, 0.0), (3, 2.5)]);
        let Err(e @ PlanError::Umax { .. }) = &plans[2] else { panic!("a negative u_max is rejected") };
        assert!(e.to_string().starts_with("u_max -1 m/s: platform.umax_mps: "), "{e}");
        // The same plan as planning the edited scenario directly.
        let mut edited = base.clone();
        edited.set_umax(2.5).unwrap();
        let direct = Plan::run(&edited, Mode::ThreeD, Objective::Time, Progress::Hidden).unwrap();
        assert_eq!(direct.solution.value, plans[1].as_ref().unwrap().solution.value);
    }

    #[test]
    fn each_stage_s_wall_time_is_its_own() {
        // The three stages run one after the other inside the call, so their times add up to at most
        // its wall time (the wind stage was once read after the other two, and so counted them again).
        let s = crate::test_support::small(9, 3, [4, 4], [0, 2]);
        let t0 = Instant::now();
        let plan = Plan::run(&s, Mode::ThreeD, Objective::Paper, Progress::Hidden).unwrap();
        let total_s = t0.elapsed().as_secs_f64();
        let Timings { wind, transitions, solve } = plan.seconds.clone();
        assert!(wind > 0.0 && transitions > 0.0 && solve > 0.0, "{:?}", plan.seconds);
        assert!(wind + transitions + solve <= total_s, "{:?} in {total_s} s", plan.seconds);
    }

    #[test]
    fn a_scenario_planned_in_time_is_refused_by_the_stationary_pipeline() {
        let mut s = crate::test_support::small(3, 1, [1, 1], [0, 1]);
        s.time = Some(crate::scenario::TimeSpec { epoch: Some("1999-05-04T00:00:00Z".into()), ..Default::default() });
        let e = Plan::run(&s, Mode::TwoD, Objective::Time, Progress::Hidden).err().unwrap();
        assert!(matches!(e, PlanError::TimeAware), "{e}");
        assert!(e.to_string().starts_with("time: this command plans the stationary MDP"), "{e}");
    }
}
