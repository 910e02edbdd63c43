//! `AnyPolicy::from_bytes` (static version 2 or time-sliced version 3) on any bytes never panics; an
//! accepted image re-encodes to exactly the same bytes (one table, one encoding); a static table answers `decide` at cell centres and layer altitudes (corners and
//! middle of the grid, each wind: calm, eight directions) with the command `command_at` gives for the
//! quantised state, and `decide` on observations read from the input (any float, NaN and infinities
//! included) never panics; a time-sliced table's `decide_at` on observations and times read from the
//! input never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use policy_runtime::{AnyPolicy, Observation, Policy, Position, SlicedPolicy};

/// Winds probed at every cell (east, north) m/s: calm, then one in each 45° sector and a slow one.
const WINDS_MPS: [(f32, f32); 10] = [
    (0.0, 0.0),
    (0.0, 9.0),
    (6.0, 6.0),
    (9.0, 0.0),
    (6.0, -6.0),
    (0.0, -9.0),
    (-6.0, -6.0),
    (-9.0, 0.0),
    (-6.0, 6.0),
    (0.1, 0.1),
];

fuzz_target!(|data: &[u8]| match AnyPolicy::from_bytes(data) {
    Ok(AnyPolicy::Static(policy)) => check_static(&policy, data),
    Ok(AnyPolicy::Sliced(policy)) => check_sliced(&policy, data),
    _ => {}
});

/// Observations from the tail of the input: any float, including NaN and infinities.
fn tail_observations(data: &[u8]) -> [Observation; 2] {
    let f = |i: usize| {
        let at = data.len().saturating_sub(4 * (i + 1));
        f32::from_le_bytes(data[at..at + 4].try_into().unwrap_or([0; 4]))
    };
    [
        Position::Local { east_m: f(0), north_m: f(1) },
        Position::LatLon { lat_deg: f64::from(f(0)), lon_deg: f64::from(f(1)) },
    ]
    .map(|position| Observation { position, alt_m: f(2), wind_east_mps: f(3), wind_north_mps: f(4) })
}

fn check_sliced(policy: &SlicedPolicy<'_>, data: &[u8]) {
    let mut buf = vec![0u8; policy.table().encoded_len()];
    let encoded = policy.table().encode(&mut buf).expect("an accepted table encodes");
    assert_eq!(&encoded[..], data, "an accepted image re-encodes to itself");
    let time_s = i64::from_le_bytes(data[data.len().saturating_sub(8)..].try_into().unwrap_or([0; 8]));
    for obs in tail_observations(data) {
        let _ = policy.decide_at(time_s, &obs);
    }
}

fn check_static(policy: &Policy<'_>, data: &[u8]) {
    let table = policy.table();
    let mut buf = vec![0u8; table.encoded_len_bound()];
    let encoded = table.encode(&mut buf).expect("an accepted table encodes");
    assert_eq!(&encoded[..], data, "an accepted image re-encodes to itself");

    let grid = table.grid;
    let cells = [(0, 0), (grid.nx - 1, 0), (0, grid.ny - 1), (grid.nx - 1, grid.ny - 1), (grid.nx / 2, grid.ny / 2)];
    for (ix, iy) in cells {
        let (east_m, north_m) = grid.cell_centre_m(ix, iy);
        for iz in [0, grid.nz / 2, grid.nz - 1] {
            for (wind_east_mps, wind_north_mps) in WINDS_MPS {
                let position = Position::Local { east_m, north_m };
                let obs = Observation { position, alt_m: grid.layer_alt_m(iz), wind_east_mps, wind_north_mps };
                let q = policy.quantise(&obs).unwrap_or_else(|e| panic!("cell ({ix}, {iy}) layer {iz}: {e}"));
                assert_eq!((q.ix, q.iy, q.iz), (ix, iy, iz), "a cell centre quantises to its cell and layer");
                let command = policy.decide(&obs).expect("a state of the grid has a command");
                assert_eq!(Ok(command), policy.command_at(ix, iy, iz, q.observation));
            }
        }
        // The same cell as a GNSS fix: any answer but a panic (near the poles the projection is not
        // one-to-one).
        let (lat_deg, lon_deg) = grid.cell_centre_latlon(ix, iy);
        let obs = Observation {
            position: Position::LatLon { lat_deg, lon_deg },
            alt_m: grid.layer_alt_m(0),
            wind_east_mps: 3.0,
            wind_north_mps: 1.0,
        };
        let _ = policy.decide(&obs);
    }

    for obs in tail_observations(data) {
        let _ = policy.decide(&obs);
    }
}
