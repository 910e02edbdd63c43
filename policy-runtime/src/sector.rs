//! Direction sectors: which of the 8 sectors of 45° a vector points **toward** (docs/architecture.md §2).
//!
//! This runs on every decision, so it avoids `atan2` (a libm call of a few hundred cycles on a
//! Cortex-M4F). Sector `k` covers bearings `[45k − 22.5°, 45k + 22.5°)`; rotating the vector by
//! +22.5° of bearing moves those boundaries onto the axes and diagonals, where the octant follows
//! from the signs of the components and one comparison of their magnitudes: two multiply-adds and
//! a few compares.

/// cos(22.5°), rounded to `f32`.
const COS_HALF_SECTOR: f32 = 0.923_879_5;
/// sin(22.5°), rounded to `f32`.
const SIN_HALF_SECTOR: f32 = 0.382_683_43;

/// Sector `0..8` of the direction the vector `(east, north)` points toward, by bearing clockwise
/// from north: 0 = N `[337.5°, 22.5°)`, 1 = NE `[22.5°, 67.5°)`, 2 = E, 3 = SE, 4 = S, 5 = SW,
/// 6 = W, 7 = NW.
///
/// A bearing exactly on a boundary belongs to the clockwise-next sector (22.5° is sector 1), up to
/// `f32` rounding of the rotation (~1e-5° near a boundary). Units do not matter (m/s or metres):
/// only the direction is used. Returns `None` for the zero vector or non-finite input.
#[inline]
pub fn sector_of(east: f32, north: f32) -> Option<u8> {
    if !(east.is_finite() && north.is_finite()) {
        return None;
    }
    sector_of_finite(east, north)
}

/// [`sector_of`] for input already known to be finite (the decision path tests finiteness of the
/// whole observation once). Still total: NaN would give `None`.
#[inline(always)]
pub(crate) fn sector_of_finite(east: f32, north: f32) -> Option<u8> {
    sector_of_key(sector_key(east, north))
}

/// The comparison key (0..64) from which [`sector_of_key`] gives the sector of `(east, north)`:
/// six comparisons of the vector rotated by +22.5°, no branch and no table. [`sector_of`] is
/// `sector_of_key(sector_key(e, n))` for finite input. It is public so that a planner classifying
/// millions of vectors can compute keys in a loop the compiler vectorises and count keys, not
/// sectors; the rule itself stays here, once. NaN input gives a key with no sector.
#[inline(always)]
pub fn sector_key(east: f32, north: f32) -> u8 {
    // Rotate the bearing by +22.5°: bearing θ has (east, north) = (sin θ, cos θ), so
    // (sin(θ + a), cos(θ + a)) = (e·cos a + n·sin a, n·cos a − e·sin a).
    let e = east * COS_HALF_SECTOR + north * SIN_HALF_SECTOR;
    let n = north * COS_HALF_SECTOR - east * SIN_HALF_SECTOR;
    // NaN makes every comparison false, which the table maps to "no sector".
    u8::from(e > 0.0)
        | u8::from(e < 0.0) << 1
        | u8::from(n > 0.0) << 2
        | u8::from(n < 0.0) << 3
        | u8::from(e.abs() < n.abs()) << 4
        | u8::from(n.abs() < e.abs()) << 5
}

/// The sector of a [`sector_key`], or `None` for the zero vector (and keys no vector produces).
#[inline(always)]
pub fn sector_of_key(key: u8) -> Option<u8> {
    match SECTOR_OF_KEY.get(usize::from(key)) {
        Some(&sector) if sector < 8 => Some(sector),
        _ => None,
    }
}

