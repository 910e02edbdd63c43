//! The semantic rules of a valid table (`table-format.md`, "Valid tables"), one test per rule.
//!
//! Each test crafts a table that is well formed and carries a correct CRC-32 (re-encoded with the
//! runtime's own types, or patched and re-checksummed), so that only the rule itself can reject
//! it, and asserts the rule's own error. The committed flight tables must pass every rule.

mod common;

use common::{
    encode, encode_unchecked, pack, recrc, rejects, small_entries, small_grid, small_table, stretch_varint,
    ALPHABET_LEN_AT, NX_AT, SMALL_GOAL, VERSION_AT,
};
use policy_runtime::{
    unpack_entry, Ballonet, Command, Grid, Policy, Rule, Table, TableError, CALM, MAX_CELL_M, MIN_CELL_M, NO_ACTION,
    OBSERVATIONS,
};

/// The committed flight tables the firmware example is built with (compiled by the host).
const COMMITTED: [&[u8]; 2] = [
    include_bytes!("../../firmware-example/tables/default-3d.bin"),
    include_bytes!("../../firmware-example/tables/default-2d.bin"),
];

#[test]
fn the_committed_tables_are_valid_and_canonical() {
    for image in COMMITTED {
        let policy = Policy::from_bytes(image).unwrap();
        assert_eq!(policy.table().check(), Ok(()));
        assert_eq!(policy.table().encoded_len(), image.len());
        assert_eq!(encode(policy.table()), image, "re-encodes to the same bytes");
        assert_eq!(policy.goal_command(), Command::STATION_KEEPING);
    }
}

#[test]
fn rule_non_canonical_overlong_varints_are_refused() {
    let invalid = Some(TableError::Invalid(Rule::NonCanonical));
    for image in COMMITTED {
        // nx = 21 as `95 00`, version 1 as `81 00`, the alphabet length in two bytes.
        assert_eq!(image[NX_AT], 21);
        let nx = stretch_varint(image, NX_AT);
        assert_eq!(&nx[NX_AT..NX_AT + 2], &[0x95, 0x00]);
        assert_eq!(Policy::from_bytes(&nx).err(), invalid);
        let version = stretch_varint(image, VERSION_AT);
        assert_eq!(&version[VERSION_AT..VERSION_AT + 2], &[0x82, 0x00]);
        assert_eq!(Policy::from_bytes(&version).err(), invalid);
        assert_eq!(Policy::from_bytes(&stretch_varint(image, ALPHABET_LEN_AT)).err(), invalid);
    }
    // Station keeping's ballonet discriminant (Hold = 0), right after its action and throttles.
    let image = encode(&small_table(&small_entries()));
    let ballonet_at = ALPHABET_LEN_AT + 1 + 1 + 16;
    assert_eq!(Policy::from_bytes(&stretch_varint(&image, ballonet_at)).err(), invalid);
    // The entries' length varint, just before the entries.
    let entries_len_at = image.len() - 4 - small_entries().len() - 1;
    assert_eq!(Policy::from_bytes(&stretch_varint(&image, entries_len_at)).err(), invalid);
    // The untouched image is accepted: the CRC fix-up itself is harmless.
    assert!(Policy::from_bytes(&recrc(image)).is_ok());
}

#[test]
fn rule_centre_in_range() {
    let invalid = TableError::Invalid(Rule::Centre);
    rejects(invalid, |t| t.grid.center_lat_deg = 89.01);
    rejects(invalid, |t| t.grid.center_lat_deg = -89.5);
    rejects(invalid, |t| t.grid.center_lat_deg = f64::NAN);
    rejects(invalid, |t| t.grid.center_lon_deg = -180.01);
    rejects(invalid, |t| t.grid.center_lon_deg = f64::INFINITY);
}

