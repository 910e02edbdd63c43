//! The flight computer: the firmware in QEMU decides exactly what policy-runtime decides on
//! the host, uplinks are accepted or rejected as they should be, and the committed tables are what the
//! planner compiles.
//!
//! - `committed_tables`: `firmware-example/tables/default-{3d,2d}.bin` are byte for byte what
//!   `planner_host::compile::compile` makes of the default scenario today (the library behind
//!   `planner-host compile`). If the planner changes, regenerate them with
//!   `planner-host compile -o firmware-example/tables/default-3d.bin` and
//!   `planner-host compile --mode 2d -o firmware-example/tables/default-2d.bin`, or run this test with
//!   `UPDATE_TABLES=1`.
//! - `qemu`: builds the firmware (`--profile firmware --target thumbv7em-none-eabihf`), writes a flight
//!   file of generated frames, uplinks and board resets (`SYSRESETREQ`, one in the middle of an
//!   uplink), runs it in `qemu-system-arm` (under `timeout`) and compares every printed line with the
//!   host's own decision for the same frame and the table that should be active, and every boot with
//!   the slot and sequence number the host model predicts and the exact line the bench
//!   (`firmware_example::bench`, the slot code on the flash simulator) prints; also the embedded
//!   flight (`cargo fw`), and that a panic or a HardFault exits non-zero.
//!   Without `qemu-system-arm` (or the thumb target) these tests skip, unless `CI` is set: then they
//!   fail.

use std::path::{Path, PathBuf};
use std::process::Command as Process;
use std::sync::OnceLock;

use firmware_example::bench::fly;
use firmware_example::flash::sim::SimFlash;
use firmware_example::flight::{Link, Step, DEFAULT_FLIGHT};
use firmware_example::record::{
    interrupted_record_header, uplink_record_header, Frame, RecordReader, HEADER, TAG_RESET,
};
use firmware_example::slots::SLOTS;
use firmware_example::{DEFAULT_TABLE, UPLINK_TABLE};
use policy_runtime::{AnyPolicy, Command, Grid, Policy, SlicedPolicy};
use tests::{TIMED_BINS, TIMED_BIN_S, TIMED_EPOCH_UNIX_S};

const TARGET: &str = "thumbv7em-none-eabihf";
const TABLE_3D: &[u8] = include_bytes!("../../firmware-example/tables/default-3d.bin");
const TABLE_2D: &[u8] = include_bytes!("../../firmware-example/tables/default-2d.bin");

mod committed_tables {
    use super::*;
    use planner_host::scenario::Mode;

    /// A fresh compile of the default scenario in `mode` (the shared fixture).
    fn compile_default(mode: Mode) -> &'static [u8] {
        &tests::default_compiled(mode).1.bytes
    }

    /// Fails unless `committed` is `fresh`; with `UPDATE_TABLES=1` in the environment it writes
    /// `fresh` to the committed file instead (rebuild the firmware afterwards).
    fn assert_same(committed: &[u8], fresh: &[u8], file: &str, mode: &str) {
        if committed == fresh {
            return;
        }
        if std::env::var_os("UPDATE_TABLES").is_some_and(|v| v == "1") {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/tables").join(file);
            std::fs::write(&path, fresh).unwrap();
            eprintln!("UPDATE_TABLES=1: wrote {} ({} bytes)", path.display(), fresh.len());
            return;
        }
        panic!(
            "firmware-example/tables/{file} ({} bytes) is not what the planner compiles today ({} bytes): \
             regenerate it with `planner-host compile --mode {mode} -o firmware-example/tables/{file}` \
             (or run this test with UPDATE_TABLES=1)",
            committed.len(),
            fresh.len()
        );
    }

    #[test]
    fn the_3d_factory_table_is_a_fresh_compile_of_the_default_scenario() {
        assert_eq!(DEFAULT_TABLE, TABLE_3D);
        assert_same(TABLE_3D, compile_default(Mode::ThreeD), "default-3d.bin", "3d");
    }

    #[test]
    fn the_2d_uplink_table_is_a_fresh_compile_of_the_default_scenario() {
        assert_eq!(UPLINK_TABLE, TABLE_2D);
        assert_same(TABLE_2D, compile_default(Mode::TwoD), "default-2d.bin", "2d");
    }
}

/// What the host expects the firmware to print for a frame, decided by policy-runtime on the host
/// (`AnyPolicy::decide_at`: a static table ignores the frame's time, a time-sliced one picks its
/// slice with it). A time-sliced table's line names the time and, inside its horizon, the slice
/// (`SlicedPolicy::slice_at`); a static table's line is the same as before frames had a time.
fn expected_frame_line(index: usize, slot: char, policy: &AnyPolicy<'_>, frame: &Frame) -> String {
    let mut head = format!("frame {index}: slot={slot} ");
    if let Some(sliced) = policy.sliced() {
        head += &format!("t={} ", frame.time_unix_s);
        if let Ok(slice) = sliced.slice_at(frame.time_unix_s) {
            head += &format!("slice={slice} ");
        }
    }
    match policy.decide_at(frame.time_unix_s, &frame.observation()) {
        Ok(Command { action, throttle: [n, e, s, w], ballonet }) => {
            let q = policy.quantise(&frame.observation()).unwrap();
            let obs =
                if q.observation == policy_runtime::CALM { "calm".to_string() } else { q.observation.to_string() };
            format!("{head}obs={obs} cmd action={action} thr={n:.3},{e:.3},{s:.3},{w:.3} ballonet={ballonet:?}")
        }
        Err(err) => format!("{head}error {err:?}"),
    }
}

/// The time axis the firmware adds to a time-sliced table's `boot` and `accepted` lines, from the
/// host's decode of the table; empty for a static table.
fn time_axis(policy: &AnyPolicy<'_>) -> String {
    policy.sliced().map_or(String::new(), |p| {
        format!(", {} slices of {} s from t={}", p.slice_count(), p.table().bin_s, p.table().epoch_unix_s)
    })
}

