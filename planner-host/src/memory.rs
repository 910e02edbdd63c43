//! How much memory a command will take, checked before any of it is built.
//!
//! A grid a few times too fine is an easy typo (`nx = 3001` for `301`), and the planner would otherwise
//! spend minutes building a wind field for it before the operating system kills it. Every command that
//! allocates per-state or per-cell arrays compares its estimate with the machine's physical memory first
//! and refuses with the numbers, in one line ([`TooLarge`]).
//!
//! The estimates follow the arrays' layouts term by term (docs/architecture.md §8):
//!
//! * **plan** ([`estimate_bytes`], `plan`, `compile`): the arrays that live through the whole solve, per
//!   state (see [`crate::mdp`] for the layout): movement probabilities and hop times per horizontal
//!   action, next layer and reward per action, two value vectors and the policy, the policy-evaluation
//!   rows when modified policy iteration is on, and per cell the uncertain wind, its sector masses and
//!   the gathered cell values; plus the sweep's compact copy of the rows, at most 670 bytes a state, for
//!   MDPs of up to 2²⁰ states ([`crate::solve::sweep_extra_bytes`]; the default 3D MDP's takes 399). The
//!   copy is made only on a CPU without AVX-512 (the AVX-512 sweep reads the MDP's own rows); the
//!   estimate counts it on any CPU, so it is an upper bound everywhere. On the large scenario (no copy)
//!   it is 1.01 GiB against a measured peak RSS of 1.02 GiB.
//! * **arrival-time DP** ([`arrival_bytes`], on top of its plan): per state the hop length in bins and the
//!   state values of the current bin; per cell the ring of `longest hop + 1` rows
//!   ([`crate::analysis::reach::ring_rows`]) with the longest hop bounded by the longest hop distance over
//!   `platform.min_ground_speed_mps` (Eq. 17 never divides by less), and the four result rows. It does
//!   not grow with the deadline or the mission limit.
//! * **reach, plot** ([`Work::Reach`], [`Work::Plot`]): one plan at a time and its DP; **paths**
//!   ([`Work::Paths`]) also the visited flag per state of the most likely path.
//! * **export-mdp** ([`Work::ExportMdp`]): the plan and the dense arrays of [`crate::export::npz`]:
//!   `succ` (i32) and `prob` (f64) per (state + 1, action, slot), `reward` (f64) and `valid` (bool) per
//!   (state + 1, action), `terminal` (bool), `value` (f64) and `policy` (i32) per state + 1.
//! * **evaluate** ([`check_evaluate`]): the 3D world's wind, and for every MDP method its plan, its table
//!   (at most a byte a state) and its DP, all alive at once (the model predictions run in parallel).
//! * **wind** ([`check_wind`]): per cell the uncertain wind and the caller's printed row.

use crate::analysis::reach::{ring_rows, BIN_H};
use crate::grid::Geometry;
use crate::mdp::actions::{ACTIONS, HORIZONTAL};
use crate::scenario::{Mode, Objective, Scenario};
use std::mem::size_of;

/// Bytes per state of the MDP and the solver.
const PER_STATE: usize = HORIZONTAL * (size_of::<[f32; 8]>() + size_of::<f32>()) // prob, hop_h
    + ACTIONS * (size_of::<u8>() + size_of::<f32>()) // next_layer, reward
    + 2 * size_of::<f64>() // value, next
    + size_of::<Option<u8>>(); // policy
/// Bytes per state of the policy-evaluation rows and the policy they are of (modified policy iteration
/// only), and one `f64` for the evaluation's two `W` per cell (`mdp::EvaluationW`: 16 bytes a cell and
/// one a layer, less than 8 bytes for each of a cell's nine states).
const PER_STATE_EVALUATION: usize =
    size_of::<[f32; 8]>() + size_of::<u8>() + size_of::<f32>() + size_of::<Option<u8>>() + size_of::<f64>();
/// Bytes per cell: the uncertain wind, the MDP's observation masses, the cell values and their
/// gathered neighbours, twice (the AVX2 kernel's copy in its own sector order).
const PER_CELL: usize = size_of::<crate::wind::CellWind>()
    + size_of::<[f64; crate::wind::uncertain::OBSERVATIONS]>()
    + size_of::<f64>()
    + 2 * size_of::<[f64; 8]>();

