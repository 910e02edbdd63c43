use super::actions::{action, ACTIONS, HORIZONTAL, LEVEL, VERTICAL};
use super::simd::Simd;
use super::*;
use crate::grid::Geometry;
use crate::scenario::{Mode, Objective, Scenario};
use crate::test_support;
use crate::wind::WindModel;

fn default_with_samples(samples: u32) -> Scenario {
    let mut s = Scenario::default_scenario();
    s.solver.samples = samples;
    s
}

fn build(s: &Scenario, mode: Mode, objective: Objective) -> Mdp {
    let geometry = Geometry::new(s, mode);
    let wind = WindModel::build(s, &geometry).unwrap();
    Mdp::build(s, &geometry, &wind, objective, None)
}

#[test]
fn every_valid_transition_row_sums_to_one() {
    let s = default_with_samples(300);
    let mdp = build(&s, Mode::ThreeD, Objective::Paper);
    let mut rows = 0;
    for st in 0..mdp.states() {
        for h in 0..HORIZONTAL {
            if (0..VERTICAL).any(|v| mdp.is_valid(st, action(h, v))) {
                let total: f64 = mdp.prob[st * HORIZONTAL + h].0.iter().map(|&p| f64::from(p)).sum();
                assert!((total - 1.0).abs() < 1e-5, "state {st} h {h}: {total}");
                rows += 1;
            }
        }
    }
    assert!(rows > mdp.states() * 8, "{rows}");
    // Observation masses at every cell sum to one too.
    for m in &mdp.observation_mass {
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn level_flight_always_allowed_vertical_band_respected() {
    let s = default_with_samples(100);
    let mdp = build(&s, Mode::ThreeD, Objective::Paper);
    let top = mdp.geometry.layers() - 1;
    for st in 0..mdp.states() {
        if mdp.is_terminal(st) {
            assert!((0..ACTIONS).all(|a| !mdp.is_valid(st, a)));
            continue;
        }
        assert!(mdp.is_valid(st, action(0, LEVEL)));
        let (_, iz) = mdp.geometry.cell_parts(mdp.geometry.state_parts(st).0);
        for a in 0..ACTIONS {
            if mdp.is_valid(st, a) {
                let layer = usize::from(mdp.next_layer[st * ACTIONS + a]);
                assert!(layer <= top);
                let v = a % VERTICAL;
                if v > LEVEL {
                    assert!(layer >= iz);
                } else if v < LEVEL {
                    assert!(layer <= iz);
                } else {
                    assert_eq!(layer, iz);
                }
            }
        }
    }
}

#[test]
fn two_d_mode_has_one_layer_and_no_vertical_actions() {
    let s = default_with_samples(100);
    let mdp = build(&s, Mode::TwoD, Objective::Paper);
    assert_eq!(mdp.states(), 21 * 21 * 9);
    assert_eq!(mdp.geometry.layer_alt_m, vec![19_400.0]);
    for st in 0..mdp.states() {
        for a in 0..ACTIONS {
            if a % VERTICAL != LEVEL {
                assert!(!mdp.is_valid(st, a));
            }
        }
    }
}

#[test]
fn platform_limits_remove_actions() {
    let mut s = default_with_samples(50);
    s.platform.thrust_units_max = 1;
    let one_unit = build(&s, Mode::TwoD, Objective::Paper);
    s.platform.umax_mps = 0.0;
    let drift = build(&s, Mode::TwoD, Objective::Paper);
    let st = one_unit.geometry.state(one_unit.geometry.cell(0, 0), 0);
    for h in 1..HORIZONTAL {
        let diagonal = (h - 1) % 2 == 1;
        assert_eq!(one_unit.is_valid(st, action(h, LEVEL)), !diagonal, "h {h}");
        assert!(!drift.is_valid(st, action(h, LEVEL)));
    }
}

#[test]
fn same_seed_same_mdp_whatever_the_thread_count() {
    let s = default_with_samples(200);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let mdp = build(&s, Mode::ThreeD, Objective::Paper);
            let sol = crate::solve::value_iteration(&mdp, &s.solver.paper, None);
            (mdp, sol)
        })
    };
    let (m1, s1) = run(1);
    let (m2, s2) = run(2);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        m1.prob.iter().flat_map(|r| r.0).map(|x| x.to_bits()).collect::<Vec<_>>(),
        m2.prob.iter().flat_map(|r| r.0).map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(bits(&m1.reward), bits(&m2.reward));
    assert_eq!(bits(&m1.hop_h), bits(&m2.hop_h));
    assert_eq!(m1.next_layer, m2.next_layer);
    assert_eq!(
        s1.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        s2.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(s1.policy, s2.policy);
    // And a different seed gives different draws.
    let mut other = s.clone();
    other.solver.seed = 2;
    let m3 = build(&other, Mode::ThreeD, Objective::Paper);
    assert_ne!(bits(&m1.hop_h), bits(&m3.hop_h));
}

