//! Helpers shared by the GRIB2 integration tests (`grib2.rs`, `grib2_ensemble.rs`): the binary, temporary
//! folders, the GFS scenario pointed at another file, and the check of a one-line failure.
#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_planner-host");
pub const GFS_SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/gfs-plains-2011-10-11-00z.toml");

/// A fresh folder under the system's temporary folder, unique to this process and `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aerostat-grib2-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the binary.
pub fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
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
