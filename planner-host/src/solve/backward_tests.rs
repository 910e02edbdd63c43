//! Backward induction against the stationary solver on a static wind, state by state.

use crate::pipeline::{Plan, Progress};
use crate::scenario::{Mode, Objective, Scenario, TimeSpec, TransitionMethod};
use crate::timed_plan::TimedPlan;

/// A 7 × 7 × 3 scenario over the real plains soundings, planned in time over `horizon_h` hours of 1 h
/// bins from the soundings' time (CSV soundings are undated: one valid time, the same wind in every bin),
/// without holding actions across bins (`hold_fraction = 0`): the induction's own policy.
pub(crate) fn timed(horizon_h: f64) -> Scenario {
    let mut s = crate::test_support::small(7, 3, [3, 3], [0, 3]);
    s.solver.transitions = TransitionMethod::Quadrature;
    s.time = Some(TimeSpec {
        bin_h: 1.0,
        horizon_h,
        epoch: Some("1999-05-04T00:00:00Z".into()),
        hold_fraction: 0.0,
        ..Default::default()
    });
    s.validate().unwrap();
    s
}

/// How the first bin's policy departs from the stationary one, by reason.
#[derive(Debug, Default)]
struct Exceptions {
    /// Same action.
    same: usize,
    /// A different action whose stationary Q is within `tie_h` of the stationary optimum: a tie.
    ties: usize,
    /// A state whose stationary value is below `−horizon`: its expected cost (hours, or failures at −200)
    /// is beyond what the horizon can hold, so the terminal cost decides its action.
    beyond_horizon: usize,
    /// Anything else: must not happen.
    unexplained: Vec<usize>,
}

fn compare(plan: &Plan, timed: &[Option<u8>], horizon: f64, tie: f64) -> Exceptions {
    let (static_mdp, value, policy) = (&plan.mdp, &plan.solution.value, &plan.solution.policy);
    let mut w = static_mdp.new_cell_values();
    static_mdp.cell_values(value, &mut w);
    let gamma = plan.solution.gamma;
    let mut e = Exceptions::default();
    for s in 0..static_mdp.states() {
        if policy[s] == timed[s] {
            e.same += 1;
            continue;
        }
        let (Some(a), Some(t)) = (policy[s], timed[s]) else {
            e.unexplained.push(s); // terminal in one and not the other
            continue;
        };
        let best = static_mdp.q(s, usize::from(a), &w, gamma).unwrap();
        let other = static_mdp.q(s, usize::from(t), &w, gamma).unwrap();
        if value[s] < -horizon {
            e.beyond_horizon += 1;
        } else if best - other <= tie {
            e.ties += 1;
        } else {
            e.unexplained.push(s);
        }
    }
    e
}

/// Plans `objective` both ways over `horizon_h` and checks the first three bins state by state; returns
/// the exceptions of bin 0. `tie` is the tie tolerance in the objective's units, `beyond` the stationary
/// value below which a state's cost is beyond the horizon.
fn first_bins_match(objective: Objective, horizon_h: f64, tie: f64, beyond: f64, values: bool) -> Exceptions {
    let scenario = timed(horizon_h);
    let mut stationary = scenario.clone();
    stationary.time = None;
    let plan = Plan::run(&stationary, Mode::ThreeD, objective, Progress::Hidden).unwrap();
    assert!(plan.solution.converged);
    let tp = TimedPlan::run(&scenario, Mode::ThreeD, objective, Progress::Hidden).unwrap();
    assert_eq!(tp.mdp.distinct(), 1, "identical bin winds share one MDP");
    assert_eq!(tp.policy.bins(), horizon_h as usize);
    assert!(tp.policy.converged());
    let states = plan.mdp.states();
    let mut first = None;
    for b in 0..3 {
        let e = compare(&plan, &tp.policy.policy[b], beyond, tie);
        assert!(e.unexplained.is_empty(), "bin {b}: states {:?} differ without a tie or the horizon", e.unexplained);
        assert!(e.ties <= states / 50, "bin {b}: {e:?}");
        assert!(e.same + e.ties + e.beyond_horizon == states);
        eprintln!("{objective:?} over {horizon_h} h, bin {b}: {e:?}");
        first.get_or_insert(e);
    }
    // The values of the states that arrive well within the horizon agree to the tie tolerance.
    for s in (0..states).filter(|_| values) {
        let v = plan.solution.value[s];
        if v > beyond / 2.0 {
            assert!((tp.policy.value[0][s] - v).abs() <= tie, "state {s}: {} vs {v}", tp.policy.value[0][s]);
        }
    }
    first.unwrap()
}

