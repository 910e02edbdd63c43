//! Closed-loop flight simulators (docs/architecture.md §7): the "true" world, the wind each flight meets, and the two
//! ways of moving the vehicle through it.
//!
//! **The world.** The truth is the scenario's 3D geometry (every layer of the band) and its uncertain
//! wind model: in each cell the true wind is a draw from that cell's law (von Mises direction, truncated
//! Normal speed; [`CellWind`]). A 2D method flies in the same world, at the station altitude.
//!
//! **Common random numbers.** Trial `i` from start point `s` has its own wind streams: the `n`-th visit of
//! the flight to cell `c` takes the `n`-th draw from the ChaCha8 stream keyed by `(seed, s, i, c)`
//! ([`WindDraws`]). Every method (and both simulators) therefore meets the same wind in the same cell on
//! the same visit, so differences between methods are the methods', not the luck's; and the result does
//! not depend on the number of threads or on the order flights run in.
//!
//! **The two simulators** ([`SimMode`]):
//! * [`grid`] (the paper's): the vehicle hops between cell centres. In each cell it meets a fresh true
//!   wind, measures it, decides, and moves to the neighbour in the sector of wind + thrust; the hop takes
//!   distance ÷ ground speed, and the altitude changes by rate × hop time, clamped to the band.
//! * [`continuous`]: position and altitude are integrated in metres with a fixed time step; the true
//!   wind is redrawn on entering a new cell (column or layer); a decision is taken every
//!   `decision_period_s` from the position and the measured wind.
//!
//! **Wind in time.** A world may have a [`Clock`]: a wind that changes in time (a scenario's `[time]`
//! section, docs/architecture.md §12). The simulated clock is mission time since the epoch (every
//! flight launches at the epoch). When a flight draws the true wind of a cell at clock `t`, the cell's
//! law is built (Eq. 6–7, 13, the scenario's κ and ρ) on the mean wind at `epoch + t`, linear in time
//! between valid times ([`TimedWind::mean_at`], the planner's own interpolation); the draw itself comes
//! from the same seeded stream as in a static world. A flight whose clock reaches the end of the
//! horizon before the goal ends [`End::OutOfHorizon`], a failure: the world (and a time-aware policy)
//! is only defined up to there; in the grid simulator a hop that would end after the horizon ends at it,
//! as continuous flight does and as the time-aware MDP counts it (an arrival after the horizon is no
//! arrival).
//!
//! Both end a flight at the goal column (any layer; success), off the grid (failure) or past the
//! mission limit (failure). Arrival differs by construction: the grid simulator counts the last hop to
//! the goal cell's **centre** (as the MDP's hop times do), the continuous one stops when the vehicle
//! **enters** the goal cell, half a cell earlier on a straight line.

pub mod continuous;
pub mod grid;

use super::flight::Pilot;
use crate::grid::Geometry;
use crate::scenario::{Platform, Scenario};
use crate::wind::timed::TimedWind;
use crate::wind::{CellWind, WindModel};
use chrono::{DateTime, Utc};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::borrow::Cow;
use std::collections::HashMap;

crate::names::named_enum! {
    /// Which simulator.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum SimMode {
        /// Cell-centre hops (the paper's simulator).
        Grid = "grid",
        /// Metres and seconds, fixed time step, periodic decisions.
        Continuous = "continuous",
    }
}

/// Default integration step of the continuous simulator, s.
pub const DEFAULT_DT_S: f64 = 10.0;

/// Settings of one simulated flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SimSettings {
    /// Which simulator.
    pub mode: SimMode,
    /// A flight not at the goal after this many hours has failed.
    pub mission_limit_h: f64,
    /// Continuous simulator: seconds between decisions.
    pub decision_period_s: f64,
    /// Continuous simulator: integration step, s.
    pub dt_s: f64,
}

impl SimSettings {
    /// The scenario's `[evaluation]` settings for `mode`, with the default time step.
    pub fn from_scenario(scenario: &Scenario, mode: SimMode) -> SimSettings {
        SimSettings {
            mode,
            mission_limit_h: scenario.evaluation.mission_limit_h,
            decision_period_s: scenario.evaluation.decision_period_s,
            dt_s: DEFAULT_DT_S,
        }
    }
}

