//! Power cuts during table updates, on the host flash simulator
//! (`firmware_example::flash::sim::SimFlash`, the STM32F407 sector layout), with the firmware's own
//! slot code.
//!
//! Every test arms a cut at an erase or program step, runs an update until the power fails, powers
//! the flash back on, boots, and asserts:
//! - a table serves (boot never fails, never installs the factory table again once one was
//!   committed);
//! - it is exactly the newest table whose commit completed: the old one if the cut came before the
//!   commit word was fully programmed, the new one after; its bytes in flash equal that table's;
//! - no slot whose record says committed holds an image that does not validate (the commit is the
//!   last write: a record committed before its image is complete would be caught here);
//! - a rejected image is never active, whatever the cut.
//!
//! The step counts are computed here from the images by hand (two sector erases, one program per
//! 4-byte word of the image that is not all `0xFF`, then six record words), not taken from the
//! firmware. Each cut is tried as "nothing happened", "completed", and two seeded partial
//! operations (half a word's bits cleared, a sector partly erased and scrambled).

use firmware_example::boot::{BootReport, SlotStatus};
use firmware_example::flash::sim::{Partial, SimFlash};
use firmware_example::flash::{Flash, FlashError};
use firmware_example::slots::{read_record, Accepted, Rejection, Slots, SLOTS};
use firmware_example::trailer::State;
use firmware_example::DEFAULT_TABLE;
use policy_runtime::Policy;

const TABLE_3D: &[u8] = include_bytes!("../../firmware-example/tables/default-3d.bin");
const TABLE_2D: &[u8] = include_bytes!("../../firmware-example/tables/default-2d.bin");

/// Record words after the image: len, crc, seq, written, validated, confirmed.
const RECORD_WORDS: u64 = 6;
/// Record words a rejected image gets: len, crc, seq, written.
const RECORD_WORDS_REJECTED: u64 = 4;

/// Program steps for `image`: its 4-byte words (the last padded with 0xFF) that are not all 0xFF.
fn image_programs(image: &[u8]) -> u64 {
    image.chunks(4).filter(|w| w.iter().any(|&b| b != 0xFF)).count() as u64
}

/// The four ways a step is cut, seeded by the step.
fn partials(k: u64) -> [Partial; 4] {
    [Partial::Nothing, Partial::Done, Partial::Bits(k.wrapping_mul(2) + 1), Partial::Bits(k.wrapping_mul(2) + 2)]
}

/// A flash that has booted once: the factory table installed in slot A with sequence 0.
fn factory_flash() -> SimFlash {
    let (slots, report) = Slots::boot(SimFlash::new(), DEFAULT_TABLE).unwrap();
    assert!(report.factory_installed);
    slots.into_flash()
}

/// Boots and uplinks `image` in 64-byte packets, with the next sequence number.
fn uplink(flash: SimFlash, image: &[u8]) -> (Result<Accepted, Rejection>, SimFlash) {
    let (mut slots, report) = Slots::boot(flash, DEFAULT_TABLE).unwrap();
    assert!(!report.factory_installed);
    let seq = slots.next_sequence();
    let mut rx = slots.receive();
    for packet in image.chunks(64) {
        rx.write(packet);
    }
    let result = rx.finish(seq);
    (result, slots.into_flash())
}

/// Powers on, boots, checks the invariants; returns the report and the active slot's (image, seq).
fn reboot(mut flash: SimFlash, what: &str) -> (BootReport, Vec<u8>, u32, char, SimFlash) {
    flash.reboot();
    let (slots, report) = match Slots::boot(flash, DEFAULT_TABLE) {
        Ok(booted) => booted,
        Err((_, e)) => panic!("{what}: no table after the cut: {e}"),
    };
    assert!(!report.factory_installed, "{what}: the factory table was installed again");
    // The boot re-validated every slot whose record is complete: none may fail.
    for (slot, status) in SLOTS.iter().zip(report.slots) {
        assert!(!matches!(status, SlotStatus::Rejected(_)), "{what}: slot {} is committed but {status}", slot.name);
    }
    let (record, _) = read_record(slots.flash(), slots.active()).unwrap();
    let image = slots.flash().read(SLOTS[slots.active()].offset, record.len as usize).unwrap().to_vec();
    assert_eq!(slots.policy().crc32(), Policy::from_bytes(&image).unwrap().crc32(), "{what}");
    let (seq, name) = (slots.sequence(), slots.active_slot());
    (report, image, seq, name, slots.into_flash())
}