/// Bytes per state of the arrival-time DP: hop length in bins, the state values of the current bin.
const ARRIVAL_PER_STATE: usize = size_of::<usize>() + size_of::<f64>();
/// Bytes per cell of the arrival-time DP besides its ring: time mass, within deadline, within limit, and
/// the row being summed.
const ARRIVAL_PER_CELL: usize = 4 * size_of::<f64>();
/// Bytes per state of the most likely path: its visited flags.
const PATH_PER_STATE: usize = size_of::<bool>();
/// Bytes per (state + 1) of the dense export: `succ` and `prob` per (action, slot), `reward` and `valid`
/// per action, `terminal`, `value` and `policy`.
const EXPORT_PER_STATE: usize = ACTIONS * crate::export::npz::K * (size_of::<i32>() + size_of::<f64>())
    + ACTIONS * (size_of::<f64>() + size_of::<bool>())
    + size_of::<bool>()
    + size_of::<f64>()
    + size_of::<i32>();

/// Estimated peak memory of planning `scenario` on `geometry`, bytes: the MDP ([`mdp_bytes`]) and the
/// stationary solver's compact copy of its rows.
pub fn estimate_bytes(scenario: &Scenario, geometry: &Geometry) -> u64 {
    mdp_bytes(scenario, geometry).saturating_add(crate::solve::sweep_extra_bytes(geometry.states(), geometry.cells()))
}

/// Estimated memory of one MDP of `scenario` on `geometry` with its uncertain wind and two value
/// vectors, bytes, without the stationary solver's compact row copy (the time-aware backward induction
/// sweeps each bin's MDP in place).
fn mdp_bytes(scenario: &Scenario, geometry: &Geometry) -> u64 {
    let per_state = PER_STATE + if scenario.solver.evaluation_sweeps > 0 { PER_STATE_EVALUATION } else { 0 };
    (geometry.states() as u64)
        .saturating_mul(per_state as u64)
        .saturating_add((geometry.cells() as u64).saturating_mul(PER_CELL as u64))
}

/// The longest hop any policy can take, in bins of [`BIN_H`]: the longest hop distance (a diagonal) over
/// the slowest mean ground speed Eq. 17 divides by, rounded up, plus one for the `f32` rounding of δt̂.
pub fn longest_hop_bins(scenario: &Scenario, geometry: &Geometry) -> usize {
    let longest_m = (0..8).map(|d| geometry.hop_m(d)).fold(0.0, f64::max);
    let hop_h = longest_m / scenario.platform.min_ground_speed_mps / 3600.0;
    if hop_h.is_finite() {
        (hop_h / BIN_H).ceil() as usize + 1
    } else {
        usize::MAX / 2
    }
}

/// Estimated memory of the arrival-time DP of one policy on `geometry` (besides its plan), bytes.
pub fn arrival_bytes(scenario: &Scenario, geometry: &Geometry) -> u64 {
    let rows = ring_rows(longest_hop_bins(scenario, geometry), usize::MAX / 2) as u64;
    let per_cell = rows.saturating_mul(size_of::<f64>() as u64).saturating_add(ARRIVAL_PER_CELL as u64);
    (geometry.states() as u64)
        .saturating_mul(ARRIVAL_PER_STATE as u64)
        .saturating_add((geometry.cells() as u64).saturating_mul(per_cell))
}

/// Bytes per state and bin of the backward induction: its value and action.
const TIMED_PER_STATE_BIN: usize = size_of::<f64>() + size_of::<Option<u8>>();
/// Bytes per cell and bin (and one beyond the horizon) of the backward induction: the cell values and
/// their gathered neighbours, twice (as [`PER_CELL`]).
const TIMED_PER_CELL_BIN: usize = size_of::<f64>() + 2 * size_of::<[f64; 8]>();

/// Bytes per state of the bin being solved: the fixed part of every Q (per action) and the weight of the
/// bin's own values (per horizontal action), f64 each (`solve/backward.rs`).
const TIMED_PER_STATE_SOLVING: usize = (ACTIONS + HORIZONTAL) * size_of::<f64>();

