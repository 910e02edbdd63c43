//! End-to-end tests of the table commands (`compile`, `inspect`, `decide`) through the real binary in
//! temporary folders: what compile writes is what inspect reads; damaged, truncated, extended or
//! inconsistent tables exit 1 with one line naming the file and the reason; decide's answers and its
//! errors; clap usage errors exit 2; a failed compile leaves nothing behind (and never touches an
//! existing output); two compiles give identical bytes.

mod common;

use common::{json, ok, one_line_failure as fails_with_one_line, run, run_in, temp_dir};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    names.sort();
    names
}

/// The default scenario in 2D, compiled once for this test binary: (path, compile's JSON report).
fn table_2d() -> &'static (PathBuf, serde_json::Value) {
    static TABLE: OnceLock<(PathBuf, serde_json::Value)> = OnceLock::new();
    TABLE.get_or_init(|| {
        let dir = temp_dir("shared");
        let path = dir.join("policy-2d.bin");
        let report = json(&run(&["compile", "--mode", "2d", "-o", path.to_str().unwrap(), "--json"]));
        (path, report)
    })
}

/// CRC-32/ISO-HDLC (the zlib CRC), bit by bit: the test's own, independent of policy-runtime.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

#[test]
fn compile_writes_what_inspect_reads() {
    let (path, report) = table_2d();
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(report["output"], path.to_str().unwrap());
    assert_eq!(report["size_bytes"], bytes.len());
    assert_eq!(report["states"], 21 * 21 * 9);
    assert_eq!(report["mode"], "2d");
    assert_eq!(report["objective"], "paper");
    assert_eq!(report["converged"], true);
    // The image ends with its CRC-32, little-endian, over everything before it.
    let (data, crc) = bytes.split_at(bytes.len() - 4);
    assert_eq!(u32::from_le_bytes(crc.try_into().unwrap()), crc32(data));
    assert_eq!(report["crc32"], crc32(data));

    let inspected = json(&run(&["inspect", path.to_str().unwrap(), "--json"]));
    for key in ["size_bytes", "states", "bits_per_entry", "alphabet_len", "crc32", "crc32_hex", "fingerprint"] {
        assert_eq!(inspected[key], report[key], "{key}");
    }
    assert_eq!(inspected["version"], 2);
    assert_eq!(inspected["goal"], serde_json::json!([10, 10]));
    assert_eq!(inspected["grid"]["nx"], 21);
    assert_eq!(inspected["grid"]["nz"], 1);
    assert_eq!(inspected["grid"]["lowest_layer_alt_m"], 19400.0);
    assert_eq!(inspected["min_wind_mps"], 0.5);
    let alphabet = inspected["alphabet"].as_array().unwrap();
    assert_eq!(alphabet.len() as u64, inspected["alphabet_len"].as_u64().unwrap());
    assert_eq!(alphabet[0]["station_keeping"], true);
    assert_eq!(alphabet[0]["states"], 9, "the goal cell's 8 sectors and calm keep station");
    let used: u64 = alphabet.iter().map(|a| a["states"].as_u64().unwrap()).sum();
    assert_eq!(used, 21 * 21 * 9);
    // 2D: level flight only.
    assert!(alphabet.iter().all(|a| a["ballonet"] == "hold"));
    assert_eq!(report["bits_per_entry"], 4);

    let text = ok(&run(&["inspect", path.to_str().unwrap()])).stdout.clone();
    let text = String::from_utf8(text).unwrap();
    assert!(text.starts_with(&format!("{}: valid policy table, format version 2", path.display())), "{text}");
    assert!(text.contains(report["crc32_hex"].as_str().unwrap()), "{text}");
    assert!(text.contains(report["fingerprint"].as_str().unwrap()), "{text}");
}

