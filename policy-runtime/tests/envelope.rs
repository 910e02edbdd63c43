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
