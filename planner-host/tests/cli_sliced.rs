//! Time-sliced tables through the real binary, on the IGRA2 series of Utqiagvik
//! (`scenarios/igra2-utqiagvik-2010-06-01.toml`, `[time]`: 12 bins of 1 h from 2010-06-01 00 UTC):
//! `compile` writes format version 3 deterministically (also signed, and refused above
//! `--max-bytes`), `inspect` shows the time axis, `decide` needs the time and refuses one outside the
//! horizon. Expected times and slices are computed by hand in the comments.

mod common;

use common::{json, one_line_failure as fails_with_one_line, run_in as run, temp_dir};
use std::path::Path;
use std::process::Output;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/igra2-utqiagvik-2010-06-01.toml");
/// 2010-06-01T00:00:00Z: 14 761 days after 1970-01-01 (40 years with 10 leap days, then 151 days of
/// January to May 2010) × 86 400 s.
const EPOCH_UNIX_S: i64 = 1_275_350_400;

fn compile(dir: &Path, output: &str, extra: &[&str]) -> Output {
    let args = ["compile", "--scenario", SCENARIO, "--mode", "2d", "-o", output, "--json"];
    run(dir, &[&args[..], extra].concat())
}

#[test]
fn compile_writes_a_deterministic_time_sliced_table_and_reports_its_size() {
    let dir = temp_dir("compile");
    let a = json(&compile(&dir, "a.bin", &[]));
    let b = json(&compile(&dir, "b.bin", &[]));
    let (bytes_a, bytes_b) = (std::fs::read(dir.join("a.bin")).unwrap(), std::fs::read(dir.join("b.bin")).unwrap());
    assert_eq!(bytes_a, bytes_b, "two runs, the same bytes");
    assert_eq!(a["crc32"], b["crc32"]);
    // The header of table-format.md: magic AERO, then the version as a varint (3).
    assert_eq!(&bytes_a[..5], b"AERO\x03");
    assert_eq!(a["format_version"], 3);
    assert_eq!(a["slices"], 12);
    assert_eq!(a["bin_s"], 3600.0);
    assert_eq!(a["epoch"], "2010-06-01T00:00:00Z");
    assert_eq!(a["epoch_unix_s"], EPOCH_UNIX_S);
    // 2D: 21 × 21 cells × 9 observations.
    assert_eq!(a["states"], 3969);
    assert_eq!(a["size_bytes"].as_u64().unwrap() as usize, bytes_a.len());
    assert_eq!(a["signed"], false);
    // The raw size: 12 static entry arrays of ceil(3969 · bits / 8) bytes, bits = ceil(log2(alphabet)).
    let alphabet = a["alphabet_len"].as_u64().unwrap();
    let bits = 64 - (alphabet - 1).leading_zeros() as u64;
    let raw = 12 * (3969 * bits).div_ceil(8);
    assert_eq!(a["raw_entry_bytes"].as_u64().unwrap(), raw);
    let ratio = a["compression_ratio"].as_f64().unwrap();
    assert!((ratio - raw as f64 / bytes_a.len() as f64).abs() < 1e-12, "{ratio}");

    // --max-bytes one below the size: one line naming both sizes, nothing written.
    let limit = (bytes_a.len() - 1).to_string();
    let e = fails_with_one_line(&compile(&dir, "c.bin", &["--max-bytes", &limit]));
    assert!(e.contains(&bytes_a.len().to_string()) && e.contains(&limit), "{e}");
    assert!(!dir.join("c.bin").exists());
}

#[test]
fn a_sliced_table_is_signed_and_inspected_with_its_time_axis() {
    let dir = temp_dir("inspect");
    let compiled = json(&compile(&dir, "t.bin", &[]));
    assert!(run(&dir, &["keygen", "-o", "k"]).status.success());
    let signed = json(&compile(&dir, "s.bin", &["--sign", "k", "--sequence", "7"]));
    assert_eq!(signed["signed"], true);
    let (raw, envelope) = (std::fs::read(dir.join("t.bin")).unwrap(), std::fs::read(dir.join("s.bin")).unwrap());
    // signed-envelope.md: 22 header bytes (magic, version, key id, sequence, length), the table, 64 signature bytes.
    assert_eq!(&envelope[22..envelope.len() - 64], &raw[..]);
    let v = json(&run(&dir, &["inspect", "s.bin", "--key", "k.pub", "--json"]));
    assert_eq!(v["signature"], "valid");
    assert_eq!(v["sequence"], 7);
    let v = json(&run(&dir, &["inspect", "t.bin", "--json"]));
    assert_eq!(v["time_sliced"], true);
    assert_eq!(v["version"], 3);
    assert_eq!(v["epoch"], "2010-06-01T00:00:00Z");
    assert_eq!(v["horizon_end"], "2010-06-01T12:00:00Z");
    assert_eq!(v["bin_s"], 3600);
    assert_eq!(v["slices"], 12);
    let per_slice: Vec<u64> = v["entries_per_slice"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).collect();
    assert_eq!(per_slice.len(), 12);
    let block_states = v["block_states"].as_u64().unwrap();
    assert_eq!(v["blocks"].as_u64().unwrap(), 3969u64.div_ceil(block_states));
    // Slice 0 is the bases: no timeline entry; the rest add up to the changes compile counted.
    assert_eq!(per_slice[0], 0);
    assert_eq!(per_slice.iter().sum::<u64>(), v["changes"].as_u64().unwrap());
    assert_eq!(v["changes"], compiled["changes"]);
    // Keys index block_states · 12 (state, slice) pairs; values the alphabet.
    let key_bits = 64 - (block_states * 12 - 1).leading_zeros() as u64;
    assert_eq!(v["key_bits"].as_u64().unwrap(), key_bits);
    let alphabet = v["alphabet_len"].as_u64().unwrap();
    assert_eq!(v["value_bits"].as_u64().unwrap(), 64 - (alphabet - 1).leading_zeros() as u64);
    let changes = v["changes"].as_u64().unwrap();
    let timeline = (changes * key_bits).div_ceil(8) + (changes * v["value_bits"].as_u64().unwrap()).div_ceil(8);
    assert_eq!(v["timeline_bytes"].as_u64().unwrap(), timeline);
    let text = String::from_utf8(run(&dir, &["inspect", "t.bin"]).stdout).unwrap();
    assert!(text.contains("valid time-sliced policy table, format version 3"), "{text}");
    assert!(text.contains("12 slices of 3600 s from 2010-06-01T00:00:00Z"), "{text}");
    assert!(text.contains("to 2010-06-01T12:00:00Z"), "{text}");
}