/// Cuts an uplink of `image` onto `base` at step `k` with `partial`; returns what boots afterwards.
fn cut_uplink(base: &SimFlash, image: &[u8], k: u64, partial: Partial) -> (Vec<u8>, u32, char, SimFlash) {
    let mut flash = base.clone();
    flash.cut_at(k, partial);
    let (result, flash) = uplink(flash, image);
    let what = format!("cut at step {k} ({partial:?})");
    assert_eq!(result, Err(Rejection::Flash(FlashError::PowerLost)), "{what}");
    let (_, got, seq, name, flash) = reboot(flash, &what);
    (got, seq, name, flash)
}

/// Uplinks `new` onto `base` (where `old`, sequence `old_seq`, flies from `old_slot`) with a cut at
/// each step in `steps`, each way; asserts old before the commit, new after.
fn check_cuts(base: &SimFlash, old: (&[u8], u32, char), new: &[u8], steps: impl Iterator<Item = u64>) -> usize {
    let total = 2 + image_programs(new) + RECORD_WORDS;
    let commit = total - 1;
    let new_slot = if old.2 == 'A' { 'B' } else { 'A' };
    let mut runs = 0;
    for k in steps {
        for partial in partials(k) {
            let (got, seq, name, _) = cut_uplink(base, new, k, partial);
            let done = k == commit && partial == Partial::Done;
            let want = if done { (new, old.1 + 1, new_slot) } else { old };
            assert!(got == want.0, "cut at step {k} ({partial:?}): the wrong table flies (slot {name}, seq {seq})");
            assert_eq!((seq, name), (want.1, want.2), "cut at step {k} ({partial:?})");
            runs += 1;
        }
    }
    // No cut: the uplink completes in exactly `total` steps.
    let mut flash = base.clone();
    flash.cut_at(u64::MAX, Partial::Nothing);
    let (result, flash) = uplink(flash, new);
    assert_eq!(result.map(|a| a.seq), Ok(old.1 + 1));
    assert_eq!(flash.ops(), total, "steps of an uplink of {} bytes", new.len());
    runs
}

/// The 2D table (2 248 bytes) uplinked over the factory 3D table: a cut at every one of its 570
/// steps, four ways each.
#[test]
fn a_cut_at_any_step_of_an_uplink_keeps_a_valid_table_and_the_commit_decides_which() {
    let base = factory_flash();
    // 2 erases + 562 words (2 248 / 4, none all 0xFF) + 6 record words.
    assert_eq!(2 + image_programs(TABLE_2D) + RECORD_WORDS, 570);
    let runs = check_cuts(&base, (TABLE_3D, 0, 'A'), TABLE_2D, 0..570);
    assert_eq!(runs, 570 * 4);
}

/// The second uplink goes to slot A, the factory slot, while B (sequence 1) is active: the cuts
/// erase and program A, never B.
#[test]
fn a_cut_during_the_next_activation_never_touches_the_active_slot() {
    let (first, base) = uplink(factory_flash(), TABLE_2D);
    assert_eq!(first.map(|a| a.seq), Ok(1));
    let active_b = base.bytes()[SLOTS[1].offset..SLOTS[1].offset + SLOTS[1].len].to_vec();
    let runs = check_cuts(&base, (TABLE_2D, 1, 'B'), TABLE_2D, 0..570);
    assert_eq!(runs, 570 * 4);
    // Spot check that the active slot's sectors are bit for bit unchanged after a cut late in the
    // uplink (the record of slot A half written).
    let (_, _, _, after) = cut_uplink(&base, TABLE_2D, 566, Partial::Bits(9));
    assert!(after.bytes()[SLOTS[1].offset..SLOTS[1].offset + SLOTS[1].len] == active_b[..]);
}

/// The 3D table (33 657 bytes, 8 423 steps) uplinked over the 2D one: 300 seeded cut points, plus
/// the two erases and the record's six words.
#[test]
fn sampled_cuts_of_a_3d_uplink() {
    let (_, base) = uplink(factory_flash(), TABLE_2D);
    let total = 2 + image_programs(TABLE_3D) + RECORD_WORDS;
    // 33 657 bytes = 8 414 words and one byte, padded: 8 415 programs (none all 0xFF).
    assert_eq!(total, 2 + 8415 + 6);
    let mut seed = 0x3D_F1A5_u64;
    let mut steps: Vec<u64> = (0..300)
        .map(|_| {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 33) % total
        })
        .collect();
    steps.extend([0, 1].into_iter().chain(total - RECORD_WORDS..total));
    let runs = check_cuts(&base, (TABLE_2D, 1, 'B'), TABLE_3D, steps.into_iter());
    assert_eq!(runs, 308 * 4);
}