/// The true world a flight moves through.
pub struct World<'a> {
    /// The 3D geometry (all layers of the band).
    pub geometry: &'a Geometry,
    /// Its wind model (one uncertain wind per cell).
    pub wind: &'a WindModel,
    /// What the vehicle can do.
    pub platform: Platform,
    /// Seed of the wind streams (the scenario's `solver.seed`).
    pub seed: u64,
    /// The wind in time, if the world has one (then `wind` is its model at the epoch, which the greedy
    /// baseline reads as its forecast).
    pub clock: Option<Clock<'a>>,
}

/// A world's wind in time (see the module doc).
#[derive(Clone, Copy)]
pub struct Clock<'a> {
    /// The mean wind at its valid times.
    pub wind: &'a TimedWind,
    /// UTC of clock 0 (launch).
    pub epoch: DateTime<Utc>,
    /// End of the horizon, seconds after the epoch.
    pub horizon_s: f64,
}

/// The clock has reached the end of the horizon (or the wind's span): the flight ends
/// [`End::OutOfHorizon`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutOfHorizon;

impl Clock<'_> {
    /// UTC at `t_s` seconds after the epoch (to the millisecond).
    pub fn at(&self, t_s: f64) -> DateTime<Utc> {
        self.epoch + chrono::Duration::milliseconds((t_s * 1000.0).round() as i64)
    }
}

impl<'a> World<'a> {
    /// The world of a 3D geometry and its wind.
    pub fn new(scenario: &Scenario, geometry: &'a Geometry, wind: &'a WindModel) -> World<'a> {
        World { geometry, wind, platform: scenario.platform.clone(), seed: scenario.solver.seed, clock: None }
    }

    /// The uncertain wind of `cell` at clock `t_s` (seconds after the epoch): the static model's cell, or
    /// with a [`Clock`] the law on the mean wind at that time; [`OutOfHorizon`] from the end of the
    /// horizon on, or outside the wind's valid times.
    pub fn cell_wind(&self, cell: usize, t_s: f64) -> Result<Cow<'_, CellWind>, OutOfHorizon> {
        let Some(clock) = &self.clock else { return Ok(Cow::Borrowed(&self.wind.cells[cell])) };
        if t_s >= clock.horizon_s {
            return Err(OutOfHorizon);
        }
        let mean = clock.wind.mean_at(cell, clock.at(t_s)).map_err(|_| OutOfHorizon)?;
        Ok(Cow::Owned(CellWind::new(mean, clock.wind.kappa, clock.wind.rho)))
    }

    /// Lowest and highest layer altitude, m: the altitude is kept within them.
    pub fn band_m(&self) -> (f64, f64) {
        let alts = &self.geometry.layer_alt_m;
        (alts[0], alts[alts.len() - 1])
    }

    /// Altitude of the station layer, m (every flight starts there).
    pub fn station_alt_m(&self) -> f64 {
        self.geometry.layer_alt_m[usize::from(self.geometry.station_layer)]
    }

    /// The layer holding `alt_m` (nearest layer, clamped to the band).
    pub fn layer_at(&self, alt_m: f64) -> usize {
        let g = &self.geometry.grid;
        let z = ((alt_m - f64::from(g.lowest_layer_alt_m)) / f64::from(g.layer_spacing_m) + 0.5).floor();
        z.clamp(0.0, (self.geometry.layers() - 1) as f64) as usize
    }

    /// The column holding local point `p`, or `None` off the grid (the flight side's quantisation).
    pub fn column_at(&self, p: Vector2<f64>) -> Option<usize> {
        let (ix, iy) = self.geometry.grid.cell_of(p.x as f32, p.y as f32).ok()?;
        Some(self.geometry.column(ix, iy))
    }

    /// Centre of the goal cell, local metres.
    pub fn goal_m(&self) -> Vector2<f64> {
        self.geometry.centre_m(self.geometry.column(self.geometry.goal.0, self.geometry.goal.1))
    }

    /// The forecast (mean) wind of `column` at `layer`, m/s.
    pub fn mean_wind(&self, column: usize, layer: usize) -> Vector2<f64> {
        self.wind.cells[self.geometry.cell(column, layer)].mean_mps
    }
}

/// Splitmix64 finaliser: spreads a key over 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The true winds of one trial (see the module doc): one ChaCha8 stream per cell, keyed by
/// `(seed, start, trial, cell)`, consumed one draw per visit.
pub struct WindDraws {
    key: u64,
    streams: HashMap<usize, ChaCha8Rng>,
}

