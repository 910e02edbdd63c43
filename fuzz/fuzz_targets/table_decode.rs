//! `AnyPolicy::from_bytes` (static version 2 or time-sliced version 3) on any bytes never panics; an
//! accepted image re-encodes to exactly the same bytes (one table, one encoding), and `decide()` /
//! `decide_at()` on observations and times read from the input never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use policy_runtime::{AnyPolicy, Observation, Position};

fuzz_target!(|data: &[u8]| {
    let Ok(any) = AnyPolicy::from_bytes(data) else { return };
    let encoded = match &any {
        AnyPolicy::Static(policy) => {
            let mut buf = vec![0u8; policy.table().encoded_len_bound()];
            let len = policy.table().encode(&mut buf).expect("an accepted table encodes").len();
            buf.truncate(len);
            buf
        }
        AnyPolicy::Sliced(policy) => {
            let mut buf = vec![0u8; policy.table().encoded_len()];
            let len = policy.table().encode(&mut buf).expect("an accepted table encodes").len();
            buf.truncate(len);
            buf
        }
        _ => return,
    };
    assert_eq!(&encoded[..], data, "an accepted image re-encodes to itself");
    // Observations from the tail of the input: any float, including NaN and infinities.
    let f = |i: usize| {
        let at = data.len().saturating_sub(4 * (i + 1));
        f32::from_le_bytes(data[at..at + 4].try_into().unwrap_or([0; 4]))
    };
    let time_s = i64::from_le_bytes(data[data.len().saturating_sub(8)..].try_into().unwrap_or([0; 8]));
    for position in [
        Position::Local { east_m: f(0), north_m: f(1) },
        Position::LatLon { lat_deg: f64::from(f(0)), lon_deg: f64::from(f(1)) },
    ] {
        let obs = Observation { position, alt_m: f(2), wind_east_mps: f(3), wind_north_mps: f(4) };
        if let AnyPolicy::Static(policy) = &any {
            let _ = policy.decide(&obs);
        }
        let _ = any.decide_at(time_s, &obs);
    }
});
