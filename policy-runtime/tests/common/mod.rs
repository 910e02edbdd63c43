//! Table builders shared by the integration tests and the `decide_driver` example.
#![allow(dead_code)]

use policy_runtime::{
    bits_for, crc32, heapless, pack_entries, packed_len, sector_of, Command, Grid, Policy, Table, TableError,
    FORMAT_VERSION, MAGIC, MDP_ACTIONS, OBSERVATIONS,
};

/// The default scenario's grid (docs/architecture.md §5): 21 × 21 cells of 20 km about 35.6 N, 96.3 W;
/// 11 layers 19 400 ± 1000 m.
pub fn default_grid() -> Grid {
    Grid {
        center_lat_deg: 35.6,
        center_lon_deg: -96.3,
        nx: 21,
        ny: 21,
        nz: 11,
        cell_m: 20_000.0,
        lowest_layer_alt_m: 18_400.0,
        layer_spacing_m: 200.0,
        sectors: 8,
    }
}

/// The full alphabet: index 0 = station keeping, index a + 1 = canonical command of MDP action a.
pub fn full_alphabet() -> heapless::Vec<Command, { policy_runtime::MAX_ALPHABET }> {
    let mut alphabet = heapless::Vec::new();
    alphabet.push(Command::STATION_KEEPING).unwrap();
    for a in 0..MDP_ACTIONS {
        alphabet.push(Command::from_action(a).unwrap()).unwrap();
    }
    alphabet
}

/// A plausible policy: station keeping at the goal; elsewhere thrust toward the goal, with a
/// vertical action that depends on the layer and the observation (the 8 sectors and calm).
pub fn plausible_entries(grid: &Grid, goal: (u16, u16)) -> Vec<u8> {
    let mut values = Vec::with_capacity(grid.state_count());
    for iz in 0..grid.nz {
        for iy in 0..grid.ny {
            for ix in 0..grid.nx {
                for sector in 0..OBSERVATIONS {
                    if (ix, iy) == goal {
                        values.push(0);
                        continue;
                    }
                    let de = f32::from(goal.0) - f32::from(ix);
                    let dn = f32::from(goal.1) - f32::from(iy);
                    let h = sector_of(de, dn).unwrap() + 1;
                    let v = (iz as u8 + sector) % 5;
                    values.push(h * 5 + v + 1);
                }
            }
        }
    }
    values
}

/// Packs `values` with the canonical width for an alphabet of `alphabet_len`.
pub fn pack(values: &[u8], alphabet_len: usize) -> Vec<u8> {
    let bits = bits_for(alphabet_len);
    let mut out = vec![0u8; packed_len(values.len(), bits).unwrap()];
    pack_entries(values.iter().copied(), bits, &mut out).unwrap();
    out
}

/// Entries of the realistic table ([`realistic_table`]).
pub fn realistic_entries() -> Vec<u8> {
    pack(&plausible_entries(&default_grid(), (10, 10)), 46)
}

/// The default scenario's table shape: 21 × 21 × 11, 46 commands, 6 bits per entry.
pub fn realistic_table(entries: &[u8]) -> Table<'_> {
    Table {
        magic: MAGIC,
        version: FORMAT_VERSION,
        fingerprint: [0x5A; 32],
        grid: default_grid(),
        goal: (10, 10),
        min_wind_mps: 0.5,
        alphabet: full_alphabet(),
        bits_per_entry: 6,
        entries,
    }
}

/// A small grid: 3 × 2 × 2 cells, 108 states (9 observations a cell).
pub fn small_grid() -> Grid {
    Grid { nx: 3, ny: 2, nz: 2, ..default_grid() }
}

/// Goal cell of the small table.
pub const SMALL_GOAL: (u16, u16) = (1, 1);

