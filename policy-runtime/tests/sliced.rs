//! The time-sliced table (format version 3, `table-format.md` "Version 3") on a table written by
//! hand from the spec — not by the host's encoder — on the small 3 × 2 × 2 grid (108 states, goal
//! (1, 1)), blocks of 36 states, 3 slices of one hour:
//!
//! | block | states | base (slice 0) | timeline (state: slice → command) |
//! |---|---|---|---|
//! | 0 | 0..36 | all command 1 (`k = 1`) | 1: 2 → 2; 35: 1 → 2, 2 → 1 |
//! | 1 | 36..72 (goal cell layer 0 = 36..45) | goal 0, else 2 | 56: 1 → 1, 2 → 2 |
//! | 2 | 72..108 (goal cell layer 1 = 90..99) | goal 0, else 1 | none |
//!
//! Each test: the table reads back as that grid of values at every (slice, state); time bins and the
//! horizon; one test per validation rule (the table tampered, encoded without the check with its CRC
//! recomputed, so only the rule can refuse it); every truncation and bit flip; the loaders' versions;
//! `decide_at` on a static table ignores the time.

mod common;

use common::{small_entries, small_grid, small_table, stretch_varint, SMALL_GOAL};
use policy_runtime::{
    AnyPolicy, Command, DecideError, Observation, Policy, Position, Rule, SlicedPolicy, SlicedTable, TableError, MAGIC,
    SLICED_FORMAT_VERSION,
};

/// 1999-05-04 00:00 UTC (`date -u -d 1999-05-04T00:00:00Z +%s`).
const EPOCH_S: i64 = 925_776_000;
const BIN_S: u32 = 3600;
const SLICES: u32 = 3;

/// The whole image of the spec's worked example (`table-format.md`, "Worked example (version 3)"),
/// 16 bytes a row as printed there: header, `blocks`, `data`, `keys`, `values`, CRC.
const SPEC_IMAGE_HEX: &str = "\
     41 45 52 4f 03 22 22 22 22 22 22 22 22 22 22 22 \
     22 22 22 22 22 22 22 22 22 22 22 22 22 22 22 22 \
     22 22 22 22 22 cd cc cc cc cc cc 41 40 33 33 33 \
     33 33 13 58 c0 03 02 02 00 40 9c 46 00 c0 8f 46 \
     00 00 48 43 08 01 01 00 00 00 3f 03 ff 00 00 00 \
     00 00 00 00 00 00 00 00 00 00 00 00 00 00 07 00 \
     00 80 3f 00 00 00 00 00 00 00 00 00 00 00 00 00 \
     12 00 00 00 00 00 00 80 3f 00 00 00 00 00 00 00 \
     00 03 80 38 2e 37 00 00 00 00 90 1c 03 24 20 00 \
     00 00 00 00 00 00 00 02 00 00 00 03 00 00 00 0a \
     00 00 00 05 00 00 00 12 00 00 00 05 00 00 00 12 \
     01 01 02 00 02 00 fe ff ff 0f 02 00 01 ff ff 03 \
     f8 0f 05 05 f5 ba e7 03 02 5a 02 16 37 0e a2
";

/// The example's CRC-32 as the spec records it (`zlib.crc32` of bytes 0..203).
const SPEC_CRC32: u32 = 0xA20E_3716;

/// The parts of the table above, written from the spec: block records `(base offset, first entry)`
/// (with the final one), the bases, and the timeline's `(key, value)` in block order.
#[derive(Clone)]
struct Parts {
    records: Vec<(u32, u32)>,
    data: Vec<u8>,
    entries: Vec<(u32, u32)>,
}

