//! Actuator commands: the alphabet a table's entries index into.
//!
//! The table does not store MDP actions but the actuator command for each, so the flight software
//! needs no knowledge of the MDP's action numbering: it applies four throttles and a ballonet
//! command. [`Command::action`] keeps the MDP index for logging and host cross-checks.

use serde::{Deserialize, Serialize};

use crate::error::{Rule, TableError};
use crate::limits::{MDP_ACTIONS, NO_ACTION};

/// Number of vertical rates per horizontal choice in the MDP action index `h·5 + v`.
pub const VERTICAL_RATES: u8 = 5;

/// 1/√2: throttle of each of the two adjacent units that make a diagonal thrust of one unit.
pub const DIAGONAL_THROTTLE: f32 = core::f32::consts::FRAC_1_SQRT_2;

/// Ballonet (air bladder) command. Inflating the ballonet with the fan adds air mass and the
/// aerostat descends; venting it through the valve makes it climb.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ballonet {
    /// Neither fan nor valve: hold the level (wire discriminant 0).
    Hold,
    /// Fan on, normal rate: descend at the normal rate (v1) (discriminant 1).
    FanNormal,
    /// Fan on, rapid rate: descend at the rapid rate (v2) (discriminant 2).
    FanRapid,
    /// Valve open, normal rate: vent, climb at the normal rate (v1) (discriminant 3).
    ValveNormal,
    /// Valve open, rapid rate: vent, climb at the rapid rate (v2) (discriminant 4).
    ValveRapid,
}

impl Ballonet {
    /// Ballonet command for the MDP's vertical action `v` (0 = rapid descent, 1 = descent,
    /// 2 = level, 3 = climb, 4 = rapid climb; docs/architecture.md §3), or `None` if `v > 4`.
    pub const fn from_vertical(v: u8) -> Option<Ballonet> {
        match v {
            0 => Some(Ballonet::FanRapid),
            1 => Some(Ballonet::FanNormal),
            2 => Some(Ballonet::Hold),
            3 => Some(Ballonet::ValveNormal),
            4 => Some(Ballonet::ValveRapid),
            _ => None,
        }
    }
}

/// One actuator command.
///
/// `throttle` is `[north, east, south, west]`: the unit that pushes the vehicle toward that
/// direction, as a fraction of one unit's maximum thrust, each in [0, 1]. At most two are
/// non-zero and never two opposite ones (N+S or E+W); a diagonal uses the two adjacent units at
/// 1/√2 each, so its thrust equals one unit's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// MDP action index `h·5 + v` (< 45), or [`NO_ACTION`] for the station-keeping command.
    pub action: u8,
    /// Unit throttles `[north, east, south, west]`, each in [0, 1].
    #[serde(with = "crate::wire::f32x4_le")]
    pub throttle: [f32; 4],
    /// Ballonet command.
    pub ballonet: Ballonet,
}

impl Command {
    /// The station-keeping command stored at the goal: no thrust, hold the level.
    pub const STATION_KEEPING: Command = Command { action: NO_ACTION, throttle: [0.0; 4], ballonet: Ballonet::Hold };

    /// The canonical command for MDP action `h·5 + v` (docs/architecture.md §3): `h = 0` no thrust,
    /// `h = 1..=8` full thrust toward sector `h − 1` (a diagonal on two units at 1/√2), `v` the
    /// vertical rate. `None` if `action ≥ 45`.
    pub const fn from_action(action: u8) -> Option<Command> {
        if action >= MDP_ACTIONS {
            return None;
        }
        let h = action / VERTICAL_RATES;
        let Some(ballonet) = Ballonet::from_vertical(action % VERTICAL_RATES) else {
            return None;
        };
        // [north, east, south, west]; thrust toward sector h − 1: even sectors use one unit, odd
        // (diagonal) sectors the two adjacent units at 1/√2.
        const D: f32 = DIAGONAL_THROTTLE;
        let throttle = match h {
            0 => [0.0, 0.0, 0.0, 0.0],
            1 => [1.0, 0.0, 0.0, 0.0], // N
            2 => [D, D, 0.0, 0.0],     // NE
            3 => [0.0, 1.0, 0.0, 0.0], // E
            4 => [0.0, D, D, 0.0],     // SE
            5 => [0.0, 0.0, 1.0, 0.0], // S
            6 => [0.0, 0.0, D, D],     // SW
            7 => [0.0, 0.0, 0.0, 1.0], // W
            _ => [D, 0.0, 0.0, D],     // NW (h = 8)
        };
        Some(Command { action, throttle, ballonet })
    }

    /// The command an action index stands for: [`Command::from_action`] for an MDP action,
    /// [`Command::STATION_KEEPING`] for [`NO_ACTION`], `None` for any other index.
    pub const fn canonical(action: u8) -> Option<Command> {
        if action == NO_ACTION {
            Some(Command::STATION_KEEPING)
        } else {
            Command::from_action(action)
        }
    }

