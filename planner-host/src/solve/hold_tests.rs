//! Holding actions across bins on a real plan: the 7 × 7 × 3 plains grid over a 6 h horizon, where the
//! deadline makes many states change their action from bin to bin. Every Q value is computed directly
//! from the bins' chains (`backward::tests::q_direct`), not through the solver's backup.

use crate::pipeline::Progress;
use crate::scenario::{Mode, Objective};
use crate::solve::backward::backward_induction;
use crate::solve::backward::tests::{q_direct, timed};
use crate::timed_plan::TimedPlan;

/// A plan with holding at `fraction`.
fn plan(fraction: f64, objective: Objective) -> TimedPlan {
    let mut s = timed(6.0);
    s.time.as_mut().unwrap().hold_fraction = fraction;
    TimedPlan::run(&s, Mode::ThreeD, objective, Progress::Hidden).unwrap()
}

/// The induction's own policy of `tp`'s MDPs, before any holding.
fn induction(tp: &TimedPlan, objective: Objective) -> Vec<Vec<Option<u8>>> {
    let rule = tp.scenario.solver.convergence(objective);
    let beyond = tp.scenario.time.as_ref().unwrap().beyond_horizon;
    backward_induction(&tp.mdp, rule, tp.scenario.solver.evaluation_sweeps, beyond, None).policy
}

/// `(Q of a, max Q)` of bin `b`, state `s`, directly from the chain.
fn q_and_best(tp: &TimedPlan, b: usize, s: usize, a: u8, gamma: f64) -> (f64, f64) {
    let best = (0..crate::mdp::actions::ACTIONS)
        .filter_map(|x| q_direct(tp, b, s, x, gamma))
        .fold(f64::NEG_INFINITY, f64::max);
    (q_direct(tp, b, s, usize::from(a), gamma).unwrap(), best)
}

/// States whose action differs from the bin before, summed over bins.
fn changes(tp: &TimedPlan) -> usize {
    let p = &tp.policy.policy;
    (1..p.len()).map(|b| p[b].iter().zip(&p[b - 1]).filter(|(x, y)| x != y).count()).sum()
}

#[test]
#[allow(clippy::needless_range_loop)] // (b, s) index four parallel policies and the Q of each state
fn holding_keeps_the_earlier_action_exactly_when_it_is_within_the_fraction() {
    // Both directions of the rule, state by state in every bin: a state that changes its action had no
    // earlier action within the fraction (up to rounding: the solver's backup and the direct chain sum
    // in different orders, so a margin of 1e-9 of the value separates them), and one that holds it had.
    let fraction = 0.02;
    for objective in [Objective::Time, Objective::Paper] {
        let free = plan(0.0, objective);
        let held = plan(fraction, objective);
        let raw = induction(&held, objective);
        let gamma = held.policy.gamma;
        assert_eq!(held.policy.policy[0], raw[0], "bin 0 is the induction's own");
        assert_eq!(held.policy.value, free.policy.value, "the stored values stay the optimal ones");
        let mut holds = 0;
        for b in 1..held.policy.bins() {
            for s in 0..held.mdp.states() {
                let (Some(now), Some(before)) = (held.policy.policy[b][s], held.policy.policy[b - 1][s]) else {
                    continue;
                };
                let (q_before, best) = q_and_best(&held, b, s, before, gamma);
                let slack = fraction * best.abs();
                let margin = 1e-9 * best.abs().max(1.0);
                if now != before {
                    assert!(q_before < best - slack + margin, "{objective:?} bin {b} state {s} could have held");
                    assert_eq!(Some(now), raw[b][s], "a change is the induction's action");
                } else if raw[b][s] != Some(now) {
                    assert!(q_before >= best - slack - margin, "{objective:?} bin {b} state {s} held too far");
                    holds += 1;
                }
            }
        }
        assert_eq!(holds, held.held.iter().sum::<usize>(), "the reported count is the states held");
        assert!(holds > 0, "{objective:?}: holding must act on this grid");
        assert!(changes(&held) < changes(&free), "{objective:?}: {} vs {}", changes(&held), changes(&free));
        eprintln!("{objective:?}: changes {} → {} at fraction {fraction}", changes(&free), changes(&held));
    }
}

#[test]
fn a_zero_fraction_keeps_every_action_optimal() {
    // Holding at 0 only chooses among exact ties, so every bin's action is still a maximiser of Q (to
    // the rounding between the solver's backup and the direct chain).
    let free = plan(0.0, Objective::Time);
    let gamma = free.policy.gamma;
    for b in 0..free.policy.bins() {
        for s in 0..free.mdp.states() {
            let Some(a) = free.policy.policy[b][s] else { continue };
            let (q, best) = q_and_best(&free, b, s, a, gamma);
            assert!(q >= best - 1e-9 * best.abs().max(1.0), "bin {b} state {s}: {q} < {best}");
        }
    }
}
