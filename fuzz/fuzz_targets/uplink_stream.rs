//! The flight computer's uplink receiver fed any packet stream: `Slots::boot` on the factory table
//! (over the host flash simulator), `receive`, every packet `write`n, `finish`. Accepted or rejected,
//! never a panic; a rejected uplink leaves the active table serving (same slot, same CRC), an accepted
//! one is what `policy()` now holds, with the sequence it was given, and it answers `decide_at` (at its
//! epoch, if it is time-sliced) at every
//! probed cell centre and layer; and the next boot flies the same table.
//!
//! Input: packets, each a length byte `n` and then `n` bytes (fewer if the input ends), like the
//! 64-byte packets of `firmware-example::replay`.
#![no_main]

use firmware_example::flash::sim::SimFlash;
use firmware_example::slots::Slots;
use firmware_example::UPLINK_TABLE;
use libfuzzer_sys::fuzz_target;
use policy_runtime::{Observation, Position};

/// The flash after the first boot: the factory table (the default 2D table, the same mission as the 3D
/// one and 15 times shorter to check on every input) installed in slot A. Made once, cloned per input.
fn factory_flash() -> SimFlash {
    static FLASH: std::sync::OnceLock<SimFlash> = std::sync::OnceLock::new();
    FLASH
        .get_or_init(|| {
            let (slots, _) =
                Slots::boot(SimFlash::new(), UPLINK_TABLE).map_err(|(_, e)| e).expect("the factory table boots");
            slots.into_flash()
        })
        .clone()
}

fuzz_target!(|data: &[u8]| {
    let (mut slots, _) =
        Slots::boot(factory_flash(), UPLINK_TABLE).map_err(|(_, e)| e).expect("the factory flash boots");
    let (factory_slot, factory_crc) = (slots.active_slot(), slots.policy().crc32());
    let sequence = slots.next_sequence();
    let mut rx = slots.receive();
    let mut rest = data;
    while let Some((&n, tail)) = rest.split_first() {
        let (packet, after) = tail.split_at(usize::from(n).min(tail.len()));
        rx.write(packet);
        rest = after;
    }
    match rx.finish(sequence) {
        Err(rejection) => {
            assert_eq!(slots.policy().crc32(), factory_crc, "a rejected uplink ({rejection}) changed the table");
            assert_eq!(slots.active_slot(), factory_slot);
        }
        Ok(accepted) => {
            assert_eq!(slots.policy().crc32(), accepted.crc);
            assert_eq!(accepted.seq, sequence);
            assert_ne!(slots.active_slot(), factory_slot);
            let grid = *slots.policy().grid();
            // A time inside the table's horizon: a time-sliced table's epoch (a static one ignores it).
            let time_unix_s = slots.policy().sliced().map_or(0, |p| p.table().epoch_unix_s);
            for (ix, iy) in [(0, 0), (grid.nx - 1, grid.ny - 1), (grid.nx / 2, grid.ny / 2)] {
                let (east_m, north_m) = grid.cell_centre_m(ix, iy);
                for iz in [0, grid.nz - 1] {
                    for (wind_east_mps, wind_north_mps) in [(0.0, 0.0), (7.0, -3.0), (-20.0, 1.0)] {
                        let position = Position::Local { east_m, north_m };
                        let obs = Observation { position, alt_m: grid.layer_alt_m(iz), wind_east_mps, wind_north_mps };
                        let command = slots.policy().decide_at(time_unix_s, &obs);
                        assert!(command.is_ok(), "cell ({ix}, {iy}) layer {iz}: {command:?}");
                    }
                }
            }
            let (slot, crc) = (slots.active_slot(), accepted.crc);
            let (again, _) = Slots::boot(slots.into_flash(), UPLINK_TABLE).map_err(|(_, e)| e).expect("reboots");
            assert_eq!((again.active_slot(), again.policy().crc32()), (slot, crc), "a reboot flies the accepted table");
        }
    }
});