/// Estimated peak memory of a time-aware plan of `bins` bins on `geometry`, bytes: as if no two bins
/// shared an MDP (the worst case; identical bin winds share one), every bin's MDP with its uncertain
/// wind ([`mdp_bytes`], which also covers the two working value vectors), the per-bin values and
/// actions, the cell values of every bin and of the horizon, and the fixed parts of the bin being solved.
pub fn timed_bytes(scenario: &Scenario, geometry: &Geometry, bins: usize) -> u64 {
    let bins = bins as u64;
    let states = geometry.states() as u64;
    let per_bin = states.saturating_mul(TIMED_PER_STATE_BIN as u64);
    let cells = (geometry.cells() as u64).saturating_mul(TIMED_PER_CELL_BIN as u64);
    bins.saturating_mul(mdp_bytes(scenario, geometry).saturating_add(per_bin))
        .saturating_add(bins.saturating_add(1).saturating_mul(cells))
        .saturating_add(states.saturating_mul(TIMED_PER_STATE_SOLVING as u64))
}

/// Refuses a time-aware plan of `bins` bins if its estimate ([`timed_bytes`]) exceeds `have_bytes`.
pub fn check_timed(
    scenario: &Scenario,
    geometry: &Geometry,
    bins: usize,
    have_bytes: Option<u64>,
) -> Result<(), TooLarge> {
    let states = geometry.states();
    refuse_above(timed_bytes(scenario, geometry, bins), have_bytes, states.saturating_mul(bins), || {
        format!("the time-aware MDP of {bins} bins × {states} states")
    })
}

/// A command whose peak is one plan and what it computes from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// `plan`, `compile`: the plan alone.
    Plan,
    /// `reach`: the plan and its arrival-time DP.
    Reach,
    /// `paths`: the plan, its DP and the most likely path.
    Paths,
    /// `plot`: the plan, its DP and the most likely paths.
    Plot,
    /// `export-mdp`: the plan and the dense arrays.
    ExportMdp,
}

impl Work {
    /// The command's name, as the refusal shows it.
    pub fn name(self) -> &'static str {
        match self {
            Work::Plan => "plan",
            Work::Reach => "reach",
            Work::Paths => "paths",
            Work::Plot => "plot",
            Work::ExportMdp => "export-mdp",
        }
    }

    /// Estimated peak memory of the command on `geometry`, bytes (see the module doc).
    pub fn bytes(self, scenario: &Scenario, geometry: &Geometry) -> u64 {
        let states = geometry.states() as u64;
        let plan = estimate_bytes(scenario, geometry);
        let extra = match self {
            Work::Plan => 0,
            Work::Reach => arrival_bytes(scenario, geometry),
            Work::Paths | Work::Plot => {
                arrival_bytes(scenario, geometry).saturating_add(states.saturating_mul(PATH_PER_STATE as u64))
            }
            Work::ExportMdp => (states + 1).saturating_mul(EXPORT_PER_STATE as u64),
        };
        plan.saturating_add(extra)
    }
}

/// Physical memory of this machine, bytes (`MemTotal` of `/proc/meminfo`); `None` where that cannot
/// be read (then nothing is checked).
pub fn machine_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.trim_start_matches("MemTotal:").trim().trim_end_matches("kB").trim().parse().ok()?;
    kib.checked_mul(1024)
}

/// The command does not fit in memory.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "grid: {what} needs about {:.1} GiB, more than this machine's {:.1} GiB \
     (reduce grid.nx, grid.ny or grid.nz, or plan in 2d)",
    *need_bytes as f64 / GIB, *have_bytes as f64 / GIB
)]
pub struct TooLarge {
    /// What needs the memory: `the MDP of N states`, and for a command other than `plan` what it adds.
    pub what: String,
    /// States of the MDP (cells for `wind`).
    pub states: usize,
    /// The estimate, bytes.
    pub need_bytes: u64,
    /// The machine's physical memory, bytes.
    pub have_bytes: u64,
}

const GIB: f64 = (1u64 << 30) as f64;

