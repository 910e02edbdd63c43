//! Unit tests of `compile` on a small scenario (7 × 7 cells, 3 layers, few samples), so they run in
//! well under a second; the default scenario is cross-checked in the `tests` crate.

use super::*;
use crate::pipeline::Progress;
use crate::scenario::{Mode, Objective, Scenario};
use policy_runtime::{unpack_entry, Ballonet, Observation, Position};

fn small_scenario() -> Scenario {
    let mut s = crate::test_support::small(7, 3, [3, 3], [1, 5]);
    s.solver.samples = 40;
    s.validate().unwrap();
    s
}

fn small_plan(mode: Mode) -> Plan {
    Plan::run(&small_scenario(), mode, Objective::Paper, Progress::Hidden).unwrap()
}

#[test]
fn table_holds_the_policy_and_the_inputs() {
    for mode in [Mode::TwoD, Mode::ThreeD] {
        let plan = small_plan(mode);
        let compiled = compile(&plan).unwrap();
        let policy = Policy::from_bytes(&compiled.bytes).unwrap();
        let t = policy.table();
        assert_eq!(t.grid, plan.geometry.grid);
        assert_eq!(t.goal, (3, 3));
        assert_eq!(t.min_wind_mps, 0.5);
        assert_eq!(t.min_wind_mps, min_wind_mps(&plan));
        assert_eq!(compiled.states, plan.geometry.states());
        assert_eq!(compiled.alphabet_len, t.alphabet.len());
        assert_eq!(compiled.bits_per_entry, bits_for(t.alphabet.len()));
        assert_eq!(compiled.crc32, policy.crc32());
        assert_eq!(compiled.fingerprint, t.fingerprint);
        let expected_fp =
            fingerprint::fingerprint(&plan.scenario, mode, Objective::Paper, plan.wind.source.fingerprint_bytes());
        assert_eq!(Ok(compiled.fingerprint), expected_fp);
        // Alphabet: station keeping first, then strictly ascending actions, each the canonical command.
        assert_eq!(t.alphabet[0], Command::STATION_KEEPING);
        let actions: Vec<u8> = t.alphabet.iter().skip(1).map(|c| c.action).collect();
        assert!(actions.windows(2).all(|w| w[0] < w[1]), "{actions:?}");
        for c in t.alphabet.iter().skip(1) {
            assert_eq!(Some(*c), Command::from_action(c.action));
        }
        // Every state's stored command is the host's action, or station keeping at the goal.
        for (state, action) in plan.solution.policy.iter().enumerate() {
            let entry = unpack_entry(t.entries, t.bits_per_entry, state).unwrap();
            let stored = t.alphabet[usize::from(entry)];
            match action {
                Some(a) => assert_eq!(stored.action, *a, "state {state}"),
                None => assert_eq!(stored, Command::STATION_KEEPING, "state {state}"),
            }
        }
        // Every action in the alphabet is used by some state (no dead commands).
        let used: std::collections::BTreeSet<u8> = plan.solution.policy.iter().flatten().copied().collect();
        assert_eq!(actions, used.into_iter().collect::<Vec<_>>());
        if mode == Mode::TwoD {
            assert!(t.alphabet.iter().all(|c| c.ballonet == Ballonet::Hold), "2D has no vertical actions");
        }
    }
}

#[test]
fn goal_decides_station_keeping() {
    let plan = small_plan(Mode::ThreeD);
    let compiled = compile(&plan).unwrap();
    let policy = Policy::from_bytes(&compiled.bytes).unwrap();
    let obs = Observation {
        position: Position::LatLon {
            lat_deg: plan.scenario.grid.center_lat_deg,
            lon_deg: plan.scenario.grid.center_lon_deg,
        },
        alt_m: plan.scenario.grid.station_alt_m as f32,
        wind_east_mps: 3.0,
        wind_north_mps: -1.0,
    };
    assert_eq!(policy.decide(&obs), Ok(Command::STATION_KEEPING));
    let d = crate::report::Decision::new(&policy, &obs).unwrap();
    assert!(d.goal && d.command.station_keeping && d.entry == 0);
    assert_eq!((d.cell, d.layer, d.observation), ([3, 3], 1, 2));
}

#[test]
fn compiling_twice_is_byte_identical() {
    let plan = small_plan(Mode::ThreeD);
    assert_eq!(compile(&plan).unwrap(), compile(&plan).unwrap());
    assert_eq!(compile(&plan).unwrap(), compile(&small_plan(Mode::ThreeD)).unwrap());
}

