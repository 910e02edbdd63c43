//! Wind that changes in time (docs/architecture.md §12): a wind source at several valid times, and the
//! wind at any time between them.
//!
//! * **Valid times.** `time.valid_times` names them; empty, every time the file holds is used:
//!   the soundings' times of an IGRA2 or Wyoming file, the valid times (forecast steps) of a GRIB2 or
//!   NetCDF file. A CSV file is undated: one time. Each valid time is read by the existing reader with
//!   `wind.time` set to it ([`WindModel::build`]), so no reader is duplicated here.
//! * **Interpolation.** Between two valid times `t_i ≤ t ≤ t_{i+1}` the mean wind of every cell (and
//!   layer) is linear in time on its east and north components,
//!   `m(t) = (1 − w)·m_i + w·m_{i+1}`, `w = (t − t_i)/(t_{i+1} − t_i)`; at a valid time it is that time's
//!   wind exactly. Before the first or after the last valid time it is [`TimedWindError::OutOfSpan`],
//!   never an extrapolation. With a single valid time the wind holds at every time.
//! * **Uncertainty.** The uncertain-wind model (von Mises direction, Normal speed, Eq. 6–7, 13) is then
//!   built per time from the interpolated mean with the scenario's κ and ρ ([`WindModel::from_means`]).

use super::{SoundingError, WindModel, WindSource};
use crate::grid::Geometry;
use crate::scenario::{Scenario, WindFormat};
use chrono::{DateTime, Utc};
use nalgebra::Vector2;

/// Why a time-varying wind cannot be built or asked for.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TimedWindError {
    /// A valid time could not be read or does not cover the grid.
    #[error(transparent)]
    Wind(#[from] SoundingError),
    /// A time outside the valid times' span.
    #[error(
        "{source_name}: the wind is asked for at {time}, outside its valid times {first} … {last} \
         (no extrapolation: move time.epoch or shorten time.horizon_h)"
    )]
    OutOfSpan {
        /// The file.
        source_name: String,
        /// The time asked for, RFC 3339.
        time: String,
        /// First valid time, RFC 3339.
        first: String,
        /// Last valid time, RFC 3339.
        last: String,
    },
    /// The file names no valid time at all that could be listed.
    #[error("{source_name}: time.valid_times: the file holds no dated wind")]
    NoTimes {
        /// The file.
        source_name: String,
    },
}

/// The mean wind of every cell at several valid times.
#[derive(Clone, Debug)]
pub struct TimedWind {
    /// The valid times, increasing; empty for an undated (CSV) source, which holds at every time.
    pub times: Vec<DateTime<Utc>>,
    /// Per valid time (one entry for an undated source), the (east, north) mean wind per cell, m/s.
    pub means: Vec<Vec<Vector2<f64>>>,
    /// Per valid time, the source it was read from (kept for reports and the fingerprint).
    pub sources: Vec<WindSource>,
    /// von Mises concentration κ of the direction, rad⁻² (Eq. 6).
    pub kappa: f64,
    /// Speed spread ρ as a fraction of the mean (Eq. 7).
    pub rho: f64,
}

/// Every valid time a scenario's wind file holds (empty for CSV, which is undated), increasing.
pub fn list_valid_times(scenario: &Scenario) -> Result<Vec<DateTime<Utc>>, SoundingError> {
    let w = &scenario.wind;
    let base = scenario.base_dir.as_deref();
    let mut times: Vec<DateTime<Utc>> = match w.format() {
        WindFormat::Csv => Vec::new(),
        // One sounding dated only by `wind.time`, which `[time]` refuses: never reached with `[time]`
        // (validation stops it first); undated, like a CSV file.
        WindFormat::WyomingList => Vec::new(),
        WindFormat::Igra2 | WindFormat::Igra2Derived => {
            let (origin, text) = super::sounding::read_source(&w.soundings, base)?;
            let kind = match w.station_position_deg {
                Some([lat_deg, lon_deg]) if w.format() == WindFormat::Igra2Derived => {
                    super::igra2::Igra2Kind::Derived { lat_deg, lon_deg }
                }
                _ => super::igra2::Igra2Kind::Data,
            };
            super::igra2::list_times(&origin, &text, kind)?.into_iter().map(|t| t.to_chrono()).collect()
        }
        WindFormat::WyomingCsv => {
            let (origin, text) = super::sounding::read_source(&w.soundings, base)?;
            super::wyoming::list_times(&origin, &text)?.into_iter().map(|t| t.to_chrono()).collect()
        }
        WindFormat::Grib2 => {
            let path = super::sounding::source_path(&w.soundings, base);
            let inventory = super::grib2::Inventory::scan(&path)?;
            inventory
                .forecasts()
                .into_iter()
                .filter(|k| w.member.is_none_or(|m| k.member == Some(m)))
                .map(|k| k.valid)
                .collect()
        }
        #[cfg(feature = "netcdf")]
        WindFormat::Netcdf => {
            let path = super::sounding::source_path(&w.soundings, base);
            let file = super::netcdf::NetcdfFile::open(&path).map_err(super::gridded::GriddedError::from)?;
            file.times.iter().flatten().copied().collect()
        }
        #[cfg(not(feature = "netcdf"))]
        WindFormat::Netcdf => return Err(super::gridded::GriddedError::NoNetcdf.into()),
    };
    times.sort();
    times.dedup();
    Ok(times)
}

