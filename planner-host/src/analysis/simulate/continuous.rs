//! The continuous simulator: metres and seconds (see the [module doc](super)).
//!
//! State: local position (east, north) and altitude, integrated with a fixed step `dt_s` (explicit
//! Euler, exact for the piecewise-constant wind and control). The true wind is redrawn whenever the
//! vehicle enters a new cell (column, or layer of its altitude), in a world with a clock from the law
//! at the time of entry, and held while the vehicle stays in the cell; the pilot decides every
//! `decision_period_s` (first at launch) from the position and the measured wind, and the control is
//! held between decisions. The flight succeeds at the end of the step that enters the goal column, fails
//! at the end of the step that leaves the grid, and fails when the mission limit is reached.

use super::{End, Flight, SimSettings, TrackPoint, WindDraws, World};
use crate::analysis::flight::{Control, Pilot, Situation};
use nalgebra::Vector2;

/// One flight (see [`super::fly`]).
pub fn fly(
    world: &World,
    pilot: &dyn Pilot,
    start: usize,
    draws: &mut WindDraws,
    settings: &SimSettings,
    record: bool,
) -> Flight {
    let g = world.geometry;
    let limit_s = settings.mission_limit_h * 3600.0;
    let dt = settings.dt_s;
    // Decisions every period, counted in whole steps so that they do not drift with rounding.
    let steps_per_decision = ((settings.decision_period_s / dt).round() as u64).max(1);
    let (low_m, high_m) = world.band_m();
    let mut p: Vector2<f64> = g.centre_m(start);
    let mut alt_m = world.station_alt_m();
    let mut column = start;
    let mut cell = usize::MAX;
    let mut w = Vector2::zeros();
    let mut control = Control::DRIFT;
    let mut decisions = 0;
    let mut track = Vec::new();
    let mut step: u64 = 0;
    let end = loop {
        let t_s = step as f64 * dt;
        if g.is_goal(column) {
            break End::Goal;
        }
        if t_s >= limit_s {
            break End::TimeLimit;
        }
        let here = g.cell(column, world.layer_at(alt_m));
        if world.clock.is_some_and(|c| t_s >= c.horizon_s) {
            break End::OutOfHorizon;
        }
        if here != cell {
            cell = here;
            let Ok(law) = world.cell_wind(cell, t_s) else { break End::OutOfHorizon };
            w = draws.draw(cell, &law).0;
        }
        if step.is_multiple_of(steps_per_decision) {
            if record {
                track.push(TrackPoint { t_h: t_s / 3600.0, east_m: p.x, north_m: p.y, alt_m });
            }
            let situation = Situation { position_m: p, alt_m, wind_mps: w, clock_s: t_s };
            control = match pilot.decide(&situation) {
                Ok(c) => c,
                Err(e) => break e.end(),
            };
            decisions += 1;
        }
        p += (w + control.thrust_mps) * dt;
        alt_m = (alt_m + control.climb_mps * dt).clamp(low_m, high_m);
        step += 1;
        match world.column_at(p) {
            Some(c) => column = c,
            None => break End::OffGrid,
        }
    };
    let hours = (step as f64 * dt).min(limit_s) / 3600.0;
    if record {
        track.push(TrackPoint { t_h: hours, east_m: p.x, north_m: p.y, alt_m });
    }
    Flight { end, hours, decisions, track }
}
