//! The `greedy` baseline of the evaluation (paper §5.3.1): a myopic pilot that needs no plan.
//!
//! The greedy baseline has no table and no look-ahead: each decision tries every allowed horizontal
//! action (no thrust, or `u_max` toward one of the 8 sectors) with every vertical action, predicts the
//! position after one step from the **forecast mean wind** of the current column at the layer the
//! vertical action reaches plus the thrust, and takes the action whose predicted position is nearest the
//! goal cell's centre (ties: level flight first, then the lowest action index). "One step" is the
//! simulator's: one hop to the neighbour in the sector of the predicted ground velocity (grid simulator,
//! the layer reached after the predicted hop time; ties between actions reaching the same neighbour go
//! to the shorter predicted hop), or one decision period (continuous simulator). It measures the wind
//! but, being myopic, uses the forecast for every layer alike.

use super::flight::{Control, NoDecision, Pilot, Situation};
use super::simulate::{movement_sector, SimMode, World};
use crate::mdp::actions::{horizontal_allowed, thrust_mps, vertical_rate_mps, HORIZONTAL, LEVEL};
use nalgebra::Vector2;
use policy_runtime::DecideError;

/// The greedy baseline (see the module doc).
pub struct Greedy<'a> {
    world: &'a World<'a>,
    mode: SimMode,
    period_s: f64,
}

impl<'a> Greedy<'a> {
    /// Greedy decisions in `world` for the simulator `mode` (its step: a hop, or `period_s`).
    pub fn new(world: &'a World<'a>, mode: SimMode, period_s: f64) -> Greedy<'a> {
        Greedy { world, mode, period_s }
    }

    /// Predicted (distance to the goal, step seconds) of thrust `u` and climb rate `r`.
    fn predict(&self, column: usize, p: Vector2<f64>, alt_m: f64, u: Vector2<f64>, r: f64) -> (f64, f64) {
        let w = self.world;
        let g = w.geometry;
        let (low, high) = w.band_m();
        let goal = w.goal_m();
        match self.mode {
            SimMode::Grid => {
                let v0 = w.mean_wind(column, w.layer_at(alt_m)) + u;
                let d0 = movement_sector(v0, 0.0);
                let t0 = g.hop_m(d0) / v0.norm().max(1e-9);
                let layer = w.layer_at((alt_m + r * t0).clamp(low, high));
                let v = w.mean_wind(column, layer) + u;
                let d = movement_sector(v, 0.0);
                let t = g.hop_m(d) / v.norm().max(1e-9);
                match g.neighbour(column, d) {
                    Some(n) => ((g.centre_m(n) - goal).norm(), t),
                    None => (f64::INFINITY, t),
                }
            }
            SimMode::Continuous => {
                let t = self.period_s;
                let layer = w.layer_at((alt_m + r * t).clamp(low, high));
                let v = w.mean_wind(column, layer) + u;
                ((p + v * t - goal).norm(), t)
            }
        }
    }
}

impl Pilot for Greedy<'_> {
    fn decide(&self, s: &Situation) -> Result<Control, NoDecision> {
        let w = self.world;
        let platform = &w.platform;
        let column = w.column_at(s.position_m).ok_or(NoDecision::Runtime(DecideError::OutsideGrid))?;
        let mut best: Option<((f64, f64), Control)> = None;
        // Level flight first, so that ties keep the altitude.
        for v in [LEVEL, 0, 1, 3, 4] {
            let r = vertical_rate_mps(platform, v);
            if w.geometry.layers() == 1 && v != LEVEL {
                continue;
            }
            for h in (0..HORIZONTAL).filter(|&h| horizontal_allowed(platform, h)) {
                let u = thrust_mps(platform, h);
                let score = self.predict(column, s.position_m, s.alt_m, u, r);
                let better = match best {
                    None => true,
                    Some(((d, t), _)) => score.0 < d - 1e-6 || (score.0 <= d + 1e-6 && score.1 < t - 1e-6),
                };
                if better {
                    best = Some((score, Control { thrust_mps: u, climb_mps: r }));
                }
            }
        }
        Ok(best.map_or(Control::DRIFT, |(_, c)| c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Geometry;
    use crate::scenario::{Mode, Scenario};
    use crate::wind::WindModel;
    use crate::wind::{CellWind, Soundings};

    /// The default geometry with one mean wind everywhere.
    fn uniform(scenario: &Scenario, wind: Vector2<f64>) -> (Geometry, WindModel) {
        let geometry = Geometry::new(scenario, Mode::ThreeD);
        let soundings = Soundings { origin: String::new(), text: String::new(), stations: Vec::new() };
        let cells = (0..geometry.cells()).map(|_| CellWind::new(wind, 8.2, 0.2)).collect();
        (geometry, WindModel { source: crate::wind::WindSource::Soundings(soundings), cells })
    }

    #[test]
    fn greedy_thrusts_straight_at_the_goal_in_a_calm_and_heeds_a_crosswind_as_far_as_its_one_step() {
        let scenario = Scenario::default_scenario();
        let east = Vector2::new(5.0, 0.0);
        for wind in [Vector2::new(0.0, 0.0), Vector2::new(0.0, 3.0)] {
            let (geometry, model) = uniform(&scenario, wind);
            let world = World::new(&scenario, &geometry, &model);
            // Four cells west of the goal, at the station altitude.
            let column = geometry.column(6, 10);
            let s = Situation {
                position_m: geometry.centre_m(column),
                alt_m: world.station_alt_m(),
                wind_mps: wind,
                clock_s: 0.0,
            };
            for mode in [SimMode::Grid, SimMode::Continuous] {
                let c = Greedy::new(&world, mode, 600.0).decide(&s).unwrap();
                assert_eq!(c.climb_mps, 0.0, "{mode:?}: every layer has the same wind, so it stays level");
                if wind.norm() == 0.0 {
                    assert!((c.thrust_mps - east).norm() < 1e-9, "{mode:?}: {c:?}");
                } else if mode == SimMode::Grid {
                    // A northward wind: only thrust south of east keeps the next hop on the goal's row.
                    assert!(c.thrust_mps.x > 0.0 && c.thrust_mps.y < 0.0, "{mode:?}: {c:?}");
                } else {
                    // Ten minutes ahead, full thrust east ends nearest the goal.
                    assert!((c.thrust_mps - east).norm() < 1e-9, "{mode:?}: {c:?}");
                }
            }
        }
    }
}
