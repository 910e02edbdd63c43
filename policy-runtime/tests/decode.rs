//! `Policy::from_bytes` rejections (magic, version, CRC, truncation, trailing bytes, bit flips)
//! and the outcomes of `decide()`.

mod common;

use common::{encode, encode_unchecked, realistic_entries, realistic_table, small_entries, small_table};
use policy_runtime::{sector_of, Command, DecideError, Observation, Policy, Position, TableError, CALM, NO_ACTION};

fn small_image() -> Vec<u8> {
    let entries = small_entries();
    encode(&small_table(&entries))
}

#[test]
fn accepts_a_valid_image() {
    let image = small_image();
    let policy = Policy::from_bytes(&image).unwrap();
    assert_eq!(policy.state_count(), 3 * 2 * 2 * 9);
}

#[test]
fn rejects_bad_magic() {
    let mut image = small_image();
    image[0] = b'X';
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::BadMagic));
    assert_eq!(Policy::from_bytes(b"XY").err(), Some(TableError::BadMagic));
    assert_eq!(Policy::from_bytes(b"AERX").err(), Some(TableError::BadMagic));
    // A prefix of the magic is a truncated table.
    assert_eq!(Policy::from_bytes(b"AER").err(), Some(TableError::Truncated));
    assert_eq!(Policy::from_bytes(b"").err(), Some(TableError::Truncated));
}

#[test]
fn rejects_bad_version_before_decoding_the_rest() {
    let mut image = small_image();
    assert_eq!(image[4], 2);
    image[4] = 3;
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::BadVersion(3)));
    // Version 1, the layout with eight observations a cell and no calm entry, is refused too.
    image[4] = 1;
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::BadVersion(1)));
    // A future version with a different layout: only magic + version need to parse.
    assert_eq!(Policy::from_bytes(b"AERO\x80\x01garbage").err(), Some(TableError::BadVersion(128)));
    assert_eq!(Policy::from_bytes(b"AERO\x80").err(), Some(TableError::Truncated));
    assert_eq!(Policy::from_bytes(b"AERO\xFF\xFF\xFF").err(), Some(TableError::Decode));
}

#[test]
fn rejects_bad_crc() {
    let image = small_image();
    let n = image.len();
    for i in n - 4..n {
        let mut bad = image.clone();
        bad[i] ^= 0x01;
        assert_eq!(Policy::from_bytes(&bad).err(), Some(TableError::BadCrc));
    }
    // Corrupt an entry byte: still decodes structurally, so the CRC catches it.
    let mut bad = image.clone();
    bad[n - 5] ^= 0x40;
    assert_eq!(Policy::from_bytes(&bad).err(), Some(TableError::BadCrc));
}

#[test]
fn rejects_every_truncation() {
    let image = small_image();
    for len in 0..image.len() {
        let err = Policy::from_bytes(&image[..len]).err();
        assert!(matches!(err, Some(TableError::Truncated | TableError::Decode)), "len {len}: {err:?}");
    }
    // Without the CRC the data is complete but the CRC is missing: truncated.
    assert_eq!(Policy::from_bytes(&image[..image.len() - 4]).err(), Some(TableError::Truncated));
}

#[test]
fn rejects_trailing_bytes() {
    let image = small_image();
    for extra in [&[0u8][..], &[0xFF; 7], &image[..]] {
        let mut longer = image.clone();
        longer.extend_from_slice(extra);
        assert_eq!(Policy::from_bytes(&longer).err(), Some(TableError::TrailingBytes));
    }
}

#[test]
fn rejects_every_single_bit_flip() {
    let image = small_image();
    for byte in 0..image.len() {
        for bit in 0..8 {
            let mut bad = image.clone();
            bad[byte] ^= 1 << bit;
            let result = Policy::from_bytes(&bad);
            assert!(result.is_err(), "flip of byte {byte} bit {bit} accepted");
        }
    }
}