impl WindDraws {
    /// The streams of trial `trial` from start point number `start`.
    pub fn new(seed: u64, start: usize, trial: u32) -> WindDraws {
        let key = mix(mix(mix(seed ^ 0x5EED_A170_57A7_0001) ^ start as u64) ^ u64::from(trial));
        WindDraws { key, streams: HashMap::new() }
    }

    /// The next true wind of `cell`: (east, north) m/s and the bearing it blows toward, radians.
    pub fn draw(&mut self, cell: usize, wind: &CellWind) -> (Vector2<f64>, f64) {
        let key = self.key;
        let rng = self.streams.entry(cell).or_insert_with(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(key);
            rng.set_stream(cell as u64);
            rng
        });
        let k = wind.sample_sector(rng);
        wind.sample_in(k, rng)
    }
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    /// Reached the goal column (success).
    Goal,
    /// Left the grid.
    OffGrid,
    /// Not at the goal by the mission limit.
    TimeLimit,
    /// The pilot could not decide (a runtime error: outside the grid or band, or not finite).
    NoDecision,
    /// The clock reached the end of the world's horizon (a [`Clock`]) or of a time-aware policy's bins
    /// before the goal (a failure).
    OutOfHorizon,
}

/// One point of a flight's track.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrackPoint {
    /// Hours since launch.
    pub t_h: f64,
    /// Local east, m.
    pub east_m: f64,
    /// Local north, m.
    pub north_m: f64,
    /// Altitude, m.
    pub alt_m: f64,
}

/// A simulated flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Flight {
    /// How it ended.
    pub end: End,
    /// Flight time, hours (the mission limit for a flight that ran out of time).
    pub hours: f64,
    /// Decisions taken.
    pub decisions: u32,
    /// Track (only when asked for): one point per hop or per decision.
    pub track: Vec<TrackPoint>,
}

impl Flight {
    /// Whether the flight reached the goal.
    pub fn success(&self) -> bool {
        self.end == End::Goal
    }

    /// The time objective's cost of this flight: hours flown, plus the MDP's failure penalty
    /// ([`crate::mdp::reward::OFF_GRID`], 200) if it failed.
    pub fn cost_h(&self) -> f64 {
        if self.success() {
            self.hours
        } else {
            self.hours - crate::mdp::reward::OFF_GRID
        }
    }
}

/// One flight of `pilot` from column `start` (at the station altitude) with the winds `draws`.
pub fn fly(
    world: &World,
    pilot: &dyn Pilot,
    start: usize,
    draws: &mut WindDraws,
    settings: &SimSettings,
    record: bool,
) -> Flight {
    match settings.mode {
        SimMode::Grid => grid::fly(world, pilot, start, draws, settings, record),
        SimMode::Continuous => continuous::fly(world, pilot, start, draws, settings, record),
    }
}

