//! Holding actions across bins (docs/architecture.md §12): after the backward induction, each bin
//! keeps the action the state had in the bin before whenever that action is within a fraction of the
//! bin's best value, so the time-sliced table changes only where the plan really does.
//!
//! Why: the induction's argmax picks, among actions whose Q values are equal or nearly so, whichever
//! the arithmetic favours in that bin. Near the horizon many states cannot arrive in the time left and
//! several of their actions are worth nearly the same; under a changing wind many states have two or
//! three actions within minutes of each other. Those flips carry almost no value, but each one is an
//! entry of the time-sliced table (`compile::sliced`). Holding the earlier action removes them.
//!
//! The rule, for bins `b = 1 … bins − 1` in order (bin 0 is the induction's own): with `a⁻` the action
//! the state flies in bin `b − 1` (already held), `Q_b` the induction's Q values of bin `b` (the module
//! doc of [`super::backward`], on the stored values of every bin) and `Q* = max_a Q_b(s, a)`,
//! keep `a⁻` if `Q_b(s, a⁻) ≥ Q* − fraction·|Q*|`, else take the induction's action.
//!
//! Relative, because the values' scale differs by orders of magnitude between states: a state 5 h
//! from the goal (value −5 under objective `time`) may give up 6 minutes at `fraction = 0.02`, a state
//! that fails at the horizon (about −200) 4 hours, which for it are noise on a lost flight. Unit-free,
//! so one setting serves both objectives.
//!
//! What it costs: every decision gives up at most `fraction·|Q*|` against the optimal continuation, so
//! the held policy's expected value is within `fraction·|V|` per decision still to come of the optimum
//! (a bound, loose: the loss does not add up where the held and the best action lead to the same
//! states); `fraction = 0` only resolves exact ties and changes no value. `evaluate` measures the actual
//! cost. The values the [`TimePolicy`] stores stay the optimal ones.

use super::backward::{cell_values_of, Backup, TimePolicy};
use crate::mdp::timed::TimedMdp;
use rayon::prelude::*;

/// How many states holding changed, per bin (bin 0 always 0).
pub type Held = Vec<usize>;

/// Applies the rule of the module doc to `policy` in place; returns, per bin, the states whose action
/// it changed from the induction's. `fraction` is dimensionless, finite and ≥ 0 (the scenario's
/// `time.hold_fraction`, validated there).
pub fn hold_actions(timed: &TimedMdp, policy: &mut TimePolicy, fraction: f64) -> Held {
    let bins = policy.bins();
    let w = cell_values_of(timed, policy);
    let bin_h = policy.bin_s / 3600.0;
    let mut held = vec![0; bins];
    for b in 1..bins {
        let backup = Backup { mdp: timed.mdp(b), b, w: &w, bin_h, gamma: policy.gamma };
        let (before, now) = policy.policy.split_at_mut(b);
        let before = &before[b - 1];
        held[b] = now[0]
            .par_iter_mut()
            .enumerate()
            .with_min_len(512)
            .map(|(s, action)| {
                let (Some(previous), Some(chosen)) = (before[s], *action) else { return 0 };
                if previous == chosen {
                    return 0;
                }
                let q = backup.q_all(s);
                let Some(q_previous) = q[usize::from(previous)] else { return 0 };
                let best = q.into_iter().flatten().fold(f64::NEG_INFINITY, f64::max);
                if q_previous >= best - fraction * best.abs() {
                    *action = Some(previous);
                    1
                } else {
                    0
                }
            })
            .sum();
    }
    held
}

#[cfg(test)]
#[path = "hold_tests.rs"]
mod tests;
