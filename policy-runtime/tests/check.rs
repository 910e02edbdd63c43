//! `Table::check` rejects each invalid field; `encode` and `encoded_len_bound` behave.

mod common;

use common::{encode, encode_unchecked, realistic_entries, realistic_table, rejects, small_entries, small_table};
use policy_runtime::{Ballonet, Command, Grid, Policy, Rule, Table, TableError, FORMAT_VERSION};

#[test]
fn valid_tables_pass() {
    let entries = small_entries();
    assert_eq!(small_table(&entries).check(), Ok(()));
    let entries = realistic_entries();
    assert_eq!(realistic_table(&entries).check(), Ok(()));
}

#[test]
fn rejects_magic_and_version() {
    rejects(TableError::BadMagic, |t| t.magic = *b"AER0");
    rejects(TableError::BadVersion(0), |t| t.version = 0);
    rejects(TableError::BadVersion(3), |t| t.version = FORMAT_VERSION + 1);
    rejects(TableError::BadVersion(1), |t| t.version = 1);
    rejects(TableError::BadVersion(u16::MAX), |t| t.version = u16::MAX);
}

#[test]
fn rejects_bad_grid_shape() {
    // The physical ranges of the geometry are rules, tested one by one in `rules.rs`.
    let cases: [fn(&mut Grid); 5] = [|g| g.nx = 0, |g| g.ny = 0, |g| g.nz = 0, |g| g.sectors = 7, |g| g.sectors = 0];
    for mutate in cases {
        rejects(TableError::BadGeometry, |t| mutate(&mut t.grid));
    }
}

#[test]
fn rejects_goal_outside_the_grid() {
    rejects(TableError::BadGoal, |t| t.goal = (3, 0));
    rejects(TableError::BadGoal, |t| t.goal = (0, 2));
    rejects(TableError::BadGoal, |t| t.goal = (u16::MAX, u16::MAX));
}

#[test]
fn rejects_bad_min_wind() {
    rejects(TableError::BadMinWind, |t| t.min_wind_mps = -0.1);
    rejects(TableError::BadMinWind, |t| t.min_wind_mps = f32::NAN);
    rejects(TableError::BadMinWind, |t| t.min_wind_mps = f32::INFINITY);
    rejects(TableError::BadMinWind, |t| t.min_wind_mps = 1e30);
}

#[test]
fn accepts_zero_min_wind() {
    let entries = small_entries();
    let mut t = small_table(&entries);
    t.min_wind_mps = 0.0;
    assert_eq!(t.check(), Ok(()));
}

#[test]
fn rejects_bad_alphabet() {
    rejects(TableError::BadAlphabet, |t| t.alphabet.clear());
}

#[test]
fn rejects_bad_commands() {
    rejects(TableError::BadAction, |t| t.alphabet[1].action = 45);
    rejects(TableError::BadAction, |t| t.alphabet[0].action = 254);
    // Partial but in-range throttles: valid throttles, not those of the action.
    rejects(TableError::Invalid(Rule::CommandMismatch), |t| t.alphabet[2].throttle = [0.0, 0.3, 0.2, 0.0]);
    rejects(TableError::BadThrottle, |t| t.alphabet[2].throttle[0] = f32::NAN);
    rejects(TableError::BadThrottle, |t| t.alphabet[2].throttle[1] = 1.5);
    rejects(TableError::BadThrottle, |t| t.alphabet[2].throttle[3] = -0.5);
    rejects(TableError::BadThrottle, |t| t.alphabet[1].throttle = [0.5, 0.0, 0.5, 0.0]);
    rejects(TableError::BadThrottle, |t| t.alphabet[1].throttle = [0.0, 0.5, 0.0, 0.5]);
    rejects(TableError::BadThrottle, |t| t.alphabet[1].throttle = [0.5, 0.5, 0.5, 0.0]);
}

#[test]
fn rejects_non_canonical_bits() {
    // The alphabet has 3 commands, so the width must be exactly 2.
    rejects(TableError::BadBits, |t| t.bits_per_entry = 1);
    rejects(TableError::BadBits, |t| t.bits_per_entry = 3);
    rejects(TableError::BadBits, |t| t.bits_per_entry = 0);
    rejects(TableError::BadBits, |t| t.bits_per_entry = 9);
    // A longer alphabet with the old width.
    rejects(TableError::BadBits, |t| {
        t.alphabet.push(Command::from_action(0).unwrap()).unwrap();
        t.alphabet.push(Command::from_action(1).unwrap()).unwrap();
    });
}