#[test]
fn mode_and_objective_change_the_fingerprint() {
    let a = compile(&small_plan(Mode::TwoD)).unwrap();
    let b = compile(&small_plan(Mode::ThreeD)).unwrap();
    let c = compile(&Plan::run(&small_scenario(), Mode::TwoD, Objective::Time, Progress::Hidden).unwrap()).unwrap();
    assert_ne!(a.fingerprint, b.fingerprint);
    assert_ne!(a.fingerprint, c.fingerprint);
}

#[test]
fn inconsistent_policies_are_rejected() {
    let plan = small_plan(Mode::TwoD);
    let goal_state = plan.geometry.column(3, 3) * 9 + 5;
    let other_state = plan.geometry.column(0, 6) * 9 + 2;

    let mut p = small_plan(Mode::TwoD);
    p.solution.policy.pop();
    assert_eq!(compile(&p), Err(CompileError::PolicyLength { expected: 441, found: 440 }));

    let mut p = small_plan(Mode::TwoD);
    p.solution.policy[goal_state] = Some(7);
    let e = compile(&p).unwrap_err();
    assert!(matches!(e, CompileError::ActionAtGoal { action: 7, .. }), "{e}");
    assert!(e.to_string().contains("cell (3, 3), layer 0, observation 5"), "{e}");

    let mut p = small_plan(Mode::TwoD);
    p.solution.policy[other_state] = None;
    let e = compile(&p).unwrap_err();
    assert_eq!(
        e,
        CompileError::MissingAction { at: StateAt { state: other_state, ix: 0, iy: 6, iz: 0, observation: 2 } }
    );

    let mut p = small_plan(Mode::TwoD);
    p.solution.policy[other_state] = Some(45);
    assert!(matches!(compile(&p), Err(CompileError::BadAction { action: 45, .. })));
}

#[test]
fn summary_counts_every_state_once() {
    let plan = small_plan(Mode::ThreeD);
    let compiled = compile(&plan).unwrap();
    let policy = Policy::from_bytes(&compiled.bytes).unwrap();
    let s = crate::report::TableSummary::new(&policy, compiled.bytes.len());
    assert_eq!(s.alphabet.iter().map(|a| a.states).sum::<usize>(), compiled.states);
    // The goal column: 3 layers × 9 observations (8 sectors and calm) of station keeping.
    assert_eq!(s.alphabet[0].states, 27);
    assert!(s.alphabet.iter().all(|a| a.states > 0));
    assert_eq!(s.size_bytes, compiled.bytes.len());
    assert_eq!(s.crc32, compiled.crc32);
    assert_eq!(s.fingerprint, fingerprint::hex(&compiled.fingerprint));
    assert_eq!(s.alphabet_len, compiled.alphabet_len);
}

/// The calm-wind threshold is the scenario's: the plan is solved with it, the table stores it, the
/// runtime applies it at exactly that speed (below it the calm observation's entry), and it is part of
/// the fingerprint (the plan changes with it). Impossible values name the setting.
#[test]
fn the_calm_wind_threshold_is_the_scenarios() {
    let plan = small_plan(Mode::ThreeD);
    let default = compile(&plan).unwrap();
    let mut scenario = small_scenario();
    scenario.set(crate::scenario::Setting::CalmWindMps(0.25)).unwrap();
    let chosen_plan = Plan::run(&scenario, Mode::ThreeD, Objective::Paper, Progress::Hidden).unwrap();
    let chosen = compile(&chosen_plan).unwrap();
    let policy = Policy::from_bytes(&chosen.bytes).unwrap();
    assert_eq!(policy.table().min_wind_mps, 0.25);
    assert_ne!(chosen.fingerprint, default.fingerprint);
    assert_ne!(chosen.bytes, default.bytes);
    let obs = |speed_mps: f32| Observation {
        position: Position::LatLon {
            lat_deg: plan.scenario.grid.center_lat_deg,
            lon_deg: plan.scenario.grid.center_lon_deg,
        },
        alt_m: plan.scenario.grid.station_alt_m as f32,
        wind_east_mps: speed_mps,
        wind_north_mps: 0.0,
    };
    assert_eq!(policy.quantise(&obs(0.24)).unwrap().observation, policy_runtime::CALM);
    assert_eq!(policy.quantise(&obs(0.26)).unwrap().observation, 2);
    // Between the two thresholds the default table sees calm where this one sees sector E.
    let default_policy = Policy::from_bytes(&default.bytes).unwrap();
    assert_eq!(default_policy.quantise(&obs(0.26)).unwrap().observation, policy_runtime::CALM);
    for bad in [-0.1, f64::NAN, f64::INFINITY, 1e20] {
        let e = small_scenario().set(crate::scenario::Setting::CalmWindMps(bad)).unwrap_err();
        assert_eq!(e.key, "platform.calm_wind_mps", "{bad}: {e}");
    }
}
