//! Analysis: reachability, simulators, methods and evaluation on winds with known answers,
//! and the CLI commands end to end.
//!
//! Small scenarios are written to a temporary folder: a single synthetic station whose wind is the same
//! at every height (so the whole grid has one uniform mean wind), a few cells, one layer unless a test
//! needs more.

use planner_host::analysis::evaluate::{add_model_predictions, evaluate, Row};
use planner_host::analysis::flight::TablePilot;
use planner_host::analysis::methods::{Method, Setup};
use planner_host::analysis::reach::reach_map;
use planner_host::analysis::simulate::{fly, End, SimMode, SimSettings, WindDraws};
use planner_host::pipeline::{Plan, Progress};
use planner_host::scenario::{Mode, Objective, Scenario};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("analysis").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Settings of a small test scenario.
struct Small {
    nx: u16,
    ny: u16,
    nz: u16,
    goal: [u16; 2],
    starts: Vec<(&'static str, [u16; 2])>,
    /// Wind speed, m/s, and the direction it blows FROM, degrees.
    wind: (f64, f64),
    umax: f64,
    kappa: f64,
    rho: f64,
    trials: u32,
}

impl Small {
    fn toml(&self) -> String {
        let starts: String = self
            .starts
            .iter()
            .map(|(name, c)| format!("[[start]]\nname = \"{name}\"\ncell = [{}, {}]\n\n", c[0], c[1]))
            .collect();
        format!(
            r#"[grid]
center_lat_deg = 35.6
center_lon_deg = -96.3
nx = {nx}
ny = {ny}
cell_m = 20000.0
station_alt_m = 19400.0
band_m = 400.0
nz = {nz}
goal = [{gx}, {gy}]

{starts}[wind]
soundings = "wind.csv"
stations = []
kappa = {kappa}
rho = {rho}

[platform]
umax_mps = {umax}
thrust_units_max = 2
rate_normal_mps = 0.05
rate_rapid_mps = 0.1
min_ground_speed_mps = 0.5

[solver]
objective = "paper"
samples = 400
seed = 7
vertical_reward_scale = 1.0

[solver.paper]
gamma = 0.95
epsilon = 0.01
max_sweeps = 300

[solver.time]
gamma = 1.0
epsilon = 0.0001
max_sweeps = 5000

[evaluation]
trials = {trials}
reach_deadline_h = 20.0
reach_probability = 0.5
mission_limit_h = 30.0
decision_period_s = 600.0
"#,
            nx = self.nx,
            ny = self.ny,
            nz = self.nz,
            gx = self.goal[0],
            gy = self.goal[1],
            kappa = self.kappa,
            rho = self.rho,
            umax = self.umax,
            trials = self.trials,
        )
    }

    /// Writes the scenario and its soundings into `dir`; returns the scenario file.
    fn write(&self, dir: &Path) -> PathBuf {
        let (speed, from) = self.wind;
        let csv = format!(
            "station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg\nS1,35.6,-96.3,17000,{speed},{from}\nS1,35.6,-96.3,22000,{speed},{from}\n"
        );
        std::fs::write(dir.join("wind.csv"), csv).unwrap();
        let path = dir.join("scenario.toml");
        std::fs::write(&path, self.toml()).unwrap();
        path
    }

