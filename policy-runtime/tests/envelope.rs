//! The worked example of `signed-envelope.md`: the committed envelope (made by Python's
//! `cryptography`, `tests/data/signed-envelope/`) parsed, each field against the spec's table
//! (written by hand there), and its table loaded by the runtime.

use policy_runtime::envelope::{header, Envelope, EnvelopeError, ENVELOPE_HEADER_LEN, ENVELOPE_OVERHEAD};
use policy_runtime::Policy;

const SIGNED: &[u8] = include_bytes!("data/signed-envelope/signed.bin");
const TABLE: &[u8] = include_bytes!("data/signed-envelope/table.bin");

#[test]
fn the_worked_example_parses_field_by_field() {
    let e = Envelope::parse(SIGNED).unwrap();
    assert_eq!(e.key_id, [0xd7, 0x5a, 0x98, 0x01, 0x82, 0xb1, 0x0a, 0xb7]);
    assert_eq!(e.sequence, 7);
    assert_eq!(e.table, TABLE);
    assert_eq!(e.signed.len(), 22 + 121);
    assert_eq!(&e.signature[..4], &[0x65, 0x08, 0x84, 0xb2]);
    assert_eq!(&e.signature[60..], &[0x37, 0x66, 0xe0, 0x05]);
    assert_eq!((ENVELOPE_HEADER_LEN, ENVELOPE_OVERHEAD, SIGNED.len()), (22, 86, 207));
    assert!(Policy::from_bytes(e.table).is_ok());
    // The header the host would write for it is the example's first 22 bytes.
    assert_eq!(header(&e.key_id, 7, TABLE.len()).unwrap(), SIGNED[..22]);
}

#[test]
fn a_raw_table_is_not_an_envelope() {
    assert_eq!(Envelope::parse(TABLE), Err(EnvelopeError::BadMagic));
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Random bytes behind the magic and version never panic, and whatever parses accounts for
        /// every byte: header + table + signature is the whole image.
        #[test]
        fn random_envelopes_never_panic_and_parse_exactly(
            tail in proptest::collection::vec(any::<u8>(), 0..400),
            len in 0u32..300,
        ) {
            let mut image = SIGNED[..18].to_vec();
            image.extend_from_slice(&len.to_le_bytes());
            image.extend_from_slice(&tail);
            match Envelope::parse(&image) {
                Ok(e) => {
                    prop_assert_eq!(e.table.len(), len as usize);
                    prop_assert_eq!(e.signed.len() + 64, image.len());
                    prop_assert_eq!(&e.signed[22..], e.table);
                }
                Err(err) => prop_assert!(matches!(err, EnvelopeError::Truncated | EnvelopeError::TrailingBytes)),
            }
        }

        /// Any byte string at all never panics.
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
            let _ = Envelope::parse(&bytes);
        }
    }
}
