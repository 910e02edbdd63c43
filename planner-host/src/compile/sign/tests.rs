//! The signer against the committed vector of `policy-runtime/tests/data/signed-envelope/`, made by
//! Python's `cryptography` (its `make_vector.py`) and checked with `openssl pkeyutl -verify` (its
//! README): Ed25519 is deterministic, so our envelope of the same table, key and sequence must be
//! the same bytes.

use super::*;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../policy-runtime/tests/data/signed-envelope").join(name)
}

fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("a scratch folder")
}

#[test]
fn sealing_the_vector_table_gives_the_bytes_python_signed() {
    let key = read_signing_key(&data("signing.key")).unwrap();
    let table = std::fs::read(data("table.bin")).unwrap();
    let expected = std::fs::read(data("signed.bin")).unwrap();
    assert_eq!(seal(&table, &key, 7).unwrap(), expected);
    let public = read_public_key(&data("signing.key.pub")).unwrap();
    assert_eq!(public, key.verifying_key());
}

#[test]
fn open_accepts_the_vector_and_refuses_raw_wrong_key_and_tampered() {
    let public = read_public_key(&data("signing.key.pub")).unwrap();
    let image = std::fs::read(data("signed.bin")).unwrap();
    let table = std::fs::read(data("table.bin")).unwrap();
    let envelope = open(&image, &public).unwrap();
    assert_eq!((envelope.sequence, envelope.table), (7, table.as_slice()));
    assert!(matches!(open(&table, &public), Err(SignError::Unsigned)));
    let other = SigningKey::from_bytes(&[7; 32]).verifying_key();
    assert!(matches!(open(&image, &other), Err(SignError::WrongKey { .. })));
    let mut tampered = image.clone();
    tampered[100] ^= 0x10;
    assert!(matches!(open(&tampered, &public), Err(SignError::BadSignature)));
    assert!(matches!(open(&image[..150], &public), Err(SignError::Envelope(EnvelopeError::Truncated))));
}

#[test]
fn key_files_must_be_one_line_of_64_hex_digits() {
    let dir = scratch();
    let good = "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a";
    let cases = [
        (&good[..63], false),
        (&format!("{good}\n\n")[..], false),
        (&format!("{good}0")[..], false),
        (&format!("+{}", &good[1..])[..], false),
        (&format!("{}g", &good[..63])[..], false),
        (good, true),
        (&good.to_uppercase()[..], true),
    ];
    for (i, (text, ok)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("k{i}.pub"));
        std::fs::write(&path, text).unwrap();
        let result = read_public_key(&path);
        assert_eq!(result.is_ok(), *ok, "{text:?}: {result:?}");
        if !ok {
            let message = result.unwrap_err().to_string();
            assert!(message.starts_with(&path.display().to_string()), "{message}");
        }
    }
    assert!(matches!(read_signing_key(&dir.path().join("none")), Err(SignError::Read { .. })));
}

#[test]
fn a_key_pair_is_written_once_with_a_private_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch();
    let private = dir.path().join("flight.key");
    let key = generate().unwrap();
    assert_ne!(key.to_bytes(), generate().unwrap().to_bytes());
    let public = write_key_pair(&private, &key).unwrap();
    assert_eq!(public, dir.path().join("flight.key.pub"));
    assert_eq!(std::fs::metadata(&private).unwrap().permissions().mode() & 0o777, 0o600);
    assert_eq!(read_signing_key(&private).unwrap().to_bytes(), key.to_bytes());
    assert_eq!(read_public_key(&public).unwrap(), key.verifying_key());
    // Never over an existing key: neither file changes.
    let before = std::fs::read(&private).unwrap();
    assert!(matches!(write_key_pair(&private, &generate().unwrap()), Err(SignError::Exists { .. })));
    assert_eq!(std::fs::read(&private).unwrap(), before);
    // An existing KEY.pub alone stops it before the private key is written.
    let lone = dir.path().join("lone.key");
    std::fs::write(public_path(&lone), "x").unwrap();
    assert!(matches!(write_key_pair(&lone, &key), Err(SignError::Exists { .. })));
    assert!(!lone.exists());
}