#[test]
fn rejects_alphabet_over_capacity() {
    // Alphabet length varint at its offset: raise it to 47 (over MAX_ALPHABET).
    let entries = small_entries();
    let table = small_table(&entries);
    let mut image = encode_unchecked(&table);
    // magic 4 + version 1 + fingerprint 32 + grid (8+8+1+1+1+4+4+4+1) + goal 2 + wind 4 = 75
    assert_eq!(image[75], 3);
    image[75] = 47;
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::Decode));
}

#[test]
fn rejects_bad_enum_discriminant() {
    let entries = small_entries();
    let table = small_table(&entries);
    let mut image = encode_unchecked(&table);
    // First command: action at 76, throttles 77..93, ballonet discriminant at 93.
    assert_eq!(image[93], 0);
    image[93] = 5;
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::Decode));
}

// ---------------------------------------------------------------------------------------------
// decide()

fn obs(east_m: f32, north_m: f32, alt_m: f32, wind: (f32, f32)) -> Observation {
    Observation { position: Position::Local { east_m, north_m }, alt_m, wind_east_mps: wind.0, wind_north_mps: wind.1 }
}

#[test]
fn decide_outcomes() {
    let entries = realistic_entries();
    let image = encode(&realistic_table(&entries));
    let p = Policy::from_bytes(&image).unwrap();
    let ok = obs(-100_000.0, 50_000.0, 19_400.0, (3.0, -1.0));
    let q = p.quantise(&ok).unwrap();
    assert_eq!((q.ix, q.iy, q.iz), (5, 13, 5));
    assert_eq!(q.observation, sector_of(3.0, -1.0).unwrap());
    assert_eq!(q.observation, 2);
    assert_eq!(q.state, ((5 * 21 + 13) * 21 + 5) * 9 + 2);
    let cmd = p.decide(&ok).unwrap();
    assert_eq!(Ok(cmd), p.command_at(5, 13, 5, 2));
    let index = p.entry(q.state).unwrap();
    assert_eq!(cmd, p.table().alphabet[usize::from(index)]);

    // NotFinite in any field, before anything else.
    let nan = f32::NAN;
    for bad in [
        obs(nan, 0.0, 19_400.0, (3.0, 0.0)),
        obs(0.0, f32::INFINITY, 19_400.0, (3.0, 0.0)),
        obs(1e9, 0.0, nan, (3.0, 0.0)),
        obs(1e9, 0.0, 1e9, (nan, 0.0)),
        obs(1e9, 0.0, 1e9, (0.0, f32::NEG_INFINITY)),
    ] {
        assert_eq!(p.decide(&bad), Err(DecideError::NotFinite), "{bad:?}");
    }
    let mut latlon_nan = ok;
    latlon_nan.position = Position::LatLon { lat_deg: f64::NAN, lon_deg: -96.3 };
    assert_eq!(p.decide(&latlon_nan), Err(DecideError::NotFinite));

    // OutsideGrid before OutsideBand.
    assert_eq!(p.decide(&obs(210_000.0, 0.0, 0.0, (0.0, 0.0))), Err(DecideError::OutsideGrid));
    let mut far = ok;
    far.position = Position::LatLon { lat_deg: 1e300, lon_deg: 0.0 };
    assert_eq!(p.decide(&far), Err(DecideError::OutsideGrid));
    // OutsideBand whatever the wind.
    assert_eq!(p.decide(&obs(0.0, 0.0, 20_500.0, (0.0, 0.0))), Err(DecideError::OutsideBand));
    assert_eq!(p.decide(&obs(0.0, 0.0, 18_299.0, (3.0, 0.0))), Err(DecideError::OutsideBand));
    // Calm: below the threshold (0.5 m/s), or exactly zero, is observation 8 of the cell, with
    // its own entry; at the threshold the wind has a sector again.
    let calm_state = ((5 * 21 + 10) * 21 + 10) * 9 + 8;
    for wind in [(0.3, 0.39), (0.0, 0.0), (-0.0, 0.0), (0.49, 0.0)] {
        let q = p.quantise(&obs(0.0, 0.0, 19_400.0, wind)).unwrap();
        assert_eq!((q.ix, q.iy, q.iz, q.observation, q.state), (10, 10, 5, CALM, calm_state), "{wind:?}");
    }
    let calm = p.quantise(&obs(-100_000.0, 50_000.0, 19_400.0, (0.1, -0.2))).unwrap();
    assert_eq!((calm.observation, calm.state), (CALM, ((5 * 21 + 13) * 21 + 5) * 9 + 8));
    assert_eq!(p.decide(&obs(-100_000.0, 50_000.0, 19_400.0, (0.1, -0.2))), p.command_at(5, 13, 5, CALM));
    let q = p.quantise(&obs(0.0, 0.0, 19_400.0, (0.3, 0.4))).unwrap();
    assert_eq!(q.observation, 1);
}

