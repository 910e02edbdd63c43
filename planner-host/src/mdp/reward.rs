//! Immediate rewards (maximised).
//!
//! Objective `paper` (Eq. 16–22): the horizontal part is the expectation over the next cell `j` of
//! `0` (j is the goal), `−δt̂` (j is closer to the goal than the current cell), `−2·δt̂` (not closer:
//! equal distance counts as away), `−200` (j is off the grid), with δt̂ the expected hop time in hours
//! (Eq. 17). The vertical part ranks the state's allowed vertical actions by the wind at the layer each
//! one reaches (Eq. 18–19) and adds `ζx·R_x + ζy·R_y` with `R = 0, −5, −10, −15, −20` for rank 1…5
//! (Eq. 20) and `ζx = |Δx|/(|Δx| + |Δy|)` (Eq. 21), all times `solver.vertical_reward_scale`.
//! Choices where the paper is silent: ranks are competition ranks (equal winds share a rank, the next
//! rank skips); the wind ranked is the mean wind of the **current** column at the layer reached (the wind
//! the vehicle meets as it changes altitude during this hop); Δx, Δy are in cells.
//!
//! Objective `time`: `−δt̂` for every hop that stays on the grid and `−200` for one that leaves it, so
//! with γ = 1 the value is minus the expected hours to the goal (plus 200 per failure).

use crate::scenario::Objective;

/// Reward of leaving the grid (absorbing failure).
pub const OFF_GRID: f64 = -200.0;
/// Vertical ranking rewards of rank 1…5 (Eq. 20).
pub const RANK_REWARD: [f64; 5] = [0.0, -5.0, -10.0, -15.0, -20.0];

/// Where a neighbour lies relative to the goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The neighbour is the goal.
    Goal,
    /// Strictly closer to the goal than the current cell.
    Closer,
    /// Not closer.
    Away,
    /// Off the grid.
    OffGrid,
}

/// Horizontal reward of one outcome for a hop of `hop_h` expected hours.
pub fn horizontal(objective: Objective, outcome: Outcome, hop_h: f64) -> f64 {
    match (objective, outcome) {
        (_, Outcome::OffGrid) => OFF_GRID,
        (Objective::Time, _) => -hop_h,
        (Objective::Paper, Outcome::Goal) => 0.0,
        (Objective::Paper, Outcome::Closer) => -hop_h,
        (Objective::Paper, Outcome::Away) => -2.0 * hop_h,
    }
}

/// Competition rank (1 = best) of each candidate, where `better(a, b)` says a is strictly better than b.
/// `None` candidates (not allowed) get no rank.
pub fn ranks(values: &[Option<f64>; 5], better: impl Fn(f64, f64) -> bool) -> [usize; 5] {
    let mut out = [0; 5];
    for (i, vi) in values.iter().enumerate() {
        if let Some(x) = vi {
            out[i] = 1 + values.iter().flatten().filter(|&&y| better(y, *x)).count();
        }
    }
    out
}

/// The "better wind" rule of Eq. 18–19 along one axis, for a goal offset `delta` (goal − here) on it:
/// toward a goal ahead the largest component wins, toward a goal behind the smallest, and on the goal's
/// line the weakest.
pub fn better_along(delta: f64) -> impl Fn(f64, f64) -> bool {
    move |a: f64, b: f64| {
        if delta > 0.0 {
            a > b
        } else if delta < 0.0 {
            a < b
        } else {
            a.abs() < b.abs()
        }
    }
}

/// Vertical rewards of the five vertical actions (Eq. 18–22) from the (east, north) mean wind at the layer
/// each reaches (`None` if not allowed), for goal offsets `dx`, `dy` in cells.
pub fn vertical(winds: &[Option<(f64, f64)>; 5], dx: f64, dy: f64, scale: f64) -> [f64; 5] {
    let east = winds.map(|w| w.map(|(e, _)| e));
    let north = winds.map(|w| w.map(|(_, n)| n));
    let rx = ranks(&east, better_along(dx));
    let ry = ranks(&north, better_along(dy));
    let sum = dx.abs() + dy.abs();
    let (zx, zy) = if sum > 0.0 { (dx.abs() / sum, dy.abs() / sum) } else { (0.0, 0.0) };
    let mut out = [0.0; 5];
    for v in 0..5 {
        if winds[v].is_some() {
            out[v] = scale * (zx * RANK_REWARD[rx[v] - 1] + zy * RANK_REWARD[ry[v] - 1]);
        }
    }
    out
}
