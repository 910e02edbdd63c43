//! The time-aware planning pipeline (docs/architecture.md §12): scenario → geometry → the wind at every
//! valid time → one MDP per distinct bin wind → backward induction. The stationary pipeline is
//! [`crate::pipeline`].

use crate::grid::Geometry;
use crate::mdp::timed::{TimeBins, TimedMdp};
use crate::pipeline::{PlanError, Progress, Timings};
use crate::scenario::{Mode, Objective, Scenario};
use crate::solve::backward::{backward_induction, TimePolicy};
use crate::solve::hold::{hold_actions, Held};
use crate::wind::timed::TimedWind;
use std::time::Instant;

/// A built and solved time-aware plan.
pub struct TimedPlan {
    /// The scenario as used (with overrides applied; its `[time]` section, or the defaults).
    pub scenario: Scenario,
    /// The discretised space (the same in every bin).
    pub geometry: Geometry,
    /// The wind at its valid times.
    pub wind: TimedWind,
    /// The per-bin MDPs.
    pub mdp: TimedMdp,
    /// The solution, its actions held across bins (`solve::hold`).
    pub policy: TimePolicy,
    /// Per bin, the states whose action holding changed from the induction's.
    pub held: Held,
    /// Stage times (`transitions` covers every distinct bin MDP, `solve` the whole induction).
    pub seconds: Timings,
}

impl TimedPlan {
    /// Checks memory ([`crate::memory::check_timed`]), reads the wind at its valid times, builds the bins'
    /// MDPs and solves them backward.
    pub fn run(
        scenario: &Scenario,
        mode: Mode,
        objective: Objective,
        progress: Progress,
    ) -> Result<TimedPlan, PlanError> {
        let t0 = Instant::now();
        let geometry = Geometry::new(scenario, mode);
        let bins = scenario.time.clone().unwrap_or_default().bins();
        crate::memory::check_timed(scenario, &geometry, bins, crate::memory::machine_bytes())?;
        let wind = TimedWind::load(scenario, &geometry)?;
        let time_bins = TimeBins::new(scenario, &wind);
        let t1 = Instant::now();
        let bar = crate::pipeline::bar(progress, bins as u64, "bin MDPs");
        let mdp = TimedMdp::build(scenario, &geometry, &wind, objective, time_bins, bar.as_ref())?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let t2 = Instant::now();
        let rule = scenario.solver.convergence(objective);
        let bar = crate::pipeline::bar(progress, bins as u64, "bins");
        let spec = scenario.time.clone().unwrap_or_default();
        let mut policy =
            backward_induction(&mdp, rule, scenario.solver.evaluation_sweeps, spec.beyond_horizon, bar.as_ref());
        let held = hold_actions(&mdp, &mut policy, spec.hold_fraction);
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let t3 = Instant::now();
        let seconds = Timings {
            wind: (t1 - t0).as_secs_f64(),
            transitions: (t2 - t1).as_secs_f64(),
            solve: (t3 - t2).as_secs_f64(),
        };
        Ok(TimedPlan { scenario: scenario.clone(), geometry, wind, mdp, policy, held, seconds })
    }
}