/// Images that must be rejected: a byte flipped (CRC), and a table that passes its CRC but not the
/// runtime's check. Cut at every step of the upload and its record, or not at all: the old table
/// flies and the rejected image's slot never boots.
#[test]
fn a_rejected_image_is_never_active_after_any_cut() {
    let base = factory_flash();
    let mut flipped = TABLE_2D.to_vec();
    flipped[1500] ^= 0x10;
    // Bits per entry 4 → 5 (entries too short for it), CRC recomputed so only Table::check fails.
    // The 2D table's tail is: bits_per_entry, the entries' length varint (2 bytes), the entries,
    // the CRC; its entries are 21·21·1 cells × 9 observations × 4 bits = 1 985 bytes (rounded up);
    // python: `b[2248-4-1985-2-1]` is 4 and the varint `b[257] | (b[258] & 0x7f) << 7` is 1985.
    let mut unchecked = TABLE_2D.to_vec();
    let at = TABLE_2D.len() - 4 - 1985 - 2 - 1;
    assert_eq!(unchecked[at], 4, "bits per entry of the 2D table");
    unchecked[at] = 5;
    let n = unchecked.len() - 4;
    let crc = policy_runtime::crc32(&unchecked[..n]);
    unchecked[n..].copy_from_slice(&crc.to_le_bytes());
    for (bad, stage) in [(&flipped, "crc"), (&unchecked, "check")] {
        let total = 2 + image_programs(bad) + RECORD_WORDS_REJECTED;
        let mut flash = base.clone();
        flash.cut_at(u64::MAX, Partial::Nothing);
        let (result, flash) = uplink(flash, bad);
        let r = result.unwrap_err();
        assert_eq!(r.stage().map(|s| s.name()), Some(stage), "{r}");
        let ops = flash.ops();
        let (report, got, seq, name, _) = reboot(flash, stage);
        assert!(got == TABLE_3D && (seq, name) == (0, 'A'), "{stage}: the rejected image flies");
        assert_eq!(report.slots[1], SlotStatus::Uncommitted(State::Written), "{stage}");
        assert_eq!(ops, total, "{stage}: steps before the rejection");
        for k in 0..total {
            for partial in partials(k) {
                let (got, seq, name, _) = cut_uplink(&base, bad, k, partial);
                assert!(got == TABLE_3D && (seq, name) == (0, 'A'), "{stage}, cut at {k} ({partial:?})");
            }
        }
    }
    assert!(Policy::from_bytes(&unchecked).is_err());
}

/// The first boot installs the factory table into slot A; a cut anywhere in that install (sampled,
/// and every record word) is followed by a boot that installs it again and flies it.
#[test]
fn a_cut_during_the_factory_install_is_repaired_by_the_next_boot() {
    let total = 2 + image_programs(DEFAULT_TABLE) + RECORD_WORDS;
    let steps = (0..total).step_by(97).chain(total - RECORD_WORDS..total);
    for k in steps {
        for partial in partials(k) {
            // QEMU's code memory powers on zeroed; a real part's flash comes erased.
            for blank in [SimFlash::from_bytes(&[]), SimFlash::new()] {
                let mut flash = blank;
                flash.cut_at(k, partial);
                let (flash, installed) = match Slots::boot(flash, DEFAULT_TABLE) {
                    Err((flash, e)) => {
                        assert!(!flash.powered(), "cut at {k}: {e}");
                        (flash, false)
                    }
                    Ok((slots, report)) => (slots.into_flash(), report.factory_installed),
                };
                let what = format!("install cut at {k} ({partial:?})");
                let mut flash = flash;
                flash.reboot();
                let (slots, report) = Slots::boot(flash, DEFAULT_TABLE).unwrap_or_else(|(_, e)| panic!("{what}: {e}"));
                let completed = k == total - 1 && partial == Partial::Done;
                assert_eq!(report.factory_installed, !completed, "{what}");
                assert!(completed || !installed, "{what}");
                assert_eq!((slots.active_slot(), slots.sequence()), ('A', 0), "{what}");
                assert_eq!(slots.policy().crc32(), Policy::from_bytes(TABLE_3D).unwrap().crc32(), "{what}");
            }
        }
    }
}

/// Once a table was committed, a unit whose committed tables have all gone bad gets a boot error,
/// not the factory table.
#[test]
fn no_valid_committed_table_is_a_boot_error_not_a_fallback() {
    let (_, flash) = uplink(factory_flash(), TABLE_2D);
    let mut bytes = flash.bytes().to_vec();
    for slot in SLOTS {
        bytes[slot.offset + 100] ^= 0x01; // bit rot in both images
    }
    let (_, e) = Slots::boot(SimFlash::from_bytes(&bytes), DEFAULT_TABLE).unwrap_err();
    let firmware_example::boot::BootError::NoValidTable([a, b]) = e else { panic!("{e:?}") };
    assert!(matches!((a, b), (SlotStatus::Rejected(_), SlotStatus::Rejected(_))), "{e}");
}