#[test]
fn a_static_wind_over_a_long_horizon_gives_the_stationary_time_policy_in_the_first_bins() {
    // Objective time: values are minus expected hours (−200 per failure). The stationary values are
    // within a few ε of the fixed point and the per-bin fixed points within ε of theirs (ε = 0.001 h);
    // 0.01 h (36 s) separates a tie from a real preference. Over 150 h no state of this grid is beyond
    // the horizon, so every state must match but ties.
    let e = first_bins_match(Objective::Time, 150.0, 0.01, -150.0, true);
    assert_eq!(e.beyond_horizon, 0, "{e:?}");
    assert!(e.same >= 1323 - 1323 / 50, "{e:?}");
}

#[test]
fn a_static_wind_gives_the_stationary_paper_policy_in_the_first_bins() {
    // Objective paper, γ = 0.95 per hop: after 150 one-hour bins the terminal −200 weighs at most
    // 200·0.95^n for the n hops that fit; ε = 0.01 so ties are within 0.1.
    let e = first_bins_match(Objective::Paper, 150.0, 0.1, -150.0, true);
    assert!(e.same >= 1323 * 9 / 10, "{e:?}");
}

#[test]
fn a_short_horizon_changes_only_the_states_it_cannot_hold() {
    // 6 h: states whose expected time exceeds what fits before the terminal cost act on the deadline.
    // (Measured: 228 of the 1323 states differ in bin 0, every one with a stationary value below −6 h.)
    // Their values differ too (the chance of missing the deadline costs −200), so only the policy is
    // compared.
    let e = first_bins_match(Objective::Time, 6.0, 0.01, -6.0, false);
    assert!(e.beyond_horizon > 0, "a 6 h horizon must bind somewhere: {e:?}");
}

/// `Q_b(s, a)` of the time-aware Bellman equation of docs/architecture.md §12, evaluated directly from
/// the public chain of each bin's MDP (`Step::expect`, `observation_mass`), not through the solver's
/// fixed parts: `(1 − f)·[R + γ·E W_{b+k}] + f·[R + γ·E W_{b+k+1}]`, past the horizon −200 for every
/// state under `beyond_horizon = "fail"`, the goal's too (an arrival after the horizon has failed), and
/// the stored terminal values under `"continue"`. `None` where `a` is not allowed.
pub(crate) fn q_direct(tp: &TimedPlan, b: usize, s: usize, a: usize, gamma: f64) -> Option<f64> {
    let bins = tp.policy.bins();
    let fail = tp.scenario.time.as_ref().unwrap().beyond_horizon == crate::scenario::BeyondHorizon::Fail;
    let value_of = |c: usize, cell: usize| -> f64 {
        let mdp = tp.mdp.mdp(c.min(bins - 1));
        let mass = mdp.observation_mass(cell);
        (0..9)
            .map(|o| {
                let s = cell * 9 + o;
                let v = match (c >= bins, fail) {
                    (true, true) => -200.0,
                    (true, false) => tp.policy.terminal[s],
                    (false, _) => tp.policy.value[c][s],
                };
                mass[o] * v
            })
            .sum()
    };
    let step = tp.mdp.mdp(b).step(s, a)?;
    let x = f64::from(step.hop_h) / tp.mdp.bins.bin_h;
    let (k, f) = (x.floor() as usize, x - x.floor());
    let r = f64::from(step.reward);
    let q0 = r + gamma * step.expect(|j| value_of(b + k, j));
    let q1 = r + gamma * step.expect(|j| value_of(b + k + 1, j));
    Some((1.0 - f) * q0 + f * q1)
}

/// `max_a Q_b(s, a)` of [`q_direct`] and its first maximiser.
pub(crate) fn bellman(tp: &TimedPlan, b: usize, s: usize, gamma: f64) -> Option<(u8, f64)> {
    let mut best: Option<(u8, f64)> = None;
    for a in 0..crate::mdp::actions::ACTIONS {
        let Some(q) = q_direct(tp, b, s, a, gamma) else { continue };
        if best.is_none_or(|(_, v)| q > v) {
            best = Some((a as u8, q));
        }
    }
    best
}

/// `small` (a grid and its starts) moved to Utqiagvik over the IGRA2 soundings of 2010-06-01 00 and 12
/// UTC, planned in time over 12 h in bins of `bin_h` hours, quadrature transitions.
fn igra2_series(mut s: Scenario, bin_h: f64) -> Scenario {
    s.grid.center_lat_deg = 71.2889;
    s.grid.center_lon_deg = -156.7833;
    s.wind.soundings = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/USM00070026-data.txt").into();
    s.wind.format = Some(crate::scenario::WindFormat::Igra2);
    s.wind.stations.clear();
    s.solver.transitions = TransitionMethod::Quadrature;
    s.time = Some(TimeSpec {
        bin_h,
        horizon_h: 12.0,
        epoch: None,
        valid_times: vec!["2010-06-01T00:00:00Z".into(), "2010-06-01T12:00:00Z".into()],
        ..Default::default()
    });
    s.validate().unwrap();
    s
}

