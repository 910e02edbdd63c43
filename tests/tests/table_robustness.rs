//! Guards the flight side against bad table images and the quantisation at edges, on a real
//! table (the default scenario in 2D, quick to build): every single-bit flip is rejected; every
//! truncation is rejected; random byte strings, random mutations, truncations and extensions never panic
//! the decoder (10 000 proptest cases each) and the damaged ones are rejected; an accepted image always
//! re-encodes to the same bytes, and one with an overlong varint (CRC recomputed) is refused as
//! non-canonical; positions near cell edges
//! and winds near sector edges quantise to the cell and sector an f64 reference computes, and a calm wind
//! is refused.

use planner_host::pipeline::Plan;
use planner_host::scenario::Mode;
use policy_runtime::{
    crc32, Command, DecideError, Observation, Policy, Position, Rule, TableError, CRC_LEN, FORMAT_VERSION, MAGIC,
};
use proptest::prelude::*;
use std::collections::BTreeMap;

/// The default scenario's calm threshold (`platform.calm_wind_mps`), m/s.
const CALM_MPS: f64 = 0.5;

/// Proptest cases for the decoder properties (at least 10 000 in CI).
const DECODER_CASES: u32 = 10_000;

/// The default scenario's 2D plan and its table image (the shared fixture, built once per test binary).
fn real() -> (&'static Plan, &'static Vec<u8>) {
    let (plan, table) = tests::default_compiled(Mode::TwoD);
    (plan, &table.bytes)
}

fn host_command(plan: &Plan, s: usize) -> Command {
    plan.solution.policy[s].map_or(Command::STATION_KEEPING, |a| Command::from_action(a).unwrap())
}

/// Uses a loaded policy the way flight software would, so a table that slipped through would show.
fn exercise(policy: &Policy<'_>) {
    let grid = policy.table().grid;
    for (e, n) in [(0.0, 0.0), (-1e5, 3e4), (f32::MAX, 0.0)] {
        let obs = Observation {
            position: Position::Local { east_m: e, north_m: n },
            alt_m: grid.lowest_layer_alt_m,
            wind_east_mps: 3.0,
            wind_north_mps: -2.0,
        };
        let _ = policy.decide(&obs);
    }
}

/// Decodes `bytes`; if they load, checks that they are the canonical image of the table they decode
/// to (re-encoding gives the same bytes; panics otherwise, which fails the property) and exercises
/// the policy. Never panics on a rejection.
fn decode(bytes: &[u8]) -> Result<(), TableError> {
    let policy = Policy::from_bytes(bytes)?;
    let mut again = vec![0u8; policy.table().encoded_len()];
    let len = policy.table().encode(&mut again).expect("an accepted table encodes").len();
    assert_eq!(&again[..len], bytes, "an accepted image re-encodes to the same bytes");
    exercise(&policy);
    Ok(())
}

/// Offsets of the real table's varints that are one byte long and come before the alphabet's
/// commands: version, nx, ny, nz, goal (ix, iy), alphabet length (`table-format.md`, "Layout").
const HEADER_VARINTS_AT: [usize; 7] = [4, 53, 54, 55, 69, 70, 75];

