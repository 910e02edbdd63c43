//! Host <-> runtime cross-checks live in tests/. This library is their one shared fixture: the default
//! scenario planned and compiled by the real pipeline, so every suite checks the same table and none
//! keeps its own copy of how it is built. (policy-runtime's own tests cannot use it: the runtime must
//! not depend on the planner, so they build their small tables by hand.)

use planner_host::compile::{compile, CompiledTable};
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Objective, Scenario};
use policy_runtime::Grid;
use std::sync::OnceLock;

/// The default scenario's calm threshold (`platform.calm_wind_mps`), m/s.
pub const CALM_MPS: f64 = 0.5;

/// `(ix, iy, iz, observation)` of state `s`, from the table's order
/// `((iz·ny + iy)·nx + ix)·9 + observation`, computed here rather than by either side's helpers.
pub fn state_parts(grid: &Grid, s: usize) -> (u16, u16, u16, u8) {
    let (nx, ny) = (usize::from(grid.nx), usize::from(grid.ny));
    let cell = s / 9;
    ((cell % nx) as u16, ((cell / nx) % ny) as u16, (cell / (nx * ny)) as u16, (s % 9) as u8)
}

/// A measured wind for observation `k`: 7 m/s toward the middle of sector `k`, or for calm (`k = 8`)
/// 0.3 m/s, below the threshold, toward a bearing that varies with the state.
pub fn wind_for(k: u8, s: usize) -> (f32, f32) {
    if k == 8 {
        wind_toward((s % 360) as f64, 0.6 * CALM_MPS)
    } else {
        wind_toward(45.0 * f64::from(k), 7.0)
    }
}

/// A wind of `speed` m/s blowing toward `bearing_deg` (clockwise from north), `(east, north)`.
pub fn wind_toward(bearing_deg: f64, speed: f64) -> (f32, f32) {
    let r = bearing_deg.to_radians();
    ((speed * r.sin()) as f32, (speed * r.cos()) as f32)
}

/// Plans the default scenario in `mode` for `objective` and compiles it, afresh on every call (for the
/// tests that compare two independent runs).
pub fn compile_default(mode: Mode, objective: Objective) -> (Plan, CompiledTable) {
    let plan =
        Plan::run(&Scenario::default_scenario(), mode, objective, Progress::Hidden).expect("default scenario plans");
    let table = compile(&plan).expect("default plan compiles");
    (plan, table)
}

/// The default scenario's plan and table in `mode`, with the scenario's own objective, built once per
/// test binary and shared by its tests.
pub fn default_compiled(mode: Mode) -> &'static (Plan, CompiledTable) {
    static PLANS: [OnceLock<(Plan, CompiledTable)>; 2] = [OnceLock::new(), OnceLock::new()];
    let slot = match mode {
        Mode::TwoD => &PLANS[0],
        Mode::ThreeD => &PLANS[1],
    };
    slot.get_or_init(|| compile_default(mode, Scenario::default_scenario().solver.objective))
}

/// A **stand-in** for a time-aware policy, made from real policies until the time-aware MDP exists:
/// the plan of `base` (its geometry, header and wind A), and `slices` policies, slice `i` solved by the
/// same pipeline (`Mdp::build`, `modified_policy_iteration`, each cell's κ and ρ of A, the solver settings)
/// for the mean wind `A + (B − A)·i/(slices − 1)` of every cell and layer, B the wind `other` builds on
/// the same geometry. Slice 0 is `base`'s own policy. `other` must have the same grid.
pub fn stand_in_slices(base: &Scenario, other: &Scenario, mode: Mode, slices: usize) -> (Plan, Vec<Vec<Option<u8>>>) {
    use planner_host::grid::Geometry;
    use planner_host::mdp::Mdp;
    use planner_host::solve::modified_policy_iteration;
    use planner_host::wind::WindModel;
    let objective = base.solver.objective;
    let plan = Plan::run(base, mode, objective, Progress::Hidden).expect("base scenario plans");
    assert_eq!(Geometry::new(other, mode).grid, plan.geometry.grid, "the two scenarios share the grid");
    let b = WindModel::build(other, &plan.geometry).expect("other scenario's wind builds");
    let rule = base.solver.convergence(objective);
    let mut policies = vec![plan.solution.policy.clone()];
    for i in 1..slices {
        let t = i as f64 / (slices - 1) as f64;
        let cells = plan.wind.cells.iter().zip(&b.cells);
        let cells = cells.map(|(a, b)| (a.mean_mps + (b.mean_mps - a.mean_mps) * t, a.kappa, a.rho)).collect();
        let wind = WindModel::from_cells(plan.wind.source.clone(), cells);
        let mdp = Mdp::build(base, &plan.geometry, &wind, objective, None);
        policies.push(modified_policy_iteration(&mdp, rule, base.solver.evaluation_sweeps, None).policy);
    }
    (plan, policies)
}

/// Start of the first bin of [`default_timed_2d`], UTC seconds: 1999-05-04T00:00:00Z, the default
/// soundings' time (`date -u -d 1999-05-04T00:00:00Z +%s`).
pub const TIMED_EPOCH_UNIX_S: i64 = 925_776_000;
/// Bin length of [`default_timed_2d`], s (one hour).
pub const TIMED_BIN_S: u32 = 3600;
/// Bins of [`default_timed_2d`] (a six-hour horizon).
pub const TIMED_BINS: u16 = 6;

/// A small time-sliced (format version 3) table of the default mission, as `planner-host compile`
/// writes it for a `[time]` scenario: the default scenario in 2D with `[time]` of
/// [`TIMED_BINS`] bins of [`TIMED_BIN_S`] from [`TIMED_EPOCH_UNIX_S`], planned by `TimedPlan::run`
/// and encoded by `compile_timed`. Its CSV wind has one valid time, so the bins differ where the
/// six-hour deadline binds (states that cannot reach the goal in the time left). Built once per test
/// binary.
pub fn default_timed_2d(
) -> &'static (planner_host::timed_plan::TimedPlan, planner_host::compile::sliced::CompiledSliced) {
    use planner_host::scenario::TimeSpec;
    static PLAN: OnceLock<(planner_host::timed_plan::TimedPlan, planner_host::compile::sliced::CompiledSliced)> =
        OnceLock::new();
    PLAN.get_or_init(|| {
        let mut scenario = Scenario::default_scenario();
        scenario.time = Some(TimeSpec {
            bin_h: f64::from(TIMED_BIN_S) / 3600.0,
            horizon_h: f64::from(TIMED_BINS) * f64::from(TIMED_BIN_S) / 3600.0,
            epoch: Some("1999-05-04T00:00:00Z".into()),
            ..TimeSpec::default()
        });
        let objective = scenario.solver.objective;
        let plan = planner_host::timed_plan::TimedPlan::run(&scenario, Mode::TwoD, objective, Progress::Hidden)
            .expect("the default scenario plans in time");
        let table = planner_host::compile::sliced::compile_timed(&plan, None).expect("the time-aware plan compiles");
        (plan, table)
    })
}