/// The host's model of the two slots: which table each holds, which is active and its sequence
/// number. Rejections leave the active table alone; a reset boots the newest committed table.
struct HostSlots {
    tables: [Option<Vec<u8>>; 2],
    active: usize,
    seq: u32,
}

impl HostSlots {
    /// The first boot: the factory table installed in slot A with sequence 0.
    fn boot() -> Self {
        HostSlots { tables: [Some(TABLE_3D.to_vec()), None], active: 0, seq: 0 }
    }
    fn name(i: usize) -> char {
        ['A', 'B'][i]
    }
    fn active_name(&self) -> char {
        Self::name(self.active)
    }
    fn inactive_name(&self) -> char {
        Self::name(1 - self.active)
    }
    fn policy(&self) -> AnyPolicy<'_> {
        AnyPolicy::from_bytes(self.tables[self.active].as_deref().unwrap()).unwrap()
    }
    /// An uplink: `Some(stage)` if the firmware must reject it at that stage (`"stage: reason"`
    /// for the whole line).
    fn uplink(&mut self, image: &[u8], rejected_at: Option<&str>) -> String {
        self.uplink_flying(image, image, self.seq + 1, rejected_at)
    }
    /// An uplink of `image` that flies `table` (a signed envelope's inner table) with `seq`.
    fn uplink_flying(&mut self, image: &[u8], table: &[u8], seq: u32, rejected_at: Option<&str>) -> String {
        let target = 1 - self.active;
        let head = format!("{} bytes", image.len());
        match rejected_at {
            None => {
                self.tables[target] = Some(table.to_vec());
                self.active = target;
                self.seq = seq;
                let p = self.policy();
                let g = p.grid();
                format!(
                    "{head} -> slot {}: accepted, sequence {}, table crc={:#010x} grid {}x{}x{}{}; active slot {}",
                    Self::name(target),
                    self.seq,
                    p.crc32(),
                    g.nx,
                    g.ny,
                    g.nz,
                    time_axis(&p),
                    self.active_name()
                )
            }
            Some(stage) => {
                self.tables[target] = None;
                let line = format!("{head} -> slot {}: rejected at {stage}", Self::name(target));
                if !stage.contains(':') {
                    return line + ":"; // the stage only: the values after it are the firmware's
                }
                let active = (self.active_name(), self.policy().crc32());
                format!("{line}; active slot {} crc={:#010x} keeps serving", active.0, active.1)
            }
        }
    }
    /// An uplink cut by a reset after `cut` bytes: the target slot holds no table any more.
    fn interrupted(&mut self, image: &[u8], cut: usize) -> String {
        let target = 1 - self.active;
        self.tables[target] = None;
        format!("{} bytes -> slot {}: reset after {cut} bytes", image.len(), Self::name(target))
    }
    /// The start of the boot line after a reset: the active slot and table are unchanged.
    fn boot_line(&self) -> String {
        format!(
            "boot: slot {} active, sequence {}, table crc={:#010x} ",
            self.active_name(),
            self.seq,
            self.policy().crc32()
        )
    }
}

/// Deterministic pseudo-random numbers (SplitMix64): the frames are the same on every run.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
}

/// `count` frames over and around `grid`: most inside the grid and the band, some outside either,
/// some calm, a few not finite, and some exactly on cell edges, layer edges and sector boundaries
/// (where host and target must round alike). The positions and winds come from `rng` alone, as
/// before frames had a time; frame `i`'s GNSS time is `time(i)`.
fn frames(rng: &mut Rng, grid: &Grid, count: usize, mut time: impl FnMut(usize) -> i64) -> Vec<Frame> {
    let g = *grid;
    let (east_per_deg, north_per_deg) = g.metres_per_deg();
    let half_x = f64::from(g.nx) * f64::from(g.cell_m) / 2.0;
    let half_y = f64::from(g.ny) * f64::from(g.cell_m) / 2.0;
    // The table's own band (`Grid::layer_of`: the layers ± Δz/2), so that a 2D table's frames are mostly
    // inside its one layer's 200 m as a 3D table's are inside its 2.2 km (with a uniform draw over the
    // 3D band, most 2D frames were OutsideBand and checked no command).
    let (lowest, dz) = (f64::from(g.lowest_layer_alt_m), f64::from(g.layer_spacing_m));
    let (band_lo, band_hi) = (lowest - dz / 2.0, lowest + (f64::from(g.nz) - 0.5) * dz);
    let station = (band_lo + band_hi) / 2.0;
    let margin = 0.1 * (band_hi - band_lo);
    (0..count)
        .map(|i| {
            let kind = rng.below(20);
            let (east, north) = match kind {
                // On a cell edge.
                0 | 1 => {
                    let ix = rng.below(u64::from(g.nx) + 1) as f64;
                    let e = ix * f64::from(g.cell_m) - half_x;
                    (e, rng.range(-half_y, half_y))
                }
                // Outside the grid.
                2 => (rng.range(-2.0 * half_x, 2.0 * half_x), half_y * rng.range(1.0, 1.5)),
                _ => (rng.range(-half_x * 1.05, half_x * 1.05), rng.range(-half_y * 1.05, half_y * 1.05)),
            };
            let lat_deg = g.center_lat_deg + north / f64::from(north_per_deg);
            let lon_deg = g.center_lon_deg + east / f64::from(east_per_deg);
            let alt_m = match rng.below(10) {
                0..=3 => station + rng.range(-0.45 * dz, 0.45 * dz),
                4 => band_lo + dz / 2.0 * rng.below(2 * u64::from(g.nz) + 1) as f64, // layers, band edges, half-way
                _ => rng.range(band_lo - margin, band_hi + margin),
            } as f32;
            let from = rng.range(0.0, std::f64::consts::TAU);
            let speed = match rng.below(10) {
                0 => rng.range(0.0, 0.6), // calm or barely not
                _ => rng.range(0.5, 9.0),
            };
            let (mut wind_east_mps, mut wind_north_mps) = ((speed * from.sin()) as f32, (speed * from.cos()) as f32);
            if rng.below(25) == 0 {
                // Exactly on a sector boundary (22.5° + k·45°).
                let k = rng.below(8) as f64;
                let a = (22.5 + 45.0 * k).to_radians();
                wind_east_mps = (4.0 * a.sin()) as f32;
                wind_north_mps = (4.0 * a.cos()) as f32;
            }
            let mut frame = Frame { time_unix_s: time(i), lat_deg, lon_deg, alt_m, wind_east_mps, wind_north_mps };
            match rng.below(100) {
                0 => frame.alt_m = f32::NAN,
                1 => frame.wind_north_mps = f32::INFINITY,
                2 => frame.lat_deg = f64::NAN,
                _ => {}
            }
            frame
        })
        .collect()
}