    fn load(&self, name: &str) -> Scenario {
        Scenario::from_file(&self.write(&folder(name))).unwrap()
    }
}

/// A 7 × 7 grid with a 10 m/s wind blowing toward the east (from 270°) and a narrow direction spread.
fn eastward(goal: [u16; 2], umax: f64) -> Small {
    Small {
        nx: 7,
        ny: 7,
        nz: 1,
        goal,
        starts: vec![("W", [0, goal[1]]), ("E", [6, goal[1]])],
        wind: (10.0, 270.0),
        umax,
        kappa: 200.0,
        rho: 0.1,
        trials: 50,
    }
}

#[test]
fn a_uniform_wind_straight_toward_the_goal_carries_a_drifting_vehicle_there() {
    let small = eastward([5, 3], 0.0);
    let scenario = small.load("drift");
    let plan = Plan::run(&scenario, Mode::TwoD, Objective::Paper, Progress::Hidden).unwrap();
    let (map, _) = reach_map(&plan, 20.0, 0.5);
    for ix in 0..5u16 {
        let c = 3 * 7 + usize::from(ix);
        assert!(map.reachable[c], "cell ({ix}, 3) upwind of the goal is reachable by drifting");
        assert!(map.prob_within_deadline[c] > 0.99, "({ix}, 3): {}", map.prob_within_deadline[c]);
        // (5 − ix) hops of 20 km at about 10 m/s.
        let want = f64::from(5 - ix) * 20_000.0 / 10.0 / 3600.0;
        let got = map.expected_h[c].unwrap();
        assert!((got - want).abs() < 0.03 * want + 0.02, "({ix}, 3): E[T] {got} h, straight line {want} h");
    }
    // Downwind of the goal nothing drifts back.
    assert!(!map.reachable[3 * 7 + 6]);

    // The compiled table, flown by policy-runtime in the grid simulator, arrives every time.
    let setup = Setup::new(&scenario, &[Method::Mdp3d]).unwrap();
    let settings = SimSettings::from_scenario(&scenario, SimMode::Grid);
    let mut rows = evaluate(&setup, 50, &settings).unwrap();
    add_model_predictions(&setup, settings.mission_limit_h, &mut rows);
    let west = &rows[0];
    assert_eq!((west.start.as_str(), west.success_rate), ("W", 1.0), "{west:?}");
    assert!((west.aft_h - 5.0 * 2000.0 / 3600.0).abs() < 0.3, "{west:?}");
    // The model agrees: it arrives, in about the simulated time.
    assert!(west.model_success_rate.unwrap() > 0.99, "{west:?}");
    assert!((west.model_aft_h.unwrap() - west.aft_h).abs() < 0.05 * west.aft_h, "{west:?}");
    assert_eq!(rows[1].success_rate, 0.0, "from the east the wind carries the vehicle off the grid");
    assert!(rows[1].model_success_rate.unwrap() < 1e-9 && rows[1].model_aft_h.is_none(), "{:?}", rows[1]);
}

#[test]
fn a_wind_away_from_the_goal_stronger_than_umax_cuts_off_every_cell_the_goal_is_upwind_of() {
    let small = eastward([3, 3], 5.0);
    let scenario = small.load("headwind");
    for mode in [Mode::TwoD, Mode::ThreeD] {
        let plan = Plan::run(&scenario, mode, Objective::Time, Progress::Hidden).unwrap();
        let (map, _) = reach_map(&plan, 20.0, 0.5);
        for iy in 0..7usize {
            for ix in 4..7usize {
                let c = iy * 7 + ix;
                assert!(!map.reachable[c], "({ix}, {iy}) is downwind of the goal");
                // Only an observed westward wind, of von Mises mass ~1e-240 here, could carry it back.
                assert!(map.prob_within_limit[c] < 1e-9, "({ix}, {iy}): {}", map.prob_within_limit[c]);
            }
        }
        // West of the goal, wind and thrust together get there.
        assert!(map.reachable[3 * 7 + 2] && map.reachable[3 * 7 + 1]);
    }
}

#[test]
fn the_two_simulators_agree_on_a_straight_line_flight() {
    for (umax, method) in [(0.0, Method::Mdp3d), (5.0, Method::Mdp3dTime)] {
        let mut small = eastward([7, 1], umax);
        (small.nx, small.ny, small.starts) = (9, 3, vec![("W", [1, 1])]);
        // A practically certain wind: 0.6° direction spread, exact speed.
        (small.kappa, small.rho) = (10_000.0, 0.0);
        let scenario = small.load(&format!("straight{umax}"));
        let setup = Setup::new(&scenario, &[method]).unwrap();
        let world = setup.world();
        let pilot = TablePilot::new(&setup.methods[0].mdp.as_ref().unwrap().table, &scenario.platform).unwrap();
        let start = setup.geometry.column(1, 1);
        let grid = SimSettings::from_scenario(&scenario, SimMode::Grid);
        let continuous = SimSettings::from_scenario(&scenario, SimMode::Continuous);
        let a = fly(&world, &pilot, start, &mut WindDraws::new(7, 0, 0), &grid, true);
        let b = fly(&world, &pilot, start, &mut WindDraws::new(7, 0, 0), &continuous, true);
        assert_eq!((a.end, b.end), (End::Goal, End::Goal));
        let speed = 10.0 + umax;
        let hops = 6.0;
        // Grid: six hops centre to centre; continuous: until the vehicle enters the goal cell, half a cell
        // earlier.
        assert!((a.hours - hops * 20_000.0 / speed / 3600.0).abs() < 1e-3, "grid {} h", a.hours);
        let half_cell_h = 10_000.0 / speed / 3600.0;
        let tolerance_h = 2.0 * continuous.dt_s / 3600.0;
        assert!(
            (b.hours + half_cell_h - a.hours).abs() < tolerance_h,
            "u_max {umax}: continuous {} h + half a cell {half_cell_h} h vs grid {} h",
            b.hours,
            a.hours
        );
        // Both stay on the start row.
        assert!(b.track.iter().all(|p| p.north_m.abs() < 10_000.0), "{:?}", b.track);
    }
}

fn rows_json(rows: &[Row]) -> String {
    serde_json::to_string(rows).unwrap()
}

#[test]
fn evaluate_and_reach_are_reproducible_for_a_seed_whatever_the_threads() {
    let mut small = eastward([3, 3], 3.0);
    small.wind = (6.0, 240.0);
    small.kappa = 8.2;
    small.rho = 0.2;
    small.nz = 3;
    small.starts = vec![("A", [0, 1]), ("B", [5, 5])];
    let scenario = small.load("repro");
    let setup = Setup::new(&scenario, &Method::ALL).unwrap();
    for sim in [SimMode::Grid, SimMode::Continuous] {
        let settings = SimSettings::from_scenario(&scenario, sim);
        let first = evaluate(&setup, 40, &settings).unwrap();
        let again = evaluate(&setup, 40, &settings).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let single = pool.install(|| evaluate(&setup, 40, &settings).unwrap());
        assert_eq!(rows_json(&first), rows_json(&again));
        assert_eq!(rows_json(&first), rows_json(&single), "{sim:?}: one thread or many, the same flights");
        // A different seed gives different winds.
        let mut other = scenario.clone();
        other.solver.seed = 8;
        let other_setup = Setup::new(&other, &[Method::Greedy]).unwrap();
        let o = evaluate(&other_setup, 40, &settings).unwrap();
        let g: Vec<&Row> = first.iter().filter(|r| r.method == Method::Greedy).collect();
        assert!(o.iter().zip(&g).any(|(a, b)| a.aft_h != b.aft_h), "{sim:?}: seed 8 should differ");
    }
    let plan = Plan::run(&scenario, Mode::ThreeD, Objective::Paper, Progress::Hidden).unwrap();
    let (a, _) = reach_map(&plan, 20.0, 0.5);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (b, _) = pool.install(|| reach_map(&plan, 20.0, 0.5));
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
}

#[test]
fn common_random_numbers_give_every_method_the_same_wind_in_the_same_cell() {
    let scenario = Scenario::default_scenario();
    let setup = Setup::new(&scenario, &[Method::Greedy]).unwrap();
    let world = setup.world();
    let wind = &world.wind.cells;
    // Visiting cells in a different order does not change what each cell's visits see.
    let mut a = WindDraws::new(1, 2, 3);
    let mut b = WindDraws::new(1, 2, 3);
    let a1 = a.draw(10, &wind[10]);
    let a2 = a.draw(20, &wind[20]);
    let a3 = a.draw(10, &wind[10]);
    let b2 = b.draw(20, &wind[20]);
    let b1 = b.draw(10, &wind[10]);
    let b3 = b.draw(10, &wind[10]);
    assert_eq!((a1, a2, a3), (b1, b2, b3));
    assert_ne!(a1, a3, "a second visit gets a fresh draw");
    assert_ne!(WindDraws::new(1, 2, 4).draw(10, &wind[10]), a1, "another trial, other winds");
}

#[test]
fn reachability_on_the_default_scenario_does_not_decrease_as_umax_grows() {
    let base = Scenario::default_scenario();
    for (mode, umax) in [(Mode::TwoD, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), (Mode::ThreeD, vec![0.0, 2.0, 5.0])] {
        let mut last = 0;
        for u in umax {
            let mut s = base.clone();
            s.set_umax(u).unwrap();
            let plan = Plan::run(&s, mode, s.solver.objective, Progress::Hidden).unwrap();
            let row = reach_map(&plan, 20.0, 0.5).0.row();
            assert!(row.reachable >= last, "{mode:?}: u_max {u} reaches {} cells, less than {last}", row.reachable);
            last = row.reachable;
        }
        assert!(last > 0);
    }
}

#[test]
fn in_the_grid_simulator_the_time_mdp_costs_no_more_than_greedy() {
    let scenario = Scenario::default_scenario();
    let setup = Setup::new(&scenario, &[Method::Mdp3dTime, Method::Greedy]).unwrap();
    let settings = SimSettings::from_scenario(&scenario, SimMode::Grid);
    let mut rows = evaluate(&setup, 100, &settings).unwrap();
    add_model_predictions(&setup, settings.mission_limit_h, &mut rows);
    let mut total = [0.0; 2];
    for pair in rows.chunks(2) {
        let (mdp, greedy) = (&pair[0], &pair[1]);
        assert_eq!((mdp.method, greedy.method), (Method::Mdp3dTime, Method::Greedy));
        // The grid simulator flies the model's hops with fresh winds: it lands near the model's E[T].
        let model_h = mdp.model_aft_h.unwrap();
        assert!(
            (mdp.aft_h - model_h).abs() < 0.08 * model_h,
            "{}: simulated {} h, model {model_h} h",
            mdp.start,
            mdp.aft_h
        );
        assert!((greedy.model_aft_h, greedy.model_success_rate) == (None, None), "greedy has no model");
        assert!(
            mdp.mean_cost_h <= greedy.mean_cost_h,
            "{}: 3d-mdp-time {} h vs greedy {} h (hours + 200 per failure)",
            mdp.start,
            mdp.mean_cost_h,
            greedy.mean_cost_h
        );
        total[0] += mdp.mean_cost_h;
        total[1] += greedy.mean_cost_h;
    }
    assert!(total[0] < total[1]);
}

// ---- the commands, end to end ----

fn planner(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_planner-host")).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn cli_scenario(name: &str) -> (PathBuf, PathBuf) {
    let mut small = eastward([3, 3], 3.0);
    small.wind = (6.0, 240.0);
    small.kappa = 8.2;
    small.nz = 3;
    small.starts = vec![("A", [0, 1]), ("B", [1, 5])];
    let dir = folder(name);
    (small.write(&dir), dir)
}

#[test]
fn evaluate_command_prints_table_5_and_json_rows() {
    let (file, _) = cli_scenario("cli-evaluate");
    let file = file.to_str().unwrap();
    let (code, text, err) = planner(&["evaluate", "--scenario", file, "--trials", "20"]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("| start | method | AFT (h) | σ (h) | SR (%) |"), "{text}");
    for m in ["3d-mdp ", "3d-mdp-time", "2d-mdp", "greedy"] {
        assert!(text.contains(m), "{m} missing:\n{text}");
    }
    let run = || {
        let (code, out, err) =
            planner(&["evaluate", "--scenario", file, "--trials", "20", "--sim", "continuous", "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        v["rows"].clone()
    };
    let rows = run();
    assert_eq!(rows.as_array().unwrap().len(), 2 * 4);
    for key in ["start", "method", "aft_h", "std_h", "success_rate", "trials"] {
        assert!(rows[0].get(key).is_some(), "{key} missing in {}", rows[0]);
    }
    assert_eq!(rows[0]["trials"], 20);
    assert_eq!(rows, run(), "the same seed gives the same table");
    let (code, _, err) = planner(&["evaluate", "--scenario", file, "--max-hours", "0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--max-hours"), "{err}");
}

#[test]
fn reach_and_paths_commands() {
    let (file, _) = cli_scenario("cli-reach");
    let file = file.to_str().unwrap();
    let (code, text, err) = planner(&["reach", "--scenario", file, "--mode", "2d", "--umax", "0,3", "--cells"]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("| u_max (m/s) | reachable cells |"), "{text}");
    let (code, out, err) = planner(&["reach", "--scenario", file, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0]["cells"], 48);
    let shares: Vec<f64> = rows.iter().map(|r| r["share"].as_f64().unwrap()).collect();
    assert!(shares.windows(2).all(|w| w[0] <= w[1]), "{shares:?}");

    let (code, out, err) = planner(&["paths", "--scenario", file, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 2 * 4, "2 starts × (2D at 0, 2, 5 and 3D)");
    assert_eq!(v["ranking"]["order"].as_array().unwrap().len(), 2);
    let (code, text, err) = planner(&["paths", "--scenario", file]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("launch-point ranking"), "{text}");
}

#[test]
fn plot_command_writes_svg_figures() {
    let (file, dir) = cli_scenario("cli-plot");
    let out = dir.join("figs");
    let (code, text, err) =
        planner(&["plot", "--scenario", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--umax", "0,3"]);
    assert_eq!(code, 0, "{err}");
    let names = [
        "fig13_2d_umax0.svg",
        "fig13_2d_umax2.svg",
        "fig13_2d_umax5.svg",
        "fig14_3d_layer1.svg",
        "fig15_paths_planform.svg",
        "fig15_paths_altitude.svg",
        "reachability_vs_umax.svg",
    ];
    for name in names {
        let svg = std::fs::read_to_string(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert!(svg.starts_with("<svg"), "{name}");
        assert!(svg.contains("</svg>"), "{name}");
    }
    let heat = std::fs::read_to_string(out.join("fig14_3d_layer1.svg")).unwrap();
    for label in ["east of the grid centre (km)", "expected flight time (h)", "mean wind", "goal"] {
        assert!(heat.contains(label), "{label} missing in the heat map");
    }
    let (code, _, err) =
        planner(&["plot", "--scenario", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--layer", "9"]);
    assert_eq!(code, 1);
    assert!(err.contains("--layer"), "{err}");
}

/// The model's predictions hold for the flight code on a small case near the calm threshold: a weak
/// 0.9 m/s wind with a wide speed spread, so that about a sixth of the measured winds are calm (below
/// 0.5 m/s: (Φ(−0.89) − Φ(−2)) / (1 − Φ(−2)) = 0.168 for Normal(0.9, 0.45²) truncated at 0) and the
/// policy's calm commands matter. With 1 000 flights per start and method in the grid
/// simulator, every MDP method's simulated success rate is within 5 points of its model's and, where
/// flights arrive, its mean flight time within 0.5 h; the time-optimal 3D policy's mean cost is not
/// above greedy's beyond three standard errors.
#[test]
fn near_the_calm_threshold_model_and_grid_simulator_agree() {
    let small = Small {
        nx: 7,
        ny: 7,
        nz: 3,
        goal: [3, 3],
        starts: vec![("SW", [1, 1]), ("N", [3, 6]), ("E", [6, 3])],
        wind: (0.9, 300.0),
        // Thrust well above the wind keeps ground speeds above the model's 0.5 m/s hop-time floor, a
        // difference by construction that the simulator does not have (the README measures it).
        umax: 5.0,
        kappa: 8.2,
        rho: 0.5,
        trials: 1000,
    };
    let scenario = small.load("calm-agreement");
    let methods = [Method::Mdp3d, Method::Mdp3dTime, Method::Mdp2d, Method::Greedy];
    let setup = Setup::new(&scenario, &methods).unwrap();
    let settings = SimSettings::from_scenario(&scenario, SimMode::Grid);
    let mut rows = evaluate(&setup, 1000, &settings).unwrap();
    add_model_predictions(&setup, settings.mission_limit_h, &mut rows);
    for row in rows.iter().filter(|r| r.method != Method::Greedy) {
        let (model_sr, model_aft) = (row.model_success_rate.unwrap(), row.model_aft_h);
        assert!(
            (row.success_rate - model_sr).abs() <= 0.05,
            "{} {}: simulated SR {} vs model {model_sr}",
            row.start,
            row.method,
            row.success_rate
        );
        if let (Some(model_h), true) = (model_aft, row.successes >= 50) {
            assert!(
                (row.aft_h - model_h).abs() <= 0.5,
                "{} {}: simulated AFT {} h vs model {model_h} h",
                row.start,
                row.method,
                row.aft_h
            );
        }
    }
    for start in ["SW", "N", "E"] {
        let of = |m: Method| rows.iter().find(|r| r.start == start && r.method == m).unwrap();
        let (time, greedy) = (of(Method::Mdp3dTime), of(Method::Greedy));
        let n = f64::from(greedy.trials);
        let p = greedy.success_rate;
        // Standard error of the mean cost: the failure penalty's Bernoulli part plus the hours' spread.
        let se = (200.0 * (p * (1.0 - p)).sqrt() + greedy.std_h.max(time.std_h)) / n.sqrt();
        assert!(
            time.mean_cost_h <= greedy.mean_cost_h + 3.0 * se,
            "{start}: 3d-mdp-time {} h vs greedy {} h (SE {se})",
            time.mean_cost_h,
            greedy.mean_cost_h
        );
    }
}
