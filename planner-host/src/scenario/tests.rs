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
fn cells_have_exactly_two_elements() {
    for (from, to) in [
        ("goal = [10, 10]", "goal = [10, 10, 99]"),
        ("goal = [10, 10]", "goal = [10, 10, \"x\"]"),
        ("goal = [10, 10]", "goal = [10]"),
        ("cell = [3, 15]", "cell = [3, 15, 7, 8]"),
    ] {
        let line = error_of(&with(from, to)).to_string();
        assert!(line.starts_with("test.toml: line ") && line.contains("exactly two"), "{to}: {line}");
    }
}

#[test]
fn every_u64_seed_is_accepted_and_round_trips() {
    let big = Scenario::from_toml(&with("seed = 1", "seed = \"18446744073709551615\""), "t").unwrap();
    assert_eq!(big.solver.seed, u64::MAX);
    assert_eq!(Scenario::from_toml(&big.to_toml().unwrap(), "round-trip").unwrap(), big);
    let line = error_of(&with("seed = 1", "seed = 18446744073709551615")).to_string();
    assert!(line.contains("seed = \"18446744073709551615\""), "{line}");
    for bad in ["seed = -1", "seed = \"12a\"", "seed = \"\"", "seed = \"18446744073709551616\""] {
        let line = error_of(&with("seed = 1", bad)).to_string();
        assert!(line.contains("a seed"), "{bad}: {line}");
    }
}

#[test]
fn a_control_character_is_named_with_its_place() {
    let line = error_of(&with("nx = 21", "nx = 21 # a\0comment")).to_string();
    assert!(line.contains("column 12: control character U+0000"), "{line}");
}

#[test]
fn values_beyond_what_the_planner_can_hold_are_refused() {
    let cases = [
        ("cell_m = 20000.0", "cell_m = 1e39", "grid.cell_m"),
        ("cell_m = 20000.0", "cell_m = 5e-324", "grid.cell_m"),
        ("band_m = 1000.0", "band_m = 1e308", "grid.band_m"),
        ("station_alt_m = 19400.0", "station_alt_m = 3.4e38", "grid.station_alt_m"),
        ("umax_mps = 5.0", "umax_mps = 1e39", "platform.umax_mps"),
        ("min_ground_speed_mps = 0.5", "min_ground_speed_mps = 1e308", "platform.min_ground_speed_mps"),
        ("kappa = 8.2", "kappa = 1e9", "wind.kappa"),
        ("samples = 1000", "samples = 4294967295", "solver.samples"),
        ("trials = 100", "trials = 2000000000", "evaluation.trials"),
        ("reach_deadline_h = 20.0", "reach_deadline_h = 1e9", "evaluation.reach_deadline_h"),
        ("mission_limit_h = 30.0", "mission_limit_h = 1e9", "evaluation.mission_limit_h"),
        ("station_alt_m = 19400.0", "station_alt_m = 99500.0", "grid.band_m"),
    ];
    for (from, to, key) in cases {
        let e = error_of(&with(from, to));
        assert_eq!(e.key, key, "{to}: {e}");
    }
}

#[test]
fn a_grid_past_a_pole_is_refused() {
    let text =
        with("center_lat_deg = 35.6", "center_lat_deg = 85.0").replacen("cell_m = 20000.0", "cell_m = 100000.0", 1);
    let e = error_of(&text);
    assert_eq!(e.key, "grid.ny", "{e}");
    assert!(e.to_string().contains("°"), "{e}");
    // The same grid near the equator is fine.
    Scenario::from_toml(&with("cell_m = 20000.0", "cell_m = 100000.0"), "t").unwrap();
}