/// A valid table for another mission: the worked example of `table-format.md` (two cells).
fn other_mission_table() -> Vec<u8> {
    use policy_runtime::{heapless, Grid, Table, FORMAT_VERSION, MAGIC, SECTORS};
    let mut alphabet = heapless::Vec::new();
    alphabet.push(Command::STATION_KEEPING).unwrap();
    alphabet.push(Command::from_action(7).unwrap()).unwrap();
    let table = Table {
        magic: MAGIC,
        version: FORMAT_VERSION,
        fingerprint: core::array::from_fn(|i| i as u8),
        grid: Grid {
            center_lat_deg: 35.6,
            center_lon_deg: -96.3,
            nx: 2,
            ny: 1,
            nz: 1,
            cell_m: 20_000.0,
            lowest_layer_alt_m: 19_400.0,
            layer_spacing_m: 200.0,
            sectors: SECTORS,
        },
        goal: (0, 0),
        min_wind_mps: 0.5,
        alphabet,
        bits_per_entry: 1,
        entries: &[0x00, 0x20, 0x02],
    };
    let mut buf = vec![0u8; table.encoded_len_bound()];
    let n = table.encode(&mut buf).unwrap().len();
    buf.truncate(n);
    buf
}

/// The `boot:` lines the bench (the firmware's slot and replay code on the flash simulator, from
/// zeroed memory as QEMU powers on) prints for the flight file `file`.
fn bench_boot_lines(file: &[u8]) -> Vec<String> {
    let mut log = String::new();
    let source = || RecordReader::new(file).unwrap();
    let result = fly(SimFlash::from_bytes(&[]), DEFAULT_TABLE, source, &mut log);
    assert!(result.is_ok(), "the bench flight failed:\n{log}");
    log.lines().filter(|l| l.starts_with("boot: ")).map(str::to_string).collect()
}

/// Skips (returns `None`) when QEMU or the thumb target is missing, unless `CI` is set.
fn firmware_elf() -> Option<&'static Path> {
    static ELF: OnceLock<Option<PathBuf>> = OnceLock::new();
    ELF.get_or_init(|| {
        let qemu = Process::new("qemu-system-arm").arg("--version").output().map(|o| o.status.success());
        let sysroot = Process::new("rustc").args(["--print", "target-libdir", "--target", TARGET]).output();
        let target =
            sysroot.is_ok_and(|o| o.status.success() && Path::new(String::from_utf8_lossy(&o.stdout).trim()).is_dir());
        let missing = match (qemu, target) {
            (Ok(true), true) => None,
            (Ok(true), false) => Some(format!("the {TARGET} target (rustup target add {TARGET})")),
            _ => Some("qemu-system-arm (apt-get install qemu-system-arm)".to_string()),
        };
        if let Some(what) = missing {
            assert!(std::env::var_os("CI").is_none(), "CI is set but {what} is missing: the firmware tests cannot run");
            eprintln!("skipping the QEMU firmware tests: {what} is missing (set CI to make this a failure)");
            return None;
        }
        Some(build_firmware())
    })
    .as_deref()
}

/// The firmware built with the committed test key (`FIRMWARE_UPLINK_KEY=firmware-example/keys/test.pub`),
/// in its own target directory so that it never replaces the unsigned build; `None` when skipping.
fn signed_firmware_elf() -> Option<&'static Path> {
    static ELF: OnceLock<Option<PathBuf>> = OnceLock::new();
    firmware_elf()?;
    ELF.get_or_init(|| {
        let key = Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/keys/test.pub");
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("signed-firmware");
        Some(build_firmware_with(Some((&key, &dir))))
    })
    .as_deref()
}

/// `cargo build -p firmware-example --profile firmware --target thumbv7em-none-eabihf`; the ELF's path.
fn build_firmware() -> PathBuf {
    build_firmware_with(None)
}

/// The build, with `FIRMWARE_UPLINK_KEY` and a target directory when given.
fn build_firmware_with(key: Option<(&Path, &Path)>) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut build = Process::new(cargo);
    build.env_remove("FIRMWARE_UPLINK_KEY");
    if let Some((key, dir)) = key {
        build
            .env("FIRMWARE_UPLINK_KEY", key)
            .arg("--config")
            .arg("build.target-dir=\"".to_string() + dir.to_str().unwrap() + "\"");
    }
    let out = build
        .current_dir(root)
        .args(["build", "-p", "firmware-example", "--profile", "firmware", "--target", TARGET])
        .args(["--message-format", "json-render-diagnostics"])
        .output()
        .expect("run cargo build for the firmware");
    assert!(out.status.success(), "firmware build failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let key = "\"executable\":\"";
    let exe = stdout
        .lines()
        .filter(|l| l.contains("\"reason\":\"compiler-artifact\"") && l.contains("firmware-example"))
        .find_map(|l| {
            let at = l.find(key)? + key.len();
            Some(l[at..].split('"').next()?.to_string())
        })
        .expect("cargo reported the firmware executable");
    PathBuf::from(exe)
}

struct Run {
    code: Option<i32>,
    stdout: String,
}

