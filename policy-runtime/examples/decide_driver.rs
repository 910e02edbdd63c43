//! Builds the default scenario's table shape (21 × 21 × 11 cells and layers, the full 46-command
//! alphabet, 6-bit entries) in memory, encodes it, decodes it, and calls `decide()` N times for a
//! fixed observation, so that `valgrind --tool=callgrind` can count instructions per decision:
//! run with N = 1000 and N = 2000 and divide the difference by 1000 (this cancels the set-up).
//! `scripts/callgrind-decide.sh` does exactly that.
//!
//! With a third argument, a table image file (either version, loaded with `AnyPolicy`), it calls
//! `decide_at` on that table instead, the time stepping through the middle of every slice in turn
//! (for a static table the time is ignored).
//!
//! Usage: `decide_driver [N] [local|latlon] [IMAGE]` (defaults: 1000, local, the built-in table).

#[path = "../tests/common/mod.rs"]
mod common;

use core::hint::black_box;
use policy_runtime::{AnyPolicy, Observation, Policy, Position};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: u64 = match args.next() {
        Some(s) => s.parse().unwrap_or_else(|_| {
            eprintln!("decide_driver: N must be a non-negative integer, got {s:?}");
            std::process::exit(2);
        }),
        None => 1000,
    };
    let position = match args.next().as_deref() {
        None | Some("local") => Position::Local { east_m: -63_250.0, north_m: 118_400.0 },
        Some("latlon") => Position::LatLon { lat_deg: 36.66, lon_deg: -97.0 },
        Some(other) => {
            eprintln!("decide_driver: position mode must be local or latlon, got {other:?}");
            std::process::exit(2);
        }
    };

    if let Some(path) = args.next() {
        return timed(n, position, &path);
    }
    let entries = common::realistic_entries();
    let image = common::encode(&common::realistic_table(&entries));
    let policy = match Policy::from_bytes(&image) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("decide_driver: table rejected: {e}");
            std::process::exit(1);
        }
    };
    let obs = Observation { position, alt_m: 19_520.0, wind_east_mps: -4.2, wind_north_mps: 1.3 };

    let mut checksum: u32 = 0;
    for _ in 0..n {
        let result = black_box(&policy).decide(black_box(&obs));
        if let Ok(cmd) = black_box(result) {
            checksum = checksum.wrapping_add(u32::from(cmd.action));
        }
    }
    let first = policy.decide(&obs);
    println!(
        "image {} bytes, crc32 {:#010x}; {n} decisions; command {:?}; checksum {checksum}",
        image.len(),
        policy.crc32(),
        first
    );
}

/// The observation of [`main`] at the middle of slice `i mod slices` (time 0 for a static table).
fn timed(n: u64, position: Position, path: &str) {
    let image = std::fs::read(path).unwrap_or_else(|e| {
        eprintln!("decide_driver: {path}: {e}");
        std::process::exit(1);
    });
    let policy = AnyPolicy::from_bytes(&image).unwrap_or_else(|e| {
        eprintln!("decide_driver: {path}: table rejected: {e}");
        std::process::exit(1);
    });
    let (epoch_s, bin_s, slices) = match &policy {
        AnyPolicy::Sliced(p) => (p.table().epoch_unix_s, i64::from(p.table().bin_s), u64::from(p.slice_count())),
        _ => (0, 1, 1),
    };
    let obs = Observation { position, alt_m: 19_520.0, wind_east_mps: -4.2, wind_north_mps: 1.3 };
    let mut checksum: u32 = 0;
    for i in 0..n {
        let t = epoch_s + (i % slices) as i64 * bin_s + bin_s / 2;
        if let Ok(cmd) = black_box(&policy).decide_at(black_box(t), black_box(&obs)) {
            checksum = checksum.wrapping_add(u32::from(cmd.action));
        }
    }
    println!(
        "image {} bytes, crc32 {:#010x}; {n} decisions over {slices} slices; checksum {checksum}",
        image.len(),
        policy.crc32()
    );
}
