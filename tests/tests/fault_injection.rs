//! Power cuts during table updates (static and time-sliced tables), on the host flash simulator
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
use firmware_example::signature::{KeyPolicy, PublicKey, SignatureError};
use firmware_example::slots::{read_record, Accepted, Rejection, Slots, SLOTS};
use firmware_example::trailer::State;
use firmware_example::DEFAULT_TABLE;
use planner_host::compile::sign::{read_public_key, read_signing_key, seal};
use policy_runtime::envelope::Envelope;
use policy_runtime::{AnyPolicy, Policy};
use std::path::Path;
use std::sync::OnceLock;

/// No key configured: raw tables fly.
const UNSIGNED: KeyPolicy<'static> = KeyPolicy::Unsigned;

/// The firmware's committed test key (`firmware-example/keys/test.pub`, RFC 8032 §7.1 TEST 1).
fn signed_policy() -> KeyPolicy<'static> {
    static KEYS: OnceLock<[PublicKey; 1]> = OnceLock::new();
    KeyPolicy::Signed(KEYS.get_or_init(|| [PublicKey::new(read_public_key(&key_file("test.pub")).unwrap().to_bytes())]))
}

fn key_file(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../firmware-example/keys").join(name)
}

/// `table` in an envelope signed by the test key (`keys/test.key`) with `sequence`.
fn signed(table: &[u8], sequence: u32) -> Vec<u8> {
    seal(table, &read_signing_key(&key_file("test.key")).unwrap(), sequence).unwrap()
}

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
fn factory_flash(keys: KeyPolicy<'static>) -> SimFlash {
    let (slots, report) = Slots::boot_with(SimFlash::new(), DEFAULT_TABLE, keys).unwrap();
    assert!(report.factory_installed);
    slots.into_flash()
}

