//! The time-sliced table (format version 3, `table-format.md` "Version 3") on a table written by
//! hand from the spec — not by the host's encoder — on the small 3 × 2 × 2 grid (108 states, goal
//! (1, 1)), blocks of 36 states, 3 slices of one hour:
//!
//! | block | states | slice 0 | slice 1 | slice 2 |
//! |---|---|---|---|---|
//! | 0 | 0..36 | all command 1 (full, `k = 1`) | unchanged | alternating 1, 2 (full) |
//! | 1 | 36..72 (goal cell layer 0 = 36..45) | goal 0, else 2 (full) | state 56 → 1 (patch, 1 state) | as slice 0 (patch, 0 states) |
//! | 2 | 72..108 (goal cell layer 1 = 90..99) | goal 0, else 1 (full) | unchanged | unchanged |
//!
//! Each test: the table reads back as that grid of values at every (slice, state); time bins and the
//! horizon; one test per validation rule (the table tampered, encoded without the check, so only the
//! rule can refuse it); every truncation and bit flip; the loaders' versions; `decide_at` on a static
//! table ignores the time.

mod common;

use common::{small_entries, small_grid, small_table, stretch_varint, SMALL_GOAL};
use policy_runtime::{
    AnyPolicy, Command, DecideError, Observation, Policy, Position, Rule, SlicedPolicy, SlicedTable, TableError,
    CHANGE_RECORD_BYTES, MAGIC, SLICED_FORMAT_VERSION,
};

/// 1999-05-04 00:00 UTC (`date -u -d 1999-05-04T00:00:00Z +%s`).
const EPOCH_S: i64 = 925_776_000;
const BIN_S: u32 = 3600;

/// The block data of the table above, per block its changes `(slice, bytes)`, written from the spec.
fn blocks() -> Vec<Vec<(u16, Vec<u8>)>> {
    vec![
        vec![
            // k = 1, palette [1]: no packed bits.
            (0, vec![0x01, 0x01]),
            // k = 2, palette [1, 2], 1 bit each: indices 0, 1, 0, 1, … → 0xAA; 36 bits, 4 used in the last byte.
            (2, vec![0x02, 0x01, 0x02, 0xAA, 0xAA, 0xAA, 0xAA, 0x0A]),
        ],
        vec![
            // k = 2, palette [0, 2]: states 0..9 (the goal) index 0, 9..36 index 1.
            (0, vec![0x02, 0x00, 0x02, 0x00, 0xFE, 0xFF, 0xFF, 0x0F]),
            // Patch on the full change at data offset 10: one state, position 20, command 1.
            (1, vec![0x00, 0x0A, 0x00, 0x00, 0x00, 0x01, 0x00, 0x14, 0x00, 0x01]),
            // Patch with no state: back to the base.
            (2, vec![0x00, 0x0A, 0x00, 0x00, 0x00, 0x00, 0x00]),
        ],
        vec![
            // k = 2, palette [0, 1]: states 18..27 (the goal) index 0, the rest 1.
            (0, vec![0x02, 0x00, 0x01, 0xFF, 0xFF, 0x03, 0xF8, 0x0F]),
        ],
    ]
}

/// The value the table above holds for `state` in `slice`, from the description in the module doc.
fn expected(slice: u16, state: usize) -> u8 {
    match state {
        0..36 if slice == 2 => 1 + (state % 2) as u8,
        0..36 => 1,
        36..45 | 90..99 => 0,
        56 if slice == 1 => 1,
        36..72 => 2,
        _ => 1,
    }
}

/// The three arrays of a table whose blocks are `blocks` (offsets in record order).
struct Arrays {
    block_starts: Vec<u8>,
    changes: Vec<u8>,
    data: Vec<u8>,
}

