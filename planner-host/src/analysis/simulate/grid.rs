//! The paper's simulator: hops between cell centres (see the [module doc](super)).
//!
//! Each hop: draw the true wind of the current cell (column, layer of the current altitude), let the
//! pilot decide from the cell centre, the altitude and that wind; the ground velocity `v = w + u` picks
//! the neighbour in its sector; the hop lasts `distance / |v|` (a zero ground speed never arrives: the
//! flight runs out of time); the altitude moves by `rate × hop time`, clamped to the band. In a world
//! with a clock the wind is drawn at the hop's start time, and a hop that would end after the horizon
//! ends at the horizon, [`End::OutOfHorizon`], as the continuous flight does.

use super::{movement_sector, End, Flight, SimSettings, TrackPoint, WindDraws, World};
use crate::analysis::flight::{Pilot, Situation};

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
    let horizon_s = world.clock.map_or(f64::INFINITY, |c| c.horizon_s);
    let deadline_s = limit_s.min(horizon_s);
    let (low_m, high_m) = world.band_m();
    let mut column = start;
    let mut alt_m = world.station_alt_m();
    let mut t_s = 0.0;
    let mut decisions = 0;
    let mut track = Vec::new();
    let point = |t_s: f64, column: usize, alt_m: f64| {
        let p = g.centre_m(column);
        TrackPoint { t_h: t_s / 3600.0, east_m: p.x, north_m: p.y, alt_m }
    };
    let end = loop {
        if record {
            track.push(point(t_s, column, alt_m));
        }
        if g.is_goal(column) {
            break End::Goal;
        }
        let cell = g.cell(column, world.layer_at(alt_m));
        let Ok(law) = world.cell_wind(cell, t_s) else { break End::OutOfHorizon };
        let (w, bearing) = draws.draw(cell, &law);
        let situation = Situation { position_m: g.centre_m(column), alt_m, wind_mps: w, clock_s: t_s };
        let control = match pilot.decide(&situation) {
            Ok(c) => c,
            Err(e) => break e.end(),
        };
        decisions += 1;
        let v = w + control.thrust_mps;
        let d = movement_sector(v, bearing);
        let speed = v.norm();
        let hop_s = if speed > 0.0 { g.hop_m(d) / speed } else { f64::INFINITY };
        // A hop that would end after the mission limit or the horizon ends there, a failure: the
        // continuous simulator and the flight computer stop at the same times.
        if t_s + hop_s > deadline_s {
            t_s = deadline_s;
            break if limit_s <= horizon_s { End::TimeLimit } else { End::OutOfHorizon };
        }
        t_s += hop_s;
        alt_m = (alt_m + control.climb_mps * hop_s).clamp(low_m, high_m);
        match g.neighbour(column, d) {
            Some(n) => column = n,
            None => break End::OffGrid,
        }
    };
    Flight { end, hours: t_s / 3600.0, decisions, track }
}