/// Sector of each comparison key of [`sector_key`], 8 for "none" (the zero vector and
/// impossible keys). Octants of the rotated bearing are half-open `[45j, 45j + 45)`:
/// `[0, 90)` is e ≥ 0, n > 0; `[90, 180)` is e > 0, n ≤ 0; `[180, 270)` is e ≤ 0, n < 0;
/// `[270, 360)` is e < 0, n ≥ 0. In the first and third quadrant the first octant has |e| < |n|,
/// in the second and fourth it has |n| < |e|.
// Evaluated at compile time: an out-of-range index here would fail the build, not the flight.
#[allow(clippy::indexing_slicing)]
const SECTOR_OF_KEY: [u8; 64] = {
    let mut table = [8u8; 64];
    let mut key = 0;
    while key < 64 {
        let (e_pos, e_neg) = (key & 1 != 0, key & 2 != 0);
        let (n_pos, n_neg) = (key & 4 != 0, key & 8 != 0);
        let (e_smaller, n_smaller) = (key & 16 != 0, key & 32 != 0);
        table[key] = if !(e_pos && e_neg) && !(n_pos && n_neg) {
            if !e_neg && n_pos {
                if e_smaller {
                    0
                } else {
                    1
                }
            } else if e_pos && !n_pos {
                if n_smaller {
                    2
                } else {
                    3
                }
            } else if !e_pos && n_neg {
                if e_smaller {
                    4
                } else {
                    5
                }
            } else if e_neg && !n_neg {
                if n_smaller {
                    6
                } else {
                    7
                }
            } else {
                8
            }
        } else {
            8
        };
        key += 1;
    }
    table
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Unit vector (east, north) of a bearing in degrees, computed in f64.
    fn toward(bearing_deg: f64) -> (f32, f32) {
        let r = bearing_deg.to_radians();
        (r.sin() as f32, r.cos() as f32)
    }

    #[test]
    fn middle_of_each_sector() {
        for k in 0..8u8 {
            let (e, n) = toward(45.0 * f64::from(k));
            assert_eq!(sector_of(e, n), Some(k), "sector {k}");
            // Scale does not matter.
            assert_eq!(sector_of(e * 1e-3, n * 1e-3), Some(k));
            assert_eq!(sector_of(e * 1e6, n * 1e6), Some(k));
        }
        assert_eq!(sector_of(0.0, 1.0), Some(0));
        assert_eq!(sector_of(1.0, 0.0), Some(2));
        assert_eq!(sector_of(0.0, -1.0), Some(4));
        assert_eq!(sector_of(-1.0, 0.0), Some(6));
        assert_eq!(sector_of(1.0, 1.0), Some(1));
        assert_eq!(sector_of(-1.0, -1.0), Some(5));
    }

    #[test]
    fn just_either_side_of_each_boundary() {
        // Boundary between sector k-1 and k is at 45k − 22.5°.
        for k in 0..8u8 {
            let boundary = 45.0 * f64::from(k) - 22.5;
            let before = (k + 7) % 8;
            for (delta, expected) in [(-1e-3, before), (1e-3, k)] {
                let (e, n) = toward(boundary + delta);
                assert_eq!(
                    sector_of(e, n),
                    Some(expected),
                    "bearing {} (boundary {boundary}{delta:+})",
                    boundary + delta
                );
                let (e, n) = toward(boundary + delta + 360.0);
                assert_eq!(sector_of(e * 30.0, n * 30.0), Some(expected));
            }
        }
    }

    #[test]
    fn dense_sweep_matches_atan2() {
        // Every 0.1° (offset by 0.05° to stay off the boundaries), against an f64 reference.
        for i in 0..3600 {
            let bearing = f64::from(i) * 0.1 + 0.05;
            let (e, n) = toward(bearing);
            let expected = (((bearing + 22.5) / 45.0).floor() as u8) % 8;
            assert_eq!(sector_of(e, n), Some(expected), "bearing {bearing}");
        }
    }

    #[test]
    fn zero_and_non_finite_have_no_sector() {
        assert_eq!(sector_of(0.0, 0.0), None);
        assert_eq!(sector_of(-0.0, 0.0), None);
        assert_eq!(sector_of(f32::NAN, 1.0), None);
        assert_eq!(sector_of(1.0, f32::INFINITY), None);
        assert_eq!(sector_of(f32::NEG_INFINITY, f32::NAN), None);
        // Huge finite components overflow inside the rotation but still classify.
        assert!(sector_of(f32::MAX, f32::MAX).is_some());
        assert!(sector_of(-f32::MAX, f32::MAX).is_some());
    }

    /// The first, branchy form of the rule, kept as the reference the table must agree with.
    fn reference(east: f32, north: f32) -> Option<u8> {
        let e = east * COS_HALF_SECTOR + north * SIN_HALF_SECTOR;
        let n = north * COS_HALF_SECTOR - east * SIN_HALF_SECTOR;
        if e >= 0.0 && n > 0.0 {
            Some(if e < n { 0 } else { 1 })
        } else if e > 0.0 && n <= 0.0 {
            Some(if -n < e { 2 } else { 3 })
        } else if e <= 0.0 && n < 0.0 {
            Some(if -e < -n { 4 } else { 5 })
        } else if e < 0.0 && n >= 0.0 {
            Some(if n < -e { 6 } else { 7 })
        } else {
            None
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]
        #[test]
        fn table_agrees_with_the_branchy_reference(east in proptest::num::f32::ANY, north in proptest::num::f32::ANY) {
            if east.is_finite() && north.is_finite() {
                proptest::prop_assert_eq!(sector_of(east, north), reference(east, north));
            }
        }

        #[test]
        fn table_agrees_near_axes_and_diagonals(t in -1.0e-6f32..1.0e-6, k in 0u8..16, scale in 1.0e-3f32..1.0e3) {
            // Points on and next to the rotated axes and diagonals, where the half-open rules matter.
            let bearing = f64::from(k) * 22.5 + f64::from(t);
            let (e, n) = toward(bearing);
            proptest::prop_assert_eq!(sector_of(e * scale, n * scale), reference(e * scale, n * scale));
        }
    }

    #[test]
    fn exact_axes_of_the_rotated_frame_agree() {
        for &(e, n) in &[
            (0.0f32, 1.0f32),
            (1.0, 0.0),
            (0.0, -1.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, 1.0),
            (1.0, -1.0),
            (-1.0, -1.0),
        ] {
            for &(re, rn) in
                &[(e, n), (e * COS_HALF_SECTOR - n * SIN_HALF_SECTOR, n * COS_HALF_SECTOR + e * SIN_HALF_SECTOR)]
            {
                assert_eq!(sector_of(re, rn), reference(re, rn), "({re}, {rn})");
            }
        }
    }
}
