//! The time-aware MDP (docs/architecture.md §12): state = (time bin, cell, layer, observation).
//!
//! * **Bins.** `time.horizon_h / time.bin_h` bins of `bin_h` hours; bin `b` covers
//!   `[epoch + b·bin_h, epoch + (b+1)·bin_h)`. The epoch (UTC of the start of bin 0) is `time.epoch`, or
//!   the first valid time of the wind.
//! * **Per-bin transitions.** Bin `b`'s MDP is the static [`Mdp`] (transitions, rewards, observation
//!   masses: Eq. 14–22) built on the wind at the bin's **centre**, `epoch + (b + ½)·bin_h`
//!   ([`TimedWind::model_at`]). Bins whose interpolated mean winds are identical share one MDP (a static
//!   wind builds one).
//! * **The clock.** A hop of expected duration δt̂ hours (Eq. 17) advances the clock by
//!   `x = δt̂ / bin_h` bins; it lands in bin `b + k` with probability `1 − (x − k)` and in `b + k + 1`
//!   with probability `x − k`, `k = ⌊x⌋` ([`advance`]), so the expected advance is exactly `x` bins:
//!   `k·(1 − f) + (k + 1)·f = k + f = x`. The time within a bin is not part of the state.

use super::Mdp;
use crate::grid::Geometry;
use crate::scenario::{Objective, Scenario};
use crate::wind::timed::{TimedWind, TimedWindError};
use chrono::{DateTime, Duration, Utc};

/// The time bins of a plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeBins {
    /// UTC start of bin 0.
    pub epoch: DateTime<Utc>,
    /// Length of one bin, hours.
    pub bin_h: f64,
    /// Number of bins.
    pub bins: usize,
}

impl TimeBins {
    /// The bins of `scenario`'s `[time]` section (the defaults when it has none) for the wind `wind`: the
    /// epoch is `time.epoch`, or the first valid time of the wind (`validate` requires `time.epoch` for an
    /// undated source).
    pub fn new(scenario: &Scenario, wind: &TimedWind) -> TimeBins {
        let spec = scenario.time.clone().unwrap_or_default();
        let epoch = spec.epoch_time().ok().flatten().or_else(|| wind.times.first().copied()).unwrap_or_default();
        TimeBins { epoch, bin_h: spec.bin_h, bins: spec.bins() }
    }

    /// `epoch + hours`, to the millisecond.
    pub fn at_h(&self, hours: f64) -> DateTime<Utc> {
        self.epoch + Duration::milliseconds((hours * 3_600_000.0).round() as i64)
    }

    /// The time whose wind bin `b`'s transitions use: the bin's centre, `epoch + (b + ½)·bin_h`.
    pub fn centre(&self, b: usize) -> DateTime<Utc> {
        self.at_h((b as f64 + 0.5) * self.bin_h)
    }

    /// Length of one bin, seconds.
    pub fn bin_s(&self) -> f64 {
        self.bin_h * 3600.0
    }
}

/// Where a hop takes the clock: `bins` whole bins further with probability `1 − p_next`, one more with
/// probability `p_next`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Advance {
    /// `k = ⌊δt̂ / bin_h⌋`.
    pub bins: usize,
    /// `δt̂ / bin_h − k`, in `[0, 1)`.
    pub p_next: f64,
}

/// The split rule of the module doc for a hop of `hop_h` expected hours and bins of `bin_h` hours.
#[inline]
pub fn advance(hop_h: f64, bin_h: f64) -> Advance {
    let x = (hop_h / bin_h).max(0.0);
    let k = x.floor();
    Advance { bins: k as usize, p_next: x - k }
}

/// The per-bin MDPs of a time-aware plan, shared between bins of identical wind.
#[derive(Clone, Debug)]
pub struct TimedMdp {
    /// The bins.
    pub bins: TimeBins,
    /// The distinct MDPs.
    mdps: Vec<Mdp>,
    /// Per bin, the index of its MDP in `mdps`.
    of_bin: Vec<usize>,
}

