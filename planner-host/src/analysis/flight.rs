//! Who flies a simulated flight: a [`Pilot`] turns what the vehicle knows (its position, its altitude
//! and the wind it measures) into a thrust vector and a climb rate.
//!
//! * [`TablePilot`] is the flight code itself: it holds the compiled table **bytes**, decodes them
//!   with [`policy_runtime::Policy::from_bytes`] and asks [`policy_runtime::Policy::decide`] for the
//!   actuator [`Command`] (four throttles and a ballonet command), which it converts back to a thrust
//!   vector (`u_max` per unit of throttle) and a vertical rate. No host-side policy lookup is involved:
//!   what the evaluation measures is what the flight runtime would do.
//! * The greedy baseline has no table; it lives in [`super::methods`] and decides on the host from the
//!   forecast mean wind.
//!
//! A calm measured wind (slower than the table's `min_wind_mps`) is an observation like a sector: the
//! table holds a command for it and `decide()` returns it, so the simulated pilot does exactly what
//! the flight code does, with no fallback of its own. A decide error (outside the grid or band, not
//! finite) ends the flight as a failure: the simulators stop a flight at the grid edge and keep the
//! altitude inside the band, so it is not expected to happen.

use nalgebra::Vector2;
use policy_runtime::{Ballonet, Command, DecideError, Observation, Policy, Position, TableError};

use super::simulate::End;
use crate::scenario::Platform;

/// What a pilot knows at a decision.
#[derive(Clone, Copy, Debug)]
pub struct Situation {
    /// Local position (east, north), m, about the grid centre.
    pub position_m: Vector2<f64>,
    /// Altitude, m above sea level.
    pub alt_m: f64,
    /// Wind measured on board (east, north), m/s: the true wind of the current cell.
    pub wind_mps: Vector2<f64>,
    /// Mission time since the epoch (launch), s: the flight computer's clock.
    pub clock_s: f64,
}

/// The actuators' effect: horizontal airspeed from thrust and the vertical rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// Airspeed from the thrust units (east, north), m/s.
    pub thrust_mps: Vector2<f64>,
    /// Vertical rate, m/s (positive climbs).
    pub climb_mps: f64,
}

impl Control {
    /// No thrust, level flight.
    pub const DRIFT: Control = Control { thrust_mps: Vector2::new(0.0, 0.0), climb_mps: 0.0 };
}

/// A decision could not be made: the flight fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoDecision {
    /// The flight runtime refused the observation (outside the grid or band, not finite).
    Runtime(DecideError),
    /// A time-aware pilot's clock is past its last bin (or schedule).
    OutOfHorizon,
}

impl NoDecision {
    /// How the flight ends.
    pub fn end(self) -> End {
        match self {
            NoDecision::Runtime(_) => End::NoDecision,
            NoDecision::OutOfHorizon => End::OutOfHorizon,
        }
    }
}

/// Something that decides. It sees only what the flight computer sees (no memory of earlier controls:
/// the flight code keeps none, and every observation, calm included, has a command).
pub trait Pilot: Sync {
    /// The control for `situation`.
    fn decide(&self, situation: &Situation) -> Result<Control, NoDecision>;
}

/// The actuator effect of a runtime [`Command`]: throttles `[north, east, south, west]` times `u_max`,
/// and the ballonet's vertical rate (fan = descend, valve = climb).
pub fn control_of(command: &Command, platform: &Platform) -> Control {
    let [n, e, s, w] = command.throttle.map(f64::from);
    let thrust_mps = Vector2::new(e - w, n - s) * platform.umax_mps;
    let climb_mps = match command.ballonet {
        Ballonet::Hold => 0.0,
        Ballonet::FanNormal => -platform.rate_normal_mps,
        Ballonet::FanRapid => -platform.rate_rapid_mps,
        Ballonet::ValveNormal => platform.rate_normal_mps,
        Ballonet::ValveRapid => platform.rate_rapid_mps,
    };
    Control { thrust_mps, climb_mps }
}

/// The flight runtime flying a compiled table.
pub struct TablePilot<'a> {
    policy: Policy<'a>,
    platform: Platform,
}

