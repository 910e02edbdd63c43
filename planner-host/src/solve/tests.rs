use super::*;
use crate::mdp::actions::{action, LEVEL};
use crate::scenario::{Mode, Objective};
use crate::test_support;

const HOP_H: f64 = 20_000.0 / 5.0 / 3600.0;

/// 3 × 3 cells, goal (2, 1), a uniform 5 m/s wind toward the east with κ = 10⁶, ρ = 0, no thrust: from
/// column x the vehicle drifts east one cell per 20 km / 5 m/s. Closed forms below.
fn tiny(objective: Objective) -> (crate::grid::Geometry, crate::mdp::Mdp, Solution) {
    let s = test_support::tiny(3, 1, [2, 1], 1.0e6, 0.0, 0.0);
    let (g, _, mdp) = test_support::build(&s, Mode::TwoD, objective, 5.0, 270.0);
    let sol = value_iteration(&mdp, s.solver.convergence(objective), None);
    (g, mdp, sol)
}

fn value(g: &crate::grid::Geometry, sol: &Solution, ix: u16, iy: u16) -> f64 {
    sol.value[g.state(g.cell(g.column(ix, iy), 0), 2)] // observed sector E, which has mass 1
}

#[test]
fn time_objective_values_are_minus_expected_hours() {
    let (g, _, sol) = tiny(Objective::Time);
    assert!(sol.converged);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4;
    assert!(close(value(&g, &sol, 1, 1), -HOP_H));
    assert!(close(value(&g, &sol, 0, 1), -2.0 * HOP_H));
    // Rows y = 0 and y = 2 drift off the east edge: −200 for the hop that leaves.
    assert!(close(value(&g, &sol, 2, 0), -200.0));
    assert!(close(value(&g, &sol, 1, 2), -HOP_H - 200.0));
    assert!(close(value(&g, &sol, 0, 0), -2.0 * HOP_H - 200.0));
    assert_eq!(value(&g, &sol, 2, 1), 0.0, "goal is absorbing with value 0");
}

#[test]
fn paper_objective_values_follow_eq16_with_discount() {
    let (g, _, sol) = tiny(Objective::Paper);
    assert!(sol.converged);
    let gamma: f64 = 0.95;
    let close = |a: f64, b: f64| (a - b).abs() < 1e-4;
    // (1,1) → goal: reward 0. (0,1) → (1,1) is closer: −δt̂ + γ·0.
    assert!(close(value(&g, &sol, 1, 1), 0.0));
    assert!(close(value(&g, &sol, 0, 1), -HOP_H));
    // (2,0) leaves the grid: −200. (1,0) → (2,0) is closer to (2,1)? dist² 1 vs 2: yes → −δt̂ + γ(−200).
    assert!(close(value(&g, &sol, 2, 0), -200.0));
    assert!(close(value(&g, &sol, 1, 0), -HOP_H + gamma * -200.0));
    // (0,0) → (1,0): dist² 5 → 2, closer.
    assert!(close(value(&g, &sol, 0, 0), -HOP_H + gamma * (-HOP_H + gamma * -200.0)));
}

#[test]
fn thrust_beats_a_cross_wind_and_the_policy_says_so() {
    // Wind toward the north at 1 m/s, 5 m/s thrust: from (0,1) the best is thrust east (h = 3).
    let s = test_support::tiny(3, 1, [2, 1], 1.0e6, 0.0, 5.0);
    let (g, _, mdp) = test_support::build(&s, Mode::TwoD, Objective::Time, 1.0, 180.0);
    let sol = value_iteration(&mdp, &s.solver.time, None);
    let st = g.state(g.cell(g.column(1, 1), 0), 0); // observed sector N (mass 1)
    assert_eq!(sol.policy[st], Some(action(3, LEVEL) as u8));
    // Ground speed |(5, 1)| with the east neighbour: hop = 20 km / √26 m/s.
    let hop = 20_000.0 / 26f64.sqrt() / 3600.0;
    assert!((sol.value[st] + hop).abs() < 1e-4, "{} vs {}", sol.value[st], -hop);
}