#[test]
fn uniform_east_wind_moves_east_with_the_exact_hop_time() {
    // κ huge and ρ = 0: the wind is exactly 5 m/s toward the east.
    let s = test_support::tiny(3, 1, [2, 1], 1.0e6, 0.0, 0.0);
    let (g, _, mdp) = test_support::build(&s, Mode::TwoD, Objective::Time, 5.0, 270.0);
    let st = g.state(g.cell(g.column(0, 1), 0), 2); // observed sector E
    let p = &mdp.prob[st * HORIZONTAL].0;
    assert_eq!(p[2], 1.0);
    let hop_h = 20_000.0 / 5.0 / 3600.0;
    // The sampler resolves directions to one bin (0.35°): cos(0.35°) = 1 − 2e-5.
    assert!((f64::from(mdp.hop_h[st * HORIZONTAL]) - hop_h).abs() < 1e-4);
    assert!((f64::from(mdp.reward[st * ACTIONS + action(0, LEVEL)]) + hop_h).abs() < 1e-4);
}

#[test]
fn paper_rewards_follow_eq16_and_the_vertical_ranking() {
    use super::reward::{horizontal, vertical, Outcome};
    assert_eq!(horizontal(Objective::Paper, Outcome::Goal, 2.0), 0.0);
    assert_eq!(horizontal(Objective::Paper, Outcome::Closer, 2.0), -2.0);
    assert_eq!(horizontal(Objective::Paper, Outcome::Away, 2.0), -4.0);
    assert_eq!(horizontal(Objective::Paper, Outcome::OffGrid, 2.0), -200.0);
    assert_eq!(horizontal(Objective::Time, Outcome::Goal, 2.0), -2.0);
    // Goal 3 cells east, 1 north: ζx = 0.75, ζy = 0.25. East winds 1..5 (rank by largest east),
    // north winds all equal (all share rank 1).
    let winds = [Some((1.0, 0.0)), Some((2.0, 0.0)), Some((3.0, 0.0)), None, Some((5.0, 0.0))];
    let r = vertical(&winds, 3.0, 1.0, 1.0);
    // East ranks: 5→1, 3→2, 2→3, 1→4 → rewards 0, −5, −10, −15 times 0.75.
    assert_eq!(r, [-11.25, -7.5, -3.75, 0.0, 0.0]);
    // Goal straight west (dx < 0): the smallest east component wins; on the line (dy = 0) the weakest |north|.
    let r = vertical(&[Some((-4.0, 2.0)), Some((1.0, -1.0)), None, None, None], -2.0, 0.0, 2.0);
    assert_eq!(r, [0.0, -10.0, 0.0, 0.0, 0.0]);
}

