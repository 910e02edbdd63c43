//! The ground's signer and the flight computer's verifier agree: an envelope that `planner-host`
//! seals around the firmware's 2D uplink table is accepted by `firmware_example::signature::verify`
//! with its sequence, and for every single-bit flip of it the host's `open` (what `inspect --key`
//! runs) and the firmware's `verify` both refuse. The key is the committed RFC 8032 test key.

use firmware_example::signature::{check_sequence, verify, PublicKey, SignatureError};
use planner_host::compile::sign::{open, read_public_key, read_signing_key, seal};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../policy-runtime/tests/data/signed-envelope").join(name)
}

#[test]
fn host_sealed_tables_verify_on_the_flight_computer_and_every_flip_fails_on_both() {
    let signer = read_signing_key(&data("signing.key")).unwrap();
    let public = read_public_key(&data("signing.key.pub")).unwrap();
    let keys = [PublicKey::new(public.to_bytes())];
    let table = firmware_example::UPLINK_TABLE;
    let envelope = seal(table, &signer, 41).unwrap();

    let verified = verify(&envelope, &keys).unwrap();
    assert_eq!((verified.table, verified.sequence), (table, 41));
    assert_eq!(check_sequence(verified.sequence, 41), Err(SignatureError::Rollback { new: 41, active: 41 }));
    assert!(open(&envelope, &public).is_ok());

    let mut image = envelope.clone();
    for offset in 0..image.len() {
        for bit in 0..8 {
            image[offset] ^= 1 << bit;
            assert!(verify(&image, &keys).is_err(), "firmware accepted a flip at byte {offset} bit {bit}");
            assert!(open(&image, &public).is_err(), "host accepted a flip at byte {offset} bit {bit}");
            image[offset] ^= 1 << bit;
        }
    }
    assert_eq!(image, envelope);
}