#[test]
fn goal_cell_returns_the_stored_station_keeping_command() {
    let entries = realistic_entries();
    let image = encode(&realistic_table(&entries));
    let p = Policy::from_bytes(&image).unwrap();
    assert!(p.is_goal(10, 10));
    for sector in 0..8u8 {
        let angle = f32::from(sector) * core::f32::consts::FRAC_PI_4;
        let wind = (5.0 * angle.sin(), 5.0 * angle.cos());
        let cmd = p.decide(&obs(1_000.0, -9_000.0, 20_400.0, wind)).unwrap();
        assert_eq!(cmd, Command::STATION_KEEPING);
        assert_eq!(cmd.action, NO_ACTION);
    }
    // The calm observation too.
    assert_eq!(p.decide(&obs(1_000.0, -9_000.0, 20_400.0, (0.1, 0.1))), Ok(Command::STATION_KEEPING));
}

#[test]
fn latlon_and_local_agree() {
    let entries = realistic_entries();
    let image = encode(&realistic_table(&entries));
    let p = Policy::from_bytes(&image).unwrap();
    let grid = p.table().grid;
    for (lat, lon) in [(35.6, -96.3), (36.9, -98.1), (34.0, -94.2), (35.61, -96.29)] {
        let (e, n) = grid.project(lat, lon);
        let a = Observation {
            position: Position::LatLon { lat_deg: lat, lon_deg: lon },
            ..obs(0.0, 0.0, 19_000.0, (-2.0, 1.0))
        };
        let b = obs(e, n, 19_000.0, (-2.0, 1.0));
        assert_eq!(p.quantise(&a), p.quantise(&b), "{lat} {lon}");
    }
}

#[test]
fn direct_lookups_are_bounds_checked() {
    let image = small_image();
    let p = Policy::from_bytes(&image).unwrap();
    assert_eq!(p.entry(108), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.entry(usize::MAX), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.entry(107), Ok((107 % 3) as u8));
    assert!(p.command_at(2, 1, 1, 7).is_ok());
    assert_eq!(p.command_at(2, 1, 1, CALM), Ok(p.table().alphabet[107 % 3]));
    assert_eq!(p.command_at(3, 0, 0, 0), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.command_at(0, 2, 0, 0), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.command_at(0, 0, 2, 0), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.command_at(0, 0, 0, 9), Err(DecideError::IndexOutOfRange));
}

#[test]
fn errors_display_one_line() {
    let all_table = [
        TableError::BadMagic,
        TableError::BadVersion(7),
        TableError::BadCrc,
        TableError::Truncated,
        TableError::Decode,
        TableError::Encode,
        TableError::BufferTooSmall,
        TableError::TrailingBytes,
        TableError::BadGeometry,
        TableError::BadGoal,
        TableError::BadMinWind,
        TableError::BadAlphabet,
        TableError::BadAction,
        TableError::BadThrottle,
        TableError::BadBits,
        TableError::SizeMismatch,
        TableError::NonZeroPadding,
        TableError::EntryOutOfRange,
    ];
    for e in all_table {
        let s = e.to_string();
        assert!(!s.is_empty() && !s.contains('\n'));
    }
    assert!(TableError::BadVersion(7).to_string().contains('7'));
    for e in [DecideError::NotFinite, DecideError::OutsideGrid, DecideError::OutsideBand, DecideError::IndexOutOfRange]
    {
        assert!(!e.to_string().is_empty());
    }
}