fn arrays(blocks: &[Vec<(u16, Vec<u8>)>]) -> Arrays {
    let (mut block_starts, mut changes, mut data) = (Vec::new(), Vec::new(), Vec::new());
    let mut records = 0u32;
    for block in blocks {
        block_starts.extend_from_slice(&records.to_le_bytes());
        for (slice, bytes) in block {
            changes.extend_from_slice(&slice.to_le_bytes());
            changes.extend_from_slice(&(data.len() as u32).to_le_bytes());
            data.extend_from_slice(bytes);
            records += 1;
        }
    }
    block_starts.extend_from_slice(&records.to_le_bytes());
    Arrays { block_starts, changes, data }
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
        slices: 3,
        block_states: 36,
        block_starts: &a.block_starts,
        changes: &a.changes,
        data: &a.data,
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

fn image() -> Vec<u8> {
    let a = arrays(&blocks());
    let t = table(&a);
    let mut buf = vec![0u8; t.encoded_len()];
    let len = t.encode(&mut buf).unwrap().len();
    assert_eq!(len, t.encoded_len());
    buf
}

/// `check()` and the loader of the unchecked image both fail with `expected`.
fn rejects(
    expected: TableError,
    mutate: impl Fn(&mut Vec<Vec<(u16, Vec<u8>)>>, &mut Arrays),
    edit: impl Fn(&mut SlicedTable<'_>),
) {
    let mut b = blocks();
    let mut a = arrays(&b);
    mutate(&mut b, &mut a);
    if !b.is_empty() {
        a = arrays(&b);
    }
    let mut t = table(&a);
    edit(&mut t);
    assert_eq!(t.check(), Err(expected), "check");
    let image = encode_unchecked(&t);
    assert_eq!(SlicedPolicy::from_bytes(&image).err(), Some(expected), "from_bytes");
}

fn no_edit(_: &mut SlicedTable<'_>) {}

#[test]
fn the_hand_made_table_reads_as_specified() {
    let image = image();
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
    // Magic 4, version 1, fingerprint 32, grid 32 (2·8 + 3·1 + 3·4 + 1), goal 2, min wind 4, alphabet
    // 1 + 3·18, epoch 8, bin 2 (3600 = `90 1C`), slices 1, block states 1, block starts 1 + 16,
    // changes 1 + 36, data 1 + 43, CRC 4: 244 bytes.
    assert_eq!(image.len(), 244);
    // The epoch as the spec's worked example gives it (python3 `(925776000).to_bytes(8, 'little')`).
    assert_eq!(&image[37 + 32 + 2 + 4 + 55..][..8], &[0x80, 0x38, 0x2E, 0x37, 0, 0, 0, 0]);
    assert_eq!(&image[37 + 32 + 2 + 4 + 55 + 8..][..4], &[0x90, 0x1C, 0x03, 0x24]);
    assert_eq!(zlib_crc(&image[..240]), u32::from_le_bytes(image[240..].try_into().unwrap()));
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
    let keep = |_: &mut Vec<Vec<(u16, Vec<u8>)>>, _: &mut Arrays| {};
    rejects(TableError::BadVersion(2), keep, |t| t.version = 2);
    rejects(TableError::Invalid(Rule::Horizon), keep, |t| t.slices = 0);
    rejects(TableError::Invalid(Rule::Horizon), keep, |t| t.bin_s = 0);
    rejects(TableError::Invalid(Rule::Horizon), keep, |t| t.epoch_unix_s = i64::MAX - 3 * 3600 + 1);
    rejects(TableError::Invalid(Rule::BlockSize), keep, |t| t.block_states = 0);
    rejects(TableError::BadGoal, keep, |t| t.goal = (3, 0));
    // A horizon ending exactly at i64::MAX is allowed.
    let a = arrays(&blocks());
    let mut t = table(&a);
    t.epoch_unix_s = i64::MAX - 3 * 3600;
    assert_eq!(t.check(), Ok(()));
}

#[test]
fn rules_of_the_index() {
    let keep = |_: &mut Vec<Vec<(u16, Vec<u8>)>>, _: &mut Arrays| {};
    // Blocks of 54 states: 2 blocks, but block_starts has 4 entries.
    rejects(TableError::SizeMismatch, keep, |t| t.block_states = 54);
    rejects(
        TableError::SizeMismatch,
        |b, a| {
            b.clear();
            a.changes.pop();
        },
        no_edit,
    );
    // Starts [0, 2, 2, 6]: block 1 has no change.
    rejects(
        TableError::Invalid(Rule::BlockStarts),
        |b, a| {
            b.clear();
            a.block_starts[8] = 2;
        },
        no_edit,
    );
    rejects(
        TableError::Invalid(Rule::BlockStarts),
        |b, a| {
            b.clear();
            a.block_starts[0] = 1;
        },
        no_edit,
    );
    // A block's first change at slice 1; changes out of order; a slice beyond the last.
    rejects(TableError::Invalid(Rule::ChangeSlices), |b, _| b[2][0].0 = 1, no_edit);
    rejects(TableError::Invalid(Rule::ChangeSlices), |b, _| b[1][2].0 = 1, no_edit);
    rejects(TableError::Invalid(Rule::ChangeSlices), |b, _| b[0][1].0 = 3, no_edit);
    // Record 1's offset one byte on.
    rejects(
        TableError::Invalid(Rule::BlockOffset),
        |b, a| {
            b.clear();
            a.changes[CHANGE_RECORD_BYTES + 2] = 3;
        },
        no_edit,
    );
    // A byte after the last block.
    rejects(
        TableError::SizeMismatch,
        |b, a| {
            b.clear();
            a.data.push(0);
        },
        no_edit,
    );
}

#[test]
fn rules_of_the_block_data() {
    // Palette [2, 1] (not ascending), a palette entry outside the alphabet, an unused entry.
    rejects(TableError::Invalid(Rule::Palette), |b, _| b[0][1].1[1..3].copy_from_slice(&[2, 1]), no_edit);
    rejects(TableError::Invalid(Rule::Palette), |b, _| b[0][0].1[1] = 3, no_edit);
    rejects(TableError::Invalid(Rule::Palette), |b, _| b[0][1].1[3..].fill(0), no_edit);
    // Padding bits of the last byte set.
    rejects(TableError::NonZeroPadding, |b, _| b[0][1].1[7] = 0xFA, no_edit);
    // A patch on the wrong base, at position 48 ≥ 36, repeating its base's value (2 at position 20),
    // with a value outside the alphabet.
    rejects(TableError::Invalid(Rule::PatchBase), |b, _| b[1][1].1[1] = 2, no_edit);
    rejects(TableError::Invalid(Rule::Patch), |b, _| b[1][1].1[7] = 48, no_edit);
    rejects(TableError::Invalid(Rule::Patch), |b, _| b[1][1].1[9] = 2, no_edit);
    rejects(TableError::EntryOutOfRange, |b, _| b[1][1].1[9] = 3, no_edit);
    // Slice 1 of block 0 stored although it repeats slice 0.
    rejects(TableError::Invalid(Rule::UnchangedBlock), |b, _| b[0].insert(1, (1, vec![0x01, 0x01])), no_edit);
    // Block 1's slice 1 in full (13 bytes) although the patch (10 bytes) is shorter: k = 3, palette
    // [0, 1, 2], 2 bits: states 0..9 → 0, 9..36 → 2 except 20 → 1.
    let full_slice_1 = {
        let mut v = vec![0x03, 0x00, 0x01, 0x02];
        let idx: Vec<u8> = (0..36)
            .map(|i| {
                if i < 9 {
                    0
                } else if i == 20 {
                    1
                } else {
                    2
                }
            })
            .collect();
        let mut packed = [0u8; 9];
        for (i, x) in idx.iter().enumerate() {
            packed[i * 2 / 8] |= x << (i * 2 % 8);
        }
        v.extend_from_slice(&packed);
        v
    };
    rejects(
        TableError::Invalid(Rule::BlockForm),
        |b, _| {
            b[1][1].1 = full_slice_1.clone();
            // The later patch's base is still the full change at 10.
        },
        no_edit,
    );
    // Block 0's slice 2 as a patch on slice 0 (18 states, 61 bytes) although in full it is 8 bytes.
    let patch: Vec<u8> = {
        let mut v = vec![0x00, 0x00, 0x00, 0x00, 0x00, 18, 0x00];
        v.extend((1..36).step_by(2).flat_map(|i: u16| i.to_le_bytes()));
        v.extend([2u8; 18]);
        v
    };
    rejects(TableError::Invalid(Rule::BlockForm), |b, _| b[0][1].1 = patch.clone(), no_edit);
    // The goal cell's state 36 (block 1, position 0) is command 2 in slice 0 (and so in 1 and 2).
    rejects(TableError::Invalid(Rule::GoalNotStationKeeping), |b, _| b[1][0].1[3] = 0x01, no_edit);
}
