//! The 45 actions `a = h·5 + v` (paper §4.3.2, docs/architecture.md §3).
//!
//! `h = 0` is no thrust; `h = 1..=8` is thrust `u_max` toward movement sector `h − 1` (a diagonal runs two
//! adjacent units at 1/√2 each, so the resultant is `u_max` in every direction). `v` indexes the vertical
//! rates `[−rapid, −normal, 0, +normal, +rapid]` m/s (rapid descent … rapid climb).

use crate::grid::sector_unit;
use crate::scenario::Platform;
use nalgebra::Vector2;

/// Horizontal actions.
pub const HORIZONTAL: usize = 9;
/// Vertical actions.
pub const VERTICAL: usize = 5;
/// All actions.
pub const ACTIONS: usize = HORIZONTAL * VERTICAL;
/// The vertical index of level flight.
pub const LEVEL: usize = 2;

// The numbering `a = h·5 + v` is also the flight runtime's (`policy_runtime::Command::from_action`
// decodes it, and the table stores it): tie the two at compile time, so that neither side can change
// it alone (docs/architecture.md §4).
const _: () = assert!(VERTICAL == policy_runtime::VERTICAL_RATES as usize, "vertical rates per h");
const _: () = assert!(ACTIONS == policy_runtime::MDP_ACTIONS as usize, "MDP actions");
const _: () = assert!(HORIZONTAL == 1 + policy_runtime::SECTORS as usize, "no thrust + one per sector");
const _: () = assert!(ACTIONS < policy_runtime::NO_ACTION as usize, "an action index is never NO_ACTION");
const _: () = {
    // Every action decodes on the runtime side with the same meaning: level flight to `Hold`, and
    // `h = 0` to no thrust.
    let mut a = 0;
    while a < ACTIONS {
        let (h, v) = split(a);
        let Some(command) = policy_runtime::Command::from_action(a as u8) else {
            panic!("an MDP action the runtime does not know");
        };
        assert!(command.action as usize == a);
        let hold = matches!(command.ballonet, policy_runtime::Ballonet::Hold);
        assert!((v == LEVEL) == hold, "level flight, and only level flight, holds the ballonet");
        let zero = command.throttle[0] == 0.0
            && command.throttle[1] == 0.0
            && command.throttle[2] == 0.0
            && command.throttle[3] == 0.0;
        assert!((h == 0) == zero, "h = 0 is no thrust, and only h = 0");
        a += 1;
    }
};

/// Action index of `(h, v)`.
pub const fn action(h: usize, v: usize) -> usize {
    h * VERTICAL + v
}

/// `(h, v)` of an action index.
pub const fn split(a: usize) -> (usize, usize) {
    (a / VERTICAL, a % VERTICAL)
}

/// Thrust (east, north) of horizontal action `h`, m/s of airspeed.
pub fn thrust_mps(platform: &Platform, h: usize) -> Vector2<f64> {
    if h == 0 {
        Vector2::zeros()
    } else {
        sector_unit(h - 1) * platform.umax_mps
    }
}

/// Whether horizontal action `h` is possible for the platform: thrust needs `u_max > 0`, and a diagonal
/// needs two units on at once.
pub fn horizontal_allowed(platform: &Platform, h: usize) -> bool {
    h == 0 || (platform.umax_mps > 0.0 && ((h - 1).is_multiple_of(2) || platform.thrust_units_max >= 2))
}

/// Vertical rate of `v`, m/s (positive climbs).
pub fn vertical_rate_mps(platform: &Platform, v: usize) -> f64 {
    [-platform.rate_rapid_mps, -platform.rate_normal_mps, 0.0, platform.rate_normal_mps, platform.rate_rapid_mps][v]
}
