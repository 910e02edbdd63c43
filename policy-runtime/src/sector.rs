//! Direction sectors: which of the 8 sectors of 45° a vector points **toward** (DESIGN.md §2).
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
    // Rotate the bearing by +22.5°: bearing θ has (east, north) = (sin θ, cos θ), so
    // (sin(θ + a), cos(θ + a)) = (e·cos a + n·sin a, n·cos a − e·sin a).
    let e = east * COS_HALF_SECTOR + north * SIN_HALF_SECTOR;
    let n = north * COS_HALF_SECTOR - east * SIN_HALF_SECTOR;
    // Octant of the rotated bearing, each half-open [45j, 45j + 45).
    let sector = if e >= 0.0 && n > 0.0 {
        // [0°, 90°)
        if e < n {
            0
        } else {
            1
        }
    } else if e > 0.0 && n <= 0.0 {
        // [90°, 180°)
        if -n < e {
            2
        } else {
            3
        }
    } else if e <= 0.0 && n < 0.0 {
        // [180°, 270°)
        if -e < -n {
            4
        } else {
            5
        }
    } else if e < 0.0 && n >= 0.0 {
        // [270°, 360°)
        if n < -e {
            6
        } else {
            7
        }
    } else {
        // For finite input only (0, 0) is left: the rotation of finite values cannot make NaN,
        // as both products are finite. (NaN input, if it ever came here, also lands here.)
        return None;
    };
    Some(sector)
}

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
}