#[test]
fn running_out_of_sweeps_is_reported() {
    let (_, mdp, _) = tiny(Objective::Time);
    let rule = crate::scenario::Convergence { gamma: 1.0, epsilon: 1e-9, max_sweeps: 1 };
    let sol = value_iteration(&mdp, &rule, None);
    assert_eq!(sol.sweeps, 1);
    assert!(!sol.converged);
    assert!(sol.residual >= 1e-9);
}

#[test]
fn modified_policy_iteration_agrees_with_value_iteration() {
    let mut s = crate::scenario::Scenario::default_scenario();
    s.solver.samples = 200;
    let g = crate::grid::Geometry::new(&s, Mode::ThreeD);
    let wind = crate::wind::WindModel::build(&s, &g).unwrap();
    let mdp = crate::mdp::Mdp::build(&s, &g, &wind, Objective::Paper, None);
    // The scenario's own stopping rule: values within ε·γ/(1−γ) of each other.
    let rule = s.solver.paper.clone();
    let vi = value_iteration(&mdp, &rule, None);
    let mpi = modified_policy_iteration(&mdp, &rule, 10, None);
    assert!(vi.converged && mpi.converged);
    assert!(mpi.sweeps < vi.sweeps, "{} vs {}", mpi.sweeps, vi.sweeps);
    let bound = rule.epsilon * rule.gamma / (1.0 - rule.gamma);
    let worst = vi.value.iter().zip(&mpi.value).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst <= bound, "{worst} > {bound}");
    // With the scenario's rule and 3 evaluation sweeps (the README's `--evaluation-sweeps 3`), every
    // state's action is plain value iteration's on this MDP, and the Bellman sweeps are under half.
    let mpi3 = modified_policy_iteration(&mdp, &rule, 3, None);
    assert!(mpi3.converged && 2 * mpi3.sweeps < vi.sweeps, "{} vs {} sweeps", mpi3.sweeps, vi.sweeps);
    let differ = vi.policy.iter().zip(&mpi3.policy).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "states whose action differs with 3 evaluation sweeps");
    // Solved tightly, both give the same policy wherever the best action is not an exact tie.
    let tight = crate::scenario::Convergence { gamma: rule.gamma, epsilon: 1e-10, max_sweeps: 5000 };
    let vi = value_iteration(&mdp, &tight, None);
    let mpi = modified_policy_iteration(&mdp, &tight, 10, None);
    let mut w = mdp.new_cell_values();
    mdp.cell_values(&vi.value, &mut w);
    let mut differ = 0;
    for st in 0..mdp.states() {
        if vi.policy[st] != mpi.policy[st] {
            let (a, b) = (usize::from(vi.policy[st].unwrap()), usize::from(mpi.policy[st].unwrap()));
            let gap = (mdp.q(st, a, &w, rule.gamma).unwrap() - mdp.q(st, b, &w, rule.gamma).unwrap()).abs();
            assert!(gap < 1e-8, "state {st}: actions {a} and {b} differ by {gap}");
            differ += 1;
        }
    }
    assert!(differ * 100 < mdp.states(), "{differ} ties");
}

/// Every value and every action of `backup`'s first 12 sweeps of value iteration against the MDP's own
/// backup ([`crate::mdp::Mdp::best`] on [`crate::mdp::Mdp::cell_values`], the code the sweep ran before
/// the compact copy and the AVX-512 kernel), bit for bit.
fn assert_sweeps_equal_the_mdp_s_own(mdp: &crate::mdp::Mdp, gamma: f64, backup: &mut Backup, what: &str) {
    let n = mdp.states();
    let (mut value, mut next, mut policy) = (vec![0.0; n], vec![0.0; n], vec![None; n]);
    let mut w = mdp.new_cell_values();
    for sweep in 0..12 {
        let residual = backup.sweep(gamma, &value, &mut next, &mut policy);
        mdp.cell_values(&value, &mut w);
        let mut expected_residual = 0.0f64;
        for st in 0..n {
            let (a, q) = mdp.best(st, &w, gamma).map_or((None, 0.0), |(a, q)| (Some(a as u8), q));
            assert_eq!((next[st].to_bits(), policy[st]), (q.to_bits(), a), "{what} sweep {sweep} state {st}");
            expected_residual = expected_residual.max((q - value[st]).abs());
        }
        assert_eq!(residual.to_bits(), expected_residual.to_bits(), "{what} sweep {sweep} residual");
        std::mem::swap(&mut value, &mut next);
    }
}

