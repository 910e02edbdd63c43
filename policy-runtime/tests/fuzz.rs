//! Property tests: `from_bytes` never panics on random, truncated, extended or mutated images,
//! and `decide()` never panics on arbitrary observations. (Rejection is checked too: a mutated
//! image either is rejected or, if it is accepted, re-encodes to itself.)

mod common;

use common::{encode, realistic_entries, realistic_table, small_entries, small_table};
use policy_runtime::{DecideError, Observation, Policy, Position};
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
            let _ = policy;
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
                prop_assert_eq!(policy.command_at(q.ix, q.iy, q.iz, q.sector), Ok(cmd));
            }
            Err(e) => prop_assert!(matches!(
                e,
                DecideError::NotFinite
                    | DecideError::OutsideGrid
                    | DecideError::OutsideBand
                    | DecideError::CalmWind
            )),
        }
    }

    #[test]
    fn decide_in_range_always_succeeds(
        east_m in -209_999.0f32..209_999.0,
        north_m in -209_999.0f32..209_999.0,
        alt_m in 18_300.0f32..20_499.0,
        speed in 0.5f32..40.0,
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
    }
}
