//! Property tests: `from_bytes` never panics on random, truncated, extended or mutated images,
//! and `decide()` never panics on arbitrary observations. Rejection is checked too: an image is
//! accepted only if it is the canonical encoding of a valid table, i.e. an accepted image
//! re-encodes to the same bytes (random mutations, and randomly crafted tables with correct CRCs,
//! some with a stretched varint).

mod common;

use common::{
    encode, encode_unchecked, pack, realistic_entries, realistic_table, small_entries, small_table, stretch_varint,
    ALPHABET_LEN_AT, NX_AT, VERSION_AT,
};
use policy_runtime::{
    bits_for, heapless, Ballonet, Command, DecideError, Grid, Observation, Policy, Position, Rule, Table, TableError,
    CALM, MAX_ALPHABET, MDP_ACTIONS, NO_ACTION, OBSERVATIONS, SECTORS,
};
use proptest::prelude::*;
use std::sync::OnceLock;

fn small_image() -> &'static [u8] {
    static IMAGE: OnceLock<Vec<u8>> = OnceLock::new();
    IMAGE.get_or_init(|| encode(&small_table(&small_entries())))
}

fn realistic_image() -> &'static [u8] {
    static IMAGE: OnceLock<Vec<u8>> = OnceLock::new();
    IMAGE.get_or_init(|| encode(&realistic_table(&realistic_entries())))
}

/// Any f32, with the special values well represented.
fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -300_000.0f32..300_000.0,
        2 => -30.0f32..30.0,
        1 => 18_000.0f32..21_000.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => Just(f32::MAX),
        1 => Just(f32::MIN),
        1 => Just(f32::MIN_POSITIVE),
        2 => any::<f32>(),
    ]
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 30.0f64..40.0,
        4 => -100.0f64..-92.0,
        2 => -400.0f64..400.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        2 => any::<f64>(),
    ]
}

/// A command for a random action (45 stands for `NO_ACTION`), sometimes with one field changed.
fn any_command() -> impl Strategy<Value = Command> {
    let edit = prop_oneof![
        16 => Just(None),
        1 => (0usize..4, prop_oneof![Just(0.0f32), Just(-0.0), Just(1.0), Just(0.5), any_f32()]).prop_map(Some),
        1 => (4usize..5, 0.0f32..5.0).prop_map(Some),
    ];
    (0u8..=MDP_ACTIONS, edit).prop_map(|(action, edit)| {
        let action = if action == MDP_ACTIONS { NO_ACTION } else { action };
        let mut c = Command::canonical(action).unwrap();
        match edit {
            Some((unit @ 0..=3, value)) => c.throttle[unit] = value,
            Some((_, b)) => {
                c.ballonet = [
                    Ballonet::Hold,
                    Ballonet::FanNormal,
                    Ballonet::FanRapid,
                    Ballonet::ValveNormal,
                    Ballonet::ValveRapid,
                ][b as usize]
            }
            None => {}
        }
        c
    })
}

/// A grid of at most 4 × 4 × 3 cells with arbitrary (often absurd) geometry.
fn any_grid() -> impl Strategy<Value = Grid> {
    let size = |max: u16| prop_oneof![6 => 1u16..=max, 1 => Just(0u16)];
    (
        prop_oneof![8 => -89.0f64..89.0, 1 => any_f64()],
        prop_oneof![8 => -180.0f64..180.0, 1 => any_f64()],
        (size(4), size(4), size(3)),
        prop_oneof![6 => Just(20_000.0f32), 2 => 0.5f32..2.0e6, 1 => any_f32()],
        prop_oneof![6 => Just(18_400.0f32), 2 => -2_000.0f32..110_000.0, 1 => any_f32()],
        prop_oneof![6 => Just(200.0f32), 2 => 0.5f32..120_000.0, 1 => any_f32()],
        prop_oneof![9 => Just(SECTORS), 1 => any::<u8>()],
    )
        .prop_map(|(lat, lon, (nx, ny, nz), cell_m, lowest_layer_alt_m, layer_spacing_m, sectors)| Grid {
            center_lat_deg: lat,
            center_lon_deg: lon,
            nx,
            ny,
            nz,
            cell_m,
            lowest_layer_alt_m,
            layer_spacing_m,
            sectors,
        })
}