#[test]
fn compile_text_names_path_size_states_bits_alphabet_and_crc() {
    let dir = temp_dir("text");
    // Default output path: policy.bin in the working folder.
    let out = ok(&run_in(&dir, &["compile", "--mode", "2d"])).stdout.clone();
    let text = String::from_utf8(out).unwrap();
    let bytes = std::fs::read(dir.join("policy.bin")).unwrap();
    let first = text.lines().next().unwrap();
    let expected = format!("policy.bin: {} bytes, 3969 states, 4 bits per entry, alphabet of ", bytes.len());
    assert!(first.starts_with(&expected), "{first}");
    assert!(first.contains(&format!("CRC-32 0x{:08x}", crc32(&bytes[..bytes.len() - 4]))), "{first}");
    assert!(text.contains("converged"), "{text}");
    assert_eq!(files_in(&dir), ["policy.bin"]);
}

#[test]
fn damaged_tables_exit_1_with_the_reason() {
    let (path, _) = table_2d();
    let good = std::fs::read(path).unwrap();
    let dir = temp_dir("damaged");
    let mut flipped = good.clone();
    flipped[good.len() / 2] ^= 0x10;
    let mut version = good.clone();
    assert_eq!(version[4], 2);
    version[4] = 1;
    let mut extended = good.clone();
    extended.push(0);
    // Consistent bytes and a correct CRC, but the goal cell (ix at offset 69) outside the 21 × 21 grid.
    let mut inconsistent = good[..good.len() - 4].to_vec();
    assert_eq!(inconsistent[69], 10, "goal ix");
    inconsistent[69] = 30;
    let crc = crc32(&inconsistent);
    inconsistent.extend_from_slice(&crc.to_le_bytes());
    let cases: [(&str, Vec<u8>, &str); 8] = [
        ("flipped.bin", flipped, "CRC mismatch"),
        ("truncated.bin", good[..good.len() - 100].to_vec(), "truncated"),
        ("no-crc.bin", good[..good.len() - 1].to_vec(), "truncated"),
        ("empty.bin", Vec::new(), "truncated"),
        ("magic.bin", b"not a table at all".to_vec(), "bad magic"),
        ("version.bin", version, "unsupported format version 1"),
        ("extended.bin", extended, "trailing bytes"),
        ("inconsistent.bin", inconsistent, "inconsistent: goal cell outside the grid"),
    ];
    for (name, bytes, reason) in cases {
        let file = dir.join(name);
        std::fs::write(&file, bytes).unwrap();
        for args in [vec!["inspect", file.to_str().unwrap()], vec!["inspect", file.to_str().unwrap(), "--json"]] {
            let line = fails_with_one_line(&run(&args));
            assert!(line.contains(file.to_str().unwrap()) && line.contains(reason), "{name}: {line}");
        }
        // decide refuses the same table with the same reason.
        let args = ["decide", file.to_str().unwrap(), "--east-m", "0", "--north-m", "0"];
        let wind = ["--alt-m", "19400", "--wind-east-mps", "3", "--wind-north-mps", "1"];
        let line = fails_with_one_line(&run(&[&args[..], &wind[..]].concat()));
        assert!(line.contains(reason), "{name}: {line}");
    }
    let missing = dir.join("missing.bin");
    let line = fails_with_one_line(&run(&["inspect", missing.to_str().unwrap()]));
    assert!(line.contains("missing.bin") && line.contains("cannot read"), "{line}");
}