/// The default scenario at 200 draws, in `mode`, for `objective`.
fn default_mdp(mode: Mode, objective: Objective) -> (crate::scenario::Scenario, crate::mdp::Mdp) {
    let mut s = crate::scenario::Scenario::default_scenario();
    s.solver.samples = 200;
    let g = crate::grid::Geometry::new(&s, mode);
    let wind = crate::wind::WindModel::build(&s, &g).unwrap();
    let mdp = crate::mdp::Mdp::build(&s, &g, &wind, objective, None);
    (s, mdp)
}

/// The compact sweep against the MDP's own backup, in 3D and 2D.
#[test]
fn the_compact_sweep_gives_the_mdp_s_own_backup_bit_for_bit() {
    for mode in [Mode::ThreeD, Mode::TwoD] {
        let (s, mdp) = default_mdp(mode, Objective::Paper);
        let mut backup = Backup::compact(&mdp);
        assert_sweeps_equal_the_mdp_s_own(&mdp, s.solver.paper.gamma, &mut backup, &format!("compact {mode:?}"));
        // Both kinds of row were exercised.
        let (dense, all) = backup.row_counts();
        assert!(dense > 0 && dense < all / 2, "{mode:?}: {dense} dense rows of {all}");
    }
}

/// The AVX2 kernel ([`crate::mdp::sweep::avx2`]) against the MDP's own backup, in 3D and 2D, for both
/// objectives (γ < 1 and γ = 1), also where AVX-512 would run; "skipped" on a CPU without AVX2.
#[test]
fn the_avx2_sweep_gives_the_mdp_s_own_backup_bit_for_bit() {
    for mode in [Mode::ThreeD, Mode::TwoD] {
        for objective in [Objective::Paper, Objective::Time] {
            let (s, mdp) = default_mdp(mode, objective);
            let Some(mut backup) = Backup::avx2(&mdp) else {
                eprintln!("skipped: the CPU lacks AVX2");
                return;
            };
            assert_eq!(backup.kernel_name(), "AVX2 kernel");
            let gamma = s.solver.convergence(objective).gamma;
            assert_sweeps_equal_the_mdp_s_own(&mdp, gamma, &mut backup, &format!("avx2 {mode:?} {objective:?}"));
        }
    }
}

/// The AVX-512 kernel ([`crate::mdp::sweep::avx512`]) against the MDP's own backup, in 3D and 2D, for
/// both objectives (γ < 1 and γ = 1); "skipped" on a CPU without AVX-512, where [`Backup::new`] does
/// not run it.
#[test]
fn the_avx512_sweep_gives_the_mdp_s_own_backup_bit_for_bit() {
    if !crate::mdp::sweep::Isa::Avx512.available() {
        eprintln!("skipped: the CPU lacks AVX-512 F, BW or VL");
        return;
    }
    for mode in [Mode::ThreeD, Mode::TwoD] {
        for objective in [Objective::Paper, Objective::Time] {
            let (s, mdp) = default_mdp(mode, objective);
            let mut backup = Backup::new(&mdp);
            assert_eq!(backup.kernel_name(), "AVX-512 kernel");
            let gamma = s.solver.convergence(objective).gamma;
            assert_sweeps_equal_the_mdp_s_own(&mdp, gamma, &mut backup, &format!("avx512 {mode:?} {objective:?}"));
        }
    }
}