#[test]
fn rule_cell_size_between_1_m_and_1000_km() {
    let invalid = TableError::Invalid(Rule::CellSize);
    for cell_m in [1.2e-38, 0.999, 0.0, -20_000.0, 1_000_001.0, 3.4e38, f32::NAN, f32::INFINITY] {
        rejects(invalid, |t| t.grid.cell_m = cell_m);
    }
    // The limits themselves are valid cell sizes (with a grid small enough for the poles).
    for cell_m in [MIN_CELL_M, MAX_CELL_M] {
        let entries = small_entries();
        let t = Table { grid: Grid { cell_m, center_lat_deg: 0.0, ..small_grid() }, ..small_table(&entries) };
        assert_eq!(t.check(), Ok(()), "{cell_m}");
    }
}

#[test]
fn rule_layer_spacing_between_1_m_and_101_km() {
    let invalid = TableError::Invalid(Rule::LayerSpacing);
    for spacing_m in [1e38, 101_001.0, 0.5, 0.0, -200.0, f32::NAN, f32::INFINITY] {
        rejects(invalid, |t| t.grid.layer_spacing_m = spacing_m);
    }
}

#[test]
fn rule_altitude_band_within_minus_1000_and_100000_m() {
    let invalid = TableError::Invalid(Rule::AltitudeBand);
    // The small grid has two layers 200 m apart: its band is [lowest − 100, lowest + 300].
    for lowest_m in [3.4e38, -3.4e38, 99_700.5, -900.5, f32::NAN, f32::NEG_INFINITY] {
        rejects(invalid, |t| t.grid.lowest_layer_alt_m = lowest_m);
    }
    let entries = small_entries();
    for lowest_m in [99_700.0, -900.0] {
        let t = Table { grid: Grid { lowest_layer_alt_m: lowest_m, ..small_grid() }, ..small_table(&entries) };
        assert_eq!(t.check(), Ok(()), "{lowest_m}");
    }
}

#[test]
fn rule_no_pole_crossing() {
    let invalid = TableError::Invalid(Rule::PoleCrossing);
    // Two rows of 200 km cells reach 1.8° north and south of a centre at ±89°.
    rejects(invalid, |t| t.grid = Grid { center_lat_deg: 89.0, cell_m: 200_000.0, ..t.grid });
    rejects(invalid, |t| t.grid = Grid { center_lat_deg: -88.5, cell_m: 200_000.0, ..t.grid });
    // 20 km cells at 89° stay 0.82° short of the pole.
    let entries = small_entries();
    let t = Table { grid: Grid { center_lat_deg: 89.0, ..small_grid() }, ..small_table(&entries) };
    assert_eq!(t.check(), Ok(()));
}

#[test]
fn rule_at_most_one_turn_of_longitude() {
    // At 60° N a degree of longitude is ~55.6 km, so 360° is ~1000.8 cells of 20 km.
    let invalid = TableError::Invalid(Rule::LongitudeWrap);
    rejects(invalid, |t| t.grid = Grid { center_lat_deg: 60.0, nx: 1_002, ..t.grid });
    rejects(invalid, |t| t.grid = Grid { center_lat_deg: -60.0, nx: u16::MAX, ..t.grid });
    let one_turn = Grid { center_lat_deg: 60.0, nx: 1_000, ..small_grid() };
    assert_eq!(one_turn.check(), Ok(()));
}

#[test]
fn rule_command_matches_its_action() {
    let invalid = TableError::Invalid(Rule::CommandMismatch);
    // Station keeping (entry 0) with thrust, or with the valve open.
    rejects(invalid, |t| t.alphabet[0].throttle = [1.0, 0.0, 0.0, 0.0]);
    rejects(invalid, |t| t.alphabet[0].ballonet = Ballonet::ValveRapid);
    // Action 7 (north, level) with the east unit's throttle or a descending ballonet.
    rejects(invalid, |t| t.alphabet[1].throttle = [0.0, 1.0, 0.0, 0.0]);
    rejects(invalid, |t| t.alphabet[1].ballonet = Ballonet::FanRapid);
    // Action 18 (east, climb) labelled as action 17 (east, level).
    rejects(invalid, |t| t.alphabet[2].action = 17);
    // A negative zero is another image of the same numbers: refused too.
    rejects(invalid, |t| t.alphabet[1].throttle[2] = -0.0);
}

