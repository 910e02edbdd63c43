//! The signature stage of the slots: uplinks and boots under a configured key.

use super::tests::{action_now, crc32_of, table_bytes, uplink};
use super::*;
use crate::flash::sim::SimFlash;
use crate::signature::tests::seal;
use crate::signature::PublicKey;
use ed25519_dalek::SigningKey;

/// The committed test key pair (`keys/test.key`, `keys/test.pub`): RFC 8032 §7.1 TEST 1.
fn test_signer() -> SigningKey {
    let hex = include_str!("../../keys/test.key").trim();
    let seed: Vec<u8> = (0..32).map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap()).collect();
    SigningKey::from_bytes(&seed.try_into().unwrap())
}

static KEYS: [PublicKey; 1] = [PublicKey::new([
    0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7, 0xd5, 0x4b, 0xfe, 0xd3, 0xc9, 0x64, 0x07, 0x3a, 0x0e, 0xe1, 0x72,
    0xf3, 0xda, 0xa6, 0x23, 0x25, 0xaf, 0x02, 0x1a, 0x68, 0xf7, 0x07, 0x51, 0x1a,
])];
const SIGNED: KeyPolicy<'static> = KeyPolicy::Signed(&KEYS);

fn signed(table: &[u8], sequence: u32) -> Vec<u8> {
    seal(table, KEYS[0].id(), sequence, &test_signer())
}

fn boot_signed(flash: SimFlash) -> Slots<SimFlash> {
    Slots::boot_with(flash, &FACTORY, SIGNED).unwrap().0
}

static FACTORY: std::sync::LazyLock<Vec<u8>> = std::sync::LazyLock::new(|| table_bytes(2, (1, 0), 7));

#[test]
fn the_test_key_file_is_the_rfc_8032_test_1_key() {
    // RFC 8032 §7.1 TEST 1: PUBLIC KEY d75a9801…511a (`keys/test.pub` holds the same hex).
    assert_eq!(test_signer().verifying_key().to_bytes(), KEYS[0].0);
    assert_eq!(
        include_str!("../../keys/test.pub").trim(),
        "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a"
    );
}

/// A signed uplink verifies its signature once, before the commit point: the policy read back after
/// it is the same bytes under the same CRC (`slots::reopen_verified`). A boot verifies the active
/// slot's signature again.
#[test]
fn a_signed_uplink_verifies_its_signature_once_and_a_boot_once_more() {
    use crate::signature::tests::VERIFICATIONS;
    let mut slots = boot_signed(SimFlash::new());
    let count = || VERIFICATIONS.with(|n| n.get());
    let before = count();
    let table = table_bytes(2, (1, 0), 12);
    let accepted = uplink(&mut slots, &signed(&table, 5), 64).unwrap();
    assert_eq!((accepted.seq, accepted.crc), (5, crc32_of(&table[..table.len() - 4])));
    assert_eq!(count() - before, 1, "verifications of one signed uplink");
    assert_eq!(action_now(&slots), 12);
    let before = count();
    let slots = boot_signed(slots.into_flash());
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('B', 5, 12));
    assert_eq!(count() - before, 1, "verifications of a boot on a signed slot");
}

/// A time-sliced table in an envelope: verified, its inner version 3 table decoded in place, and
/// verified again at boot.
#[test]
fn a_signed_time_sliced_table_flies_and_boots_again() {
    let mut slots = boot_signed(SimFlash::new());
    let table = super::sliced_tests::sliced_table_bytes(2, (1, 0), 12);
    let accepted = uplink(&mut slots, &signed(&table, 41), 64).unwrap();
    assert_eq!((accepted.seq, accepted.crc), (41, crc32_of(&table[..table.len() - 4])));
    assert_eq!(slots.flash().read(SLOTS[1].offset + 22, table.len()).unwrap(), &table[..]);
    let slots = boot_signed(slots.into_flash());
    assert_eq!((slots.active_slot(), slots.sequence()), ('B', 41));
    assert_eq!(slots.policy().sliced().map(|p| p.slice_count()), Some(2));
    // Unsigned, the same table is refused under the key.
    let mut slots = slots;
    let r = uplink(&mut slots, &table, 64).unwrap_err();
    assert_eq!(r, Rejection::Signature(SignatureError::Unsigned));
}

#[test]
fn a_signed_uplink_flies_its_inner_table_with_its_own_sequence() {
    let mut slots = boot_signed(SimFlash::new());
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('A', 0, 7));
    let table = table_bytes(2, (1, 0), 12);
    let accepted = uplink(&mut slots, &signed(&table, 40), 64).unwrap();
    assert_eq!((accepted.seq, accepted.crc), (40, crc32_of(&table[..table.len() - 4])));
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('B', 40, 12));
    // Decoded in place: the policy's table lies inside slot B, after the 22-byte envelope header.
    let inner = slots.flash().read(SLOTS[1].offset + 22, table.len()).unwrap();
    assert_eq!(inner, &table[..]);
    assert_eq!(read_record(slots.flash(), 1).unwrap().0.seq, 40);
    // It survives a reboot under the same key.
    let slots = boot_signed(slots.into_flash());
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('B', 40, 12));
}