fn parts() -> Parts {
    Parts {
        // Block 0: base at 0 (2 bytes), entries 0..3; block 1: base at 2 (8 bytes), entries 3..5;
        // block 2: base at 10 (8 bytes), no entry; final: data length 18, entry count 5.
        records: vec![(0, 0), (2, 3), (10, 5), (18, 5)],
        data: vec![
            // Block 0: k = 1, palette [1]: no packed bits.
            0x01, 0x01, //
            // Block 1: k = 2, palette [0, 2]: positions 0..9 (the goal) index 0, 9..36 index 1.
            0x02, 0x00, 0x02, 0x00, 0xFE, 0xFF, 0xFF, 0x0F, //
            // Block 2: k = 2, palette [0, 1]: positions 18..27 (the goal) index 0, the rest 1.
            0x02, 0x00, 0x01, 0xFF, 0xFF, 0x03, 0xF8, 0x0F,
        ],
        // key = position · 3 + slice.
        #[allow(clippy::identity_op)]
        entries: vec![(1 * 3 + 2, 2), (35 * 3 + 1, 2), (35 * 3 + 2, 1), (20 * 3 + 1, 1), (20 * 3 + 2, 2)],
    }
}

/// The value the table above holds for `state` in `slice`, from the description in the module doc.
fn expected(slice: u16, state: usize) -> u8 {
    match state {
        1 if slice == 2 => 2,
        35 if slice == 1 => 2,
        0..36 => 1,
        36..45 | 90..99 => 0,
        56 if slice == 1 => 1,
        36..72 => 2,
        _ => 1,
    }
}

/// `values` packed LSB-first with `bits` bits each, bit by bit here (not by the runtime).
fn pack(values: impl IntoIterator<Item = u32>, bits: u32) -> Vec<u8> {
    let mut out = Vec::new();
    let mut n = 0usize;
    for v in values {
        for j in 0..bits {
            if n.is_multiple_of(8) {
                out.push(0);
            }
            *out.last_mut().unwrap() |= (((v >> j) & 1) as u8) << (n % 8);
            n += 1;
        }
    }
    out
}

/// The four arrays of a table.
struct Arrays {
    blocks: Vec<u8>,
    data: Vec<u8>,
    keys: Vec<u8>,
    values: Vec<u8>,
}

/// Key width of the example, `bits_for(36 · 3 = 108)` = 7; value width `bits_for(3)` = 2.
const KEY_BITS: u32 = 7;
const VALUE_BITS: u32 = 2;

fn arrays(p: &Parts) -> Arrays {
    Arrays {
        blocks: p.records.iter().flat_map(|(o, e)| [o.to_le_bytes(), e.to_le_bytes()].concat()).collect(),
        data: p.data.clone(),
        keys: pack(p.entries.iter().map(|e| e.0), KEY_BITS),
        values: pack(p.entries.iter().map(|e| e.1), VALUE_BITS),
    }
}

fn table(a: &Arrays) -> SlicedTable<'_> {
    let t = small_table(&[]);
    SlicedTable {
        magic: MAGIC,
        version: SLICED_FORMAT_VERSION,
        fingerprint: [0x22; 32],
        grid: small_grid(),
        goal: SMALL_GOAL,
        min_wind_mps: 0.5,
        alphabet: t.alphabet,
        epoch_unix_s: EPOCH_S,
        bin_s: BIN_S,
        slices: SLICES as u16,
        block_states: 36,
        blocks: &a.blocks,
        data: &a.data,
        keys: &a.keys,
        values: &a.values,
    }
}

/// Encodes without the check: a well-formed image with a correct CRC.
fn encode_unchecked(t: &SlicedTable<'_>) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut buf = vec![0u8; t.encoded_len() + 64];
    let len = postcard::to_slice_crc32(t, &mut buf, crc.digest()).unwrap().len();
    buf.truncate(len);
    buf
}

