//! The flight computer's uplink receiver fed any packet stream: `Slots::boot` on the factory table,
//! `receive`, every packet `write`n, `finish`. Accepted or rejected, never a panic; a rejected uplink
//! leaves the active table serving (same CRC), an accepted one is what `policy()` now holds and
//! answers `decide` at every probed cell centre and layer.
//!
//! Input: packets, each a length byte `n` and then `n` bytes (fewer if the input ends), like the
//! 64-byte packets of `firmware-example::replay`.
#![no_main]

use firmware_example::slots::{Bank, Slots};
use firmware_example::UPLINK_TABLE;
use libfuzzer_sys::fuzz_target;
use policy_runtime::{Observation, Position};

/// The firmware's bank size (`firmware-example/memory.x`: two 40 KiB banks).
const BANK_BYTES: usize = 40 * 1024;

/// Two banks leaked once, as the library's host tests leak theirs; each input boots afresh on them.
fn banks() -> (Bank, Bank) {
    struct Raw(*mut u8, *mut u8);
    // SAFETY: the pointers are only dereferenced on the fuzzing thread (libFuzzer runs one input at
    // a time on one thread), below.
    unsafe impl Sync for Raw {}
    unsafe impl Send for Raw {}
    static RAW: std::sync::OnceLock<Raw> = std::sync::OnceLock::new();
    let leak = || Box::leak(vec![0u8; BANK_BYTES].into_boxed_slice()).as_mut_ptr();
    let raw = RAW.get_or_init(|| Raw(leak(), leak()));
    // SAFETY: each pointer is a leaked `BANK_BYTES` allocation. The `Slots` of the previous input (the
    // only other user of these bytes) was dropped when its `fuzz_target!` body returned, so these are
    // the only live references to the memory, as `Bank::new` requires.
    let (a, b) = unsafe {
        (std::slice::from_raw_parts_mut(raw.0, BANK_BYTES), std::slice::from_raw_parts_mut(raw.1, BANK_BYTES))
    };
    // The factory image: the default 2D table (the same mission as the 3D one, and 15 times shorter
    // to check bit by bit on every input).
    a[..UPLINK_TABLE.len()].copy_from_slice(UPLINK_TABLE);
    (Bank::new(a), Bank::new(b))
}

fuzz_target!(|data: &[u8]| {
    let (a, b) = banks();
    let mut slots = Slots::boot(a, UPLINK_TABLE.len(), b).expect("the factory table boots");
    let factory_crc = slots.policy().crc32();
    let mut rx = slots.receive();
    let mut rest = data;
    while let Some((&n, tail)) = rest.split_first() {
        let (packet, after) = tail.split_at(usize::from(n).min(tail.len()));
        rx.write(packet);
        rest = after;
    }
    match rx.finish() {
        Err(rejection) => {
            assert_eq!(slots.policy().crc32(), factory_crc, "a rejected uplink ({rejection}) changed the table");
            assert_eq!(slots.active_slot(), 'A');
        }
        Ok(crc) => {
            assert_eq!(slots.policy().crc32(), crc);
            assert_eq!(slots.active_slot(), 'B');
            let grid = slots.policy().table().grid;
            for (ix, iy) in [(0, 0), (grid.nx - 1, grid.ny - 1), (grid.nx / 2, grid.ny / 2)] {
                let (east_m, north_m) = grid.cell_centre_m(ix, iy);
                for iz in [0, grid.nz - 1] {
                    for (wind_east_mps, wind_north_mps) in [(0.0, 0.0), (7.0, -3.0), (-20.0, 1.0)] {
                        let position = Position::Local { east_m, north_m };
                        let obs = Observation { position, alt_m: grid.layer_alt_m(iz), wind_east_mps, wind_north_mps };
                        let command = slots.policy().decide(&obs);
                        assert!(command.is_ok(), "cell ({ix}, {iy}) layer {iz}: {command:?}");
                    }
                }
            }
        }
    }
});