#[test]
fn a_duplicate_start_name_is_found_among_many() {
    let mut text = DEFAULT_TOML.to_string();
    for i in 0..60_000 {
        text.push_str(&format!("\n[[start]]\nname = \"P{i}\"\ncell = [1, 1]\n"));
    }
    text.push_str("\n[[start]]\nname = \"P17\"\ncell = [1, 1]\n");
    let e = error_of(&text);
    assert_eq!(e.key, "start[60005].name", "{e}");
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

/// The default scenario with a `[time]` section holding `body`.
fn with_time(body: &str) -> String {
    format!("{DEFAULT_TOML}\n[time]\n{body}\n")
}

#[test]
fn a_time_section_is_read_and_its_faults_are_named_by_key() {
    let s =
        Scenario::from_toml(&with_time("epoch = \"1999-05-04T00:00:00Z\"\nbin_h = 0.5\nhorizon_h = 6"), "t").unwrap();
    let t = s.time.as_ref().unwrap();
    assert_eq!((t.bin_h, t.horizon_h, t.bins()), (0.5, 6.0, 12));
    assert_eq!(t.epoch_time().unwrap().unwrap().to_rfc3339(), "1999-05-04T00:00:00+00:00");
    // Absent keys take the defaults: 24 bins of 1 h.
    let d = Scenario::from_toml(&with_time("epoch = \"1999-05-04T00:00:00Z\""), "t").unwrap();
    let d = d.time.unwrap();
    assert_eq!(d.bins(), 24);
    // Holding at 2 %, and the mission ending at the horizon.
    assert_eq!((d.hold_fraction, d.beyond_horizon), (0.02, crate::scenario::BeyondHorizon::Fail));
    let c = Scenario::from_toml(
        &with_time("epoch = \"1999-05-04T00:00:00Z\"\nbeyond_horizon = \"continue\"\nhold_fraction = 0"),
        "t",
    )
    .unwrap();
    let c = c.time.unwrap();
    assert_eq!((c.hold_fraction, c.beyond_horizon), (0.0, crate::scenario::BeyondHorizon::Continue));
    let epoch = "epoch = \"1999-05-04T00:00:00Z\"\n";
    for (body, key, says) in [
        (format!("{epoch}bin_h = 0"), "time.bin_h", "must be within 0.01 … 1000"),
        (format!("{epoch}bin_h = 1\nhorizon_h = 2.5"), "time.horizon_h", "whole number"),
        (format!("{epoch}bin_h = 0.01\nhorizon_h = 1000"), "time.horizon_h", "at most 10000 bins"),
        ("epoch = \"1999-05-04T00:00:00+02:00\"".to_string(), "time.epoch", "UTC"),
        ("bin_h = 1".to_string(), "time.epoch", "needed with CSV soundings"),
        (format!("{epoch}valid_times = [\"1999-05-04T00:00:00Z\"]"), "time.valid_times", "CSV"),
        (format!("{epoch}valid_times = [\"yesterday\"]"), "time.valid_times", "not an RFC 3339 time"),
        (format!("{epoch}cadence = 3"), "", "unknown field `cadence`"),
        (format!("{epoch}hold_fraction = 0.6"), "time.hold_fraction", "must be within 0 … 0.5"),
        (format!("{epoch}hold_fraction = -0.1"), "time.hold_fraction", "must be within 0 … 0.5"),
        (format!("{epoch}beyond_horizon = \"stop\""), "", "unknown variant `stop`"),
    ] {
        let e = error_of(&with_time(&body));
        assert_eq!(e.key, key, "{body}: {e}");
        assert!(e.to_string().contains(says), "{body}: {e}");
    }
}

#[test]
fn a_time_section_with_a_gridded_file_needs_its_times_in_order_and_not_wind_time() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml"))
            .unwrap();
    let e = error_of(&format!("{text}\n[time]\nbin_h = 1\n"));
    assert_eq!(e.key, "wind.time", "{e}");
    let untimed = text.replace("time = \"2011-10-11T00:00:00Z\"", "");
    let e =
        error_of(&format!("{untimed}\n[time]\nvalid_times = [\"2011-10-11T06:00:00Z\", \"2011-10-11T00:00:00Z\"]\n"));
    assert_eq!(e.key, "time.valid_times", "{e}");
    assert!(e.to_string().contains("increasing order"), "{e}");
    Scenario::from_toml(&format!("{untimed}\n[time]\nvalid_times = [\"2011-10-11T00:00:00Z\"]\n"), "t").unwrap();
}

#[test]
fn the_time_flags_are_checked_by_the_file_rule_and_named_by_their_flag() {
    let s = Scenario::from_toml(&with_time("epoch = \"1999-05-04T00:00:00Z\""), "t").unwrap();
    let mut set = s.clone();
    set.set_by_flag("--bin-h", Setting::TimeBinH(2.0)).unwrap();
    set.set_by_flag("--horizon-h", Setting::TimeHorizonH(12.0)).unwrap();
    assert_eq!(set.time.as_ref().unwrap().bins(), 6);
    let mut kept = s.clone();
    let e = kept.set_by_flag("--horizon-h", Setting::TimeHorizonH(13.5)).unwrap_err();
    assert_eq!(kept, s);
    assert!(e.to_string().starts_with("--horizon-h: must be a whole number"), "{e}");
    // On a scenario without [time] the flag adds one with the defaults (and CSV soundings need an epoch).
    let e = Scenario::default_scenario().set_by_flag("--bin-h", Setting::TimeBinH(1.0)).unwrap_err();
    assert_eq!(e.key, "time.epoch", "{e}");
}