/// The spec's image, parsed from its hex.
fn image() -> Vec<u8> {
    let hex: String = SPEC_IMAGE_HEX.split_whitespace().collect();
    (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect()
}

/// `check()` and the loader of the unchecked image both fail with `expected`: `mutate` edits the parts
/// (the arrays are rebuilt from them), then `edit_arrays` the arrays, then `edit` the table.
fn rejects_with(
    expected: TableError,
    mutate: impl Fn(&mut Parts),
    edit_arrays: impl Fn(&mut Arrays),
    edit: impl Fn(&mut SlicedTable<'_>),
) {
    let mut p = parts();
    mutate(&mut p);
    let mut a = arrays(&p);
    edit_arrays(&mut a);
    let mut t = table(&a);
    edit(&mut t);
    assert_eq!(t.check(), Err(expected), "check");
    let image = encode_unchecked(&t);
    assert_eq!(image.len(), t.encoded_len(), "canonical length");
    assert_eq!(zlib_crc(&image[..image.len() - 4]).to_le_bytes(), image[image.len() - 4..], "CRC recomputed");
    assert_eq!(SlicedPolicy::from_bytes(&image).err(), Some(expected), "from_bytes");
}

/// [`rejects_with`] editing only the parts.
fn rejects(expected: TableError, mutate: impl Fn(&mut Parts)) {
    rejects_with(expected, mutate, |_| {}, |_| {})
}

#[test]
fn the_hand_made_table_reads_as_specified() {
    let image = image();
    // The spec's bytes are the parts above, encoded (the encoder's own check passes on them).
    let a = arrays(&parts());
    assert_eq!(a.keys, [0x05, 0xF5, 0xBA, 0xE7, 0x03], "keys as the spec packs them");
    assert_eq!(a.values, [0x5A, 0x02], "values as the spec packs them");
    let t = table(&a);
    let mut buf = vec![0u8; t.encoded_len()];
    assert_eq!(t.encode(&mut buf).unwrap(), &image[..]);
    let p = SlicedPolicy::from_bytes(&image).unwrap();
    assert_eq!((p.slice_count(), p.state_count()), (3, 108));
    for slice in 0..3 {
        for state in 0..108 {
            assert_eq!(p.entry_at(slice, state), Ok(expected(slice, state)), "slice {slice} state {state}");
        }
    }
    assert_eq!(p.entry_at(3, 0), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.entry_at(0, 108), Err(DecideError::IndexOutOfRange));
    assert_eq!(p.goal_command(), Command::STATION_KEEPING);
    assert_eq!((p.table().key_bits(), p.table().value_bits(), p.table().entry_count()), (7, 2, Some(5)));
    assert_eq!(p.table().timeline_entry(1), Some((106, 2)));
    // Magic 4, version 1, fingerprint 32, grid 32 (2·8 + 3·1 + 3·4 + 1), goal 2, min wind 4, alphabet
    // 1 + 3·18, epoch 8, bin 2 (3600 = `90 1C`), slices 1, block states 1, blocks 1 + 32, data 1 + 18,
    // keys 1 + 5, values 1 + 2, CRC 4: 207 bytes.
    assert_eq!(image.len(), 207);
    // The epoch as the spec's worked example gives it (python3 `(925776000).to_bytes(8, 'little')`).
    assert_eq!(&image[37 + 32 + 2 + 4 + 55..][..8], &[0x80, 0x38, 0x2E, 0x37, 0, 0, 0, 0]);
    assert_eq!(&image[37 + 32 + 2 + 4 + 55 + 8..][..5], &[0x90, 0x1C, 0x03, 0x24, 0x20]);
    // The CRC the spec records (python3 zlib.crc32 over bytes 0..203), and bit by bit here.
    assert_eq!(u32::from_le_bytes(image[203..].try_into().unwrap()), SPEC_CRC32);
    assert_eq!(zlib_crc(&image[..203]), SPEC_CRC32);
}

/// CRC-32/ISO-HDLC computed bit by bit here (reflected polynomial 0xEDB88320), not by the runtime.
fn zlib_crc(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

#[test]
fn times_pick_their_bin_and_the_horizon_is_enforced() {
    let image = image();
    let p = SlicedPolicy::from_bytes(&image).unwrap();
    let grid = small_grid();
    // State 56 is cell 6 (56 / 9), observation 2 (56 % 9); cell 6 is layer 1 (6 / 6), (ix, iy) = (0, 0).
    // Wind toward the middle of sector 2 (east), 7 m/s.
    let (east_m, north_m) = grid.cell_centre_m(0, 0);
    let obs = Observation {
        position: Position::Local { east_m, north_m },
        alt_m: grid.layer_alt_m(1),
        wind_east_mps: 7.0,
        wind_north_mps: 0.0,
    };
    assert_eq!(p.quantise(&obs).unwrap().state, 56);
    let alphabet = &p.table().alphabet;
    let at = |t: i64| p.decide_at(t, &obs);
    let bin = i64::from(BIN_S);
    assert_eq!(at(EPOCH_S), Ok(alphabet[2]));
    assert_eq!(at(EPOCH_S + bin - 1), Ok(alphabet[2]));
    assert_eq!(at(EPOCH_S + bin), Ok(alphabet[1]), "epoch + 1·bin is bin 1");
    assert_eq!(at(EPOCH_S + 2 * bin - 1), Ok(alphabet[1]));
    assert_eq!(at(EPOCH_S + 2 * bin), Ok(alphabet[2]), "epoch + 2·bin is bin 2");
    assert_eq!(at(EPOCH_S + 3 * bin - 1), Ok(alphabet[2]));
    assert_eq!(at(EPOCH_S - 1), Err(DecideError::BeforeEpoch));
    assert_eq!(at(i64::MIN), Err(DecideError::BeforeEpoch));
    assert_eq!(at(EPOCH_S + 3 * bin), Err(DecideError::AfterHorizon));
    assert_eq!(at(i64::MAX), Err(DecideError::AfterHorizon));
    let any = AnyPolicy::from_bytes(&image).unwrap();
    assert_eq!(any.decide_at(EPOCH_S + bin, &obs), Ok(alphabet[1]));
    assert_eq!(any.decide_at(EPOCH_S - 1, &obs), Err(DecideError::BeforeEpoch));
}

#[test]
fn a_static_table_ignores_the_time() {
    let entries = small_entries();
    let image = common::encode(&small_table(&entries));
    let p = Policy::from_bytes(&image).unwrap();
    let any = AnyPolicy::from_bytes(&image).unwrap();
    let grid = small_grid();
    for state in [0usize, 13, 50, 107] {
        let (ix, iy, iz) = ((state / 9 % 3) as u16, (state / 27 % 2) as u16, (state / 54) as u16);
        let (east_m, north_m) = grid.cell_centre_m(ix, iy);
        let obs = Observation {
            position: Position::Local { east_m, north_m },
            alt_m: grid.layer_alt_m(iz),
            wind_east_mps: 0.0,
            wind_north_mps: 0.0,
        };
        let now = p.decide(&obs);
        assert!(now.is_ok());
        for t in [i64::MIN, -1, 0, EPOCH_S, i64::MAX] {
            assert_eq!(p.decide_at(t, &obs), now);
            assert_eq!(any.decide_at(t, &obs), now);
        }
    }
}

#[test]
fn versions_do_not_mix() {
    let sliced = image();
    let entries = small_entries();
    let static_image = common::encode(&small_table(&entries));
    assert_eq!(Policy::from_bytes(&sliced).unwrap_err(), TableError::BadVersion(3));
    assert_eq!(SlicedPolicy::from_bytes(&static_image).unwrap_err(), TableError::BadVersion(2));
    assert!(matches!(AnyPolicy::from_bytes(&static_image), Ok(AnyPolicy::Static(_))));
    assert!(matches!(AnyPolicy::from_bytes(&sliced), Ok(AnyPolicy::Sliced(_))));
    let mut v4 = sliced.clone();
    v4[4] = 4;
    assert_eq!(AnyPolicy::from_bytes(&v4).unwrap_err(), TableError::BadVersion(4));
    assert_eq!(SlicedPolicy::from_bytes(&v4).unwrap_err(), TableError::BadVersion(4));
}

#[test]
fn every_truncation_and_bit_flip_is_rejected() {
    let image = image();
    for len in 0..image.len() {
        assert!(SlicedPolicy::from_bytes(&image[..len]).is_err(), "cut to {len}");
    }
    let mut flipped = image.clone();
    for bit in 0..image.len() * 8 {
        flipped[bit / 8] ^= 1 << (bit % 8);
        assert!(SlicedPolicy::from_bytes(&flipped).is_err(), "bit {bit}");
        flipped[bit / 8] ^= 1 << (bit % 8);
    }
    let mut longer = image.clone();
    longer.push(0);
    assert_eq!(SlicedPolicy::from_bytes(&longer).unwrap_err(), TableError::TrailingBytes);
    // The version varint `03` written `83 00`: same table, overlong image.
    assert_eq!(
        SlicedPolicy::from_bytes(&stretch_varint(&image, 4)).unwrap_err(),
        TableError::Invalid(Rule::NonCanonical)
    );
}

#[test]
fn rules_of_the_header_and_the_horizon() {
    let keep = |_: &mut Parts| {};
    let keep_arrays = |_: &mut Arrays| {};
    rejects_with(TableError::BadVersion(2), keep, keep_arrays, |t| t.version = 2);
    rejects_with(TableError::Invalid(Rule::Horizon), keep, keep_arrays, |t| t.slices = 0);
    rejects_with(TableError::Invalid(Rule::Horizon), keep, keep_arrays, |t| t.bin_s = 0);
    rejects_with(TableError::Invalid(Rule::Horizon), keep, keep_arrays, |t| t.epoch_unix_s = i64::MAX - 3 * 3600 + 1);
    rejects_with(TableError::Invalid(Rule::BlockSize), keep, keep_arrays, |t| t.block_states = 0);
    rejects_with(TableError::BadGoal, keep, keep_arrays, |t| t.goal = (3, 0));
    // A horizon ending exactly at i64::MAX is allowed.
    let a = arrays(&parts());
    let mut t = table(&a);
    t.epoch_unix_s = i64::MAX - 3 * 3600;
    assert_eq!(t.check(), Ok(()));
}

#[test]
fn rules_of_the_array_lengths_and_padding() {
    let keep = |_: &mut Parts| {};
    // Blocks of 54 states: 2 blocks, 3 records needed, 4 stored.
    rejects_with(TableError::SizeMismatch, keep, |_| {}, |t| t.block_states = 54);
    // One record byte missing.
    rejects_with(TableError::SizeMismatch, keep, |a| a.blocks.truncate(31), |_| {});
    // Keys one byte short or long for 5 entries of 7 bits (35 bits: 5 bytes); values likewise (2 bytes).
    rejects_with(TableError::SizeMismatch, keep, |a| a.keys.truncate(4), |_| {});
    rejects_with(TableError::SizeMismatch, keep, |a| a.keys.push(0), |_| {});
    rejects_with(TableError::SizeMismatch, keep, |a| a.values.push(0), |_| {});
    // An entry count of 6 in the final record: keys and values are too short for it.
    rejects(TableError::SizeMismatch, |p| p.records[3].1 = 6);
    // Padding: bit 35 of the keys (bit 3 of their last byte), bit 10 of the values.
    rejects_with(TableError::NonZeroPadding, keep, |a| a.keys[4] |= 0x08, |_| {});
    rejects_with(TableError::NonZeroPadding, keep, |a| a.values[1] |= 0x04, |_| {});
    // Padding of block 1's base: 36 one-bit indices, bits 4..8 of its last byte unused.
    rejects(TableError::NonZeroPadding, |p| p.data[9] = 0x1F);
}

#[test]
fn rules_of_the_block_records() {
    // Block 1's base one byte on; block 2's one byte early; the final offset short of the data, or the
    // data one byte longer than the last base.
    rejects(TableError::Invalid(Rule::BlockOffset), |p| p.records[1].0 = 3);
    rejects(TableError::Invalid(Rule::BlockOffset), |p| p.records[2].0 = 9);
    rejects(TableError::Invalid(Rule::BlockOffset), |p| p.records[3].0 = 17);
    rejects(TableError::Invalid(Rule::BlockOffset), |p| {
        p.data.push(0);
        p.records[3].0 = 19;
    });
    // The first block's entries from 1; block 2's first entry (2) before block 1's (3).
    rejects(TableError::Invalid(Rule::BlockEntries), |p| p.records[0].1 = 1);
    rejects(TableError::Invalid(Rule::BlockEntries), |p| p.records[2].1 = 2);
    // Block 1's first entry beyond the 5 entries the final record counts.
    rejects(TableError::Invalid(Rule::BlockEntries), |p| p.records[1].1 = 6);
}

#[test]
fn rules_of_the_bases() {
    // Block 1's palette [2, 0] (not ascending), block 0's palette entry 3 (outside the alphabet),
    // block 2 with an unused palette entry (every index 0), k = 0.
    rejects(TableError::Invalid(Rule::Palette), |p| p.data[3..5].copy_from_slice(&[2, 0]));
    rejects(TableError::Invalid(Rule::Palette), |p| p.data[1] = 3);
    rejects(TableError::Invalid(Rule::Palette), |p| p.data[13..18].fill(0));
    rejects(TableError::Invalid(Rule::Palette), |p| p.data[0] = 0);
    // A palette of 4 entries (longer than the alphabet of 3).
    rejects(TableError::Invalid(Rule::Palette), |p| p.data[10] = 4);
    // Block 2 with k = 3: palette [0, 1, 2] and 2-bit indices, of which the 36 states need 9 bytes
    // but only 4 follow: the base runs past the data.
    rejects(TableError::SizeMismatch, |p| p.data[10..14].copy_from_slice(&[3, 0, 1, 2]));
}

#[test]
fn rules_of_the_timeline() {
    // Keys out of order within block 0 (106 before 5); two entries with the same key.
    rejects(TableError::Invalid(Rule::EntryOrder), |p| p.entries.swap(0, 1));
    rejects(TableError::Invalid(Rule::EntryOrder), |p| p.entries[2].0 = 106);
    // A key past block 0's 36 positions: 36·3 + 1 = 109 (fits 7 bits); last entries of the table,
    // so the order still holds: key 36·3 + 1 as block 1's last.
    rejects(TableError::Invalid(Rule::EntryPosition), |p| p.entries[2].0 = 109);
    rejects(TableError::Invalid(Rule::EntryPosition), |p| p.entries[4].0 = 109);
    // Slice 0 of position 35 (key 105) and of position 20 (key 60).
    rejects(TableError::Invalid(Rule::EntrySlice), |p| p.entries[1].0 = 105);
    rejects(TableError::Invalid(Rule::EntrySlice), |p| p.entries[3].0 = 60);
    // A value outside the alphabet of 3.
    rejects(TableError::EntryOutOfRange, |p| p.entries[3].1 = 3);
    // Unchanged: state 1 at slice 2 "changing" to its base's 1; state 35 at slice 2 "changing" to the
    // 2 of its entry at slice 1; state 56 at slice 1 to its base's 2.
    rejects(TableError::Invalid(Rule::UnchangedEntry), |p| p.entries[0].1 = 1);
    rejects(TableError::Invalid(Rule::UnchangedEntry), |p| p.entries[2].1 = 2);
    rejects(TableError::Invalid(Rule::UnchangedEntry), |p| p.entries[3].1 = 2);
    // An entry alone may return to the base only after a change: state 56's entry at slice 2 (to 2)
    // without the one at slice 1 repeats the base.
    rejects(TableError::Invalid(Rule::UnchangedEntry), |p| {
        p.entries.remove(3);
        p.records[2].1 = 4;
        p.records[3].1 = 4;
    });
}

#[test]
fn the_goal_is_station_keeping_in_every_slice() {
    // Block 1's base: state 36 (the goal cell, position 0) index 1, command 2, in every slice.
    rejects(TableError::Invalid(Rule::GoalNotStationKeeping), |p| p.data[5] = 0x01);
    // A timeline entry moving goal state 40 (block 1, position 4) to command 1 at slice 2: key 14,
    // block 1's first entry.
    rejects(TableError::Invalid(Rule::GoalNotStationKeeping), |p| {
        p.entries.insert(3, (4 * 3 + 2, 1));
        p.records[2].1 = 6;
        p.records[3].1 = 6;
    });
}