#[test]
fn unsigned_wrong_key_tampered_and_replayed_tables_are_refused() {
    let mut slots = boot_signed(SimFlash::new());
    uplink(&mut slots, &signed(&table_bytes(2, (1, 0), 12), 5), 64).unwrap();
    let good = table_bytes(2, (1, 0), 17);
    let r = uplink(&mut slots, &good, 64).unwrap_err();
    assert_eq!((r, r.stage()), (Rejection::Signature(SignatureError::Unsigned), Some(Validation::Signature)));
    // RFC 8032 §7.1 TEST 2's key, naming its own key id: unknown; naming ours: bad signature.
    let other = SigningKey::from_bytes(&[
        0x4c, 0xcd, 0x08, 0x9b, 0x28, 0xff, 0x96, 0xda, 0x9d, 0xb6, 0xc3, 0x46, 0xec, 0x11, 0x4e, 0x0f, 0x5b, 0x8a,
        0x31, 0x9f, 0x35, 0xab, 0xa6, 0x24, 0xda, 0x8c, 0x5d, 0x5f, 0xb2, 0x3c, 0x4f, 0x2d,
    ]);
    let other_id = policy_runtime::envelope::key_id(&other.verifying_key().to_bytes());
    let r = uplink(&mut slots, &seal(&good, other_id, 6, &other), 64).unwrap_err();
    assert_eq!(r, Rejection::Signature(SignatureError::UnknownKey(other_id)));
    let r = uplink(&mut slots, &seal(&good, KEYS[0].id(), 6, &other), 64).unwrap_err();
    assert_eq!(r, Rejection::Signature(SignatureError::BadSignature));
    // A table byte altered after signing, its table CRC fixed: the CRC stage passes, the signature not.
    let mut tampered = signed(&good, 6);
    let table_end = 22 + good.len();
    tampered[60] ^= 0x10;
    let crc = crc32_of(&tampered[22..table_end - 4]);
    tampered[table_end - 4..table_end].copy_from_slice(&crc.to_le_bytes());
    let r = uplink(&mut slots, &tampered, 64).unwrap_err();
    assert_eq!((r, r.stage()), (Rejection::Signature(SignatureError::BadSignature), Some(Validation::Signature)));
    // An older (or the same) signed sequence: the anti-rollback rule.
    for old in [1, 5] {
        let r = uplink(&mut slots, &signed(&good, old), 64).unwrap_err();
        assert_eq!(
            (r, r.stage()),
            (Rejection::Signature(SignatureError::Rollback { new: old, active: 5 }), Some(Validation::Sequence))
        );
        assert_eq!(
            read_record(slots.flash(), 0).unwrap().0,
            Record {
                len: (good.len() + 86) as u32,
                crc: crc32_of(&signed(&good, old)),
                seq: old,
                state: State::Written
            }
        );
    }
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('B', 5, 12));
    uplink(&mut slots, &signed(&good, 6), 64).unwrap();
    assert_eq!((slots.active_slot(), slots.sequence(), action_now(&slots)), ('A', 6, 17));
    // Without a key, an envelope cannot be checked and is refused.
    let mut unsigned = Slots::boot(SimFlash::new(), &FACTORY).unwrap().0;
    assert_eq!(
        uplink(&mut unsigned, &signed(&good, 6), 64),
        Err(Rejection::Signature(SignatureError::NoKeyConfigured))
    );
}

/// Rewrites slot `slot`'s record over `mem` with the trailer encoder.
fn set_record(mem: &mut [u8], slot: usize, seq: u32, image_len: usize) {
    let region = SLOTS[slot];
    let crc = crc32_of(&mem[region.offset..region.offset + image_len]);
    let t = region.trailer_offset();
    mem[t..t + TRAILER_LEN].copy_from_slice(&trailer::encode(seq, image_len as u32, crc, State::Confirmed));
}

#[test]
fn boot_verifies_the_signature_again_and_keeps_the_highest_sequence() {
    let mut slots = boot_signed(SimFlash::new());
    let table = table_bytes(2, (1, 0), 12);
    let image = signed(&table, 9);
    uplink(&mut slots, &image, 64).unwrap();
    let mem = slots.into_flash().bytes().to_vec();
    // Slot B's table altered in flash, with the table CRC and the record CRC recomputed: not flown.
    let mut altered = mem.clone();
    let at = SLOTS[1].offset + 22;
    altered[at + 50] ^= 0x01;
    let crc = crc32_of(&altered[at..at + table.len() - 4]);
    altered[at + table.len() - 4..at + table.len()].copy_from_slice(&crc.to_le_bytes());
    set_record(&mut altered, 1, 9, image.len());
    let (slots, report) = Slots::boot_with(SimFlash::from_bytes(&altered), &FACTORY, SIGNED).unwrap();
    assert_eq!((slots.active_slot(), slots.sequence()), ('A', 0));
    assert_eq!(report.slots[1], crate::boot::SlotStatus::Rejected(Rejection::Signature(SignatureError::BadSignature)));
    // A record whose sequence word was raised above the signed one: not flown either.
    let mut raised = mem.clone();
    set_record(&mut raised, 1, 99, image.len());
    let (_, report) = Slots::boot_with(SimFlash::from_bytes(&raised), &FACTORY, SIGNED).unwrap();
    assert_eq!(report.slots[1], crate::boot::SlotStatus::Rejected(Rejection::RecordSequence { record: 99, signed: 9 }));
    // A raw table put over the factory slot with sequence 0 is not the factory table: refused.
    let mut raw = mem;
    let other = table_bytes(2, (1, 0), 22);
    raw[SLOTS[0].offset..SLOTS[0].offset + other.len()].copy_from_slice(&other);
    set_record(&mut raw, 0, 0, other.len());
    let (_, report) = Slots::boot_with(SimFlash::from_bytes(&raw), &FACTORY, SIGNED).unwrap();
    assert_eq!(report.slots[0], crate::boot::SlotStatus::Rejected(Rejection::Signature(SignatureError::Unsigned)));
}