    /// Checks the command: action < 45 or [`NO_ACTION`] ([`TableError::BadAction`]); throttles
    /// finite and in [0, 1], at most two non-zero, never N+S or E+W ([`TableError::BadThrottle`]);
    /// and the whole command bit for bit the [`Command::canonical`] command of its action
    /// ([`Rule::CommandMismatch`]).
    ///
    /// The last rule is why the action index is stored at all: a flight log or a host cross-check
    /// reads the action, the actuators read the throttles and ballonet, and the two must not tell
    /// different stories. Comparing bits (not `==`) also rejects `-0.0` throttles, so a command
    /// has exactly one encoding.
    pub fn check(&self) -> Result<(), TableError> {
        let Some(canonical) = Command::canonical(self.action) else {
            return Err(TableError::BadAction);
        };
        let [n, e, s, w] = self.throttle;
        let in_range = self.throttle.iter().all(|t| (0.0..=1.0).contains(t));
        let non_zero = self.throttle.iter().filter(|t| **t != 0.0).count();
        let opposite = (n != 0.0 && s != 0.0) || (e != 0.0 && w != 0.0);
        if !(in_range && non_zero <= 2 && !opposite) {
            return Err(TableError::BadThrottle);
        }
        let same_throttle =
            self.throttle.iter().zip(canonical.throttle.iter()).all(|(a, b)| a.to_bits() == b.to_bits());
        if same_throttle && self.ballonet == canonical.ballonet {
            Ok(())
        } else {
            Err(TableError::Invalid(Rule::CommandMismatch))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mdp_action_has_a_valid_canonical_command() {
        for action in 0..MDP_ACTIONS {
            let c = Command::from_action(action).unwrap();
            assert_eq!(c.action, action);
            assert_eq!(c.check(), Ok(()), "{c:?}");
            let h = action / 5;
            let thrust: f32 = c.throttle.iter().map(|t| t * t).sum::<f32>().sqrt();
            if h == 0 {
                assert_eq!(thrust, 0.0);
            } else {
                assert!((thrust - 1.0).abs() < 1e-6, "{c:?}");
            }
        }
        assert_eq!(Command::from_action(45), None);
        assert_eq!(Command::from_action(NO_ACTION), None);
        assert_eq!(Command::STATION_KEEPING.check(), Ok(()));
    }

    #[test]
    fn canonical_thrust_directions() {
        let d = DIAGONAL_THROTTLE;
        // h = 1 (N), v = 2 (level) is action 7.
        let north = Command::from_action(7).unwrap();
        assert_eq!(north.throttle, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(north.ballonet, Ballonet::Hold);
        assert_eq!(Command::from_action(2 * 5).unwrap().throttle, [d, d, 0.0, 0.0]);
        assert_eq!(Command::from_action(5 * 5 + 4).unwrap().throttle, [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(Command::from_action(5 * 5 + 4).unwrap().ballonet, Ballonet::ValveRapid);
        assert_eq!(Command::from_action(8 * 5).unwrap().throttle, [d, 0.0, 0.0, d]);
        assert_eq!(Command::from_action(8 * 5).unwrap().ballonet, Ballonet::FanRapid);
        assert_eq!(Command::from_action(1).unwrap().ballonet, Ballonet::FanNormal);
        assert_eq!(Command::from_action(3).unwrap().ballonet, Ballonet::ValveNormal);
        assert_eq!(Ballonet::from_vertical(5), None);
    }

    #[test]
    fn check_rejects_bad_commands() {
        let ok = Command::STATION_KEEPING;
        let bad_throttles = [
            [f32::NAN, 0.0, 0.0, 0.0],
            [0.0, f32::INFINITY, 0.0, 0.0],
            [-0.1, 0.0, 0.0, 0.0],
            [1.01, 0.0, 0.0, 0.0],
            [0.5, 0.0, 0.5, 0.0], // N + S
            [0.0, 0.5, 0.0, 0.5], // E + W
            [0.5, 0.5, 0.5, 0.0], // three units
            [0.1, 0.1, 0.1, 0.1],
        ];
        for throttle in bad_throttles {
            let c = Command { throttle, ..ok };
            assert_eq!(c.check(), Err(TableError::BadThrottle), "{throttle:?}");
        }
        for action in [45u8, 100, 254] {
            let c = Command { action, ..ok };
            assert_eq!(c.check(), Err(TableError::BadAction));
        }
    }

    #[test]
    fn check_rejects_a_command_that_contradicts_its_action() {
        let mismatch = Err(TableError::Invalid(Rule::CommandMismatch));
        let north_level = Command::from_action(7).unwrap();
        // Valid throttles, but not those of action 12 (NE, level).
        let partial = Command { action: 12, throttle: [0.0, 0.3, 0.2, -0.0], ..north_level };
        assert_eq!(partial.check(), mismatch);
        // Right throttles, wrong ballonet; right everything but a negative zero.
        assert_eq!(Command { ballonet: Ballonet::FanRapid, ..north_level }.check(), mismatch);
        assert_eq!(Command { throttle: [1.0, -0.0, 0.0, 0.0], ..north_level }.check(), mismatch);
        // Station keeping with thrust, or with the ballonet working.
        let sk = Command::STATION_KEEPING;
        assert_eq!(Command { throttle: [0.0, 1.0, 0.0, 0.0], ..sk }.check(), mismatch);
        assert_eq!(Command { ballonet: Ballonet::ValveNormal, ..sk }.check(), mismatch);
        assert_eq!(Command::canonical(NO_ACTION), Some(sk));
        assert_eq!(Command::canonical(7), Some(north_level));
        assert_eq!(Command::canonical(45), None);
    }
}