impl TimedWind {
    /// Reads the scenario's wind at each valid time of `time.valid_times` (every time the file holds when
    /// that is empty or there is no `[time]` section) on `geometry`.
    pub fn load(scenario: &Scenario, geometry: &Geometry) -> Result<TimedWind, TimedWindError> {
        let w = &scenario.wind;
        let chosen = scenario.time.as_ref().map(|t| t.valid_time_list()).transpose().map_err(SoundingError::BadTime)?;
        let times = match chosen {
            Some(list) if !list.is_empty() => list,
            _ => list_valid_times(scenario)?,
        };
        if times.is_empty() && w.format() != WindFormat::Csv {
            return Err(TimedWindError::NoTimes { source_name: w.soundings.clone() });
        }
        let mut means = Vec::new();
        let mut sources = Vec::new();
        let mut read = |time: Option<DateTime<Utc>>| -> Result<(), TimedWindError> {
            let mut at = scenario.clone();
            at.wind.time = time.map(super::grib2::rfc3339);
            let model = WindModel::build(&at, geometry)?;
            means.push(model.cells.iter().map(|c| c.mean_mps).collect());
            sources.push(model.source);
            Ok(())
        };
        if times.is_empty() {
            read(None)?;
        }
        for t in &times {
            read(Some(*t))?;
        }
        Ok(TimedWind { times, means, sources, kappa: w.kappa, rho: w.rho })
    }

    /// The file or builtin the wind comes from.
    pub fn origin(&self) -> &str {
        self.sources[0].origin()
    }

    /// The two valid times bracketing `time` and the weight `w` of the later one (see the module doc), or
    /// [`TimedWindError::OutOfSpan`]. With one valid time (or none: undated), `(0, 0, 0.0)`.
    pub fn bracket(&self, time: DateTime<Utc>) -> Result<(usize, usize, f64), TimedWindError> {
        if self.means.len() == 1 {
            return Ok((0, 0, 0.0));
        }
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        if time < first || time > last {
            return Err(TimedWindError::OutOfSpan {
                source_name: self.origin().to_string(),
                time: super::grib2::rfc3339(time),
                first: super::grib2::rfc3339(first),
                last: super::grib2::rfc3339(last),
            });
        }
        // The last valid time ≤ `time`, but never the very last one (then the weight is 1).
        let i = self.times.partition_point(|t| *t <= time).clamp(1, self.times.len() - 1) - 1;
        let span_s = (self.times[i + 1] - self.times[i]).num_milliseconds() as f64 / 1000.0;
        let into_s = (time - self.times[i]).num_milliseconds() as f64 / 1000.0;
        Ok((i, i + 1, into_s / span_s))
    }

    /// The (east, north) mean wind of every cell at `time`, m/s: linear in time between the bracketing
    /// valid times (module doc).
    pub fn means_at(&self, time: DateTime<Utc>) -> Result<Vec<Vector2<f64>>, TimedWindError> {
        let (i, j, w) = self.bracket(time)?;
        Ok((0..self.means[i].len()).map(|c| lerp(self.means[i][c], self.means[j][c], w)).collect())
    }

    /// The (east, north) mean wind of one `cell` at `time`, m/s: the same interpolation as
    /// [`TimedWind::means_at`] (the simulators ask for one cell at a time, at the simulated clock).
    pub fn mean_at(&self, cell: usize, time: DateTime<Utc>) -> Result<Vector2<f64>, TimedWindError> {
        let (i, j, w) = self.bracket(time)?;
        Ok(lerp(self.means[i][cell], self.means[j][cell], w))
    }

    /// The uncertain wind model at `time` (Eq. 6–7, 13 on the interpolated mean, κ and ρ of the scenario);
    /// its source is that of the earlier bracketing valid time.
    pub fn model_at(&self, time: DateTime<Utc>) -> Result<WindModel, TimedWindError> {
        let (i, _, _) = self.bracket(time)?;
        Ok(WindModel::from_means(self.sources[i].clone(), self.means_at(time)?, self.kappa, self.rho))
    }
}