/// `bytes` with the one-byte varint at `at` written in two bytes (same value, overlong), and the CRC
/// recomputed by the runtime's own routine.
fn stretched(bytes: &[u8], at: usize) -> Vec<u8> {
    let mut out = bytes[..at].to_vec();
    out.extend_from_slice(&[bytes[at] | 0x80, 0x00]);
    out.extend_from_slice(&bytes[at + 1..bytes.len() - CRC_LEN]);
    let crc = crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

#[test]
fn the_real_table_loads() {
    let (plan, bytes) = real();
    let policy = Policy::from_bytes(bytes).unwrap();
    assert_eq!(policy.state_count(), plan.solution.policy.len());
    assert!(bytes.len() > 1000, "{} bytes", bytes.len());
}

#[test]
fn the_real_table_is_canonical_and_keeps_station_keeping_at_the_goal() {
    let (_, bytes) = real();
    assert_eq!(decode(bytes), Ok(()));
    let policy = Policy::from_bytes(bytes).unwrap();
    assert_eq!(policy.goal_command(), Command::STATION_KEEPING);
    let (gx, gy) = policy.table().goal;
    for observation in 0..9 {
        assert_eq!(policy.command_at(gx, gy, 0, observation), Ok(policy.goal_command()));
    }
    // The same stretch of every header varint is refused, and the untouched image is not.
    for at in HEADER_VARINTS_AT {
        assert_eq!(decode(&stretched(bytes, at)), Err(TableError::Invalid(Rule::NonCanonical)), "varint at {at}");
    }
}

#[test]
fn every_single_bit_flip_is_rejected() {
    let (_, bytes) = real();
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    let mut damaged = bytes.clone();
    for bit in 0..bytes.len() * 8 {
        damaged[bit / 8] ^= 1 << (bit % 8);
        match decode(&damaged) {
            Ok(()) => panic!("flipping bit {bit} (byte {}) was accepted", bit / 8),
            Err(e) => *reasons.entry(format!("{e:?}")).or_default() += 1,
        }
        damaged[bit / 8] ^= 1 << (bit % 8);
    }
    assert_eq!(&damaged, bytes);
    eprintln!("{} flips of a {}-byte table rejected: {reasons:?}", bytes.len() * 8, bytes.len());
    // A flip in the CRC itself, or in any entry byte, can only be caught by the CRC.
    assert!(reasons.get("BadCrc").copied().unwrap_or(0) > bytes.len(), "{reasons:?}");
}

#[test]
fn every_truncation_is_rejected() {
    let (_, bytes) = real();
    for len in 0..bytes.len() {
        let result = Policy::from_bytes(&bytes[..len]).map(|_| ());
        assert!(result.is_err(), "a {len}-byte prefix was accepted");
        if len >= 4 {
            assert_ne!(result, Err(TableError::BadMagic), "prefix {len}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: DECODER_CASES, ..ProptestConfig::default() })]

    /// Arbitrary bytes: never a panic (and essentially never a table).
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..3000)) {
        let _ = decode(&bytes);
    }

    /// Arbitrary bytes behind a valid magic and version, so the decoder gets past its first checks.
    #[test]
    fn random_bytes_after_a_valid_header_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..3000)) {
        let mut bytes = MAGIC.to_vec();
        bytes.push(FORMAT_VERSION as u8);
        bytes.extend_from_slice(&tail);
        let _ = decode(&bytes);
    }

    /// The real table with 1–8 bytes overwritten at random: never a panic, and rejected unless the
    /// bytes are unchanged.
    #[test]
    fn random_mutations_are_rejected(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)) {
        let (_, good) = real();
        let mut bytes = good.clone();
        for (at, value) in &edits {
            bytes[at.index(good.len())] = *value;
        }
        let result = decode(&bytes);
        if &bytes == good {
            prop_assert_eq!(result, Ok(()));
        } else {
            prop_assert!(result.is_err(), "mutation {:?} accepted", edits);
        }
    }

    /// The real table with a header varint, or one command's ballonet discriminant, stretched to an
    /// overlong form of the same value and the CRC recomputed: refused as non-canonical (decoding
    /// alone would accept it).
    #[test]
    fn overlong_varints_are_refused(header in any::<prop::sample::Index>(), command in any::<prop::sample::Index>(), in_header in any::<bool>()) {
        let (_, good) = real();
        let policy = Policy::from_bytes(good).unwrap();
        // A command is 18 bytes (action, four f32 throttles, ballonet) after the alphabet length at 75.
        let ballonet_at = 76 + 18 * command.index(policy.table().alphabet.len()) + 17;
        let at = if in_header { HEADER_VARINTS_AT[header.index(HEADER_VARINTS_AT.len())] } else { ballonet_at };
        prop_assert!(good[at] < 0x80, "one-byte varint at {}", at);
        prop_assert_eq!(decode(&stretched(good, at)), Err(TableError::Invalid(Rule::NonCanonical)));
    }

    /// The real table cut short anywhere: rejected, never a panic.
    #[test]
    fn truncations_are_rejected(cut in any::<prop::sample::Index>()) {
        let (_, good) = real();
        let len = cut.index(good.len());
        prop_assert!(decode(&good[..len]).is_err());
    }

    /// The real table with bytes appended: rejected as trailing bytes, never a panic.
    #[test]
    fn extensions_are_rejected(tail in proptest::collection::vec(any::<u8>(), 1..512)) {
        let (_, good) = real();
        let mut bytes = good.clone();
        bytes.extend_from_slice(&tail);
        prop_assert_eq!(decode(&bytes), Err(TableError::TrailingBytes));
    }

    /// The real table with its tail replaced by random bytes (a torn write): rejected, never a panic.
    #[test]
    fn torn_tails_are_rejected(cut in any::<prop::sample::Index>(), tail in proptest::collection::vec(any::<u8>(), 1..64)) {
        let (_, good) = real();
        let mut bytes = good[..cut.index(good.len())].to_vec();
        bytes.extend_from_slice(&tail);
        if &bytes != good {
            prop_assert!(decode(&bytes).is_err());
        }
    }
}

