//! Value iteration (paper §3.1 and §4.4): `V₀ = 0`; each sweep computes `V_{n+1}(s) = max_a Q(s, a)` from
//! `V_n` for every state at once (synchronous, in parallel with rayon); terminal states stay 0; stop when
//! `max_s |V_{n+1} − V_n| < ε` or after `max_sweeps`. The policy is the argmax of the last sweep (ties to
//! the lowest action index). Running out of sweeps is reported as not converged, never hidden.
//!
//! Every state is computed independently in a fixed order of operations, so the result does not depend
//! on the number of threads.
//!
//! Modified policy iteration (`solver.evaluation_sweeps = m > 0`, used by the large scenario): after
//! every Bellman sweep that has not met the stopping rule, `m` cheap sweeps evaluate the current greedy
//! policy (one action per state instead of 45) before the next Bellman sweep. The stopping rule is
//! unchanged — a full Bellman sweep with `max |T V − V| < ε` — so the result carries the same guarantee,
//! `‖V − V*‖ ≤ ε·γ/(1−γ)`, while far fewer full sweeps are needed. With `m = 0` (the default) this is
//! plain value iteration, the paper's method and the semantics `export-mdp` documents.

mod backup;
pub mod backward;
pub mod hold;
#[cfg(test)]
mod tests;

pub use backup::{extra_bytes as sweep_extra_bytes, Backup, COMPACT_MAX_STATES};

use crate::mdp::Mdp;
use crate::scenario::Convergence;

/// The solved MDP.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Optimal value per state (approximately, within the stopping rule).
    pub value: Vec<f64>,
    /// Greedy action per state; `None` for terminal states.
    pub policy: Vec<Option<u8>>,
    /// Sweeps done.
    pub sweeps: u32,
    /// `max |V_n − V_{n−1}|` of the last sweep.
    pub residual: f64,
    /// Whether the residual fell below ε before the sweep cap.
    pub converged: bool,
    /// γ used.
    pub gamma: f64,
    /// Policy-evaluation sweeps done between Bellman sweeps (0 for plain value iteration).
    pub evaluation_sweeps: u32,
    /// Wall time of the Bellman sweeps, seconds (for reports; not part of the answer).
    pub bellman_seconds: f64,
    /// Wall time of the policy-evaluation sweeps, seconds.
    pub evaluation_seconds: f64,
}

/// Synchronous value iteration; `progress` (if any) advances once per sweep.
pub fn value_iteration(mdp: &Mdp, rule: &Convergence, progress: Option<&indicatif::ProgressBar>) -> Solution {
    modified_policy_iteration(mdp, rule, 0, progress)
}

/// Value iteration with `evaluation` policy-evaluation sweeps after each Bellman sweep (see the module
/// doc); `evaluation = 0` is plain value iteration. `sweeps` counts the Bellman sweeps.
pub fn modified_policy_iteration(
    mdp: &Mdp,
    rule: &Convergence,
    evaluation: u32,
    progress: Option<&indicatif::ProgressBar>,
) -> Solution {
    let states = mdp.states();
    // Written, not `vec![0.0; n]` (fresh zero pages): the first sweep reads `value` and the second
    // writes it, and a zero page read first is faulted in twice, once to read and once to write.
    let mut value = Vec::with_capacity(states);
    value.resize(states, 0.0f64);
    let mut next = Vec::with_capacity(states);
    next.resize(states, 0.0f64);
    let mut policy: Vec<Option<u8>> = vec![None; states];
    let mut backup = Backup::new(mdp);
    let (mut w, mut w_next) = (mdp.evaluation_w(&value), mdp.evaluation_w(&value));
    let mut rows = crate::mdp::PolicyRows::default();
    let mut sweeps = 0;
    let mut evaluations = 0;
    let mut residual = f64::INFINITY;
    let (mut bellman_seconds, mut evaluation_seconds) = (0.0, 0.0);
    while sweeps < rule.max_sweeps {
        let started = std::time::Instant::now();
        residual = backup.sweep(rule.gamma, &value, &mut next, &mut policy);
        std::mem::swap(&mut value, &mut next);
        sweeps += 1;
        bellman_seconds += started.elapsed().as_secs_f64();
        if let Some(bar) = progress {
            bar.set_message(format!("residual {residual:.3e}"));
            bar.inc(1);
        }
        if residual < rule.epsilon {
            break;
        }
        let started = std::time::Instant::now();
        if evaluation > 0 {
            mdp.policy_rows(&policy, &mut rows);
            w = mdp.evaluation_w(&value);
        }
        for _ in 0..evaluation {
            mdp.evaluate(&rows, &w, rule.gamma, &mut next, &mut w_next);
            std::mem::swap(&mut value, &mut next);
            std::mem::swap(&mut w, &mut w_next);
            evaluations += 1;
        }
        evaluation_seconds += started.elapsed().as_secs_f64();
    }
    Solution {
        value,
        policy,
        sweeps,
        residual,
        converged: residual < rule.epsilon,
        gamma: rule.gamma,
        evaluation_sweeps: evaluations,
        bellman_seconds,
        evaluation_seconds,
    }
}
