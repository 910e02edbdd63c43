//! `Policy::from_bytes` on any bytes never panics; an accepted image re-encodes to exactly the same
//! bytes (one table, one encoding), and `decide()` on observations read from the input never panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use policy_runtime::{Observation, Policy, Position};

fuzz_target!(|data: &[u8]| {
    let Ok(policy) = Policy::from_bytes(data) else { return };
    let table = policy.table();
    let mut buf = vec![0u8; table.encoded_len_bound()];
    let encoded = table.encode(&mut buf).expect("an accepted table encodes");
    assert_eq!(&encoded[..], data, "an accepted image re-encodes to itself");
    // Observations from the tail of the input: any float, including NaN and infinities.
    let f = |i: usize| {
        let at = data.len().saturating_sub(4 * (i + 1));
        f32::from_le_bytes(data[at..at + 4].try_into().unwrap_or([0; 4]))
    };
    for position in [
        Position::Local { east_m: f(0), north_m: f(1) },
        Position::LatLon { lat_deg: f64::from(f(0)), lon_deg: f64::from(f(1)) },
    ] {
        let obs = Observation { position, alt_m: f(2), wind_east_mps: f(3), wind_north_mps: f(4) };
        let _ = policy.decide(&obs);
    }
});