#[test]
fn on_the_igra2_series_every_bin_satisfies_the_time_aware_bellman_equation() {
    // A 5 × 5 × 3 grid at Utqiagvik over the 00 and 12 UTC soundings. Bins of 0.25 h make most hops
    // cross one or more bins (k ≥ 1), bins of 3 h keep them inside (k = 0, the within-bin fixed point).
    for (bin_h, objective) in [(0.25, Objective::Time), (3.0, Objective::Time), (3.0, Objective::Paper)] {
        let s = igra2_series(crate::test_support::small(5, 3, [2, 2], [0, 2]), bin_h);
        let tp = TimedPlan::run(&s, Mode::ThreeD, objective, Progress::Hidden).unwrap();
        assert_eq!(tp.mdp.distinct(), tp.policy.bins(), "the wind changes in every bin");
        assert!(tp.policy.converged());
        let rule = s.solver.convergence(objective);
        let states = tp.mdp.states();
        let mut crossing = 0;
        for b in 0..tp.policy.bins() {
            for st in 0..states {
                let direct = bellman(&tp, b, st, rule.gamma);
                let v = tp.policy.value[b][st];
                match direct {
                    None => assert_eq!((tp.policy.policy[b][st], v), (None, 0.0)),
                    Some((_, q)) => {
                        // Within a bin the values are a fixed point to the stopping rule's ε.
                        assert!((q - v).abs() <= rule.epsilon, "{bin_h} h, bin {b}, state {st}: {q} vs {v}");
                        let a = usize::from(tp.policy.policy[b][st].unwrap());
                        let step = tp.mdp.mdp(b).step(st, a).unwrap();
                        crossing += usize::from(f64::from(step.hop_h) >= bin_h);
                    }
                }
            }
        }
        if bin_h < 1.0 {
            assert!(crossing > 0, "some hops cross a whole bin");
        }
    }
}

#[test]
fn beyond_the_horizon_continue_on_a_static_wind_gives_the_stationary_policy_in_every_bin() {
    // With the last bin's stationary values as the terminal, a static wind has the stationary fixed
    // point in every bin: no state acts on a deadline, so every bin matches but ties (no state is
    // "beyond the horizon": the threshold −1e9 classes none so).
    let mut scenario = timed(6.0);
    scenario.time.as_mut().unwrap().beyond_horizon = crate::scenario::BeyondHorizon::Continue;
    let mut stationary = scenario.clone();
    stationary.time = None;
    let plan = Plan::run(&stationary, Mode::ThreeD, Objective::Time, Progress::Hidden).unwrap();
    let tp = TimedPlan::run(&scenario, Mode::ThreeD, Objective::Time, Progress::Hidden).unwrap();
    for b in 0..tp.policy.bins() {
        let e = compare(&plan, &tp.policy.policy[b], -1e9, 0.01);
        assert!(e.unexplained.is_empty() && e.beyond_horizon == 0, "bin {b}: {e:?}");
        assert!(e.ties <= 1323 / 50, "bin {b}: {e:?}");
    }
    // And the deadline's effect under "fail" is real on this grid (the control: 228 states differ).
    let fail = TimedPlan::run(&timed(6.0), Mode::ThreeD, Objective::Time, Progress::Hidden).unwrap();
    assert!(compare(&plan, &fail.policy.policy[0], -6.0, 0.01).beyond_horizon > 100);
}