/// Entries of `grid` for an alphabet of `len`: `values` cycled, and the goal cell zeroed if asked.
fn entries_for(grid: &Grid, goal: (u16, u16), len: usize, values: &[u8], zero_goal: bool) -> Vec<u8> {
    let states = grid.checked_state_count().unwrap_or(0).min(4 * 4 * 3 * 9);
    let per_state: Vec<u8> = (0..states)
        .map(|s| {
            let cell = s / usize::from(OBSERVATIONS) % (usize::from(grid.nx) * usize::from(grid.ny)).max(1);
            let at_goal = cell == usize::from(goal.1) * usize::from(grid.nx) + usize::from(goal.0);
            if zero_goal && at_goal {
                0
            } else {
                values[s % values.len()] % len as u8
            }
        })
        .collect();
    pack(&per_state, len)
}

fn any_observation() -> impl Strategy<Value = Observation> {
    let position = prop_oneof![
        (any_f32(), any_f32()).prop_map(|(east_m, north_m)| Position::Local { east_m, north_m }),
        (any_f64(), any_f64()).prop_map(|(lat_deg, lon_deg)| Position::LatLon { lat_deg, lon_deg }),
    ];
    (position, any_f32(), any_f32(), any_f32()).prop_map(|(position, alt_m, we, wn)| Observation {
        position,
        alt_m,
        wind_east_mps: we,
        wind_north_mps: wn,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = Policy::from_bytes(&bytes);
    }

    #[test]
    fn random_bytes_after_a_valid_header_never_panic(
        tail in proptest::collection::vec(any::<u8>(), 0..400),
    ) {
        // Get past magic and version so the decoder sees the random bytes.
        let mut bytes = small_image()[..37].to_vec();
        bytes.extend_from_slice(&tail);
        let _ = Policy::from_bytes(&bytes);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2_000))]

    #[test]
    fn truncations_and_extensions_are_rejected(
        cut in 0usize..1000,
        extra in proptest::collection::vec(any::<u8>(), 1..64),
    ) {
        let image = small_image();
        let cut = cut % image.len();
        prop_assert!(Policy::from_bytes(&image[..cut]).is_err());
        let mut longer = image.to_vec();
        longer.extend_from_slice(&extra);
        prop_assert!(Policy::from_bytes(&longer).is_err());
    }

    #[test]
    fn mutations_are_rejected_or_harmless(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6),
    ) {
        let mut image = small_image().to_vec();
        for (at, value) in edits {
            let at = at % image.len();
            image[at] = value;
        }
        if let Ok(policy) = Policy::from_bytes(&image) {
            // Only possible if the edits restored the original bytes (CRC-32 catches the rest).
            prop_assert_eq!(&image[..], small_image());
            prop_assert_eq!(&encode(policy.table())[..], &image[..], "an accepted image re-encodes to itself");
        }
    }

    #[test]
    fn decide_never_panics(obs in any_observation()) {
        let policy = Policy::from_bytes(realistic_image()).unwrap();
        match policy.decide(&obs) {
            Ok(cmd) => {
                prop_assert!(cmd.check().is_ok());
                let q = policy.quantise(&obs).unwrap();
                prop_assert!(q.state < policy.state_count());
                prop_assert_eq!(policy.command_at(q.ix, q.iy, q.iz, q.observation), Ok(cmd));
            }
            Err(e) => prop_assert!(matches!(
                e,
                DecideError::NotFinite | DecideError::OutsideGrid | DecideError::OutsideBand
            )),
        }
    }

    #[test]
    fn decide_in_range_always_succeeds(
        east_m in -209_999.0f32..209_999.0,
        north_m in -209_999.0f32..209_999.0,
        alt_m in 18_300.0f32..20_499.0,
        speed in 0.0f32..40.0,
        bearing_deg in 0.0f32..360.0,
    ) {
        let policy = Policy::from_bytes(realistic_image()).unwrap();
        let r = bearing_deg.to_radians();
        let obs = Observation {
            position: Position::Local { east_m, north_m },
            alt_m,
            wind_east_mps: speed * 1.001 * r.sin(),
            wind_north_mps: speed * 1.001 * r.cos(),
        };
        prop_assert!(policy.decide(&obs).is_ok(), "{:?}", obs);
        // Calm (observation 8) below the table's 0.5 m/s, a sector above; the speed computed in f64.
        let q = policy.quantise(&obs).unwrap();
        let measured = f64::from(obs.wind_east_mps).hypot(f64::from(obs.wind_north_mps));
        if measured < 0.499 {
            prop_assert_eq!(q.observation, CALM);
        } else if measured > 0.501 {
            prop_assert_eq!(Some(q.observation), policy_runtime::sector_of(obs.wind_east_mps, obs.wind_north_mps));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5_000))]

    /// Random tables, encoded with the runtime's own types and a correct CRC: accepted exactly when
    /// `Table::check` accepts them, and then the image re-encodes to the same bytes; the same image
    /// with one varint stretched (same value, overlong) is always refused as non-canonical. (About
    /// one case in twenty is a valid table, so every run round-trips a few hundred of them.)
    #[test]
    fn crafted_tables_are_accepted_only_as_their_canonical_image(
        grid in any_grid(),
        goal in (0u16..5, 0u16..5),
        min_wind_mps in prop_oneof![8 => Just(0.5f32), 1 => any_f32()],
        commands in proptest::collection::vec(any_command(), 1..5),
        station_keeping_first in any::<bool>(),
        values in proptest::collection::vec(any::<u8>(), 1..64),
        zero_goal in prop_oneof![4 => Just(true), 1 => Just(false)],
        stretch in proptest::option::weighted(0.3, 0usize..6),
    ) {
        let mut alphabet: heapless::Vec<Command, MAX_ALPHABET> = heapless::Vec::new();
        if station_keeping_first {
            alphabet.push(Command::STATION_KEEPING).unwrap();
        }
        for c in commands {
            alphabet.push(c).unwrap();
        }
        // Mostly inside the grid (one in nx + 1 chances outside along each axis).
        let goal = (goal.0 % (grid.nx.saturating_add(1)), goal.1 % (grid.ny.saturating_add(1)));
        let entries = entries_for(&grid, goal, alphabet.len(), &values, zero_goal);
        // Magic, version and fingerprint of the small table; everything else random.
        let table = Table {
            grid,
            goal,
            min_wind_mps,
            bits_per_entry: bits_for(alphabet.len()),
            alphabet,
            entries: &entries,
            ..small_table(&entries)
        };
        let image = encode_unchecked(&table);
        prop_assert_eq!(image.len(), table.encoded_len());
        if let Some(which) = stretch {
            // One-byte varints before the alphabet: version, nx, ny, nz, goal.0, the alphabet length.
            let at = [VERSION_AT, NX_AT, NX_AT + 1, NX_AT + 2, NX_AT + 16, ALPHABET_LEN_AT][which];
            let stretched = stretch_varint(&image, at);
            prop_assert_eq!(Policy::from_bytes(&stretched).err(), Some(TableError::Invalid(Rule::NonCanonical)));
        }
        match Policy::from_bytes(&image) {
            Ok(policy) => {
                prop_assert_eq!(table.check(), Ok(()));
                prop_assert_eq!(&encode(policy.table())[..], &image[..], "an accepted image re-encodes to itself");
                prop_assert_eq!(policy.goal_command(), Command::STATION_KEEPING);
            }
            Err(e) => prop_assert_eq!(table.check(), Err(e)),
        }
    }
}