#[test]
fn decide_prints_the_command_and_its_state() {
    let (path, _) = table_2d();
    let file = path.to_str().unwrap();
    // 60 km west and 100 km north of the centre: cell (7, 15); a wind toward 104° (E): sector 2.
    let v = json(&run(&[
        "decide",
        file,
        "--east-m",
        "-60000",
        "--north-m",
        "100000",
        "--alt-m",
        "19400",
        "--wind-east-mps",
        "4",
        "--wind-north-mps",
        "-1",
        "--json",
    ]));
    assert_eq!(v["cell"], serde_json::json!([7, 15]));
    assert_eq!(
        (v["layer"].as_u64(), v["observation"].as_u64(), v["wind_toward"].as_str()),
        (Some(0), Some(2), Some("E"))
    );
    assert_eq!(v["state"], (15 * 21 + 7) * 9 + 2);
    assert_eq!(v["goal"], false);
    assert_eq!(v["command"]["station_keeping"], false);
    let action = v["command"]["action"].as_u64().unwrap();
    assert!(action < 45 && action % 5 == 2, "2D flies level: {action}");
    let t = &v["command"]["throttle"];
    let throttles: Vec<f64> = ["north", "east", "south", "west"].iter().map(|k| t[k].as_f64().unwrap()).collect();
    assert!(throttles.iter().filter(|x| **x != 0.0).count() <= 2, "{throttles:?}");
    assert_eq!(v["command"]["ballonet"], "hold");

    // The grid centre by latitude/longitude is the goal: station keeping.
    let v = json(&run(&[
        "decide",
        file,
        "--lat-deg",
        "35.6",
        "--lon-deg",
        "-96.3",
        "--alt-m",
        "19450",
        "--wind-east-mps=-2",
        "--wind-north-mps=-2",
        "--json",
    ]));
    assert_eq!(v["cell"], serde_json::json!([10, 10]));
    assert_eq!((v["goal"].as_bool(), v["observation"].as_u64(), v["entry"].as_u64()), (Some(true), Some(5), Some(0)));
    assert_eq!(v["command"]["station_keeping"], true);
    assert_eq!(v["command"]["action"], 255);

    let text = ok(&run(&[
        "decide",
        file,
        "--lat-deg",
        "35.6",
        "--lon-deg",
        "-96.3",
        "--alt-m",
        "19400",
        "--wind-east-mps",
        "1",
        "--wind-north-mps",
        "0",
    ]))
    .stdout
    .clone();
    let text = String::from_utf8(text).unwrap();
    assert!(text.contains("cell (10, 10), the goal") && text.contains("station keeping"), "{text}");
}

#[test]
fn decide_outside_the_grid_band_or_model_exits_1() {
    let (path, _) = table_2d();
    let file = path.to_str().unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["--east-m", "210000", "--north-m", "0", "--alt-m", "19400"], "outside the grid"),
        (&["--east-m", "0", "--north-m", "-210001", "--alt-m", "19400"], "outside the grid"),
        (&["--lat-deg", "40.0", "--lon-deg", "-96.3", "--alt-m", "19400"], "outside the grid"),
        // 2D: the single layer accepts 19 400 ± 100 m.
        (&["--east-m", "0", "--north-m", "0", "--alt-m", "19500"], "outside the layer band"),
        (&["--east-m", "0", "--north-m", "0", "--alt-m", "19299"], "outside the layer band"),
        (&["--east-m", "NaN", "--north-m", "0", "--alt-m", "19400"], "not finite"),
    ];
    for (position, reason) in cases {
        let args = [&["decide", file][..], position, &["--wind-east-mps", "3", "--wind-north-mps", "1"]].concat();
        let line = fails_with_one_line(&run(&args));
        assert!(line.contains(file) && line.contains(reason), "{position:?}: {line}");
    }
    // A calm wind (0.42 m/s, below the table's 0.5) is the calm observation of cell (5, 10), whatever
    // its direction: a decision, state (10·21 + 5)·9 + 8.
    let calm = ["decide", file, "--east-m", "-100000", "--north-m", "0", "--alt-m", "19400", "--json"];
    for wind in [["0.3", "0.3"], ["-0.3", "0.3"], ["0", "0"]] {
        let out = run(&[&calm[..], &["--wind-east-mps", wind[0], "--wind-north-mps", wind[1]]].concat());
        let v = json(&out);
        assert_eq!((v["observation"].as_u64(), v["wind_toward"].as_str()), (Some(8), Some("calm")), "{wind:?}");
        assert_eq!(v["state"], (10 * 21 + 5) * 9 + 8);
    }
    let text = run(&calm[..calm.len() - 1]
        .iter()
        .copied()
        .chain(["--wind-east-mps", "0.3", "--wind-north-mps", "0"])
        .collect::<Vec<_>>());
    assert!(String::from_utf8_lossy(&text.stdout).contains("calm wind (observation 8)"));
}