#[test]
fn quadrature_transitions_agree_with_monte_carlo() {
    // A 5 × 5 × 3 grid over the real soundings; Monte Carlo with many draws as the reference.
    let mut s = test_support::small(5, 3, [2, 2], [0, 0]);
    s.solver.samples = 20_000;
    let mc = build(&s, Mode::ThreeD, Objective::Paper);
    s.solver.transitions = crate::scenario::TransitionMethod::Quadrature;
    let quad = build(&s, Mode::ThreeD, Objective::Paper);
    let (mut worst, mut sum, mut n) = (0.0f64, 0.0, 0);
    for st in 0..mc.states() {
        for h in 0..HORIZONTAL {
            if mc.is_valid(st, action(h, LEVEL)) {
                for d in 0..8 {
                    let diff = (f64::from(mc.prob[st * HORIZONTAL + h].0[d])
                        - f64::from(quad.prob[st * HORIZONTAL + h].0[d]))
                    .abs();
                    worst = worst.max(diff);
                    sum += diff;
                    n += 1;
                }
            }
        }
    }
    assert!(worst < 0.06, "max |ΔP| = {worst}");
    assert!(sum / (n as f64) < 0.005, "mean |ΔP| = {}", sum / n as f64);
}

/// The build shares a cell's samplers, node speeds and buffers among its nine states: every state's
/// movement rows are still, bit for bit, those of its own draws made alone (`Draws::new` from its own
/// stream, `Draws::quadrature`), for both transition methods.
#[test]
fn each_state_s_rows_are_those_of_its_own_draws_made_alone() {
    use super::quadrature::Lattice;
    use crate::wind::uncertain::OBSERVATIONS;
    for method in [crate::scenario::TransitionMethod::MonteCarlo, crate::scenario::TransitionMethod::Quadrature] {
        let mut s = test_support::small(5, 3, [2, 2], [0, 0]);
        s.solver.samples = 300;
        s.solver.transitions = method;
        let geometry = Geometry::new(&s, Mode::ThreeD);
        let wind = WindModel::build(&s, &geometry).unwrap();
        let mdp = Mdp::build(&s, &geometry, &wind, Objective::Paper, None);
        let (platform, calm) = (&s.platform, s.platform.calm_wind_mps);
        let lattice = Lattice::new(s.solver.quadrature_points as usize);
        let mut compared = 0;
        for cell in 0..geometry.cells() {
            if geometry.is_goal(geometry.cell_parts(cell).0) {
                continue;
            }
            for o in 0..OBSERVATIONS {
                let here = &wind.cells[cell];
                let draws = match method {
                    crate::scenario::TransitionMethod::MonteCarlo => {
                        let n = s.solver.samples as usize;
                        sampling::Draws::new(here, o, calm, n, &mut sampling::stream(s.solver.seed, cell, o))
                    }
                    crate::scenario::TransitionMethod::Quadrature => {
                        sampling::Draws::quadrature(here, o, calm, &lattice)
                    }
                };
                let st = cell * OBSERVATIONS + o;
                for h in (0..HORIZONTAL).filter(|&h| actions::horizontal_allowed(platform, h)) {
                    let thrust = actions::thrust_mps(platform, h);
                    let (prob, _) = draws.movement_and_hops(thrust, platform.min_ground_speed_mps);
                    let alone = prob.map(|p| (p as f32).to_bits());
                    assert_eq!(mdp.prob[st * HORIZONTAL + h].0.map(f32::to_bits), alone, "{method:?} state {st} h {h}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 1000, "{compared} rows");
    }
}

/// The key count (as built, and in every vector variant the CPU has) equals the plain per-draw count
/// with the flight code's `sector_of`, on random winds and on the boundary cases: exact zeros, exact
/// diagonals and ground speed exactly zero.
#[test]
fn movement_counts_equal_the_per_draw_sector_rule() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // One set of buffers for every trial, as the transition build keeps one a task: each trial finds
    // what the trials before, of other sizes, left in them.
    let mut shared = MovementBuffers::default();
    for trial in 0..200 {
        // Blocks of 256 draws, four at a time: short blocks, and more than one group of four.
        let n = [1, 3, 255, 256, 257, 1000, 1025, 2600][trial % 8];
        let special = [0.0f32, 1.0, -1.0, 2.0, -2.0, 0.5];
        let pick = |rng: &mut rand_chacha::ChaCha8Rng| {
            if rng.random_bool(0.3) {
                special[rng.random_range(0..special.len())]
            } else {
                rng.random_range(-5.0f32..5.0)
            }
        };
        let east: Vec<f32> = (0..n).map(|_| pick(&mut rng)).collect();
        let north: Vec<f32> = (0..n).map(|_| pick(&mut rng)).collect();
        let sector = rng.random_range(0..8u8);
        let draws = sampling::Draws { east, north, mean_mps: nalgebra::Vector2::zeros(), sector };
        let thrust = nalgebra::Vector2::new(f64::from(pick(&mut rng)), f64::from(pick(&mut rng)));
        let mut expected = [0u32; 8];
        for (&e, &nn) in draws.east.iter().zip(&draws.north) {
            let d = policy_runtime::sector_of(e + thrust.x as f32, nn + thrust.y as f32).unwrap_or(sector);
            expected[usize::from(d)] += 1;
        }
        let expected = expected.map(|c| f64::from(c) / n as f64);
        assert_eq!(draws.movement(thrust), expected, "trial {trial}");
        // The inverse speeds, the plain way: per block of 256 draws, per sector key, an `f32` sum in
        // draw order (one key at a time, as the code did before it summed eight keys side by side).
        let floor = [0.1f32, 1.0, 3.0][trial % 3];
        let mut inverse = [0f64; 64];
        for (east, north) in draws.east.chunks(256).zip(draws.north.chunks(256)) {
            for (key, total) in (0..64u8).zip(&mut inverse) {
                let mut sum = 0f32;
                for (&e, &nn) in east.iter().zip(north) {
                    let (ve, vn) = (e + thrust.x as f32, nn + thrust.y as f32);
                    if policy_runtime::sector_key(ve, vn) == key {
                        sum += 1.0 / (ve * ve + vn * vn).sqrt().max(floor);
                    }
                }
                *total += f64::from(sum);
            }
        }
        // Then per movement sector, the keys in order (a key no draw had adds an exact zero).
        let mut hops = [0f64; 8];
        for (key, &x) in (0..64u8).zip(&inverse) {
            hops[usize::from(policy_runtime::sector_of_key(key).unwrap_or(draws.sector)) & 7] += x;
        }
        let hops = hops.map(|x| x / n as f64);
        let (prob, counted_hops) = draws.movement_and_hops(thrust, f64::from(floor));
        assert_eq!(prob, expected, "trial {trial}");
        assert_eq!(counted_hops.map(f64::to_bits), hops.map(f64::to_bits), "trial {trial}: {counted_hops:?} {hops:?}");
        let (prob, counted_hops) = draws.movement_and_hops_with(thrust, f64::from(floor), &mut shared);
        assert_eq!(prob, expected, "trial {trial}, reused buffers");
        assert_eq!(counted_hops.map(f64::to_bits), hops.map(f64::to_bits), "trial {trial}, reused buffers");
        assert_eq!(draws.movement_with(thrust, &mut shared), expected, "trial {trial}, reused buffers");
        for level in Simd::ALL {
            // `None` exactly when the CPU lacks the variant (reported once below): never the baseline again.
            assert_eq!(draws.movement_at(level, thrust).is_some(), level.available(), "{level:?}");
            if let Some(counted) = draws.movement_at(level, thrust) {
                assert_eq!(counted, expected, "trial {trial} ({level:?})");
            }
        }
    }
    for level in Simd::ALL.into_iter().filter(|l| !l.available()) {
        eprintln!("movement_counts_equal_the_per_draw_sector_rule: {level:?} skipped: CPU lacks it");
    }
}

/// An evaluation sweep gives every state exactly `Q(s, policy(s))` of the full MDP, for a policy mixing
/// every allowed action, and 0 for terminal states; and the `W` of its result, as `cell_values` makes
/// it. Its rows made fresh, and made for another policy first and then updated (only the changed states
/// are copied again).
#[test]
fn an_evaluation_sweep_gives_q_of_the_policy_s_action() {
    let s = test_support::small(9, 5, [4, 4], [1, 1]);
    let mdp = build(&s, Mode::ThreeD, Objective::Paper);
    assert!(
        !mdp.geometry().columns().is_multiple_of(evaluation::CELLS),
        "a layer's last evaluation task has fewer cells"
    );
    let values: Vec<f64> = (0..mdp.states()).map(|i| -(((i * 7919) % 101) as f64)).collect();
    let mut w = mdp.new_cell_values();
    mdp.cell_values(&values, &mut w);
    let mixing = |shift: usize| -> Vec<Option<u8>> {
        (0..mdp.states())
            .map(|st| {
                let allowed: Vec<usize> = (0..ACTIONS).filter(|&a| mdp.is_valid(st, a)).collect();
                (!allowed.is_empty()).then(|| allowed[(st + shift) % allowed.len()] as u8)
            })
            .collect()
    };
    let (policy, before) = (mixing(0), mixing(1));
    assert!(policy.iter().any(Option::is_none), "the goal column's states are terminal");
    let changed = policy.iter().zip(&before).filter(|(a, b)| a != b).count();
    assert!(changed > 0 && changed < mdp.states(), "{changed} states change action");
    let mut fresh = PolicyRows::default();
    mdp.policy_rows(&policy, &mut fresh);
    let mut updated = PolicyRows::default();
    mdp.policy_rows(&before, &mut updated);
    mdp.policy_rows(&policy, &mut updated);
    let w0 = mdp.evaluation_w(&values);
    assert!((0..mdp.geometry().cells()).all(|cell| w0.of(cell).to_bits() == w.of(cell).to_bits()), "W of the values");
    for rows in [&fresh, &updated] {
        // Two sweeps, the second from the first's `W` (its zero slots included).
        let (mut w1, mut w2) = (mdp.evaluation_w(&values), mdp.evaluation_w(&values));
        let (mut v1, mut v2) = (vec![f64::NAN; mdp.states()], vec![f64::NAN; mdp.states()]);
        mdp.evaluate(rows, &w0, 0.95, &mut v1, &mut w1);
        mdp.evaluate(rows, &w1, 0.95, &mut v2, &mut w2);
        for (input, output, w_output) in [(&values, &v1, &w1), (&v1, &v2, &w2)] {
            let (mut w_input, mut expected_w) = (mdp.new_cell_values(), mdp.new_cell_values());
            mdp.cell_values(input, &mut w_input);
            mdp.cell_values(output, &mut expected_w);
            for (st, a) in policy.iter().enumerate() {
                let full = a.and_then(|a| mdp.q(st, usize::from(a), &w_input, 0.95)).unwrap_or(0.0);
                assert_eq!(output[st].to_bits(), full.to_bits(), "state {st}");
            }
            for cell in 0..mdp.geometry().cells() {
                assert_eq!(w_output.of(cell).to_bits(), expected_w.of(cell).to_bits(), "W of the result, cell {cell}");
            }
        }
    }
}

/// `W` and both gathered copies, the plain way, on grids whose layers are smaller and larger than
/// `cell_values`' split (a layer of 4 900 cells is split, the 3D grid's of 49 are not).
#[test]
fn cell_values_gather_each_cell_s_neighbours_at_its_own_layer() {
    for (n, nz, mode) in [(70, 1, Mode::TwoD), (7, 5, Mode::ThreeD)] {
        let s = test_support::small(n, nz, [n / 2, n / 2], [1, 1]);
        let mdp = build(&s, mode, Objective::Time);
        let values: Vec<f64> = (0..mdp.states()).map(|i| -(((i * 7919) % 101) as f64) / 7.0).collect();
        let mut w = mdp.new_cell_values();
        mdp.cell_values(&values, &mut w);
        let (geometry, columns) = (mdp.geometry(), mdp.geometry().columns());
        let plain_w = |cell: usize| -> f64 {
            let mass = mdp.observation_mass(cell);
            (0..OBSERVATIONS).map(|o| mass[o] * values[cell * OBSERVATIONS + o]).sum()
        };
        for cell in 0..geometry.cells() {
            let (column, layer) = (cell % columns, cell / columns);
            let expected: [f64; 8] =
                std::array::from_fn(|d| geometry.neighbour(column, d).map_or(0.0, |j| plain_w(layer * columns + j)));
            assert_eq!(w.w[cell].to_bits(), plain_w(cell).to_bits(), "W of cell {cell}");
            assert_eq!(w.gathered[cell].0.map(f64::to_bits), expected.map(f64::to_bits), "cell {cell}");
            let interleaved = [0, 2, 4, 6, 1, 3, 5, 7].map(|d| expected[d].to_bits());
            assert_eq!(w.interleaved[cell].0.map(f64::to_bits), interleaved, "cell {cell}");
        }
    }
}

/// The AVX2 winds of a sector state's draws (`draws_avx2.rs`) against the scalar loop
/// (`sampling::winds_one_at_a_time`), bit for bit: every sector of winds from calm to strong and from
/// concentrated to spread out, random bits and speeds, lengths with a remainder of 0 to 3 draws past
/// the last group of four, and edge bits (all zeros, all ones, the first and last fraction of several
/// knots); "skipped" on a CPU without AVX2, where the scalar loop runs.
#[test]
fn the_avx2_winds_of_a_sector_state_are_the_scalar_loop_s_bit_for_bit() {
    use crate::wind::CellWind;
    use nalgebra::Vector2;
    use rand::{Rng, SeedableRng};
    if !super::draws_avx2::available() {
        eprintln!("skipped: the CPU lacks AVX2");
        return;
    }
    let winds = [
        CellWind::new(Vector2::new(5.0, -3.0), 8.2, 0.2),
        CellWind::new(Vector2::new(0.0, 0.0), 8.2, 0.2),
        CellWind::new(Vector2::new(-20.0, 1.0), 60.0, 0.05),
        CellWind::new(Vector2::new(0.3, 0.2), 0.4, 1.5),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut compared = 0;
    for wind in &winds {
        for k in 0..8 {
            let sampler = wind.sampler(k);
            for n in [0usize, 1, 2, 3, 4, 5, 7, 1000, 1003] {
                let mut bits: Vec<u64> = (0..n).map(|_| rng.random()).collect();
                let mut speeds: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * 40.0).collect();
                if n == 1003 {
                    let mut edge = vec![0, u64::MAX];
                    for j in [0u64, 1, 63, 126, 127] {
                        edge.extend([j << 57, (j << 57) | ((1 << 57) - 1), (j << 57) | (1 << 11)]);
                    }
                    bits[..edge.len()].copy_from_slice(&edge);
                    speeds[..3].copy_from_slice(&[0.0, 1e300, 5e-324]);
                }
                let (mut east, mut north) = (vec![0f32; n], vec![0f32; n]);
                let vector = super::draws_avx2::sector_winds(&sampler, &bits, &speeds, &mut east, &mut north)
                    .expect("the CPU has AVX2");
                let (mut east_1, mut north_1) = (vec![0f32; n], vec![0f32; n]);
                let direction = sampling::Direction::Sector(&sampler);
                let scalar =
                    sampling::winds_one_at_a_time(&direction, &bits, &speeds, &mut east_1, &mut north_1, (0.0, 0.0));
                let what = format!("wind {:?} sector {k} n {n}", wind.mean_mps);
                assert_eq!(
                    (vector.0.to_bits(), vector.1.to_bits()),
                    (scalar.0.to_bits(), scalar.1.to_bits()),
                    "{what}"
                );
                assert_eq!(
                    east.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    east_1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "{what}"
                );
                assert_eq!(
                    north.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    north_1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "{what}"
                );
                compared += n;
            }
        }
    }
    assert_eq!(compared, 4 * 8 * 2025);
}