/// Runs the firmware in QEMU with semihosting arguments `args` (after the program name).
fn qemu(elf: &Path, args: &[&str]) -> Run {
    let mut semihosting = String::from("enable=on,target=native,arg=firmware-example");
    for a in args {
        assert!(!a.contains(','), "semihosting arguments cannot contain commas: {a}");
        semihosting.push_str(",arg=");
        semihosting.push_str(a);
    }
    let out = Process::new("timeout")
        .args(["60", "qemu-system-arm", "-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic"])
        .args(["-semihosting-config", &semihosting, "-kernel"])
        .arg(elf)
        .output()
        .expect("run qemu-system-arm");
    Run { code: out.status.code(), stdout: String::from_utf8_lossy(&out.stdout).into_owned() }
}

/// Compares the firmware's frame and uplink lines with the expected ones, in order.
fn assert_lines(run: &Run, expected: &[String]) {
    assert_eq!(run.code, Some(0), "the firmware failed:\n{}", run.stdout);
    let got: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with("frame ") || l.starts_with("uplink ")).collect();
    assert_eq!(got.len(), expected.len(), "line count differs:\n{}", run.stdout);
    for (got, want) in got.iter().zip(expected) {
        if want.starts_with("uplink ") && want.ends_with(':') {
            // A rejection: the stage is fixed, the CRC values after it are the firmware's.
            assert!(got.starts_with(want.as_str()), "firmware: {got}\nexpected: {want}…");
        } else {
            assert_eq!(*got, want.as_str());
        }
    }
    assert!(run.stdout.lines().any(|l| l.starts_with("end: ")), "no end line:\n{}", run.stdout);
}

mod qemu {
    use super::*;