/// Cell index in f64 along an axis of `n` cells of `cell` m centred on 0, or `None` outside.
fn reference_index(x: f32, n: u16, cell: f32) -> Option<u16> {
    let t = ((f64::from(x) + f64::from(n) * f64::from(cell) / 2.0) / f64::from(cell)).floor();
    (t >= 0.0 && t < f64::from(n)).then_some(t as u16)
}

/// A wind of `speed` toward `bearing_deg`, `(east, north)`.
fn wind_toward(bearing_deg: f64, speed: f64) -> (f32, f32) {
    let r = bearing_deg.to_radians();
    ((speed * r.sin()) as f32, (speed * r.cos()) as f32)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    /// A point `delta_m` (≥ 10 cm; ≥ 1 m by lat/lon) either side of a cell edge (west/east or
    /// south/north, the outer edges included), anywhere along the edge, given as local metres or as
    /// latitude/longitude, lands in the reference cell (or outside the grid) and gets the host's command
    /// for that cell.
    #[test]
    fn positions_near_cell_edges_quantise_to_the_right_cell(
        edge in 0u16..=21,
        other_cell in 0u16..21,
        along in -0.45f64..0.45,
        north_axis in any::<bool>(),
        delta_m in prop_oneof![0.1f64..1.0, 1.0f64..100.0, 100.0f64..9_999.0],
        before in any::<bool>(),
        by_lat_lon in any::<bool>(),
        sector in 0u8..8,
    ) {
        let (plan, bytes) = real();
        let policy = Policy::from_bytes(bytes).unwrap();
        let grid = policy.table().grid;
        let cell = f64::from(grid.cell_m);
        let half = f64::from(grid.nx) * cell / 2.0;
        let edge_m = -half + f64::from(edge) * cell;
        let x = edge_m + if before { -delta_m } else { delta_m };
        // The other coordinate: inside a cell, at least 1 km from its edges.
        let y = -half + (f64::from(other_cell) + 0.5 + along) * cell;
        let (east, north) = if north_axis { (y, x) } else { (x, y) };
        let (wind_east_mps, wind_north_mps) = wind_toward(45.0 * f64::from(sector), 5.0);
        let (position, east_m, north_m) = if by_lat_lon && delta_m >= 1.0 {
            let (e_per_deg, n_per_deg) = grid.metres_per_deg();
            let lat_deg = grid.center_lat_deg + north / f64::from(n_per_deg);
            let lon_deg = grid.center_lon_deg + east / f64::from(e_per_deg);
            (Position::LatLon { lat_deg, lon_deg }, east as f32, north as f32)
        } else {
            let (e, n) = (east as f32, north as f32);
            (Position::Local { east_m: e, north_m: n }, e, n)
        };
        let obs = Observation { position, alt_m: grid.lowest_layer_alt_m, wind_east_mps, wind_north_mps };
        match (reference_index(east_m, grid.nx, grid.cell_m), reference_index(north_m, grid.ny, grid.cell_m)) {
            (Some(ix), Some(iy)) => {
                let s = (usize::from(iy) * 21 + usize::from(ix)) * 9 + usize::from(sector);
                let q = policy.quantise(&obs).unwrap();
                prop_assert_eq!((q.ix, q.iy, q.observation, q.state), (ix, iy, sector, s));
                prop_assert_eq!(policy.decide(&obs), Ok(host_command(plan, s)));
            }
            _ => prop_assert_eq!(policy.decide(&obs), Err(DecideError::OutsideGrid)),
        }
    }

    /// A wind `delta_deg` either side of a sector boundary, at any usable speed, in any cell, lands in the
    /// reference sector and gets the host's command for that state.
    #[test]
    fn winds_near_sector_edges_quantise_to_the_right_sector(
        boundary in 0u8..8,
        delta_deg in prop_oneof![0.001f64..0.01, 0.01f64..1.0, 1.0f64..22.49],
        clockwise in any::<bool>(),
        speed in prop_oneof![CALM_MPS * 1.001..2.0, 2.0f64..60.0],
        ix in 0u16..21,
        iy in 0u16..21,
    ) {
        let (plan, bytes) = real();
        let policy = Policy::from_bytes(bytes).unwrap();
        let grid = policy.table().grid;
        let bearing = 45.0 * f64::from(boundary) - 22.5 + if clockwise { delta_deg } else { -delta_deg };
        let k = ((bearing + 22.5) / 45.0).floor().rem_euclid(8.0) as u8;
        prop_assert_eq!(k, if clockwise { boundary } else { (boundary + 7) % 8 });
        let (wind_east_mps, wind_north_mps) = wind_toward(bearing, speed);
        let (east_m, north_m) = grid.cell_centre_m(ix, iy);
        let obs = Observation {
            position: Position::Local { east_m, north_m },
            alt_m: grid.lowest_layer_alt_m,
            wind_east_mps,
            wind_north_mps,
        };
        let s = (usize::from(iy) * 21 + usize::from(ix)) * 9 + usize::from(k);
        let q = policy.quantise(&obs).unwrap();
        prop_assert_eq!((q.ix, q.iy, q.observation, q.state), (ix, iy, k, s));
        prop_assert_eq!(policy.decide(&obs), Ok(host_command(plan, s)));
    }

    /// A wind slower than the table's threshold has no sector: it is the calm observation (state
    /// `cell·9 + 8`), whatever its direction, and gets the host's command for that state.
    #[test]
    fn calm_winds_are_the_calm_observation(
        bearing in 0.0f64..360.0,
        speed in 0.0f64..CALM_MPS * 0.999,
        ix in 0u16..21,
        iy in 0u16..21,
    ) {
        let (plan, bytes) = real();
        let policy = Policy::from_bytes(bytes).unwrap();
        let grid = policy.table().grid;
        let (wind_east_mps, wind_north_mps) = wind_toward(bearing, speed);
        let (east_m, north_m) = grid.cell_centre_m(ix, iy);
        let obs = Observation {
            position: Position::Local { east_m, north_m },
            alt_m: grid.lowest_layer_alt_m,
            wind_east_mps,
            wind_north_mps,
        };
        let s = (usize::from(iy) * 21 + usize::from(ix)) * 9 + 8;
        let q = policy.quantise(&obs).unwrap();
        prop_assert_eq!((q.observation, q.state), (8, s));
        prop_assert_eq!(policy.decide(&obs), Ok(host_command(plan, s)));
    }
}