#[test]
fn rejects_wrong_entries_length() {
    let entries = small_entries();
    let longer: Vec<u8> = entries.iter().copied().chain([0]).collect();
    let shorter = &entries[..entries.len() - 1];
    for bad in [&longer[..], shorter, &[]] {
        let mut t = small_table(&entries);
        t.entries = bad;
        assert_eq!(t.check(), Err(TableError::SizeMismatch));
        let image = encode_unchecked(&t);
        assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::SizeMismatch));
    }
}

#[test]
fn rejects_entry_outside_the_alphabet() {
    // 2-bit entries with an alphabet of 3: the value 3 is out of range.
    let mut entries = small_entries();
    entries[5] |= 0b1100_0000;
    let t = small_table(&entries);
    assert_eq!(t.check(), Err(TableError::EntryOutOfRange));
    let image = encode_unchecked(&t);
    assert_eq!(Policy::from_bytes(&image).err(), Some(TableError::EntryOutOfRange));
}

#[test]
fn padding_bits_must_be_zero() {
    // A 1 × 1 × 1 grid has 9 states (8 sectors and calm): with 2 bits each, 18 bits in 3 bytes and
    // 6 padding bits, which must be zero. Written out by hand: every entry 0 (the goal cell is
    // the only cell).
    let zero = [0u8; 3];
    let mut t = small_table(&zero);
    t.grid = Grid { nx: 1, ny: 1, nz: 1, ..t.grid };
    t.goal = (0, 0);
    assert_eq!(policy_runtime::packed_len(9, 2), Some(3));
    assert_eq!(t.check(), Ok(()));
    for bit in 2..8 {
        let padded = [0, 0, 1u8 << bit];
        let bad = Table { entries: &padded, ..t.clone() };
        assert_eq!(bad.check(), Err(TableError::NonZeroPadding), "bit {bit}");
        assert_eq!(Policy::from_bytes(&encode_unchecked(&bad)).err(), Some(TableError::NonZeroPadding));
    }
}

#[test]
fn encode_reports_a_short_buffer() {
    let entries = small_entries();
    let t = small_table(&entries);
    let image = encode(&t);
    let mut exact = vec![0u8; image.len()];
    assert_eq!(t.encode(&mut exact).unwrap(), &image[..]);
    let mut short = vec![0u8; image.len() - 1];
    assert_eq!(t.encode(&mut short), Err(TableError::BufferTooSmall));
    assert_eq!(t.encode(&mut []), Err(TableError::BufferTooSmall));
}

#[test]
fn encoded_len_bound_is_safe_and_tight() {
    for (image, bound) in [
        {
            let e = small_entries();
            let t = small_table(&e);
            (encode(&t), t.encoded_len_bound())
        },
        {
            let e = realistic_entries();
            let t = realistic_table(&e);
            (encode(&t), t.encoded_len_bound())
        },
    ] {
        assert!(bound >= image.len());
        assert!(bound - image.len() <= 64 + 46 * 4, "{bound} vs {}", image.len());
    }
}

#[test]
fn round_trip_realistic_table() {
    let entries = realistic_entries();
    let table = realistic_table(&entries);
    assert_eq!(entries.len(), 32_745); // ceil(21·21·11·9 · 6 bits / 8)
    let image = encode(&table);
    let policy = Policy::from_bytes(&image).unwrap();
    assert_eq!(policy.table(), &table);
    assert_eq!(policy.state_count(), 43_659);
    let crc = u32::from_le_bytes(image[image.len() - 4..].try_into().unwrap());
    assert_eq!(policy.crc32(), crc);
    // Every ballonet variant survives the round trip.
    let ballonets: Vec<Ballonet> = policy.table().alphabet.iter().map(|c| c.ballonet).collect();
    for b in [Ballonet::Hold, Ballonet::FanNormal, Ballonet::FanRapid, Ballonet::ValveNormal, Ballonet::ValveRapid] {
        assert!(ballonets.contains(&b));
    }
}