/// The AVX2 kernel ([`crate::mdp::sweep`]) against [`Mdp::best_affine`] on the sweeps of real bins: the
/// IGRA2 series (a wind that changes in every bin) in 3D and 2D, with bins of 0.25 h (most hops cross a
/// bin: weights 0) and 3 h (within the bin: weights γ·(1 − f)), both objectives; every bin, three sweeps
/// from the value the induction started it from and one with constants of −0 and weights of 0, every
/// value, action and residual bit for bit.
/// "skipped" on a CPU without AVX2.
#[test]
fn the_avx2_kernel_sweeps_a_bin_as_best_affine_does() {
    use super::{affine_sweep, cell_values_of, Backup, FixedParts};
    use crate::mdp::actions::{ACTIONS, HORIZONTAL};
    if !crate::mdp::sweep::Isa::Avx2.available() {
        eprintln!("skipped: the CPU lacks AVX2");
        return;
    }
    let cases = [
        (Mode::ThreeD, 0.25, Objective::Time),
        (Mode::ThreeD, 3.0, Objective::Time),
        (Mode::ThreeD, 3.0, Objective::Paper),
        (Mode::TwoD, 1.0, Objective::Paper),
    ];
    let (mut weightless, mut weighted, mut ties) = (0usize, 0usize, 0usize);
    for (mode, bin_h, objective) in cases {
        let s = igra2_series(crate::test_support::small(7, 3, [2, 2], [0, 3]), bin_h);
        let tp = TimedPlan::run(&s, mode, objective, Progress::Hidden).unwrap();
        let gamma = s.solver.convergence(objective).gamma;
        let w = cell_values_of(&tp.mdp, &tp.policy);
        let bins = tp.policy.bins();
        for b in 0..bins {
            let mdp = tp.mdp.mdp(b);
            let states = mdp.states();
            let backup = Backup { mdp, b, w: &w, bin_h, gamma };
            let mut constant = vec![[0.0; ACTIONS]; states];
            let mut coef = vec![[0.0; HORIZONTAL]; states];
            for st in 0..states {
                backup.fixed_part(st, &mut constant[st], &mut coef[st]);
            }
            weightless += coef.iter().flatten().filter(|c| **c == 0.0).count();
            weighted += coef.iter().flatten().filter(|c| **c != 0.0).count();
            // Beside the real terms, constants of −0 with weights of 0: `best_affine` takes the future as
            // +0 there, so every Q is −0 + (+0) = +0, where a product 0·future of −0 would keep the −0.
            let (minus_zero, zero) = (vec![[-0.0; ACTIONS]; states], vec![[0.0; HORIZONTAL]; states]);
            let signed = FixedParts { constant: &minus_zero, coef: &zero };
            let terms = FixedParts { constant: &constant, coef: &coef };
            let start = if b + 1 < bins { tp.policy.value[b + 1].clone() } else { tp.policy.terminal.clone() };
            let (mut value, mut own) = (start, mdp.new_cell_values());
            for (sweep, terms) in [terms, terms, terms, signed].into_iter().enumerate() {
                mdp.cell_values(&value, &mut own);
                let (mut v_plain, mut p_plain) = (vec![0.0; states], vec![None; states]);
                let (mut v_kernel, mut p_kernel) = (vec![0.0; states], vec![None; states]);
                let r_plain = affine_sweep(mdp, &own, terms, &value, &mut v_plain, &mut p_plain, false);
                let r_kernel = affine_sweep(mdp, &own, terms, &value, &mut v_kernel, &mut p_kernel, true);
                let at = format!("{mode:?} {bin_h} h {objective:?}, bin {b}, sweep {sweep}");
                assert_eq!(r_kernel.to_bits(), r_plain.to_bits(), "residual, {at}");
                for st in 0..states {
                    assert_eq!(v_kernel[st].to_bits(), v_plain[st].to_bits(), "value of state {st}, {at}");
                    assert_eq!(p_kernel[st], p_plain[st], "action of state {st}, {at}");
                }
                // Exact ties between actions, which the lowest-index rule decides.
                ties += (0..states)
                    .filter(|&st| {
                        let Some(a) = p_plain[st] else { return false };
                        (0..ACTIONS).any(|o| {
                            o > usize::from(a)
                                && mdp.is_valid(st, o)
                                && backup_q(mdp, &own, &constant[st], &coef[st], st, o) == Some(v_plain[st])
                        })
                    })
                    .count();
                if sweep < 3 {
                    value = v_plain;
                }
            }
        }
    }
    // Both kinds of weight and some ties were met, so every path of the kernel was compared.
    assert!(weightless > 0 && weighted > 0, "weights: {weightless} zero, {weighted} non-zero");
    assert!(ties > 0, "no exact tie met");
}

/// `constant[a] + coef[h]·future` of one action, as [`Mdp::best_affine`] computes it.
fn backup_q(
    mdp: &crate::mdp::Mdp,
    own: &crate::mdp::CellValues,
    constant: &[f64; crate::mdp::actions::ACTIONS],
    coef: &[f64; crate::mdp::actions::HORIZONTAL],
    s: usize,
    a: usize,
) -> Option<f64> {
    // `best_affine` of the state with every other action's constant −∞: the one action's own Q.
    let mut only = [f64::NEG_INFINITY; crate::mdp::actions::ACTIONS];
    only[a] = constant[a];
    mdp.best_affine(s, own, &only, coef).map(|(_, q)| q)
}
