//! Golden test: the worked example of `table-format.md`, written out by hand from the spec (not
//! produced by the encoder), decoded field by field, then re-encoded and compared.

use policy_runtime::{Ballonet, Command, Observation, Policy, Position, Table, NO_ACTION};

/// The 2×1×1 example image, byte for byte as in `table-format.md`.
#[rustfmt::skip]
const EXAMPLE: [u8; 121] = [
    // 0: magic "AERO"
    0x41, 0x45, 0x52, 0x4F,
    // 4: version 2 (varint)
    0x02,
    // 5: fingerprint, 32 raw bytes 0x00..0x1F
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F,
    0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F,
    // 37: center_lat_deg 35.6 (f64 LE)
    0xCD, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC, 0x41, 0x40,
    // 45: center_lon_deg -96.3 (f64 LE)
    0x33, 0x33, 0x33, 0x33, 0x33, 0x13, 0x58, 0xC0,
    // 53: nx = 2, ny = 1, nz = 1 (varints)
    0x02, 0x01, 0x01,
    // 56: cell_m 20000.0 (f32 LE)
    0x00, 0x40, 0x9C, 0x46,
    // 60: lowest_layer_alt_m 19400.0
    0x00, 0x90, 0x97, 0x46,
    // 64: layer_spacing_m 200.0
    0x00, 0x00, 0x48, 0x43,
    // 68: sectors 8 (u8)
    0x08,
    // 69: goal (0, 0) (two varints)
    0x00, 0x00,
    // 71: min_wind_mps 0.5
    0x00, 0x00, 0x00, 0x3F,
    // 75: alphabet length 2 (varint)
    0x02,
    // 76: alphabet[0]: action 255, throttle [0; 4], ballonet Hold (0)
    0xFF,
    0x00, 0x00, 0x00, 0x00,  0x00, 0x00, 0x00, 0x00,  0x00, 0x00, 0x00, 0x00,  0x00, 0x00, 0x00, 0x00,
    0x00,
    // 94: alphabet[1]: action 7, throttle [1, 0, 0, 0], ballonet Hold (0)
    0x07,
    0x00, 0x00, 0x80, 0x3F,  0x00, 0x00, 0x00, 0x00,  0x00, 0x00, 0x00, 0x00,  0x00, 0x00, 0x00, 0x00,
    0x00,
    // 112: bits_per_entry 1
    0x01,
    // 113: entries: length 3 (varint), then 18 one-bit entries, 9 observations a cell: the goal
    // cell (0, 0), states 0-8, all 0 (station keeping); cell (1, 0), states 9-17: sector 4
    // (state 13 = bit 5 of byte 1) and calm (state 17 = bit 1 of byte 2) -> command 1, the rest 0;
    // bits 2-7 of the last byte are padding, zero
    0x03, 0x00, 0x20, 0x02,
    // 117: CRC-32/ISO-HDLC of bytes 0..117, little-endian (0xA158E011)
    0x11, 0xE0, 0x58, 0xA1,
];

/// Bitwise CRC-32/ISO-HDLC (reflected 0xEDB88320, init and xorout all ones), written from the
/// algorithm's definition to cross-check the `crc` crate and the spec's constant.
fn crc32_iso_hdlc(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &byte in data {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

#[test]
fn crc_algorithm_is_iso_hdlc() {
    assert_eq!(crc32_iso_hdlc(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32_iso_hdlc(&EXAMPLE[..117]), 0xA158_E011);
}

#[test]
fn decodes_the_spec_example_field_by_field() {
    let policy = Policy::from_bytes(&EXAMPLE).expect("the spec example is a valid table");
    let t = policy.table();
    assert_eq!(t.magic, *b"AERO");
    assert_eq!(t.version, 2);
    let fingerprint: Vec<u8> = (0..32).collect();
    assert_eq!(t.fingerprint[..], fingerprint[..]);
    assert_eq!(t.grid.center_lat_deg, 35.6);
    assert_eq!(t.grid.center_lon_deg, -96.3);
    assert_eq!((t.grid.nx, t.grid.ny, t.grid.nz), (2, 1, 1));
    assert_eq!(t.grid.cell_m, 20_000.0);
    assert_eq!(t.grid.lowest_layer_alt_m, 19_400.0);
    assert_eq!(t.grid.layer_spacing_m, 200.0);
    assert_eq!(t.grid.sectors, 8);
    assert_eq!(t.goal, (0, 0));
    assert_eq!(t.min_wind_mps, 0.5);
    assert_eq!(t.alphabet.len(), 2);
    assert_eq!(t.alphabet[0], Command { action: NO_ACTION, throttle: [0.0; 4], ballonet: Ballonet::Hold });
    assert_eq!(t.alphabet[1], Command { action: 7, throttle: [1.0, 0.0, 0.0, 0.0], ballonet: Ballonet::Hold });
    assert_eq!(t.bits_per_entry, 1);
    assert_eq!(t.entries, &[0x00, 0x20, 0x02]);
    // Zero copy: the entries point into the image.
    assert!(core::ptr::eq(t.entries.as_ptr(), &EXAMPLE[114]));
    assert_eq!(policy.crc32(), 0xA158_E011);
    assert_eq!(policy.state_count(), 18);
    for state in 0..18 {
        let expected = if state == 9 + 4 || state == 9 + 8 { 1 } else { 0 };
        assert_eq!(policy.entry(state), Ok(expected), "state {state}");
    }
}

#[test]
fn encoder_reproduces_the_spec_example() {
    let policy = Policy::from_bytes(&EXAMPLE).unwrap();
    let table: &Table<'_> = policy.table();
    let mut buf = [0u8; 256];
    assert_eq!(table.encoded_len(), EXAMPLE.len());
    let encoded = table.encode(&mut buf).unwrap();
    assert_eq!(encoded, &EXAMPLE[..]);
}

#[test]
fn spec_example_decisions() {
    let policy = Policy::from_bytes(&EXAMPLE).unwrap();
    // 10 km east of the centre: the middle of cell (1, 0).
    let mut obs = Observation {
        position: Position::Local { east_m: 10_000.0, north_m: 0.0 },
        alt_m: 19_450.0,
        wind_east_mps: 0.0,
        wind_north_mps: -2.0, // blowing toward south: sector 4
    };
    assert_eq!(policy.decide(&obs).unwrap().action, 7);
    obs.wind_north_mps = 2.0;
    assert_eq!(policy.decide(&obs).unwrap().action, NO_ACTION);
    // A calm wind (below 0.5 m/s, whatever its direction, or zero): the calm entry, command 1.
    for (east, north) in [(0.3, -0.3), (0.0, 0.0), (-0.49, 0.0)] {
        (obs.wind_east_mps, obs.wind_north_mps) = (east, north);
        assert_eq!(policy.decide(&obs).unwrap().action, 7, "({east}, {north})");
    }
    obs.wind_east_mps = 0.0;
    // The goal cell (0, 0), 10 km west of the centre: station keeping in sector 4 and calm too.
    obs.wind_north_mps = 0.1;
    obs.position = Position::Local { east_m: -10_000.0, north_m: 0.0 };
    assert_eq!(policy.decide(&obs), Ok(policy.goal_command()));
    obs.wind_north_mps = -2.0;
    obs.position = Position::Local { east_m: -10_000.0, north_m: 0.0 };
    assert_eq!(policy.decide(&obs), Ok(policy.goal_command()));
    obs.alt_m = 19_500.0;
    assert_eq!(policy.decide(&obs), Err(policy_runtime::DecideError::OutsideBand));
}