#[test]
fn bad_usage_exits_2() {
    let (path, _) = table_2d();
    let file = path.to_str().unwrap();
    let wind = ["--alt-m", "19400", "--wind-east-mps", "3", "--wind-north-mps", "1"];
    let positions: [&[&str]; 5] = [
        &[],                                                                         // no position
        &["--east-m", "0"],                                                          // half a position
        &["--lat-deg", "35"],                                                        // half a fix
        &["--east-m", "0", "--north-m", "0", "--lat-deg", "35", "--lon-deg", "-96"], // both kinds
        &["--east-m", "zero", "--north-m", "0"],                                     // not a number
    ];
    for position in positions {
        let args = [&["decide", file][..], position, &wind[..]].concat();
        assert_eq!(run(&args).status.code(), Some(2), "{args:?}");
    }
    let no_file = [&["decide", "--east-m", "0", "--north-m", "0"][..], &wind[..]].concat();
    assert_eq!(run(&no_file).status.code(), Some(2));
    assert_eq!(run(&["decide", file, "--east-m", "0", "--north-m", "0"]).status.code(), Some(2), "no altitude or wind");
    assert_eq!(run(&["inspect"]).status.code(), Some(2));
    assert_eq!(run(&["compile", "--mode", "4d"]).status.code(), Some(2));
}

#[test]
fn failed_compile_leaves_nothing_behind() {
    let dir = temp_dir("failed");
    // Output into a folder that does not exist.
    let target = dir.join("missing-folder").join("policy.bin");
    let line = fails_with_one_line(&run(&["compile", "--mode", "2d", "-o", target.to_str().unwrap()]));
    assert!(line.contains("missing-folder/policy.bin"), "{line}");
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
    // Output onto an existing folder: the rename fails, the temporary file is removed.
    let folder = dir.join("a-folder");
    std::fs::create_dir(&folder).unwrap();
    let line = fails_with_one_line(&run(&["compile", "--mode", "2d", "-o", folder.to_str().unwrap()]));
    assert!(line.contains("a-folder"), "{line}");
    assert_eq!(files_in(&dir), ["a-folder"]);
    assert!(files_in(&folder).is_empty());
    // A bad scenario fails before anything is written, and an existing output is left as it was.
    let existing = dir.join("policy.bin");
    std::fs::write(&existing, b"previous table").unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[grid]\nnx = 0\n").unwrap();
    let line =
        fails_with_one_line(&run(&["compile", "--scenario", bad.to_str().unwrap(), "-o", existing.to_str().unwrap()]));
    assert!(line.contains("bad.toml"), "{line}");
    assert_eq!(std::fs::read(&existing).unwrap(), b"previous table");
    assert_eq!(files_in(&dir), ["a-folder", "bad.toml", "policy.bin"]);
}

#[test]
fn compile_takes_the_calm_wind_threshold_and_refuses_impossible_ones() {
    let dir = temp_dir("min-wind");
    let path = dir.join("calm.bin");
    let out =
        json(&run(&["compile", "--mode", "2d", "--min-wind-mps", "0.25", "-o", path.to_str().unwrap(), "--json"]));
    assert_eq!(out["min_wind_mps"], 0.25);
    let inspected = json(&run(&["inspect", path.to_str().unwrap(), "--json"]));
    assert_eq!(inspected["min_wind_mps"], 0.25);
    assert_ne!(inspected["fingerprint"], table_2d().1["fingerprint"], "a planner input: the plan changes with it");
    // Impossible values fail before anything is planned or written, naming the flag.
    for bad in ["--min-wind-mps=-1", "--min-wind-mps=inf"] {
        let line =
            fails_with_one_line(&run(&["compile", "--mode", "2d", bad, "-o", dir.join("x.bin").to_str().unwrap()]));
        assert!(line.contains("--min-wind-mps"), "{line}");
    }
    assert_eq!(files_in(&dir), ["calm.bin"]);
}