/// The ground velocity's movement sector, or the wind's bearing sector when it is exactly zero.
pub(crate) fn movement_sector(v: Vector2<f64>, bearing_rad: f64) -> usize {
    policy_runtime::sector_of(v.x as f32, v.y as f32)
        .or_else(|| policy_runtime::sector_of(bearing_rad.sin() as f32, bearing_rad.cos() as f32))
        .map_or(0, usize::from)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Mode;
    use crate::wind::WindSource;

    fn utc(text: &str) -> DateTime<Utc> {
        text.parse().unwrap()
    }

    /// Nine cells; cell `c` blows (c, 0) m/s at 00 UTC and (c + 2, −4) m/s at 12 UTC.
    fn timed(scenario: &Scenario) -> TimedWind {
        let source = WindSource::Soundings(crate::test_support::uniform_soundings(scenario, 1.0, 0.0));
        TimedWind {
            times: vec![utc("2010-06-01T00:00:00Z"), utc("2010-06-01T12:00:00Z")],
            means: vec![
                (0..9).map(|c| Vector2::new(c as f64, 0.0)).collect(),
                (0..9).map(|c| Vector2::new(c as f64 + 2.0, -4.0)).collect(),
            ],
            sources: vec![source.clone(), source],
            kappa: 8.2,
            rho: 0.2,
        }
    }

    /// The 3 × 3 2D grid of these tests (goal in the middle, start west of it), its geometry, the wind
    /// of [`timed`] and that wind's model at the epoch: what a clocked [`World`] borrows.
    fn clocked() -> (Scenario, Geometry, TimedWind, WindModel) {
        let scenario = crate::test_support::small(3, 1, [1, 1], [0, 1]);
        let geometry = Geometry::new(&scenario, Mode::TwoD);
        let tw = timed(&scenario);
        let at_epoch = tw.model_at(tw.times[0]).unwrap();
        (scenario, geometry, tw, at_epoch)
    }

    #[test]
    fn the_wind_at_the_clock_is_the_hand_interpolation_and_ends_at_the_horizon() {
        let (scenario, geometry, tw, at_epoch) = clocked();
        let mut world = World::new(&scenario, &geometry, &at_epoch);
        world.clock = Some(Clock { wind: &tw, epoch: tw.times[0], horizon_s: 12.0 * 3600.0 });
        // By hand: w = t / 12 h; mean = (1 − w)·(c, 0) + w·(c + 2, −4) = (c + 2w, −4w).
        for (t_h, want) in [(0.0, (0.0, 0.0)), (3.0, (0.5, -1.0)), (9.0, (1.5, -3.0)), (10.8, (1.8, -3.6))] {
            for cell in [0usize, 4, 8] {
                let law = world.cell_wind(cell, t_h * 3600.0).unwrap();
                let expect = Vector2::new(cell as f64 + want.0, want.1);
                assert!((law.mean_mps - expect).norm() < 1e-12, "cell {cell} at {t_h} h: {:?}", law.mean_mps);
                assert_eq!((law.kappa, law.rho), (8.2, 0.2));
            }
        }
        assert_eq!(world.cell_wind(0, 12.0 * 3600.0).err(), Some(OutOfHorizon), "the horizon's end");
        // A horizon longer than the wind's span ends where the valid times do.
        world.clock = Some(Clock { wind: &tw, epoch: tw.times[0], horizon_s: 24.0 * 3600.0 });
        assert!(world.cell_wind(0, 12.0 * 3600.0).is_ok());
        assert_eq!(world.cell_wind(0, 13.0 * 3600.0).err(), Some(OutOfHorizon), "past the last valid time");
        // Without a clock the static model's cell, whatever the time.
        world.clock = None;
        assert_eq!(world.cell_wind(5, 1e9).unwrap().mean_mps, Vector2::new(5.0, 0.0));
    }

    use crate::analysis::flight::{Control, NoDecision, Situation};

    /// A pilot that never thrusts or changes altitude.
    struct Drift;

    impl Pilot for Drift {
        fn decide(&self, _: &Situation) -> Result<Control, NoDecision> {
            Ok(Control::DRIFT)
        }
    }

    #[test]
    fn no_simulator_arrives_after_the_horizon() {
        // Drifting from the cell west of the goal on about 3 m/s eastward (cell 3 of `timed`): one hop of
        // 20 km, about 1.9 h. A horizon shorter than the flight ends every flight at the horizon in both
        // simulators, where the grid simulator used to count the hop that crossed it as an arrival;
        // a longer one lets flights arrive, each before the horizon.
        let (scenario, geometry, tw, at_epoch) = clocked();
        let mut world = World::new(&scenario, &geometry, &at_epoch);
        let start = geometry.column(0, 1);
        // (Continuous flight enters the goal cell after half the hop, about 0.9 h.)
        for (mode, short_h) in [(SimMode::Grid, 1.0), (SimMode::Continuous, 0.5)] {
            let settings = SimSettings { mode, mission_limit_h: 30.0, decision_period_s: 600.0, dt_s: 10.0 };
            for (horizon_h, arrivals) in [(short_h, false), (8.0, true)] {
                world.clock = Some(Clock { wind: &tw, epoch: tw.times[0], horizon_s: horizon_h * 3600.0 });
                let mut arrived = 0;
                for trial in 0..50 {
                    let mut draws = WindDraws::new(1, start, trial);
                    let f = fly(&world, &Drift, start, &mut draws, &settings, false);
                    match f.end {
                        End::Goal => {
                            assert!(f.hours <= horizon_h, "{mode:?}, trial {trial}: arrived at {} h", f.hours);
                            arrived += 1;
                        }
                        End::OutOfHorizon => assert_eq!(f.hours, horizon_h, "{mode:?}, trial {trial}"),
                        _ => {}
                    }
                }
                assert_eq!(arrived > 0, arrivals, "{mode:?} over {horizon_h} h: {arrived} of 50 arrived");
            }
        }
    }
}