#[test]
fn rule_station_keeping_first() {
    let invalid = TableError::Invalid(Rule::StationKeepingFirst);
    // Action 2 (no thrust, level) acts like station keeping, but is an MDP action.
    rejects(invalid, |t| t.alphabet[0] = Command::from_action(2).unwrap());
    rejects(invalid, |t| t.alphabet.swap(0, 1));
}

#[test]
fn rule_no_duplicate_commands() {
    let invalid = TableError::Invalid(Rule::DuplicateCommand);
    rejects(invalid, |t| t.alphabet[2] = t.alphabet[1]);
    rejects(invalid, |t| t.alphabet[2] = Command::STATION_KEEPING);
    // The last of a full alphabet repeated.
    rejects(invalid, |t| {
        t.alphabet.push(Command::from_action(44).unwrap()).unwrap();
        t.alphabet.push(Command::from_action(44).unwrap()).unwrap();
        t.bits_per_entry = 3;
    });
}

#[test]
fn rule_goal_cell_is_station_keeping() {
    let grid = small_grid();
    let entries = small_entries();
    let mut values: Vec<u8> = (0..grid.state_count()).map(|s| unpack_entry(&entries, 2, s).unwrap()).collect();
    let invalid = TableError::Invalid(Rule::GoalNotStationKeeping);
    // Thrust north at the goal: top layer, sector 7, and the calm observation (the last goal state
    // of all), each alone.
    for observation in [7, CALM] {
        let state = grid.state_index(SMALL_GOAL.0, SMALL_GOAL.1, grid.nz - 1, observation);
        assert_eq!(values[state], 0);
        values[state] = 1;
        let thrust_at_goal = pack(&values, 3);
        let table = small_table(&thrust_at_goal);
        assert_eq!(table.check(), Err(invalid), "observation {observation}");
        assert_eq!(Policy::from_bytes(&encode_unchecked(&table)).err(), Some(invalid));
        values[state] = 0;
    }
    // The same table with the goal moved to a cell that is station keeping nowhere.
    let elsewhere = small_table(&entries);
    assert_eq!(Table { goal: (0, 0), ..elsewhere }.check(), Err(invalid));
}

#[test]
fn the_goal_command_is_read_from_the_table() {
    let entries = small_entries();
    let policy_image = encode(&small_table(&entries));
    let policy = Policy::from_bytes(&policy_image).unwrap();
    let goal = policy.goal_command();
    assert_eq!(goal, Command::STATION_KEEPING);
    assert_eq!(goal.action, NO_ACTION);
    for iz in 0..small_grid().nz {
        for observation in 0..OBSERVATIONS {
            assert_eq!(policy.command_at(SMALL_GOAL.0, SMALL_GOAL.1, iz, observation), Ok(goal));
        }
    }
}

#[test]
fn rules_display_one_line() {
    let rules = [
        Rule::NonCanonical,
        Rule::Centre,
        Rule::CellSize,
        Rule::LayerSpacing,
        Rule::AltitudeBand,
        Rule::PoleCrossing,
        Rule::LongitudeWrap,
        Rule::CommandMismatch,
        Rule::StationKeepingFirst,
        Rule::DuplicateCommand,
        Rule::GoalNotStationKeeping,
    ];
    let mut texts: Vec<String> = rules.iter().map(|r| TableError::Invalid(*r).to_string()).collect();
    for t in &texts {
        assert!(t.starts_with("invalid table: ") && !t.contains('\n'), "{t}");
    }
    texts.sort();
    texts.dedup();
    assert_eq!(texts.len(), rules.len(), "each rule has its own text");
}
