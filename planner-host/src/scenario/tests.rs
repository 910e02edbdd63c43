use super::*;

fn with(edit: &str, replacement: &str) -> String {
    assert!(DEFAULT_TOML.contains(edit), "default scenario lacks {edit:?}");
    DEFAULT_TOML.replacen(edit, replacement, 1)
}

fn error_of(text: &str) -> ScenarioError {
    Scenario::from_toml(text, "test.toml").expect_err("scenario should be rejected")
}

#[test]
fn default_scenario_parses_and_matches_design() {
    let s = Scenario::default_scenario();
    assert_eq!((s.grid.nx, s.grid.ny, s.grid.nz), (21, 21, 11));
    assert_eq!(s.grid.goal, [10, 10]);
    assert_eq!(s.starts.len(), 5);
    assert_eq!(s.wind.stations.len(), 7);
    assert_eq!(s.solver.paper.gamma, 0.95);
}

#[test]
fn printed_toml_round_trips() {
    let s = Scenario::default_scenario();
    let back = Scenario::from_toml(&s.to_toml().unwrap(), "round-trip").unwrap();
    assert_eq!(s, back);
}

#[test]
fn unknown_key_is_named() {
    let e = error_of(&with("nx = 21", "nx = 21\nnxx = 3"));
    let line = e.to_string();
    assert!(line.contains("nxx") && line.starts_with("test.toml: line "), "{line}");
    assert!(!line.contains('\n'));
}

#[test]
fn impossible_values_name_their_key() {
    let cases = [
        ("nx = 21", "nx = 0", "grid.nx"),
        ("ny = 21", "ny = 0", "grid.ny"),
        ("nz = 11", "nz = 10", "grid.nz"),
        ("goal = [10, 10]", "goal = [21, 10]", "grid.goal"),
        ("cell = [3, 15]", "cell = [3, 25]", "start[0].cell"),
        ("kappa = 8.2", "kappa = 0.0", "wind.kappa"),
        ("kappa = 8.2", "kappa = -1.0", "wind.kappa"),
        ("rho = 0.2", "rho = -0.1", "wind.rho"),
        ("gamma = 0.95", "gamma = 1.5", "solver.paper.gamma"),
        ("gamma = 0.95", "gamma = 0.0", "solver.paper.gamma"),
        ("epsilon = 0.01", "epsilon = 0.0", "solver.paper.epsilon"),
        ("cell_m = 20000.0", "cell_m = -5.0", "grid.cell_m"),
        ("umax_mps = 5.0", "umax_mps = -1.0", "platform.umax_mps"),
        ("thrust_units_max = 2", "thrust_units_max = 3", "platform.thrust_units_max"),
        ("samples = 1000", "samples = 0", "solver.samples"),
        ("min_ground_speed_mps = 0.5", "min_ground_speed_mps = 0.0", "platform.min_ground_speed_mps"),
        ("trials = 100", "trials = 0", "evaluation.trials"),
    ];
    for (from, to, key) in cases {
        let e = error_of(&with(from, to));
        assert_eq!(e.key, key, "{from} -> {to}: {e}");
        assert!(e.to_string().starts_with(&format!("test.toml: {key}: ")), "{e}");
    }
}

#[test]
fn type_errors_are_one_line_with_the_key() {
    let e = error_of(&with("nx = 21", "nx = \"many\""));
    let line = e.to_string();
    assert!(line.contains("line") && !line.contains('\n'), "{line}");
}

#[test]
fn a_flag_override_is_checked_by_the_file_rule_and_named_by_its_flag() {
    let s = Scenario::default_scenario();
    for (setting, bad) in [
        (Setting::UmaxMps(2.5), Setting::UmaxMps(-1.0)),
        (Setting::ReachDeadlineH(12.0), Setting::ReachDeadlineH(0.0)),
        (Setting::ReachProbability(0.9), Setting::ReachProbability(1.5)),
        (Setting::MissionLimitH(40.0), Setting::MissionLimitH(f64::NAN)),
        (Setting::Trials(7), Setting::Trials(0)),
    ] {
        let mut set = s.clone();
        set.set_by_flag("--x", setting).unwrap();
        assert_ne!(set, s, "{setting:?} changed nothing");
        // The same value in a file is accepted too: one rule for both.
        let mut file_rule = s.clone();
        file_rule.set(setting).unwrap();
        assert_eq!(set, file_rule);

        let mut kept = s.clone();
        let e = kept.set_by_flag("--x", bad).unwrap_err();
        assert_eq!(kept, s, "{bad:?}: a refused value leaves the scenario as it was");
        assert_eq!(e.key, "--x", "{bad:?}: {e}");
        assert!(e.to_string().starts_with("--x: must be"), "{e}");
        // Without a flag the error names the file key.
        assert_eq!(s.clone().set(bad).unwrap_err().key, bad.key());
    }
}