/// Refuses `need_bytes` above `have_bytes` (the machine's memory, if known); `what` names it.
fn refuse_above(
    need_bytes: u64,
    have_bytes: Option<u64>,
    states: usize,
    what: impl FnOnce() -> String,
) -> Result<(), TooLarge> {
    match have_bytes {
        Some(have_bytes) if need_bytes > have_bytes => Err(TooLarge { what: what(), states, need_bytes, have_bytes }),
        _ => Ok(()),
    }
}

/// Refuses a plan whose estimate exceeds `have_bytes` (the machine's memory, if known).
pub fn check(scenario: &Scenario, geometry: &Geometry, have_bytes: Option<u64>) -> Result<(), TooLarge> {
    check_work(Work::Plan, scenario, geometry, have_bytes)
}

/// Refuses `work` on `geometry` if its estimate ([`Work::bytes`]) exceeds `have_bytes`.
pub fn check_work(
    work: Work,
    scenario: &Scenario,
    geometry: &Geometry,
    have_bytes: Option<u64>,
) -> Result<(), TooLarge> {
    let states = geometry.states();
    refuse_above(work.bytes(scenario, geometry), have_bytes, states, || match work {
        Work::Plan => format!("the MDP of {states} states"),
        Work::Reach => format!("reach on the MDP of {states} states (the plan and its arrival-time DP)"),
        Work::Paths | Work::Plot => {
            format!("{} on the MDP of {states} states (the plan, its arrival-time DP and paths)", work.name())
        }
        Work::ExportMdp => format!("export-mdp of the MDP of {states} states (the plan and its dense arrays)"),
    })
}

/// Estimated peak memory of `evaluate` with the MDP methods that plan in `plans`, bytes (module doc).
pub fn evaluate_bytes(scenario: &Scenario, plans: &[(Mode, Objective)]) -> u64 {
    let world = Geometry::new(scenario, Mode::ThreeD);
    let wind = (world.cells() as u64).saturating_mul(size_of::<crate::wind::CellWind>() as u64);
    plans.iter().fold(wind, |total, &(mode, _)| {
        let g = Geometry::new(scenario, mode);
        let table = g.states() as u64;
        total
            .saturating_add(estimate_bytes(scenario, &g))
            .saturating_add(table)
            .saturating_add(arrival_bytes(scenario, &g))
    })
}

/// Refuses `evaluate` with the MDP methods that plan in `plans` if its estimate exceeds `have_bytes`.
pub fn check_evaluate(
    scenario: &Scenario,
    plans: &[(Mode, Objective)],
    have_bytes: Option<u64>,
) -> Result<(), TooLarge> {
    let states = Geometry::new(scenario, Mode::ThreeD).states();
    refuse_above(evaluate_bytes(scenario, plans), have_bytes, states, || {
        format!("evaluate on the MDP of {states} states ({} plans, their tables and arrival-time DPs)", plans.len())
    })
}

/// Estimated peak of `evaluate` on a `[time]` scenario, bytes: the time-aware plan of `bins` bins
/// ([`timed_bytes`]), two stationary plans alive at once (the static one and the re-plan being made),
/// and one table (a byte a state, an upper bound on any entry width ≤ 8 bits) per bin and per uplink.
pub fn evaluate_timed_bytes(scenario: &Scenario, geometry: &Geometry, bins: usize, uplinks: usize) -> u64 {
    let tables = (bins.saturating_add(uplinks) as u64).saturating_mul(geometry.states() as u64);
    timed_bytes(scenario, geometry, bins)
        .saturating_add(estimate_bytes(scenario, geometry).saturating_mul(2))
        .saturating_add(tables)
}

/// Refuses `evaluate` on a `[time]` scenario that would not fit ([`evaluate_timed_bytes`]).
pub fn check_evaluate_timed(
    scenario: &Scenario,
    geometry: &Geometry,
    bins: usize,
    uplinks: usize,
    have_bytes: Option<u64>,
) -> Result<(), TooLarge> {
    let states = geometry.states();
    refuse_above(
        evaluate_timed_bytes(scenario, geometry, bins, uplinks),
        have_bytes,
        states.saturating_mul(bins),
        || {
            format!("evaluate in time: the time-aware MDP of {bins} bins × {states} states, two stationary plans and {} tables", bins + uplinks)
        },
    )
}