impl<'a> TablePilot<'a> {
    /// Decodes and validates `bytes` with the flight side's loader.
    pub fn new(bytes: &'a [u8], platform: &Platform) -> Result<TablePilot<'a>, TableError> {
        Ok(TablePilot { policy: Policy::from_bytes(bytes)?, platform: platform.clone() })
    }

    /// The decoded policy.
    pub fn policy(&self) -> &Policy<'a> {
        &self.policy
    }
}

impl Pilot for TablePilot<'_> {
    fn decide(&self, situation: &Situation) -> Result<Control, NoDecision> {
        let obs = Observation {
            position: Position::Local { east_m: situation.position_m.x as f32, north_m: situation.position_m.y as f32 },
            alt_m: situation.alt_m as f32,
            wind_east_mps: situation.wind_mps.x as f32,
            wind_north_mps: situation.wind_mps.y as f32,
        };
        match self.policy.decide(&obs) {
            Ok(command) => Ok(control_of(&command, &self.platform)),
            Err(e) => Err(NoDecision::Runtime(e)),
        }
    }
}

/// Tables on a schedule of the clock: table `k` flies during `[k·period_s, (k+1)·period_s)`. A time-aware
/// policy is one table per bin (`period_s` = the bin length, table `b` = bin `b`'s policy in the static
/// state order); a re-planned one is the table the firmware accepted at each uplink. At or after the end
/// of the schedule the pilot does not decide ([`NoDecision::OutOfHorizon`]).
pub struct ScheduledPilot<'a> {
    period_s: f64,
    tables: Vec<TablePilot<'a>>,
}

impl<'a> ScheduledPilot<'a> {
    /// Decodes every table with the flight side's loader.
    pub fn new(period_s: f64, tables: &'a [Vec<u8>], platform: &Platform) -> Result<ScheduledPilot<'a>, TableError> {
        let tables = tables.iter().map(|t| TablePilot::new(t, platform)).collect::<Result<_, _>>()?;
        Ok(ScheduledPilot { period_s, tables })
    }

    /// The table flying at clock `clock_s`, if any.
    pub fn table_at(&self, clock_s: f64) -> Option<&TablePilot<'a>> {
        if clock_s.is_nan() || clock_s < 0.0 {
            return None;
        }
        self.tables.get((clock_s / self.period_s).floor() as usize)
    }
}

impl Pilot for ScheduledPilot<'_> {
    fn decide(&self, situation: &Situation) -> Result<Control, NoDecision> {
        self.table_at(situation.clock_s).ok_or(NoDecision::OutOfHorizon)?.decide(situation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn a_scheduled_pilot_flies_the_table_of_the_clocks_period_and_none_after_the_last() {
        let platform = Scenario::default_scenario().platform;
        let tables = vec![firmware_example::DEFAULT_TABLE.to_vec(); 3];
        let pilot = ScheduledPilot::new(3600.0, &tables, &platform).unwrap();
        let index = |clock_s: f64| {
            pilot.table_at(clock_s).map(|t| pilot.tables.iter().position(|p| std::ptr::eq(p, t)).unwrap())
        };
        let got: Vec<Option<usize>> =
            [0.0, 3599.9, 3600.0, 7300.0, 10799.0, 10800.0, -1.0, f64::NAN].into_iter().map(index).collect();
        assert_eq!(got, [Some(0), Some(0), Some(1), Some(2), Some(2), None, None, None]);
        let s = Situation {
            position_m: Vector2::zeros(),
            alt_m: 19500.0,
            wind_mps: Vector2::new(3.0, 0.0),
            clock_s: 10800.0,
        };
        assert_eq!(pilot.decide(&s), Err(NoDecision::OutOfHorizon));
        assert_eq!(NoDecision::OutOfHorizon.end(), End::OutOfHorizon);
    }

    #[test]
    fn commands_map_back_to_the_mdp_actions_thrust_and_rate() {
        let platform = Scenario::default_scenario().platform;
        for a in 0..45u8 {
            let c = control_of(&Command::from_action(a).unwrap(), &platform);
            let (h, v) = crate::mdp::actions::split(usize::from(a));
            let want = crate::mdp::actions::thrust_mps(&platform, h);
            assert!((c.thrust_mps - want).norm() < 1e-6, "action {a}: {c:?} vs {want:?}");
            assert_eq!(c.climb_mps, crate::mdp::actions::vertical_rate_mps(&platform, v));
        }
        assert_eq!(control_of(&Command::STATION_KEEPING, &platform), Control::DRIFT);
    }
}