#[test]
fn decide_on_a_sliced_table_needs_the_time_and_stays_inside_the_horizon() {
    let dir = temp_dir("decide");
    json(&compile(&dir, "t.bin", &[]));
    let grid = json(&run(&dir, &["inspect", "t.bin", "--json"]))["grid"].clone();
    let alt = grid["lowest_layer_alt_m"].to_string();
    let obs = ["decide", "t.bin", "--east-m", "-30000", "--north-m", "10000", "--alt-m", &alt];
    let obs = [&obs[..], &["--wind-east-mps", "3", "--wind-north-mps", "1"]].concat();
    let at = |time: &[&str]| run(&dir, &[&obs[..], time, &["--json"]].concat());
    let e = fails_with_one_line(&at(&[]));
    assert!(e.contains("t.bin") && e.contains("--time"), "{e}");
    // 05:30 is in bin 5; 06:00:00 exactly starts bin 6 (the later bin).
    let mid = json(&at(&["--time", "2010-06-01T05:30:00Z"]));
    assert_eq!(mid["slice"], 5);
    assert_eq!(mid["time_unix_s"], EPOCH_UNIX_S + 5 * 3600 + 1800);
    assert_eq!(json(&at(&["--time-unix-s", &(EPOCH_UNIX_S + 5 * 3600 + 1800).to_string()])), mid);
    assert_eq!(json(&at(&["--time", "2010-06-01T06:00:00Z"]))["slice"], 6);
    assert_eq!(json(&at(&["--time", "2010-06-01T11:59:59Z"]))["slice"], 11);
    let e = fails_with_one_line(&at(&["--time", "2010-06-01T12:00:00Z"]));
    assert!(e.contains("after"), "{e}");
    let e = fails_with_one_line(&at(&["--time-unix-s", &(EPOCH_UNIX_S - 1).to_string()]));
    assert!(e.contains("before"), "{e}");
    // Both forms at once is clap's usage error.
    assert_eq!(at(&["--time", "2010-06-01T05:30:00Z", "--time-unix-s", "0"]).status.code(), Some(2));
}

#[test]
fn a_static_table_ignores_the_time_and_says_so() {
    let dir = temp_dir("static");
    assert!(run(&dir, &["compile", "--mode", "2d", "-o", "s.bin"]).status.success());
    let obs = ["decide", "s.bin", "--east-m", "30000", "--north-m", "0", "--alt-m", "19400"];
    let obs = [&obs[..], &["--wind-east-mps", "3", "--wind-north-mps", "0", "--json"]].concat();
    let without = json(&run(&dir, &obs));
    let with = json(&run(&dir, &[&obs[..], &["--time-unix-s", "0"]].concat()));
    assert_eq!(with["time_used"], false);
    assert_eq!(with["time_sliced"], false);
    assert!(with["note"].as_str().unwrap().contains("ignored"));
    assert_eq!(with["command"], without["command"]);
    assert_eq!(with["state"], without["state"]);
}

#[test]
fn a_bin_of_a_fraction_of_a_second_is_refused_before_planning() {
    let dir = temp_dir("axis");
    // 12 h / 7 bins = 1.7142857… h = 6171.43 s: a whole number of bins, not of seconds.
    let out =
        run(&dir, &["compile", "--scenario", SCENARIO, "--mode", "2d", "--bin-h", "1.7142857142857142", "-o", "t.bin"]);
    let e = fails_with_one_line(&out);
    assert!(e.contains("6171.428") && e.contains("whole number of seconds"), "{e}");
    assert!(!dir.join("t.bin").exists());
}
