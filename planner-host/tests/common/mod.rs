//! Helpers shared by the integration tests that run the binary (`grib2.rs`, `grib2_ensemble.rs`,
//! `cli_sign.rs`, `cli_sliced.rs`, `cli_table.rs`): the binary, temporary folders, runs, the JSON of a
//! successful run, the check of a one-line failure, and the GFS scenario pointed at another file.
#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
pub const GFS_SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml");

/// A fresh, empty folder under the system's temporary folder, unique to this test binary, this process
/// and `name` (anything a process of the same id left there is removed first).
pub fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("planner-host-{}-{name}-{}", env!("CARGO_CRATE_NAME"), std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary.
pub fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// Runs the binary in `dir` (relative paths are read and written there).
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN).args(args).current_dir(dir).output().expect("run planner-host")
}

/// `out`, after asserting the run succeeded.
pub fn ok(out: &Output) -> &Output {
    assert!(out.status.success(), "exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr));
    out
}

/// The JSON object a successful run printed.
pub fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&ok(out).stdout).expect("JSON on stdout")
}

/// A failing run: exit 1, one line on stderr, nothing on stdout; returns the line.
pub fn one_line_failure(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty(), "partial output: {}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    stderr
}

/// The GFS scenario with `soundings` pointing at `grib` and `edits` (key prefix → new line) applied,
/// written to `dir/scenario.toml`.
pub fn scenario_with(dir: &Path, grib: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(GFS_SCENARIO).unwrap();
    let mut lines: Vec<String> = Vec::new();
    for line in text.lines() {
        let replaced = if line.starts_with("soundings =") {
            format!("soundings = {:?}", grib.display().to_string())
        } else {
            edits.iter().find(|(k, _)| line.starts_with(k)).map_or(line.to_string(), |(_, v)| v.to_string())
        };
        lines.push(replaced);
    }
    let path = dir.join("scenario.toml");
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}