/// Estimated peak memory of `wind` on `geometry` with `row_bytes` per printed cell, bytes.
pub fn wind_bytes(geometry: &Geometry, row_bytes: usize) -> u64 {
    (geometry.cells() as u64).saturating_mul((size_of::<crate::wind::CellWind>() + row_bytes) as u64)
}

/// Refuses `wind` on `geometry` with `row_bytes` per printed cell if its estimate exceeds `have_bytes`.
pub fn check_wind(geometry: &Geometry, row_bytes: usize, have_bytes: Option<u64>) -> Result<(), TooLarge> {
    let cells = geometry.cells();
    refuse_above(wind_bytes(geometry, row_bytes), have_bytes, cells, || format!("the wind of {cells} cells"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{Plan, PlanError, Progress};

    #[test]
    fn the_estimate_counts_the_layout_and_refuses_what_does_not_fit() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        // 9·36 + 45·5 + 16 + 2 = 567 bytes a state; 112 + 72 + 8 + 2·64 = 320 a cell; and the sweep's copy
        // at most 9·(12 + 32) + 4 + 45·6 = 670 a state and 8 a cell.
        assert_eq!((PER_STATE, PER_CELL), (567, 320));
        assert_eq!(estimate_bytes(&scenario, &g), 43_659 * (567 + 670) + 4_851 * (PER_CELL as u64 + 8));
        let mut mpi = scenario.clone();
        mpi.solver.evaluation_sweeps = 5;
        // The evaluation rows 32 + 1 + 4, the policy they are of 2, the evaluation's cell values 8.
        assert_eq!(estimate_bytes(&mpi, &g) - estimate_bytes(&scenario, &g), 43_659 * 47);
        let need = estimate_bytes(&scenario, &g);
        assert_eq!(check(&scenario, &g, Some(need)), Ok(()));
        assert_eq!(check(&scenario, &g, None), Ok(()), "unknown machine: not checked");
        let e = check(&scenario, &g, Some(need - 1)).unwrap_err();
        assert_eq!((e.states, e.need_bytes, e.have_bytes), (43_659, need, need - 1));
        assert!(e.to_string().starts_with("grid: the MDP of 43659 states needs about 0.1 GiB"), "{e}");
    }

    #[test]
    fn evaluate_in_time_counts_the_time_aware_plan_two_stationary_plans_and_a_table_a_bin_and_uplink() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        // 12 bins and 2 uplinks: 14 tables of at most a byte a state (43 659 states).
        let need = evaluate_timed_bytes(&scenario, &g, 12, 2);
        assert_eq!(need, timed_bytes(&scenario, &g, 12) + 2 * estimate_bytes(&scenario, &g) + 14 * 43_659);
        assert_eq!(check_evaluate_timed(&scenario, &g, 12, 2, Some(need)), Ok(()));
        let e = check_evaluate_timed(&scenario, &g, 12, 2, Some(need - 1)).unwrap_err();
        assert!(e.to_string().contains("evaluate in time: the time-aware MDP of 12 bins × 43659 states"), "{e}");
    }

    #[test]
    fn a_time_aware_plan_counts_every_bin_as_its_own_mdp_and_is_refused_before_anything_is_built() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        // Per bin: the whole static plan (567 B a state, 320 a cell) and 8 + 2 bytes a state; per bin and
        // one more, 8 + 2·64 bytes a cell; once, (45 + 9)·8 bytes a state for the bin being solved.
        assert_eq!((TIMED_PER_STATE_BIN, TIMED_PER_CELL_BIN, TIMED_PER_STATE_SOLVING), (10, 136, 432));
        let per_bin = 43_659 * 567 + 4_851 * 320 + 43_659 * 10;
        assert_eq!(timed_bytes(&scenario, &g, 24), 24 * per_bin + 25 * 4_851 * 136 + 43_659 * 432);
        // 0.63 GiB for the 24-bin default: under the 1 GB the README asks of it.
        assert!(timed_bytes(&scenario, &g, 24) < 1 << 30);
        let need = timed_bytes(&scenario, &g, 24);
        assert_eq!(check_timed(&scenario, &g, 24, Some(need)), Ok(()));
        let e = check_timed(&scenario, &g, 24, Some(need - 1)).unwrap_err();
        assert_eq!(e.states, 24 * 43_659);
        assert!(e.to_string().starts_with("grid: the time-aware MDP of 24 bins × 43659 states needs about"), "{e}");
        // Through the pipeline: a horizon of 10 000 bins of the default grid is refused at once.
        let mut huge = scenario.clone();
        huge.time = Some(crate::scenario::TimeSpec {
            bin_h: 0.1,
            horizon_h: 1000.0,
            epoch: Some("1999-05-04T00:00:00Z".into()),
            ..Default::default()
        });
        huge.validate().unwrap();
        let e =
            crate::timed_plan::TimedPlan::run(&huge, Mode::ThreeD, crate::scenario::Objective::Time, Progress::Hidden);
        assert!(matches!(e, Err(PlanError::TooLarge(_))), "{:?}", e.err());
    }

    #[test]
    fn each_command_adds_its_own_arrays_to_the_plan() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        let plan = estimate_bytes(&scenario, &g);
        // The longest hop: a 20 km diagonal at 0.5 m/s is 15.71 h, 786 bins rounded up, plus one.
        assert_eq!(longest_hop_bins(&scenario, &g), 787);
        // 788 ring rows of 8 bytes and 4 result rows a cell; 16 bytes a state.
        assert_eq!((ARRIVAL_PER_STATE, ARRIVAL_PER_CELL), (16, 32));
        assert_eq!(arrival_bytes(&scenario, &g), 43_659 * 16 + 4_851 * (788 * 8 + 32));
        assert_eq!(Work::Plan.bytes(&scenario, &g), plan);
        assert_eq!(Work::Reach.bytes(&scenario, &g), plan + arrival_bytes(&scenario, &g));
        assert_eq!(Work::Paths.bytes(&scenario, &g), Work::Reach.bytes(&scenario, &g) + 43_659);
        assert_eq!(Work::Plot.bytes(&scenario, &g), Work::Paths.bytes(&scenario, &g));
        // 45·72·(4 + 8) + 45·(8 + 1) + 1 + 8 + 4 bytes per state of the dense export (72 slots: 8
        // movement sectors × 9 observations), failure state included: 1.6 GiB on the default 3D
        // scenario, the bulk of export-mdp.
        assert_eq!(EXPORT_PER_STATE, 39_298);
        assert_eq!(Work::ExportMdp.bytes(&scenario, &g), plan + 43_660 * 39_298);
        // evaluate: the 3D world's wind, and each plan with its table and DP.
        let g2 = Geometry::new(&scenario, Mode::TwoD);
        let with_plan = |g: &Geometry| estimate_bytes(&scenario, g) + g.states() as u64 + arrival_bytes(&scenario, g);
        let methods =
            [(Mode::ThreeD, Objective::Paper), (Mode::ThreeD, Objective::Time), (Mode::TwoD, Objective::Paper)];
        let world = 4_851 * size_of::<crate::wind::CellWind>() as u64;
        assert_eq!(evaluate_bytes(&scenario, &methods), world + 2 * with_plan(&g) + with_plan(&g2));
        assert_eq!(evaluate_bytes(&scenario, &[]), world, "greedy alone plans nothing");
        assert_eq!(wind_bytes(&g, 100), 4_851 * (size_of::<crate::wind::CellWind>() as u64 + 100));
    }

    #[test]
    fn the_dp_estimate_bounds_the_longest_hop_a_policy_can_take() {
        // A 0.3 m/s wind without thrust: every mean ground speed is below the 0.5 m/s floor, so the hops
        // are as long as any can be.
        let scenario = crate::test_support::tiny(5, 1, [2, 2], 8.2, 0.2, 0.0);
        let (g, _, mdp) = crate::test_support::build(&scenario, Mode::TwoD, Objective::Time, 0.3, 270.0);
        let bound = longest_hop_bins(&scenario, &g);
        let longest = (0..mdp.states())
            .flat_map(|s| (0..ACTIONS).map(move |a| (s, a)))
            .filter_map(|(s, a)| mdp.step(s, a))
            .map(|step| (f64::from(step.hop_h) / BIN_H).round() as usize)
            .max()
            .unwrap();
        assert!(longest <= bound && 10 * longest >= 7 * bound, "longest {longest} bins, bound {bound}");
    }

    #[test]
    fn every_command_is_refused_in_one_line_with_its_estimate() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        for work in [Work::Plan, Work::Reach, Work::Paths, Work::Plot, Work::ExportMdp] {
            let need = work.bytes(&scenario, &g);
            assert_eq!(check_work(work, &scenario, &g, Some(need)), Ok(()));
            assert_eq!(check_work(work, &scenario, &g, None), Ok(()));
            let e = check_work(work, &scenario, &g, Some(need - 1)).unwrap_err();
            assert_eq!((e.states, e.need_bytes, e.have_bytes), (43_659, need, need - 1));
            let line = e.to_string();
            assert!(!line.contains('\n') && line.starts_with("grid: "), "{line}");
            assert!(line.contains("of 43659 states") && line.contains(&format!("{:.1} GiB", need as f64 / GIB)));
            if work != Work::Plan {
                assert!(line.starts_with(&format!("grid: {} ", work.name())), "{line}");
            }
        }
        let export = check_work(Work::ExportMdp, &scenario, &g, Some(1 << 30)).unwrap_err().to_string();
        assert!(export.contains("needs about 1.6 GiB, more than this machine's 1.0 GiB"), "{export}");
        let methods = [(Mode::ThreeD, Objective::Paper), (Mode::TwoD, Objective::Paper)];
        let need = evaluate_bytes(&scenario, &methods);
        assert_eq!(check_evaluate(&scenario, &methods, Some(need)), Ok(()));
        let e = check_evaluate(&scenario, &methods, Some(need - 1)).unwrap_err();
        assert!(e.to_string().starts_with("grid: evaluate on the MDP of 43659 states (2 plans"), "{e}");
        let need = wind_bytes(&g, 64);
        assert_eq!(check_wind(&g, 64, Some(need)), Ok(()));
        let e = check_wind(&g, 64, Some(need - 1)).unwrap_err();
        assert!(e.to_string().starts_with("grid: the wind of 4851 cells needs about"), "{e}");
    }

    #[test]
    fn the_large_scenario_through_reach_fits_in_2_gib() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/large-101x101x21.toml");
        let scenario = Scenario::from_file(std::path::Path::new(path)).unwrap();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        assert_eq!(g.states(), 101 * 101 * 21 * 9);
        let need = Work::Reach.bytes(&scenario, &g);
        // The DP's ring (5 km cells: 199 rows) is a third of the plan, where the whole history of a 30 h
        // horizon (1 501 rows) would have been 2.6 GB on its own.
        assert!(arrival_bytes(&scenario, &g) * 2 < estimate_bytes(&scenario, &g), "{need}");
        assert!(need < 2 << 30, "{need}");
        assert!(check_work(Work::Reach, &scenario, &g, Some(2 << 30)).is_ok());
    }

    #[test]
    fn a_typo_sized_grid_is_refused_before_anything_is_built() {
        let mut scenario = Scenario::default_scenario();
        (scenario.grid.nx, scenario.grid.ny) = (3001, 3001);
        let g = Geometry::new(&scenario, Mode::ThreeD);
        let e = check(&scenario, &g, Some(24 << 30)).unwrap_err();
        assert!(e.need_bytes > 100 << 30, "{e}");
        assert!(e.to_string().contains("more than this machine's 24.0 GiB"), "{e}");
        // Through the pipeline, on this machine (only where it is known to be too small, so the test
        // never starts building 450 GB).
        if machine_bytes().is_some_and(|m| m < e.need_bytes) {
            let plan = Plan::run(&scenario, Mode::ThreeD, Objective::Paper, Progress::Hidden);
            assert!(matches!(plan, Err(PlanError::TooLarge(_))));
        }
    }
}