/// Boots under `keys` and uplinks `image` in 64-byte packets, with the next sequence number (a
/// signed image brings its own).
fn uplink(flash: SimFlash, image: &[u8], keys: KeyPolicy<'static>) -> (Result<Accepted, Rejection>, SimFlash) {
    let (mut slots, report) = Slots::boot_with(flash, DEFAULT_TABLE, keys).unwrap();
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
fn reboot(mut flash: SimFlash, what: &str, keys: KeyPolicy<'static>) -> (BootReport, Vec<u8>, u32, char, SimFlash) {
    flash.reboot();
    let (slots, report) = match Slots::boot_with(flash, DEFAULT_TABLE, keys) {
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
    // The table that flies (static or time-sliced): the image, or the table inside its envelope.
    let table = Envelope::parse(&image).map_or(&image[..], |e| e.table);
    assert_eq!(slots.policy().crc32(), AnyPolicy::from_bytes(table).unwrap().crc32(), "{what}");
    let (seq, name) = (slots.sequence(), slots.active_slot());
    (report, image, seq, name, slots.into_flash())
}

/// Cuts an uplink of `image` onto `base` at step `k` with `partial`; returns what boots afterwards.
fn cut_uplink(
    base: &SimFlash,
    image: &[u8],
    k: u64,
    partial: Partial,
    keys: KeyPolicy<'static>,
) -> (Vec<u8>, u32, char, SimFlash) {
    let mut flash = base.clone();
    flash.cut_at(k, partial);
    let (result, flash) = uplink(flash, image, keys);
    let what = format!("cut at step {k} ({partial:?})");
    assert_eq!(result, Err(Rejection::Flash(FlashError::PowerLost)), "{what}");
    let (_, got, seq, name, flash) = reboot(flash, &what, keys);
    (got, seq, name, flash)
}

/// Uplinks `new` (sequence `new_seq`) onto `base` (where `old`, sequence `old_seq`, flies from
/// `old_slot`) under `keys`, with a cut at each step in `steps`, each way; asserts old before the
/// commit, new after.
fn check_cuts(
    base: &SimFlash,
    old: (&[u8], u32, char),
    (new, new_seq): (&[u8], u32),
    steps: impl Iterator<Item = u64>,
    keys: KeyPolicy<'static>,
) -> usize {
    let total = 2 + image_programs(new) + RECORD_WORDS;
    let commit = total - 1;
    let new_slot = if old.2 == 'A' { 'B' } else { 'A' };
    let mut runs = 0;
    for k in steps {
        for partial in partials(k) {
            let (got, seq, name, _) = cut_uplink(base, new, k, partial, keys);
            let done = k == commit && partial == Partial::Done;
            let want = if done { (new, new_seq, new_slot) } else { old };
            assert!(got == want.0, "cut at step {k} ({partial:?}): the wrong table flies (slot {name}, seq {seq})");
            assert_eq!((seq, name), (want.1, want.2), "cut at step {k} ({partial:?})");
            runs += 1;
        }
    }
    // No cut: the uplink completes in exactly `total` steps.
    let mut flash = base.clone();
    flash.cut_at(u64::MAX, Partial::Nothing);
    let (result, flash) = uplink(flash, new, keys);
    assert_eq!(result.map(|a| a.seq), Ok(new_seq));
    assert_eq!(flash.ops(), total, "steps of an uplink of {} bytes", new.len());
    runs
}

/// The 2D table (2 248 bytes) uplinked over the factory 3D table: a cut at every one of its 570
/// steps, four ways each.
#[test]
fn a_cut_at_any_step_of_an_uplink_keeps_a_valid_table_and_the_commit_decides_which() {
    let base = factory_flash(UNSIGNED);
    // 2 erases + 562 words (2 248 / 4, none all 0xFF) + 6 record words.
    assert_eq!(2 + image_programs(TABLE_2D) + RECORD_WORDS, 570);
    let runs = check_cuts(&base, (TABLE_3D, 0, 'A'), (TABLE_2D, 1), 0..570, UNSIGNED);
    assert_eq!(runs, 570 * 4);
}

/// A time-sliced (format version 3) table — the default mission planned in time, six hourly bins
/// in 2D (`tests::default_timed_2d`, planner-host's `compile_timed`) — uplinked over the factory 3D
/// table: a cut at every one of its steps, four ways each; the new table flies only once its commit
/// word is complete, and then as a time-sliced table.
#[test]
fn a_cut_at_any_step_of_a_time_sliced_uplink_keeps_a_valid_table() {
    let sliced = &tests::default_timed_2d().1.bytes;
    assert!(matches!(AnyPolicy::from_bytes(sliced), Ok(AnyPolicy::Sliced(_))));
    let base = factory_flash(UNSIGNED);
    let total = 2 + image_programs(sliced) + RECORD_WORDS;
    eprintln!("time-sliced uplink: {} bytes, {total} steps", sliced.len());
    let runs = check_cuts(&base, (TABLE_3D, 0, 'A'), (sliced, 1), 0..total, UNSIGNED);
    assert_eq!(runs as u64, total * 4);
    let (accepted, flash) = uplink(base, sliced, UNSIGNED);
    assert_eq!(accepted.map(|a| a.seq), Ok(1));
    let (slots, _) = Slots::boot(flash, DEFAULT_TABLE).unwrap();
    assert_eq!(slots.policy().sliced().map(|p| p.slice_count()), Some(tests::TIMED_BINS));
}

/// The second uplink goes to slot A, the factory slot, while B (sequence 1) is active: the cuts
/// erase and program A, never B.
#[test]
fn a_cut_during_the_next_activation_never_touches_the_active_slot() {
    let (first, base) = uplink(factory_flash(UNSIGNED), TABLE_2D, UNSIGNED);
    assert_eq!(first.map(|a| a.seq), Ok(1));
    let active_b = base.bytes()[SLOTS[1].offset..SLOTS[1].offset + SLOTS[1].len].to_vec();
    let runs = check_cuts(&base, (TABLE_2D, 1, 'B'), (TABLE_2D, 2), 0..570, UNSIGNED);
    assert_eq!(runs, 570 * 4);
    // Spot check that the active slot's sectors are bit for bit unchanged after a cut late in the
    // uplink (the record of slot A half written).
    let (_, _, _, after) = cut_uplink(&base, TABLE_2D, 566, Partial::Bits(9), UNSIGNED);
    assert!(after.bytes()[SLOTS[1].offset..SLOTS[1].offset + SLOTS[1].len] == active_b[..]);
}

/// The 3D table (33 657 bytes, 8 423 steps) uplinked over the 2D one: 300 seeded cut points, plus
/// the two erases and the record's six words.
#[test]
fn sampled_cuts_of_a_3d_uplink() {
    let (_, base) = uplink(factory_flash(UNSIGNED), TABLE_2D, UNSIGNED);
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
    let runs = check_cuts(&base, (TABLE_2D, 1, 'B'), (TABLE_3D, 2), steps.into_iter(), UNSIGNED);
    assert_eq!(runs, 308 * 4);
}

/// Uplinks each `(bad, stage)` onto `base` (where `old`, its sequence and slot fly) under `keys`:
/// rejected at `stage` without a cut, and cut at every step of its upload and its record, or not at
/// all: the old table flies and the rejected image's slot never boots.
fn check_rejected(base: &SimFlash, old: (&[u8], u32, char), cases: &[(&[u8], &str)], keys: KeyPolicy<'static>) {
    let other = if old.2 == 'A' { 1 } else { 0 };
    for &(bad, stage) in cases {
        let total = 2 + image_programs(bad) + RECORD_WORDS_REJECTED;
        let mut flash = base.clone();
        flash.cut_at(u64::MAX, Partial::Nothing);
        let (result, flash) = uplink(flash, bad, keys);
        let r = result.unwrap_err();
        assert_eq!(r.stage().map(|s| s.name()), Some(stage), "{r}");
        let ops = flash.ops();
        let (report, got, seq, name, _) = reboot(flash, stage, keys);
        assert!(got == old.0 && (seq, name) == (old.1, old.2), "{stage}: the rejected image flies");
        assert_eq!(report.slots[other], SlotStatus::Uncommitted(State::Written), "{stage}");
        assert_eq!(ops, total, "{stage}: steps before the rejection");
        for k in 0..total {
            for partial in partials(k) {
                let (got, seq, name, _) = cut_uplink(base, bad, k, partial, keys);
                assert!(got == old.0 && (seq, name) == (old.1, old.2), "{stage}, cut at {k} ({partial:?})");
            }
        }
    }
}

/// Images that must be rejected: a byte flipped (CRC), and a table that passes its CRC but not the
/// runtime's check, under any cut (`check_rejected`).
#[test]
fn a_rejected_image_is_never_active_after_any_cut() {
    let base = factory_flash(UNSIGNED);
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
    check_rejected(&base, (TABLE_3D, 0, 'A'), &[(&flipped, "crc"), (&unchecked, "check")], UNSIGNED);
    assert!(Policy::from_bytes(&unchecked).is_err());
}

/// With the test key set: a signed uplink (sequence 5) commits only at its commit word under any
/// cut; then an unsigned table, a table signed by another key, a signed table with a byte altered
/// (its table CRC recomputed, so only the signature catches it) and replays of older signed
/// tables (sequence 3, and 5 again) are rejected and never fly under any cut. (The 2D table: 570
/// steps each; the 3D one takes minutes with a verification per boot.)
#[test]
fn with_a_key_unsigned_forged_tampered_and_replayed_tables_never_fly_after_any_cut() {
    let keys = signed_policy();
    let base = factory_flash(keys);
    let first = signed(TABLE_2D, 5);
    // 2 erases + (22 + 2 248 + 64) / 4 = 583.5 → 584 words + 6 record words.
    let total = 2 + image_programs(&first) + RECORD_WORDS;
    assert_eq!(total, 592);
    let runs = check_cuts(&base, (TABLE_3D, 0, 'A'), (&first, 5), (0..total).step_by(7).chain(total - 6..total), keys);
    assert!(runs > 300);
    let (accepted, base) = uplink(base, &first, keys);
    assert_eq!(accepted.map(|a| a.seq), Ok(5));
    // RFC 8032 §7.1 TEST 2's seed, in the key-file format: another ground station's key.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fault-injection-keys");
    std::fs::create_dir_all(&dir).unwrap();
    let other = dir.join("other.key");
    std::fs::write(&other, "4ccd089b28ff96da9db6c346ec114e0f5b8a319f35aba624da8c5d5fb23c4f2d\n").unwrap();
    let forged = seal(TABLE_2D, &read_signing_key(&other).unwrap(), 6).unwrap();
    let mut tampered = signed(TABLE_2D, 6);
    let table_end = 22 + TABLE_2D.len();
    tampered[22 + 1000] ^= 0x20;
    let crc = policy_runtime::crc32(&tampered[22..table_end - 4]);
    tampered[table_end - 4..table_end].copy_from_slice(&crc.to_le_bytes());
    let (older, again) = (signed(TABLE_2D, 3), signed(TABLE_2D, 5));
    let cases: [(&[u8], &str); 5] = [
        (TABLE_2D, "signature"),
        (&forged, "signature"),
        (&tampered, "signature"),
        (&older, "sequence"),
        (&again, "sequence"),
    ];
    // The reasons, typed: checked once without a cut.
    let reasons: Vec<Rejection> = cases.iter().map(|(bad, _)| uplink(base.clone(), bad, keys).0.unwrap_err()).collect();
    assert_eq!(reasons[0], Rejection::Signature(SignatureError::Unsigned));
    assert!(matches!(reasons[1], Rejection::Signature(SignatureError::UnknownKey(_))), "{}", reasons[1]);
    assert_eq!(reasons[2], Rejection::Signature(SignatureError::BadSignature));
    assert_eq!(reasons[3], Rejection::Signature(SignatureError::Rollback { new: 3, active: 5 }));
    assert_eq!(reasons[4], Rejection::Signature(SignatureError::Rollback { new: 5, active: 5 }));
    check_rejected(&base, (&first, 5, 'B'), &cases, keys);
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
    let (_, flash) = uplink(factory_flash(UNSIGNED), TABLE_2D, UNSIGNED);
    let mut bytes = flash.bytes().to_vec();
    for slot in SLOTS {
        bytes[slot.offset + 100] ^= 0x01; // bit rot in both images
    }
    let (_, e) = Slots::boot(SimFlash::from_bytes(&bytes), DEFAULT_TABLE).unwrap_err();
    let firmware_example::boot::BootError::NoValidTable([a, b]) = e else { panic!("{e:?}") };
    assert!(matches!((a, b), (SlotStatus::Rejected(_), SlotStatus::Rejected(_))), "{e}");
}
