//! Host tests of the verifier. The committed test vector (`policy-runtime/tests/data/signed-envelope/`)
//! was signed by Python's `cryptography` and checked with `openssl pkeyutl -verify` (its README), so
//! the accepting case does not rest on this crate's signer; the rejections are built from it.

use super::*;
use ed25519_dalek::{Signer, SigningKey, Verifier};
use policy_runtime::envelope::{header, ENVELOPE_HEADER_LEN};
use policy_runtime::{crc32, Policy, CRC_LEN};

thread_local! {
    /// Signature verifications run on this thread ([`verify`] counts them in test builds), so that a
    /// test can tell how many an uplink or a boot pays; per thread, as the tests run in parallel.
    pub(crate) static VERIFICATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// The envelope: header, the 2×1×1 example table of `table-format.md`, signature (207 bytes).
/// Made by `python3 make_vector.py` (Python `cryptography` 48.0.0) and checked in that folder with
/// `openssl pkeyutl -verify -pubin -inkey public.pem -rawin -in message.bin -sigfile signature.bin`
/// → `Signature Verified Successfully` (OpenSSL 3.0.19; with byte 30 altered:
/// `Signature Verification Failure`).
const SIGNED: &[u8] = include_bytes!("../../../policy-runtime/tests/data/signed-envelope/signed.bin");
/// The inner table alone (121 bytes).
const TABLE: &[u8] = include_bytes!("../../../policy-runtime/tests/data/signed-envelope/table.bin");
/// RFC 8032 §7.1 TEST 1 public key, the vector's signer (`signing.key.pub`).
const KEY: PublicKey = PublicKey::new([
    0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7, 0xd5, 0x4b, 0xfe, 0xd3, 0xc9, 0x64, 0x07, 0x3a, 0x0e, 0xe1, 0x72,
    0xf3, 0xda, 0xa6, 0x23, 0x25, 0xaf, 0x02, 0x1a, 0x68, 0xf7, 0x07, 0x51, 0x1a,
]);
/// RFC 8032 §7.1 TEST 2 secret key: another signer.
const OTHER_SEED: [u8; 32] = [
    0x4c, 0xcd, 0x08, 0x9b, 0x28, 0xff, 0x96, 0xda, 0x9d, 0xb6, 0xc3, 0x46, 0xec, 0x11, 0x4e, 0x0f, 0x5b, 0x8a, 0x31,
    0x9f, 0x35, 0xab, 0xa6, 0x24, 0xda, 0x8c, 0x5d, 0x5f, 0xb2, 0x3c, 0x4f, 0x2d,
];

/// An envelope of `table` naming key id `id`, signed by `signer`.
pub(crate) fn seal(table: &[u8], id: [u8; 8], sequence: u32, signer: &SigningKey) -> Vec<u8> {
    let mut image = header(&id, sequence, table.len()).unwrap().to_vec();
    image.extend_from_slice(table);
    let signature = signer.sign(&image);
    image.extend_from_slice(&signature.to_bytes());
    image
}

#[test]
fn the_committed_vector_verifies_and_names_its_table_and_sequence() {
    let v = verify(SIGNED, &[KEY]).unwrap();
    assert_eq!(v.table, TABLE);
    assert_eq!(v.sequence, 7); // make_vector.py signs sequence 7
    assert_eq!(v.key_id, [0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7]);
    assert!(Policy::from_bytes(v.table).is_ok());
    assert_eq!(accept(SIGNED, KeyPolicy::from_keys(&[KEY])), Ok(Accepted::Signed(v)));
}

#[test]
fn the_key_policy_decides_raw_or_signed() {
    assert_eq!(KeyPolicy::from_keys(&[]), KeyPolicy::Unsigned);
    assert_eq!(accept(TABLE, KeyPolicy::Unsigned), Ok(Accepted::Unsigned(TABLE)));
    assert_eq!(accept(TABLE, KeyPolicy::Signed(&[KEY])), Err(SignatureError::Unsigned));
    assert_eq!(accept(SIGNED, KeyPolicy::Unsigned), Err(SignatureError::NoKeyConfigured));
    // A raw table given straight to `verify` is not an envelope.
    assert_eq!(verify(TABLE, &[KEY]), Err(SignatureError::Envelope(EnvelopeError::BadMagic)));
}

#[test]
fn a_wrong_key_is_refused() {
    let other = SigningKey::from_bytes(&OTHER_SEED);
    let other_pub = PublicKey::new(other.verifying_key().to_bytes());
    // Only the other key configured: the envelope names a key the flight computer lacks.
    assert_eq!(verify(SIGNED, &[other_pub]), Err(SignatureError::UnknownKey(KEY.id())));
    // Signed by the other key but naming ours: the signature check, not the id, refuses it.
    let forged = seal(TABLE, KEY.id(), 8, &other);
    assert_eq!(verify(&forged, &[KEY, other_pub]), Err(SignatureError::BadSignature));
    // Signed by the other key and naming it: accepted only where that key is trusted.
    let honest = seal(TABLE, other_pub.id(), 8, &other);
    assert_eq!(verify(&honest, &[KEY]), Err(SignatureError::UnknownKey(other_pub.id())));
    assert_eq!(verify(&honest, &[KEY, other_pub]).map(|v| v.sequence), Ok(8));
}

#[test]
fn every_bit_flip_of_the_envelope_is_refused_even_with_the_table_crc_recomputed() {
    let table_start = ENVELOPE_HEADER_LEN;
    let crc_start = table_start + TABLE.len() - CRC_LEN;
    let mut loadable_tables = 0;
    for offset in 0..SIGNED.len() {
        for bit in 0..8 {
            let mut image = SIGNED.to_vec();
            image[offset] ^= 1 << bit;
            assert!(verify(&image, &[KEY]).is_err(), "flip of bit {bit} at byte {offset} accepted");
            assert!(accept(&image, KeyPolicy::Signed(&[KEY])).is_err(), "byte {offset} bit {bit}");
            if (table_start..crc_start).contains(&offset) {
                // The attacker also fixes the inner table's CRC-32: the table alone now looks intact.
                let crc = crc32(&image[table_start..crc_start]).to_le_bytes();
                image[crc_start..crc_start + CRC_LEN].copy_from_slice(&crc);
                loadable_tables += usize::from(Policy::from_bytes(&image[table_start..crc_start + CRC_LEN]).is_ok());
                assert!(verify(&image, &[KEY]).is_err(), "flip at {offset} bit {bit} with CRC fixed accepted");
            }
        }
    }
    // Some of those CRC-fixed tables pass every table rule: only the signature stops them.
    assert!(loadable_tables > 0);
}

#[test]
fn every_truncation_and_an_extension_are_refused() {
    for n in 0..SIGNED.len() {
        assert_eq!(
            verify(&SIGNED[..n], &[KEY]),
            Err(SignatureError::Envelope(EnvelopeError::Truncated)),
            "cut to {n} bytes"
        );
    }
    let mut long = SIGNED.to_vec();
    long.push(0);
    assert_eq!(verify(&long, &[KEY]), Err(SignatureError::Envelope(EnvelopeError::TrailingBytes)));
}

#[test]
fn a_signed_table_not_above_the_active_sequence_is_a_rollback() {
    let v = verify(SIGNED, &[KEY]).unwrap();
    assert_eq!(check_sequence(v.sequence, 7), Err(SignatureError::Rollback { new: 7, active: 7 }));
    assert_eq!(check_sequence(v.sequence, 8), Err(SignatureError::Rollback { new: 7, active: 8 }));
    assert_eq!(check_sequence(v.sequence, 6), Ok(()));
    assert_eq!(check_sequence(0, 0), Err(SignatureError::Rollback { new: 0, active: 0 }));
    assert_eq!(check_sequence(u32::MAX, u32::MAX - 1), Ok(()));
}

#[test]
fn a_small_order_key_cannot_be_used_to_forge() {
    // The identity point (y = 1) as the "trusted" key, R = identity and S = 0: [S]B = R + [k]A holds
    // for every message, so plain (non-strict) verification accepts this forgery.
    let mut identity = [0u8; 32];
    identity[0] = 1;
    let weak = PublicKey::new(identity);
    let mut image = header(&weak.id(), 9, TABLE.len()).unwrap().to_vec();
    image.extend_from_slice(TABLE);
    let mut signature = [0u8; 64];
    signature[0] = 1;
    image.extend_from_slice(&signature);
    let lax = VerifyingKey::from_bytes(&identity).unwrap();
    let signed = &image[..image.len() - 64];
    assert!(lax.verify(signed, &Signature::from_bytes(&signature)).is_ok(), "the forgery works without strictness");
    assert_eq!(verify(&image, &[weak]), Err(SignatureError::BadSignature));
}

#[test]
fn errors_are_one_line_for_the_log() {
    let e = SignatureError::UnknownKey([0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7]);
    assert_eq!(e.to_string(), "signed by an unknown key d75a980182b10ab7");
    let e = SignatureError::Rollback { new: 3, active: 5 };
    assert_eq!(e.to_string(), "sequence 3 is not above the active table's 5 (rollback)");
}