/// `(1 − w)·a + w·b`, exactly `a` at `w = 0` and `b` at `w = 1`.
fn lerp(a: Vector2<f64>, b: Vector2<f64>, w: f64) -> Vector2<f64> {
    if w == 0.0 {
        a
    } else if w == 1.0 {
        b
    } else {
        a * (1.0 - w) + b * w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn utc(text: &str) -> DateTime<Utc> {
        text.parse().unwrap()
    }

    /// Two cells at 00 and 12 UTC: cell 0 from (1, 0) to (3, 4) m/s, cell 1 from (−2, 2) to (−2, −6).
    fn two_times() -> TimedWind {
        let source = WindSource::Soundings(crate::test_support::uniform_soundings(
            &crate::test_support::small(3, 1, [1, 1], [0, 1]),
            1.0,
            0.0,
        ));
        TimedWind {
            times: vec![utc("2010-06-01T00:00:00Z"), utc("2010-06-01T12:00:00Z")],
            means: vec![
                vec![Vector2::new(1.0, 0.0), Vector2::new(-2.0, 2.0)],
                vec![Vector2::new(3.0, 4.0), Vector2::new(-2.0, -6.0)],
            ],
            sources: vec![source.clone(), source],
            kappa: 8.2,
            rho: 0.2,
        }
    }

    #[test]
    fn the_wind_is_linear_in_time_on_east_and_north_between_valid_times() {
        let w = two_times();
        // By hand: at 03 UTC w = 3/12 = 0.25: cell 0 (1 + 0.25·2, 0 + 0.25·4) = (1.5, 1.0),
        // cell 1 (−2, 2 − 0.25·8) = (−2, 0); at 09 UTC w = 0.75: (2.5, 3.0) and (−2, −4);
        // at 10:30 w = 10.5/12 = 0.875: (2.75, 3.5) and (−2, −5).
        let cases = [
            ("2010-06-01T03:00:00Z", [(1.5, 1.0), (-2.0, 0.0)]),
            ("2010-06-01T09:00:00Z", [(2.5, 3.0), (-2.0, -4.0)]),
            ("2010-06-01T10:30:00Z", [(2.75, 3.5), (-2.0, -5.0)]),
            ("2010-06-01T00:00:00Z", [(1.0, 0.0), (-2.0, 2.0)]),
            ("2010-06-01T12:00:00Z", [(3.0, 4.0), (-2.0, -6.0)]),
        ];
        for (time, want) in cases {
            let got = w.means_at(utc(time)).unwrap();
            for (g, (e, n)) in got.iter().zip(want) {
                assert!((g.x - e).abs() < 1e-12 && (g.y - n).abs() < 1e-12, "{time}: {g:?} vs ({e}, {n})");
            }
        }
        // The uncertain model is built per time on the interpolated mean (Eq. 6–7, 13).
        let model = w.model_at(utc("2010-06-01T03:00:00Z")).unwrap();
        assert_eq!(model.cells[0].mean_mps, Vector2::new(1.5, 1.0));
        assert_eq!(model.cells[0].kappa, 8.2);
    }

    #[test]
    fn a_time_outside_the_valid_times_is_an_error_never_an_extrapolation() {
        let w = two_times();
        for time in ["2010-05-31T23:59:59Z", "2010-06-01T12:00:01Z", "2011-01-01T00:00:00Z"] {
            let e = w.means_at(utc(time)).unwrap_err();
            assert_eq!(
                e,
                TimedWindError::OutOfSpan {
                    source_name: "uniform.csv".into(),
                    time: time.into(),
                    first: "2010-06-01T00:00:00Z".into(),
                    last: "2010-06-01T12:00:00Z".into(),
                }
            );
            assert!(e.to_string().contains("outside its valid times"), "{e}");
        }
    }

    #[test]
    fn one_valid_time_holds_at_every_time() {
        let mut w = two_times();
        w.times.truncate(1);
        w.means.truncate(1);
        for time in ["1900-01-01T00:00:00Z", "2010-06-01T05:00:00Z", "2100-01-01T00:00:00Z"] {
            assert_eq!(w.means_at(utc(time)).unwrap(), w.means[0]);
        }
    }

    #[test]
    fn the_real_igra2_series_reads_both_soundings_and_its_midpoint_is_their_mean() {
        let mut s = crate::test_support::small(5, 3, [2, 2], [0, 2]);
        s.grid.center_lat_deg = 71.2889;
        s.grid.center_lon_deg = -156.7833;
        s.wind.soundings = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/USM00070026-data.txt").into();
        s.wind.format = Some(WindFormat::Igra2);
        s.wind.stations.clear();
        s.time = Some(crate::scenario::TimeSpec {
            valid_times: vec!["2010-06-01T00:00:00Z".into(), "2010-06-01T12:00:00Z".into()],
            ..Default::default()
        });
        s.validate().unwrap();
        let g = Geometry::new(&s, crate::scenario::Mode::ThreeD);
        let w = TimedWind::load(&s, &g).unwrap();
        assert_eq!(w.times, [utc("2010-06-01T00:00:00Z"), utc("2010-06-01T12:00:00Z")]);
        assert_ne!(w.means[0], w.means[1], "two different soundings");
        let mid = w.means_at(utc("2010-06-01T06:00:00Z")).unwrap();
        for (c, m) in mid.iter().enumerate() {
            let mean = (w.means[0][c] + w.means[1][c]) / 2.0;
            assert!((m - mean).norm() < 1e-12);
        }
        assert_eq!(mid.len(), g.cells());
        // Listing every time of this file fails on its third sounding, whose levels are cut off.
        let mut all = s.clone();
        all.time.as_mut().unwrap().valid_times.clear();
        let e = TimedWind::load(&all, &g).unwrap_err();
        assert!(e.to_string().contains("147 level records, but 0 follow"), "{e}");
    }
}