#[test]
fn compiling_twice_gives_identical_files_and_overwrites_atomically() {
    let (path, _) = table_2d();
    let dir = temp_dir("twice");
    let again = dir.join("again.bin");
    std::fs::write(&again, b"old contents").unwrap();
    ok(&run(&["compile", "--mode", "2d", "-o", again.to_str().unwrap()]));
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(path).unwrap());
    assert_eq!(files_in(&dir), ["again.bin"]);
    // A different objective is a different table with a different fingerprint.
    let time = dir.join("time.bin");
    let report =
        json(&run(&["compile", "--mode", "2d", "--objective", "time", "-o", time.to_str().unwrap(), "--json"]));
    assert_eq!(report["objective"], "time");
    assert_ne!(report["fingerprint"], table_2d().1["fingerprint"]);
}

#[test]
fn values_that_look_like_flags_or_overflow_are_handled() {
    let (path, _) = table_2d();
    let file = path.to_str().unwrap();
    let wind = ["--wind-east-mps", "3", "--wind-north-mps", "1"];
    // `-inf` and `-1e-45` are values, not flags: the runtime answers them.
    let line = fails_with_one_line(&run(&[
        &["decide", file, "--lat-deg", "-inf", "--lon-deg", "-96.3", "--alt-m", "19400"][..],
        &wind[..],
    ]
    .concat()));
    assert!(line.contains("not finite"), "{line}");
    let v = json(&run(&[
        &["decide", file, "--east-m", "-1e-45", "--north-m", "0", "--alt-m", "19400", "--json"][..],
        &wind[..],
    ]
    .concat()));
    assert_eq!(v["cell"], serde_json::json!([10, 10]));
    // A finite number beyond f32 is refused as such (usage, exit 2), not reported as "not finite".
    let out = run(&[&["decide", file, "--east-m", "0", "--north-m", "0", "--alt-m", "1e39"][..], &wind[..]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("beyond the range"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Longitude wraps any number of turns: 623.7° E is the centre's 96.3° W.
    let v = json(&run(&[
        &["decide", file, "--lat-deg", "35.6", "--lon-deg", "623.7", "--alt-m", "19400", "--json"][..],
        &wind[..],
    ]
    .concat()));
    assert_eq!(v["cell"], serde_json::json!([10, 10]));
    // A negative thrust is a value the scenario's rule refuses (exit 1 naming the flag), not an unknown flag.
    let line = fails_with_one_line(&run(&["plan", "--mode", "2d", "--umax", "-1"]));
    assert!(line.contains("--umax"), "{line}");
}

#[test]
fn inspect_reads_a_bounded_prefix_and_names_the_goal_command_from_the_table() {
    let line = fails_with_one_line(&run(&["inspect", "/dev/zero"]));
    assert!(line.contains("/dev/zero") && line.contains("too large"), "{line}");
    let (path, _) = table_2d();
    let text = String::from_utf8(ok(&run(&["inspect", path.to_str().unwrap()])).stdout.clone()).unwrap();
    assert!(text.contains("goal         cell (10, 10), every layer and observation: station keeping"), "{text}");
    let v = json(&run(&["inspect", path.to_str().unwrap(), "--json"]));
    assert_eq!(v["goal_command"]["station_keeping"], true);
}

/// `--max-bytes` refuses a table larger than the slot with one line naming both sizes, writes nothing,
/// and lets a table of exactly the limit through. The 2D table's size is the one `--json` reports.
#[test]
fn compile_refuses_a_table_larger_than_max_bytes() {
    let (_, report) = table_2d();
    let size = report["size_bytes"].as_u64().unwrap() as usize;
    let dir = temp_dir("max-bytes");
    let target = dir.join("small-slot.bin");
    let limit = (size - 1).to_string();
    let line =
        fails_with_one_line(&run(&["compile", "--mode", "2d", "--max-bytes", &limit, "-o", target.to_str().unwrap()]));
    assert!(line.contains(&format!("the table is {size} bytes, larger than the {limit}-byte limit")), "{line}");
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
    let exact = size.to_string();
    ok(&run(&["compile", "--mode", "2d", "--max-bytes", &exact, "-o", target.to_str().unwrap()]));
    assert_eq!(std::fs::metadata(&target).unwrap().len() as usize, size);
}
