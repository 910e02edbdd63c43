//! End-to-end tests of the planning commands (`scenario`, `plan`, `wind`, `export-mdp`): exit codes, the
//! one-line errors for bad scenarios and soundings, the JSON fields, and that the exported MDP is the one
//! we solve (an independent value iteration over the `.npz` arrays reproduces our values and policy).

use ndarray::{Array1, Array2, Array3};
use ndarray_npy::NpzReader;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("planner-host-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run planner-host")
}

fn default_toml() -> String {
    String::from_utf8(run(&["scenario"]).stdout).unwrap()
}

fn write_scenario(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = default_toml();
    for (from, to) in edits {
        assert!(text.contains(from), "default scenario lacks {from:?}");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn stderr_line(out: &Output) -> String {
    let text = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(text.trim_end().lines().count(), 1, "one line expected: {text}");
    text
}

/// A 5 × 5 × 3 scenario over the real soundings: small enough for quick runs.
const SMALL: [(&str, &str); 10] = [
    ("nx = 21", "nx = 5"),
    ("ny = 21", "ny = 5"),
    ("nz = 11", "nz = 3"),
    ("goal = [10, 10]", "goal = [2, 2]"),
    ("samples = 1000", "samples = 200"),
    ("cell = [3, 15]", "cell = [0, 4]"),
    ("cell = [5, 4]", "cell = [4, 0]"),
    ("cell = [16, 6]", "cell = [4, 4]"),
    ("cell = [17, 14]", "cell = [1, 1]"),
    ("cell = [1, 2]", "cell = [0, 0]"),
];

#[test]
fn plan_json_on_the_default_scenario_converges() {
    let out = run(&["plan", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["states"], 21 * 21 * 11 * 9);
    assert_eq!(v["actions"], 45);
    assert_eq!(v["converged"], true);
    assert!(v["sweeps"].as_u64().unwrap() >= 1);
    assert!(v["residual"].as_f64().unwrap() < 0.01);
    for stage in ["wind", "transitions", "solve"] {
        assert!(v["seconds"][stage].as_f64().unwrap() >= 0.0, "{stage}");
    }
    let starts = v["starts"].as_array().unwrap();
    let names: Vec<&str> = starts.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["SP1", "SP2", "SP3", "SP4", "SP5"]);
    for s in starts {
        let cells = s["cells"].as_array().unwrap();
        assert!(!cells.is_empty());
        if s["end"] == "goal" {
            assert_eq!(cells.last().unwrap(), &serde_json::json!([10, 10]));
            let hops: f64 = s["hop_h"].as_array().unwrap().iter().map(|h| h.as_f64().unwrap()).sum();
            assert!((hops - s["hours"].as_f64().unwrap()).abs() < 1e-9);
        }
    }
    assert_eq!(starts[0]["cells"][0], serde_json::json!([3, 15]));
}

#[test]
fn plan_text_reports_sweeps_residual_and_convergence() {
    // `--evaluation-sweeps` runs modified policy iteration, and says so.
    let mpi = run(&["plan", "--mode", "2d", "--evaluation-sweeps", "3", "--json"]);
    assert!(mpi.status.success(), "{}", String::from_utf8_lossy(&mpi.stderr));
    let v: serde_json::Value = serde_json::from_slice(&mpi.stdout).unwrap();
    assert_eq!(v["converged"], true);
    assert_eq!(v["evaluation_sweeps"].as_u64().unwrap(), 3 * (v["sweeps"].as_u64().unwrap() - 1));

    let dir = temp_dir("plan-text");
    let path = write_scenario(&dir, &SMALL);
    let out = run(&["plan", "--scenario", path.to_str().unwrap(), "--mode", "2d", "--objective", "time"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("225 states") && text.contains("converged"), "{text}");
    // A sweep cap of 1 is reported as not converged, with exit 0 (the plan is still printed).
    let mut edits = SMALL.to_vec();
    edits.push(("max_sweeps = 5000", "max_sweeps = 1"));
    let capped = write_scenario(&dir, &edits);
    let out = run(&["plan", "--scenario", capped.to_str().unwrap(), "--objective", "time"]);
    assert!(String::from_utf8(out.stdout).unwrap().contains("NOT CONVERGED"));
}

#[test]
fn bad_scenarios_exit_1_naming_the_key() {
    let dir = temp_dir("bad-scenario");
    let cases: [(&str, &str, &str); 7] = [
        ("nz = 11", "nz = 10", "grid.nz"),
        ("nx = 21", "nx = 0", "grid.nx"),
        ("goal = [10, 10]", "goal = [10, 30]", "grid.goal"),
        ("kappa = 8.2", "kappa = 0.0", "wind.kappa"),
        ("gamma = 0.95", "gamma = 1.2", "solver.paper.gamma"),
        ("evaluation_sweeps = 0 ", "evaluation_sweeps = 1001 ", "solver.evaluation_sweeps"),
        ("rho = 0.2", "rho = 0.2\ncolour = 3", "colour"),
    ];
    for (from, to, key) in cases {
        let path = write_scenario(&dir, &[(from, to)]);
        let out = run(&["plan", "--scenario", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{from} -> {to}");
        let line = stderr_line(&out);
        assert!(line.contains(key) && line.contains("scenario.toml"), "{line}");
    }
    let missing = run(&["plan", "--scenario", "/nonexistent/scenario.toml"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr_line(&missing).contains("/nonexistent/scenario.toml"));
    let bad_umax = run(&["plan", "--umax=-3"]);
    assert_eq!(bad_umax.status.code(), Some(1));
    assert!(stderr_line(&bad_umax).contains("umax"));
}

#[test]
fn a_grid_too_large_for_the_machine_exits_1_before_building_anything() {
    let dir = temp_dir("too-large");
    // 1 km cells, so that the grid (3000 km a side) stays clear of the poles.
    let path = write_scenario(
        &dir,
        &[("nx = 21", "nx = 3001"), ("ny = 21", "ny = 3001"), ("cell_m = 20000.0", "cell_m = 1000.0")],
    );
    // About 440 GiB: refused wherever the machine's memory is known and smaller (checked here as the
    // planner reads it, so the test never makes a machine with more memory build it).
    let mem_kib: Option<u64> = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("MemTotal:"))?.split_whitespace().nth(1)?.parse().ok());
    if mem_kib.is_none_or(|kib| kib >= 400 << 20) {
        return;
    }
    let out = run(&["plan", "--scenario", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let line = stderr_line(&out);
    assert!(
        line.contains("grid: the MDP of 891594099 states needs about 500.3 GiB, more than") && line.contains("GiB"),
        "{line}"
    );
}

#[test]
fn sounding_heights_must_be_geopotential_or_geometric() {
    let dir = temp_dir("heights");
    let json = |heights: &str| {
        let path = write_scenario(&dir, &[("heights = \"geopotential\"", heights)]);
        run(&["plan", "--mode", "2d", "--scenario", path.to_str().unwrap(), "--json"])
    };
    let geometric = json("heights = \"geometric\"");
    let geopotential = json("heights = \"geopotential\"");
    assert!(geometric.status.success() && geopotential.status.success());
    assert_ne!(geometric.stdout, geopotential.stdout, "the 60 m shift changes the plan");
    let bad = json("heights = \"pressure\"");
    assert_eq!(bad.status.code(), Some(1));
    let line = stderr_line(&bad);
    assert!(line.contains("pressure") && line.contains("geometric") && line.contains("scenario.toml"), "{line}");
}

#[test]
fn bad_usage_exits_2() {
    assert_eq!(run(&["plan", "--mode", "4d"]).status.code(), Some(2));
    assert_eq!(run(&["no-such-command"]).status.code(), Some(2));
}

#[test]
fn bad_soundings_exit_1_naming_file_line_or_station() {
    let dir = temp_dir("bad-soundings");
    let header = "station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg\n";
    let cases = [
        ("A,35,-97,15000,5,270\nA,35,-97,oops,5,270\n", "bad.csv:3:"),
        ("A,35,-97,15000,5,270\nA,35,-97,16000,5\n", "bad.csv:3:"),
        ("A,35,-97,1000,5,270\nA,35,-97,2000,5,270\n", "station A: height 18400"),
    ];
    for (body, needle) in cases {
        std::fs::write(dir.join("bad.csv"), format!("{header}{body}")).unwrap();
        let path = write_scenario(
            &dir,
            &[
                ("soundings = \"builtin:iem-plains-1999-05-04-00z\"", "soundings = \"bad.csv\""),
                ("stations = [\"KFWD\", \"KDDC\", \"KAMA\", \"KSGF\", \"KSHV\", \"KTOP\", \"KLZK\"]", "stations = []"),
            ],
        );
        let out = run(&["plan", "--scenario", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1));
        let line = stderr_line(&out);
        assert!(line.contains(needle), "{needle}: {line}");
    }
    let path = write_scenario(&dir, &[("\"KLZK\"]", "\"KXXX\"]")]);
    let out = run(&["wind", "--scenario", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr_line(&out).contains("KXXX"));
}

#[test]
fn printed_default_scenario_round_trips_through_a_file() {
    let dir = temp_dir("round-trip");
    let path = write_scenario(&dir, &SMALL);
    let out = run(&["wind", "--scenario", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 5 * 5 * 3);
    for c in cells {
        let masses: f64 = c["sector_mass"].as_array().unwrap().iter().map(|m| m.as_f64().unwrap()).sum();
        assert!((masses - 1.0).abs() < 1e-9);
        let calm = c["calm_mass"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&calm), "{calm}");
        let (e, n) = (c["east_mps"].as_f64().unwrap(), c["north_mps"].as_f64().unwrap());
        let speed = c["speed_mps"].as_f64().unwrap();
        assert!((e.hypot(n) - speed).abs() < 1e-9);
        // FROM direction: the air moves the opposite way.
        let from = c["from_deg"].as_f64().unwrap().to_radians();
        assert!((-speed * from.sin() - e).abs() < 1e-6 && (-speed * from.cos() - n).abs() < 1e-6);
    }
    assert_eq!(cells[0]["alt_m"], 18_400.0);
}

#[test]
fn exported_mdp_is_the_one_we_solve() {
    let dir = temp_dir("export");
    let path = write_scenario(&dir, &SMALL);
    let npz_path = dir.join("mdp.npz");
    let out = run(&["export-mdp", "--scenario", path.to_str().unwrap(), "-o", npz_path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut npz = NpzReader::new(std::fs::File::open(&npz_path).unwrap()).unwrap();
    let succ: Array3<i32> = npz.by_name("succ").unwrap();
    let prob: Array3<f64> = npz.by_name("prob").unwrap();
    let reward: Array2<f64> = npz.by_name("reward").unwrap();
    let valid: Array2<bool> = npz.by_name("valid").unwrap();
    let terminal: Array1<bool> = npz.by_name("terminal").unwrap();
    let gamma: f64 = npz.by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix0>("gamma").unwrap().into_scalar();
    let epsilon: f64 = npz.by_name::<ndarray::OwnedRepr<f64>, ndarray::Ix0>("epsilon").unwrap().into_scalar();
    let max_iter: i64 = npz.by_name::<ndarray::OwnedRepr<i64>, ndarray::Ix0>("max_iter").unwrap().into_scalar();
    let value: Array1<f64> = npz.by_name("value").unwrap();
    let policy: Array1<i32> = npz.by_name("policy").unwrap();
    let iterations: i64 = npz.by_name::<ndarray::OwnedRepr<i64>, ndarray::Ix0>("iterations").unwrap().into_scalar();
    let s = 5 * 5 * 3 * 9 + 1;
    assert_eq!(succ.dim(), (s, 45, 72));
    assert_eq!(prob.dim(), (s, 45, 72));
    assert!(terminal[s - 1], "the extra failure state is terminal");
    assert_eq!((gamma, epsilon, max_iter), (0.95, 0.01, 300));
    // Rows of valid actions sum to 1; unused slots are −1 with probability 0.
    for st in 0..s {
        for a in 0..45 {
            let total: f64 = (0..72).map(|k| prob[[st, a, k]]).sum();
            if valid[[st, a]] {
                assert!(!terminal[st]);
                assert!((total - 1.0).abs() < 1e-5, "{st} {a} {total}");
            } else {
                assert_eq!(total, 0.0);
            }
            for k in 0..72 {
                assert_eq!(succ[[st, a, k]] < 0, prob[[st, a, k]] == 0.0, "{st} {a} {k}");
            }
        }
    }
    // An independent value iteration with the documented semantics.
    let mut v = vec![0.0f64; s];
    let mut pi = vec![-1i32; s];
    let mut n = 0;
    loop {
        let mut next = vec![0.0f64; s];
        for st in 0..s {
            if terminal[st] {
                continue;
            }
            let mut best = f64::NEG_INFINITY;
            for a in 0..45 {
                if !valid[[st, a]] {
                    continue;
                }
                let mut q = reward[[st, a]];
                for k in 0..72 {
                    if succ[[st, a, k]] >= 0 {
                        q += gamma * prob[[st, a, k]] * v[succ[[st, a, k]] as usize];
                    }
                }
                if q > best {
                    best = q;
                    pi[st] = a as i32;
                }
            }
            next[st] = best;
        }
        let residual = next.iter().zip(&v).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        v = next;
        n += 1;
        if residual < epsilon || n == max_iter {
            break;
        }
    }
    assert_eq!(n, iterations);
    for st in 0..s {
        assert!((v[st] - value[st]).abs() < 1e-6, "state {st}: {} vs {}", v[st], value[st]);
    }
    assert_eq!(pi, policy.to_vec());
    // Writing into a missing folder fails with exit 1 and leaves nothing behind.
    let bad = dir.join("missing").join("mdp.npz");
    let out = run(&["export-mdp", "--scenario", path.to_str().unwrap(), "-o", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!bad.exists());
}

#[test]
fn a_full_stdout_is_one_error_line_and_exit_1_not_a_panic() {
    // /dev/full accepts the open and fails every write with ENOSPC: the command must report it.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full");
    let out = Command::new(BIN).arg("scenario").stdout(full).output().expect("run planner-host");
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let line = stderr_line(&out);
    assert!(line.starts_with("planner-host: error: cannot write to standard output: "), "{line}");
    assert!(!line.contains("panicked"), "{line}");
}

#[test]
fn a_reader_that_went_away_ends_the_command_quietly() {
    // The read end of the pipe is closed before the child writes anything, so its first write meets
    // EPIPE (Rust ignores SIGPIPE, so it is an error, not a signal): a normal end, like ripgrep's.
    let mut child = Command::new(BIN)
        .arg("scenario")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run planner-host");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("wait for planner-host");
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert_eq!(String::from_utf8_lossy(&out.stderr), "", "no message, no panic");
}

#[test]
fn overrides_out_of_range_exit_1_naming_the_flag() {
    for (args, flag) in [
        (&["reach", "--deadline=-1"][..], "--deadline: must be a finite number > 0 (got -1)"),
        (&["reach", "--probability", "1.5"][..], "--probability: must be in (0, 1] (got 1.5)"),
        (&["evaluate", "--max-hours", "0"][..], "--max-hours: must be a finite number > 0 (got 0)"),
        (&["evaluate", "--trials", "0"][..], "--trials: must be at least 1"),
        (&["plan", "--umax=-2"][..], "--umax: must be a finite number ≥ 0 (got -2)"),
        (&["plan", "--umax", "-2"][..], "--umax: must be a finite number ≥ 0 (got -2)"),
        (
            &["plan", "--evaluation-sweeps", "4294967295"][..],
            "--evaluation-sweeps: must be at most 1000 (policy-evaluation sweeps after each Bellman sweep; got 4294967295)",
        ),
        (
            &["export-mdp", "--evaluation-sweeps", "3", "-o", "/tmp/never-written.npz"][..],
            "--evaluation-sweeps: export-mdp solves by plain value iteration, the semantics the .npz documents \
             (a scenario's solver.evaluation_sweeps is set to 0 here)",
        ),
        // Sizes derived from input are bounded before anything is allocated (these once aborted or
        // grew without end).
        (
            &["reach", "--mode", "2d", "--deadline", "1e9"][..],
            "--deadline: must be within 0 … 1000 (hours; 0.02 h time bins; got 1e9)",
        ),
        (
            &["reach", "--deadline", "1e308"][..],
            "--deadline: must be within 0 … 1000 (hours; 0.02 h time bins; got 1e308)",
        ),
        (
            &["evaluate", "--max-hours", "1e9"][..],
            "--max-hours: must be within 0 … 1000 (hours; 0.02 h time bins; got 1e9)",
        ),
        (
            &["evaluate", "--methods", "2d-mdp", "--trials", "2000000000"][..],
            "--trials: must be within 1 … 1000000 (flights per start point and method; got 2e9)",
        ),
    ] {
        let out = run(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {out:?}");
        assert_eq!(stderr_line(&out).trim_end(), format!("planner-host: error: {flag}"), "{args:?}");
    }
}