impl TimedMdp {
    /// Builds the MDP of every bin on the wind at its centre time (module doc); bins whose mean winds are
    /// identical share one. A centre outside the wind's valid times is [`TimedWindError::OutOfSpan`].
    pub fn build(
        scenario: &Scenario,
        geometry: &Geometry,
        wind: &TimedWind,
        objective: Objective,
        bins: TimeBins,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<TimedMdp, TimedWindError> {
        // Every bin's wind first: an out-of-span bin is refused before any MDP is built.
        let means: Vec<_> = (0..bins.bins).map(|b| wind.means_at(bins.centre(b))).collect::<Result<_, _>>()?;
        let mut distinct: Vec<usize> = Vec::new(); // the first bin of each distinct MDP
        let mut of_bin = Vec::with_capacity(bins.bins);
        for m in &means {
            match distinct.iter().position(|&first| &means[first] == m) {
                Some(i) => of_bin.push(i),
                None => {
                    of_bin.push(distinct.len());
                    distinct.push(of_bin.len() - 1);
                }
            }
        }
        let mut mdps = Vec::with_capacity(distinct.len());
        for &first in &distinct {
            let model = wind.model_at(bins.centre(first))?;
            mdps.push(Mdp::build(scenario, geometry, &model, objective, None));
            if let Some(bar) = progress {
                bar.inc(1);
            }
        }
        Ok(TimedMdp { bins, mdps, of_bin })
    }

    /// The MDP of bin `b`.
    pub fn mdp(&self, b: usize) -> &Mdp {
        &self.mdps[self.of_bin[b]]
    }

    /// How many distinct MDPs the bins share.
    pub fn distinct(&self) -> usize {
        self.mdps.len()
    }

    /// Per bin, the index of its MDP among the distinct ones (bins with the same index share it).
    pub fn mdp_index(&self) -> &[usize] {
        &self.of_bin
    }

    /// Static states per bin.
    pub fn states(&self) -> usize {
        self.mdps[0].states()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_rule_keeps_the_expected_elapsed_time_exact() {
        // By hand: 0.3 h in 1 h bins stays with 0.7, moves one bin with 0.3; 2.5 h in 1 h bins moves 2
        // or 3 bins with 0.5 each; 0.75 h in 0.5 h bins is 1.5 bins; 3 h in 1 h bins is exactly 3.
        assert_eq!(advance(0.3, 1.0), Advance { bins: 0, p_next: 0.3 });
        assert_eq!(advance(2.5, 1.0), Advance { bins: 2, p_next: 0.5 });
        assert_eq!(advance(0.75, 0.5), Advance { bins: 1, p_next: 0.5 });
        assert_eq!(advance(3.0, 1.0), Advance { bins: 3, p_next: 0.0 });
        for (hop_h, bin_h) in [(0.3, 1.0), (2.5, 1.0), (0.1, 0.25), (7.77, 2.0), (15.6, 1.0), (0.0, 1.0)] {
            let a = advance(hop_h, bin_h);
            assert!((0.0..1.0).contains(&a.p_next));
            let expected_bins = a.bins as f64 * (1.0 - a.p_next) + (a.bins + 1) as f64 * a.p_next;
            assert!((expected_bins * bin_h - hop_h).abs() < 1e-12, "{hop_h} h in {bin_h} h bins: {a:?}");
        }
    }

    #[test]
    fn bins_use_the_wind_at_their_centre() {
        let wind = TimedWind {
            times: vec!["2010-06-01T00:00:00Z".parse().unwrap()],
            means: vec![vec![]],
            sources: vec![],
            kappa: 1.0,
            rho: 0.0,
        };
        let mut s = crate::test_support::small(3, 1, [1, 1], [0, 1]);
        s.time = Some(crate::scenario::TimeSpec { bin_h: 0.5, horizon_h: 3.0, ..Default::default() });
        let bins = TimeBins::new(&s, &wind);
        assert_eq!(bins.bins, 6);
        assert_eq!(bins.bin_s(), 1800.0);
        assert_eq!(crate::wind::grib2::rfc3339(bins.epoch), "2010-06-01T00:00:00Z");
        assert_eq!(crate::wind::grib2::rfc3339(bins.centre(0)), "2010-06-01T00:15:00Z");
        assert_eq!(crate::wind::grib2::rfc3339(bins.centre(5)), "2010-06-01T02:45:00Z");
    }
}