/// Entries of the small table ([`small_table`]): alphabet of 3, 2 bits each; every command occurs,
/// and the goal cell is station keeping (index 0) at every layer and observation, as a valid table needs.
pub fn small_entries() -> Vec<u8> {
    let grid = small_grid();
    let values: Vec<u8> = (0..grid.state_count())
        .map(|i| {
            let cell = i / usize::from(OBSERVATIONS) % (usize::from(grid.nx) * usize::from(grid.ny));
            let at_goal = cell == usize::from(SMALL_GOAL.1) * usize::from(grid.nx) + usize::from(SMALL_GOAL.0);
            if at_goal {
                0
            } else {
                (i % 3) as u8
            }
        })
        .collect();
    pack(&values, 3)
}

/// A small table: 3 × 2 × 2 grid, three commands (station keeping, N level, E climb).
pub fn small_table(entries: &[u8]) -> Table<'_> {
    let mut alphabet = heapless::Vec::new();
    alphabet.push(Command::STATION_KEEPING).unwrap();
    alphabet.push(Command::from_action(7).unwrap()).unwrap();
    alphabet.push(Command::from_action(3 * 5 + 3).unwrap()).unwrap();
    Table {
        magic: MAGIC,
        version: FORMAT_VERSION,
        fingerprint: [0x11; 32],
        grid: small_grid(),
        goal: SMALL_GOAL,
        min_wind_mps: 0.5,
        alphabet,
        bits_per_entry: 2,
        entries,
    }
}

/// Encodes a (valid) table with `Table::encode`.
pub fn encode(table: &Table<'_>) -> Vec<u8> {
    let mut buf = vec![0u8; table.encoded_len_bound()];
    let len = table.encode(&mut buf).unwrap().len();
    buf.truncate(len);
    buf
}

/// Encodes any table, valid or not, bypassing `Table::check` (for decode-side rejection tests):
/// a well-formed image with a correct CRC, so only the runtime's semantic checks can refuse it.
pub fn encode_unchecked(table: &Table<'_>) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut buf = vec![0u8; table.encoded_len_bound() + 64];
    let len = postcard::to_slice_crc32(table, &mut buf, crc.digest()).unwrap().len();
    buf.truncate(len);
    buf
}

/// Applies `mutate` to a copy of the small table and expects `check()`, `encode`, and the loading
/// of the same table encoded without the check (a well-formed image with a correct CRC) to fail
/// with `expected`.
pub fn rejects(expected: TableError, mutate: impl Fn(&mut Table<'_>)) {
    let entries = small_entries();
    let mut table = small_table(&entries);
    mutate(&mut table);
    assert_eq!(table.check(), Err(expected), "check: {table:?}");
    let mut buf = vec![0u8; table.encoded_len_bound() + 64];
    assert_eq!(table.encode(&mut buf), Err(expected));
    let image = encode_unchecked(&table);
    assert_eq!(image.len(), table.encoded_len(), "canonical length");
    assert_eq!(Policy::from_bytes(&image).err(), Some(expected));
}

/// Byte offsets in a table image of one-byte varints that tests stretch (`table-format.md`,
/// "Layout"; the same in every table whose nx, ny, nz and goal are below 128).
pub const VERSION_AT: usize = 4;
/// Offset of `nx`.
pub const NX_AT: usize = 53;
/// Offset of the alphabet length.
pub const ALPHABET_LEN_AT: usize = 75;

/// `image` with the runtime's CRC-32 recomputed over everything but its last four bytes.
pub fn recrc(mut image: Vec<u8>) -> Vec<u8> {
    let n = image.len() - 4;
    let crc = crc32(&image[..n]);
    image[n..].copy_from_slice(&crc.to_le_bytes());
    image
}

/// `image` with the one-byte varint at `at` rewritten in two bytes (`v | 0x80`, `0x00`): the same
/// value, overlong; CRC recomputed, so the image still decodes and checks.
pub fn stretch_varint(image: &[u8], at: usize) -> Vec<u8> {
    assert!(image[at] < 0x80, "not a one-byte varint at {at}");
    let mut out = image[..at].to_vec();
    out.extend_from_slice(&[image[at] | 0x80, 0x00]);
    out.extend_from_slice(&image[at + 1..]);
    recrc(out)
}