    /// 1 500 generated frames, eight uplinks and three board resets (one in the middle of an
    /// uplink) from a flight file read through semihosting. Every frame and uplink line is the
    /// host runtime's; every boot picks the slot and sequence the host model says, and its line is
    /// exactly what the bench (the same slot code on the flash simulator) prints for the same file.
    #[test]
    fn every_command_from_a_flight_file_matches_the_host_runtime() {
        let Some(elf) = firmware_elf() else { return };
        let mut rng = Rng(0x00AE_2057_A7F1_1647);
        let mut host = HostSlots::boot();
        let mut file = HEADER.to_vec();
        let mut expected = Vec::new();
        let mut boots = vec!["boot: slot A active, sequence 0, table crc=".to_string()];
        let mut frame_index = 0;
        // Any GNSS time at all, from a clock of its own (so the frames are those of the flight
        // before frames had a time): static tables ignore it.
        let mut clock = Rng(0x7143_0000_0000_0001);
        let mut fly = |host: &HostSlots, file: &mut Vec<u8>, expected: &mut Vec<String>, rng: &mut Rng| {
            let policy = host.policy();
            for frame in frames(rng, policy.grid(), 250, |_| clock.next_u64() as i64) {
                file.extend_from_slice(&frame.to_record());
                expected.push(expected_frame_line(frame_index, host.active_name(), &policy, &frame));
                frame_index += 1;
            }
        };
        let next_uplink = |expected: &[String]| expected.iter().filter(|l| l.starts_with("uplink ")).count() + 1;
        let uplink =
            |host: &mut HostSlots, file: &mut Vec<u8>, expected: &mut Vec<String>, image: &[u8], rejected_at| {
                file.extend_from_slice(&uplink_record_header(image.len() as u32));
                file.extend_from_slice(image);
                let k = next_uplink(expected);
                expected.push(format!("uplink {k}: {}", host.uplink(image, rejected_at)));
            };
        let reset = |host: &HostSlots, file: &mut Vec<u8>, boots: &mut Vec<String>| {
            file.push(TAG_RESET);
            boots.push(host.boot_line());
        };

        let mut corrupted_2d = TABLE_2D.to_vec();
        corrupted_2d[TABLE_2D.len() / 2] ^= 0x01;
        let mut corrupted_3d = TABLE_3D.to_vec();
        corrupted_3d[100] ^= 0x80; // in the alphabet
        let oversize = vec![0x5Au8; SLOTS[0].capacity() + 1];

        fly(&host, &mut file, &mut expected, &mut rng);
        assert_eq!(host.inactive_name(), 'B');
        uplink(&mut host, &mut file, &mut expected, TABLE_2D, None); // → B, sequence 1
        reset(&host, &mut file, &mut boots); // after an activation: boots B
        fly(&host, &mut file, &mut expected, &mut rng);
        uplink(&mut host, &mut file, &mut expected, &corrupted_2d, Some("crc")); // → A, rejected
        fly(&host, &mut file, &mut expected, &mut rng);
        uplink(&mut host, &mut file, &mut expected, &TABLE_2D[..TABLE_2D.len() / 2], Some("crc"));
        uplink(&mut host, &mut file, &mut expected, &other_mission_table(), Some("mission"));
        uplink(&mut host, &mut file, &mut expected, &oversize, Some("size"));
        // The 3D table, cut by a reset after 16 KiB of it were programmed into A: boots B again.
        let cut = 16 * 1024;
        file.extend_from_slice(&interrupted_record_header(TABLE_3D.len() as u32, cut as u32));
        file.extend_from_slice(TABLE_3D);
        let k = next_uplink(&expected);
        expected.push(format!("uplink {k}: {}", host.interrupted(TABLE_3D, cut)));
        boots.push(host.boot_line());
        fly(&host, &mut file, &mut expected, &mut rng);
        assert_eq!(host.active_name(), 'B');
        uplink(&mut host, &mut file, &mut expected, TABLE_3D, None); // → A, sequence 2
        reset(&host, &mut file, &mut boots); // boots A, the newest
        fly(&host, &mut file, &mut expected, &mut rng);
        uplink(&mut host, &mut file, &mut expected, &corrupted_3d, Some("crc")); // → B, rejected
        fly(&host, &mut file, &mut expected, &mut rng);
        assert_eq!((host.active_name(), host.seq), ('A', 2));

        let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("firmware-flight.bin");
        std::fs::write(&path, &file).unwrap();
        let run = qemu(elf, &[path.to_str().unwrap()]);
        assert_lines(&run, &expected);
        let commands = expected.iter().filter(|l| l.contains(" cmd ")).count();
        let errors = expected.iter().filter(|l| l.contains(" error ")).count();
        assert!(commands > 600, "only {commands} of {frame_index} frames gave a command");
        for error in ["OutsideGrid", "OutsideBand", "NotFinite"] {
            let n = expected.iter().filter(|l| l.ends_with(&format!(" error {error}"))).count();
            assert!(n >= 10, "only {n} frames give {error}: the frames should exercise every outcome");
        }
        // Every observation, the calm one included, is decided (and its command checked) often.
        for obs in ["0", "1", "2", "3", "4", "5", "6", "7", "calm"] {
            let n = expected.iter().filter(|l| l.contains(&format!(" obs={obs} cmd "))).count();
            assert!(n >= 10, "only {n} frames observe {obs}: the frames should exercise every observation");
        }
        let end = format!(
            "end: {frame_index} frames ({commands} commands, {errors} errors), 8 uplinks (2 accepted, 5 rejected, 1 cut by a reset), 3 resets"
        );
        assert!(run.stdout.contains(&end), "expected `{end}` in:\n{}", run.stdout);
        // The boots: the host model's slot and sequence, and the bench's exact line.
        let got: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with("boot: slot")).collect();
        assert_eq!(got.len(), boots.len(), "{}", run.stdout);
        for (got, want) in got.iter().zip(&boots) {
            assert!(got.starts_with(want.as_str()), "firmware: {got}\nhost model: {want}…");
        }
        let bench = bench_boot_lines(&file);
        assert_eq!(run.stdout.lines().filter(|l| l.starts_with("boot: ")).collect::<Vec<_>>(), bench);
        assert!(got[1].ends_with("slot A standby, sequence 0, table crc=0xb22d42f4"), "{}", got[1]);
        assert!(got[2].ends_with("slot A uncommitted (no record)"), "{}", got[2]);
        let resumes = run.stdout.lines().filter(|l| l.starts_with("resume: after reset ")).count();
        assert_eq!(resumes, 3, "{}", run.stdout);
    }

    /// The firmware built with the test key: signed uplinks fly their inner table with their own
    /// sequence; a raw table, another key's table, a tampered one and a replay of an older signed
    /// table are refused with their one-line reasons; the boots after resets keep the highest
    /// sequence (the host model's).
    #[test]
    fn a_signed_flight_accepts_signed_uplinks_and_refuses_a_replayed_older_one() {
        let Some(elf) = signed_firmware_elf() else { return };
        let seal = seal_with_test_key;
        let mut rng = Rng(0x5167_4ED0_F11E_0001);
        let mut host = HostSlots::boot();
        let (mut file, mut expected, mut boots) = (HEADER.to_vec(), Vec::new(), Vec::new());
        let mut frame_index = 0;
        let mut clock = Rng(0x7143_0000_0000_0002);
        let mut fly = |host: &HostSlots, file: &mut Vec<u8>, expected: &mut Vec<String>, rng: &mut Rng| {
            let policy = host.policy();
            for frame in frames(rng, policy.grid(), 100, |_| clock.next_u64() as i64) {
                file.extend_from_slice(&frame.to_record());
                expected.push(expected_frame_line(frame_index, host.active_name(), &policy, &frame));
                frame_index += 1;
            }
        };
        let mut k = 0;
        let mut uplink = |host: &mut HostSlots,
                          file: &mut Vec<u8>,
                          expected: &mut Vec<String>,
                          image: &[u8],
                          table: &[u8],
                          seq,
                          why| {
            file.extend_from_slice(&uplink_record_header(image.len() as u32));
            file.extend_from_slice(image);
            k += 1;
            expected.push(format!("uplink {k}: {}", host.uplink_flying(image, table, seq, why)));
        };
        let mut tampered = seal(TABLE_3D, 9);
        tampered[22 + 500] ^= 0x02;
        let end = 22 + TABLE_3D.len();
        let crc = policy_runtime::crc32(&tampered[22..end - 4]);
        tampered[end - 4..end].copy_from_slice(&crc.to_le_bytes());
        fly(&host, &mut file, &mut expected, &mut rng);
        uplink(&mut host, &mut file, &mut expected, &seal(TABLE_2D, 4), TABLE_2D, 4, None); // → B, sequence 4
        file.push(TAG_RESET);
        boots.push(host.boot_line());
        fly(&host, &mut file, &mut expected, &mut rng);
        let unsigned = Some("signature: unsigned table, but a signature is required");
        uplink(&mut host, &mut file, &mut expected, TABLE_3D, TABLE_3D, 0, unsigned);
        let bad = Some("signature: signature does not verify");
        uplink(&mut host, &mut file, &mut expected, &tampered, TABLE_3D, 0, bad);
        let replay = Some("sequence: sequence 2 is not above the active table's 4 (rollback)");
        uplink(&mut host, &mut file, &mut expected, &seal(TABLE_3D, 2), TABLE_3D, 0, replay);
        fly(&host, &mut file, &mut expected, &mut rng);
        uplink(&mut host, &mut file, &mut expected, &seal(TABLE_3D, 9), TABLE_3D, 9, None); // → A, sequence 9
        file.push(TAG_RESET);
        boots.push(host.boot_line());
        fly(&host, &mut file, &mut expected, &mut rng);
        assert_eq!((host.active_name(), host.seq), ('A', 9));

        let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("firmware-signed-flight.bin");
        std::fs::write(&path, &file).unwrap();
        let run = qemu(elf, &[path.to_str().unwrap()]);
        assert_lines(&run, &expected);
        assert!(
            run.stdout.contains(", 5 uplinks (2 accepted, 3 rejected, 0 cut by a reset), 2 resets"),
            "{}",
            run.stdout
        );
        let got: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with("boot: slot")).collect();
        assert_eq!(got.len(), 1 + boots.len(), "{}", run.stdout);
        for (got, want) in got[1..].iter().zip(&boots) {
            assert!(got.starts_with(want.as_str()), "firmware: {got}\nhost model: {want}…");
        }
        // The stack peak with the verifier in the uplink path (README, "The flight computer").
        let peak = run.stdout.lines().find_map(|l| l.strip_prefix("stack: peak ")).expect("a stack line");
        let bytes: usize = peak.split(' ').next().unwrap().parse().unwrap();
        assert!(bytes < 24 * 1024, "stack peak {bytes} bytes: more than 24 KiB");
    }

    /// The flight embedded in the image, as `cargo fw` runs it.
    #[test]
    fn the_embedded_flight_matches_the_host_runtime() {
        let Some(elf) = firmware_elf() else { return };
        let mut host = HostSlots::boot();
        let mut expected = Vec::new();
        let (mut frames, mut uplinks) = (0, 0);
        let mut boots = vec![host.boot_line()];
        for step in DEFAULT_FLIGHT {
            match *step {
                Step::Reset => boots.push(host.boot_line()),
                Step::Frame(frame) => {
                    expected.push(expected_frame_line(frames, host.active_name(), &host.policy(), &frame));
                    frames += 1;
                }
                Step::Uplink(link) => {
                    uplinks += 1;
                    let (image, note, rejected_at) = match link {
                        Link::Intact => (UPLINK_TABLE.to_vec(), "", None),
                        Link::Flip { offset, mask } => {
                            let mut image = UPLINK_TABLE.to_vec();
                            image[offset] ^= mask;
                            (image, " (one byte flipped in transit)", Some("crc"))
                        }
                        Link::Cut { len } => (UPLINK_TABLE[..len].to_vec(), " (link lost mid-transfer)", Some("crc")),
                    };
                    let line = host.uplink(&image, rejected_at);
                    let (len, rest) = line.split_once(" bytes").unwrap();
                    expected.push(format!("uplink {uplinks}: {len} bytes{note}{rest}"));
                }
            }
        }
        assert_eq!(host.active_name(), 'B');
        let run = qemu(elf, &[]);
        assert_lines(&run, &expected);
        assert!(run.stdout.starts_with("boot: factory table installed in slot A, sequence 0\n"), "{}", run.stdout);
        let got: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with("boot: slot")).collect();
        assert_eq!(got.len(), boots.len(), "{}", run.stdout);
        for (got, want) in got.iter().zip(&boots) {
            assert!(got.starts_with(want.as_str()), "firmware: {got}\nhost model: {want}…");
        }
        let table = Policy::from_bytes(TABLE_3D).unwrap();
        assert!(run.stdout.contains(&format!("crc={:#010x}", table.crc32())));
        // Static tables only: no frame line names a time.
        assert!(!run.stdout.lines().any(|l| l.starts_with("frame ") && l.contains(" t=")), "{}", run.stdout);
        // RAM is 128 KiB less the 64-byte reset log; no statics, so the stack has it all. The
        // firmware reports its stack's peak at the end of each boot's replay.
        for peak in run.stdout.lines().filter_map(|l| l.strip_prefix("stack: peak ")) {
            let (used, size) = peak.split_once(" of ").unwrap();
            let used: usize = used.parse().unwrap();
            assert_eq!(size, "131008 bytes");
            assert!(used < 24 * 1024, "stack peak {used} bytes: more than 24 KiB");
        }
    }

    /// `table` in an envelope signed with `sequence` by the committed test key
    /// (`firmware-example/keys/test.key`, the key the signed firmware is built with).
    fn seal_with_test_key(table: &[u8], sequence: u32) -> Vec<u8> {
        let key = Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/keys/test.key");
        let signer = planner_host::compile::sign::read_signing_key(&key).unwrap();
        planner_host::compile::sign::seal(table, &signer, sequence).unwrap()
    }

    /// A flight file being written and the lines the host model expects of it.
    struct TimedFlight {
        host: HostSlots,
        file: Vec<u8>,
        expected: Vec<String>,
        /// Every frame with the table kind that decided it (`true`: time-sliced).
        frames: Vec<(Frame, bool)>,
        boots: Vec<String>,
        uplinks: usize,
        rng: Rng,
        clock: Rng,
    }

    impl TimedFlight {
        fn new(seed: u64) -> Self {
            TimedFlight {
                host: HostSlots::boot(),
                file: HEADER.to_vec(),
                expected: Vec::new(),
                frames: Vec::new(),
                boots: vec!["boot: slot A active, sequence 0, table crc=".to_string()],
                uplinks: 0,
                rng: Rng(seed),
                clock: Rng(seed ^ 0x7143),
            }
        }

        /// `count` frames on the active table. Every fourth frame's time is the next of
        /// [`time_probes`]; the others are uniform over the horizon of `tests::default_timed_2d`.
        fn fly(&mut self, count: usize) {
            let probes = time_probes();
            let (epoch, span_s) = (TIMED_EPOCH_UNIX_S, u64::from(TIMED_BINS) * u64::from(TIMED_BIN_S));
            let (base, clock) = (self.frames.len(), &mut self.clock);
            let time = |i: usize| {
                let n = base + i;
                if n.is_multiple_of(4) {
                    probes[(n / 4) % probes.len()]
                } else {
                    epoch + clock.below(span_s) as i64
                }
            };
            let policy = self.host.policy();
            for frame in frames(&mut self.rng, policy.grid(), count, time) {
                self.file.extend_from_slice(&frame.to_record());
                let index = self.frames.len();
                self.expected.push(expected_frame_line(index, self.host.active_name(), &policy, &frame));
                self.frames.push((frame, policy.sliced().is_some()));
            }
        }

        /// An uplink of `image`, which flies `table` with `seq` unless `rejected_at`.
        fn uplink(&mut self, image: &[u8], table: &[u8], seq: u32, rejected_at: Option<&str>) {
            self.file.extend_from_slice(&uplink_record_header(image.len() as u32));
            self.file.extend_from_slice(image);
            self.uplinks += 1;
            let line = self.host.uplink_flying(image, table, seq, rejected_at);
            self.expected.push(format!("uplink {}: {line}", self.uplinks));
        }

        fn reset(&mut self) {
            self.file.push(TAG_RESET);
            self.boots.push(self.host.boot_line());
        }

        /// Runs the file in QEMU and checks every frame, uplink and boot line; returns the output.
        fn run(&self, elf: &Path, name: &str) -> String {
            let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
            std::fs::write(&path, &self.file).unwrap();
            let run = qemu(elf, &[path.to_str().unwrap()]);
            assert_lines(&run, &self.expected);
            let got: Vec<&str> = run.stdout.lines().filter(|l| l.starts_with("boot: slot")).collect();
            assert_eq!(got.len(), self.boots.len(), "{}", run.stdout);
            for (got, want) in got.iter().zip(&self.boots) {
                assert!(got.starts_with(want.as_str()), "firmware: {got}\nhost model: {want}…");
            }
            let peak = run.stdout.lines().find_map(|l| l.strip_prefix("stack: peak ")).expect("a stack line");
            let bytes: usize = peak.split(' ').next().unwrap().parse().unwrap();
            eprintln!("{name}: stack peak {bytes} bytes");
            assert!(bytes < 24 * 1024, "stack peak {bytes} bytes: more than 24 KiB");
            run.stdout
        }
    }

    /// The times that must be tried on the time-sliced table of `tests::default_timed_2d`, from its
    /// epoch, bin and bin count alone: every bin boundary `epoch + k·bin` (k = 0 … bins, the last
    /// the end of the horizon) and the second before each, a day before the epoch and a day after
    /// the end, and the extremes of `i64`.
    fn time_probes() -> Vec<i64> {
        let (epoch, bin) = (TIMED_EPOCH_UNIX_S, i64::from(TIMED_BIN_S));
        let end = epoch + i64::from(TIMED_BINS) * bin;
        let mut probes: Vec<i64> =
            (0..=i64::from(TIMED_BINS)).flat_map(|k| [epoch + k * bin, epoch + k * bin - 1]).collect();
        probes.extend([epoch - 86_400, end + 86_400, i64::MIN, i64::MAX]);
        probes
    }

    /// A time-sliced table of the default 3D plan (planner-host's `compile_sliced`) that does not fit
    /// a slot: nine seeded random slices on the plan's states (random, so that no block repeats and
    /// the size is some 34 kB a slice).
    fn oversize_sliced() -> Vec<u8> {
        use planner_host::compile::sliced::{compile_sliced, TimeSlices};
        use rand::{Rng as _, SeedableRng};
        let (plan, _) = tests::default_compiled(planner_host::scenario::Mode::ThreeD);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x0005_10A7);
        let policies: Vec<Vec<Option<u8>>> = (0..9)
            .map(|_| {
                plan.solution
                    .policy
                    .iter()
                    .map(|a| a.map(|_| rng.random_range(0..policy_runtime::MDP_ACTIONS)))
                    .collect()
            })
            .collect();
        let slices = TimeSlices { epoch_unix_s: TIMED_EPOCH_UNIX_S, bin_s: TIMED_BIN_S, policies: &policies };
        let bytes = compile_sliced(plan, &slices, None).unwrap().bytes;
        assert!(bytes.len() > SLOTS[0].capacity(), "{} bytes fit a slot", bytes.len());
        bytes
    }

    /// A time-sliced (format version 3) table in QEMU: the default mission planned in time (six
    /// hourly bins in 2D, planner-host's `compile_timed`) uplinked over the factory 3D table, 650
    /// frames at times across its slices, on every bin boundary and the second before it, before the
    /// epoch and at and after the end of its horizon; a reset (it boots again, its time axis on the
    /// boot line); a damaged copy (crc) and a time-sliced table too large for a slot (size)
    /// rejected; then the static 2D table replaces it and the time is ignored again. Every frame line
    /// is `AnyPolicy::decide_at` of the host's own decode of the table, with `SlicedPolicy::slice_at`
    /// for the slice it names.
    #[test]
    fn a_time_sliced_table_flies_in_time_and_every_line_matches_the_host_runtime() {
        let Some(elf) = firmware_elf() else { return };
        let sliced = &tests::default_timed_2d().1.bytes;
        let host_sliced = SlicedPolicy::from_bytes(sliced).unwrap();
        assert_eq!(host_sliced.slice_count(), TIMED_BINS);
        let oversize = oversize_sliced();
        let mut flipped = sliced.clone();
        flipped[sliced.len() / 2] ^= 0x08;
        let mut f = TimedFlight::new(0x7153_11CE_D0F1_0003);
        f.fly(50);
        f.uplink(sliced, sliced, 1, None); // → B, sequence 1
        f.fly(300);
        f.reset(); // boots B, the time-sliced table
        f.fly(200);
        f.uplink(&flipped, &flipped, 0, Some("crc"));
        let capacity = SLOTS[0].capacity();
        let size = format!("size: {} bytes for a {capacity}-byte slot", oversize.len());
        f.uplink(&oversize, &oversize, 0, Some(&size));
        f.fly(150);
        f.uplink(TABLE_2D, TABLE_2D, 2, None); // → A, sequence 2: a static table again
        f.fly(100);
        f.reset();
        f.fly(50);
        let stdout = f.run(elf, "firmware-timed-flight.bin");

        let (epoch, bin) = (TIMED_EPOCH_UNIX_S, i64::from(TIMED_BIN_S));
        let end = epoch + i64::from(TIMED_BINS) * bin;
        let lines = |needle: &str| f.expected.iter().filter(|l| l.contains(needle)).count();
        let frames = f.frames.len();
        let commands = lines(" cmd ");
        let end_line = format!(
            "end: {frames} frames ({commands} commands, {} errors), 4 uplinks (2 accepted, 2 rejected, 0 cut by a reset), 2 resets",
            frames - commands
        );
        assert!(stdout.contains(&end_line), "expected `{end_line}` in:\n{stdout}");
        // The boot on the time-sliced table names its time axis (values from the fixture's
        // scenario: six slices of an hour from 1999-05-04T00:00:00Z; 21·21·9 states).
        let boot = stdout.lines().filter(|l| l.starts_with("boot: slot")).nth(1).unwrap();
        let want = format!(
            "boot: slot B active, sequence 1, table crc={:#010x} grid 21x21x1, 3969 states, 6 slices of 3600 s from t=925776000; slot A standby, sequence 0, table crc=0xb22d42f4",
            host_sliced.crc32()
        );
        assert_eq!(boot, want);
        assert_eq!(stdout.lines().filter(|l| l.starts_with("boot: ")).collect::<Vec<_>>(), bench_boot_lines(&f.file));
        // Every bin boundary is the later bin; the second before it the earlier one; the horizon's
        // ends are the runtime's typed errors (the rule of the table format, written out here).
        for k in 0..i64::from(TIMED_BINS) {
            assert!(lines(&format!(" t={} slice={k} ", epoch + k * bin)) > 0, "no frame at the start of bin {k}");
            assert!(
                lines(&format!(" t={} slice={k} ", epoch + (k + 1) * bin - 1)) > 0,
                "no frame at the end of bin {k}"
            );
        }
        for t in [epoch - 1, epoch - 86_400, i64::MIN] {
            assert!(lines(&format!(" t={t} error BeforeEpoch")) > 0, "t = {t}");
        }
        for t in [end, end + 86_400, i64::MAX] {
            assert!(lines(&format!(" t={t} error AfterHorizon")) > 0, "t = {t}");
        }
        for k in 0..TIMED_BINS {
            let n = lines(&format!(" slice={k} obs="));
            assert!(n >= 10, "only {n} commands from slice {k}");
        }
        // The time matters: frames the table answers differently than it would at the epoch.
        let timed: Vec<&Frame> = f.frames.iter().filter(|(_, s)| *s).map(|(fr, _)| fr).collect();
        let moved = timed
            .iter()
            .filter(|fr| {
                let at = host_sliced.decide_at(fr.time_unix_s, &fr.observation());
                at.is_ok() && at != host_sliced.decide_at(epoch, &fr.observation())
            })
            .count();
        eprintln!(
            "time-sliced table: {} bytes; {} frames flown on it, {moved} of them commanded otherwise than at the epoch",
            sliced.len(),
            timed.len()
        );
        // (Measured 26 of them; a control that the frames reach slices that differ, not a property of
        // the table.)
        assert!(moved >= 20, "only {moved} frames depend on the time");
        // After the static table took over, a time outside the old horizon is no error.
        let last_static = f.frames.iter().enumerate().skip(frames - 150);
        let late = last_static.filter(|(i, (fr, s))| !s && fr.time_unix_s >= end && f.expected[*i].contains(" cmd "));
        assert!(late.count() > 0);
    }

    /// The firmware built with the test key: a time-sliced table in a signed envelope is verified,
    /// flies with the frames' times, and is verified again when it boots after a reset.
    #[test]
    fn a_signed_time_sliced_table_flies_in_time() {
        let Some(elf) = signed_firmware_elf() else { return };
        let sliced = &tests::default_timed_2d().1.bytes;
        let envelope = seal_with_test_key(sliced, 3);
        let mut f = TimedFlight::new(0x7153_11CE_D0F1_0004);
        f.fly(20);
        f.uplink(&envelope, sliced, 3, None); // → B, sequence 3
        f.fly(100);
        f.reset();
        f.fly(60);
        f.uplink(sliced, sliced, 0, Some("signature: unsigned table, but a signature is required"));
        f.fly(20);
        let stdout = f.run(elf, "firmware-signed-timed-flight.bin");
        assert!(stdout.contains(", 2 uplinks (1 accepted, 1 rejected, 0 cut by a reset), 1 resets"), "{stdout}");
        let boot = stdout.lines().filter(|l| l.starts_with("boot: slot")).nth(1).unwrap();
        assert!(
            boot.starts_with("boot: slot B active, sequence 3, ")
                && boot.contains(", 6 slices of 3600 s from t=925776000; "),
            "{boot}"
        );
    }

    #[test]
    fn a_panic_or_a_hardfault_ends_qemu_with_a_failure_code() {
        let Some(elf) = firmware_elf() else { return };
        let run = qemu(elf, &["--panic"]);
        assert_eq!(run.code, Some(101), "{}", run.stdout);
        assert!(run.stdout.contains("panic: "), "{}", run.stdout);
        let run = qemu(elf, &["--fault"]);
        assert_eq!(run.code, Some(3), "{}", run.stdout);
        assert!(run.stdout.contains("hardfault: pc="), "{}", run.stdout);
    }

    #[test]
    fn a_damaged_flight_file_fails_the_replay() {
        let Some(elf) = firmware_elf() else { return };
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        let frame = Frame {
            time_unix_s: firmware_example::flight::LAUNCH_UNIX_S,
            lat_deg: 35.6,
            lon_deg: -96.3,
            alt_m: 19_400.0,
            wind_east_mps: 2.0,
            wind_north_mps: 1.0,
        };
        let mut truncated = HEADER.to_vec();
        truncated.extend_from_slice(&frame.to_record());
        truncated.extend_from_slice(&frame.to_record()[..10]);
        let path = dir.join("firmware-truncated.bin");
        std::fs::write(&path, &truncated).unwrap();
        let run = qemu(elf, &[path.to_str().unwrap()]);
        assert_eq!(run.code, Some(1), "{}", run.stdout);
        assert!(run.stdout.contains("frame 0: slot=A obs=1 cmd "), "{}", run.stdout);
        assert!(run.stdout.contains("replay failed: flight source: file ends inside a record"), "{}", run.stdout);
        let path = dir.join("firmware-not-a-flight.bin");
        std::fs::write(&path, b"hello").unwrap();
        let run = qemu(elf, &[path.to_str().unwrap()]);
        assert_eq!(run.code, Some(1), "{}", run.stdout);
        assert!(run.stdout.contains("not a flight file"), "{}", run.stdout);
    }
}
