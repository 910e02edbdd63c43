//! How much memory a plan will take, checked before any of it is built.
//!
//! A grid a few times too fine is an easy typo (`nx = 3001` for `301`), and the planner would otherwise
//! spend minutes building a wind field for it before the operating system kills it. [`check`] compares
//! the estimate with the machine's physical memory first and refuses with the numbers.
//!
//! The estimate counts the arrays that live through the whole solve, per state (see [`crate::mdp`] for
//! the layout): movement probabilities and hop times per horizontal action, next layer and reward per
//! action, two value vectors and the policy, the policy-evaluation rows when modified policy iteration
//! is on, and per cell the uncertain wind, its sector masses and the gathered cell values. On the large
//! scenario it is 1.01 GiB against a measured peak RSS of 1.02 GiB.

use crate::grid::Geometry;
use crate::mdp::actions::{ACTIONS, HORIZONTAL};
use crate::scenario::Scenario;
use std::mem::size_of;

/// Bytes per state of the MDP and the solver.
const PER_STATE: usize = HORIZONTAL * (size_of::<[f32; 8]>() + size_of::<f32>()) // prob, hop_h
    + ACTIONS * (size_of::<u8>() + size_of::<f32>()) // next_layer, reward
    + 2 * size_of::<f64>() // value, next
    + size_of::<Option<u8>>(); // policy
/// Bytes per state of the policy-evaluation rows (modified policy iteration only).
const PER_STATE_EVALUATION: usize = size_of::<[f32; 8]>() + size_of::<u8>() + size_of::<f32>();
/// Bytes per cell: the uncertain wind, the MDP's copy of the sector masses, the cell values and their
/// gathered neighbours.
const PER_CELL: usize =
    size_of::<crate::wind::CellWind>() + size_of::<[f64; 8]>() + size_of::<f64>() + size_of::<[f64; 8]>();

/// Estimated peak memory of planning `scenario` on `geometry`, bytes.
pub fn estimate_bytes(scenario: &Scenario, geometry: &Geometry) -> u64 {
    let per_state = PER_STATE + if scenario.solver.evaluation_sweeps > 0 { PER_STATE_EVALUATION } else { 0 };
    (geometry.states() as u64)
        .saturating_mul(per_state as u64)
        .saturating_add((geometry.cells() as u64).saturating_mul(PER_CELL as u64))
}

/// Physical memory of this machine, bytes (`MemTotal` of `/proc/meminfo`); `None` where that cannot
/// be read (then nothing is checked).
pub fn machine_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.trim_start_matches("MemTotal:").trim().trim_end_matches("kB").trim().parse().ok()?;
    kib.checked_mul(1024)
}

/// The plan does not fit in memory.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "grid: the MDP of {states} states needs about {:.1} GiB, more than this machine's {:.1} GiB \
     (reduce grid.nx, grid.ny or grid.nz, or plan in 2d)",
    *need_bytes as f64 / GIB, *have_bytes as f64 / GIB
)]
pub struct TooLarge {
    /// States of the MDP.
    pub states: usize,
    /// The estimate, bytes.
    pub need_bytes: u64,
    /// The machine's physical memory, bytes.
    pub have_bytes: u64,
}

const GIB: f64 = (1u64 << 30) as f64;

/// Refuses a plan whose estimate exceeds `have_bytes` (the machine's memory, if known).
pub fn check(scenario: &Scenario, geometry: &Geometry, have_bytes: Option<u64>) -> Result<(), TooLarge> {
    let need_bytes = estimate_bytes(scenario, geometry);
    match have_bytes {
        Some(have_bytes) if need_bytes > have_bytes => {
            Err(TooLarge { states: geometry.states(), need_bytes, have_bytes })
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{Plan, PlanError, Progress};
    use crate::scenario::{Mode, Objective};

    #[test]
    fn the_estimate_counts_the_layout_and_refuses_what_does_not_fit() {
        let scenario = Scenario::default_scenario();
        let g = Geometry::new(&scenario, Mode::ThreeD);
        // 9·36 + 45·5 + 16 + 2 = 567 bytes a state; 112 + 64 + 8 + 64 = 248 a cell.
        assert_eq!((PER_STATE, PER_CELL), (567, 248));
        assert_eq!(estimate_bytes(&scenario, &g), 38_808 * 567 + 4_851 * PER_CELL as u64);
        let mut mpi = scenario.clone();
        mpi.solver.evaluation_sweeps = 5;
        assert_eq!(estimate_bytes(&mpi, &g) - estimate_bytes(&scenario, &g), 38_808 * 37);
        let need = estimate_bytes(&scenario, &g);
        assert_eq!(check(&scenario, &g, Some(need)), Ok(()));
        assert_eq!(check(&scenario, &g, None), Ok(()), "unknown machine: not checked");
        let e = check(&scenario, &g, Some(need - 1)).unwrap_err();
        assert_eq!((e.states, e.need_bytes, e.have_bytes), (38_808, need, need - 1));
        assert!(e.to_string().starts_with("grid: the MDP of 38808 states needs about 0.0 GiB"), "{e}");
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
