//! The streaming reduction of an ensemble: everything the summary needs, in a
//! mergeable, serialisable accumulator whose size does not depend on the number of stars or
//! encounters.
//!
//! Per output time t_k: the count and exact power sums (p = 1..4) of the per-star kick sums X and
//! of each mass bin's X_bin; the escaped and untrapped counts; and sum_i S_free(D, Delta I_half,
//! x_i, t_k), the free-diffusion survival of star i's initial x (the free-series prediction
//! averaged over the stars; D computed once before the run). Per run: the escaped count at the
//! end, of which escaped by a single kick; per mass bin, how many escaped stars took their largest
//! kick there; the largest kick with its star; total encounters; the star range covered.
//!
//! Bit-identity. Every floating sum is an [`ExactSum`], the counts are integers, and the largest
//! kick is the largest |Delta I| with ties to the lowest star index; so the accumulator of a star
//! range is one value whatever the thread count or the partition of the range, and
//! [`EnsembleAccumulator::merge`] of the accumulators of [0, a) and [a, N) equals, bit for bit,
//! the accumulator of [0, N). Merging is refused (a typed error) unless the two cover adjacent
//! star ranges of the same output times, mass bins and free-series parameters, so a missing or
//! overlapping part of a sharded run cannot pass unnoticed.
//!
//! Memory: (times) x (mass bins + 1) power sums of 4 exact sums of 67 limbs, ~2.2 KiB each: for
//! 32 output times and 5 mass decades about 0.45 MiB per accumulator, one per worker thread.

use super::encounter::{Encounter, mass_bin};
use super::ensemble::StarRecord;
use super::exact_sum::ExactSum;
use super::star::StarState;
use super::statistics::{PowerSums, TimeSample, larger_kick};
use crate::diffusion::free_diffusion_survival;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The free-diffusion prediction the accumulator averages over the stars' initial x: D
/// (action^2 per internal time, the run's analytic D_II) and the wall position Delta I_half.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FreeSeries {
    pub diffusion: f64,
    pub half_width: f64,
}

/// The accumulators of one output time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeAccumulator {
    /// Power sums of X, the per-star sum of every kick up to this time.
    pub kick_sums: PowerSums,
    /// Power sums of X_bin, the per-star sum of the kicks of each mass bin.
    pub bin_sums: Vec<PowerSums>,
    pub escaped: u64,
    pub untrapped: u64,
    /// sum_i S_free(D, Delta I_half, x_i(0), t) (only with a [`FreeSeries`]).
    pub free_survival: ExactSum,
}

/// Why two accumulators cannot be merged.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MergeError {
    #[error("the star ranges {a:?} and {b:?} are not adjacent (a part is missing or overlaps)")]
    NotAdjacent { a: Range<u64>, b: Range<u64> },
    #[error("the accumulators come from runs with different {what}")]
    Incompatible { what: &'static str },
}

/// Everything a run's summary needs, for a contiguous range of stars (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleAccumulator {
    /// The stars accumulated (empty: none yet).
    pub stars: Range<u64>,
    /// The output times, internal units.
    pub times: Vec<f64>,
    /// The mass-bin edges, M_sun.
    pub mass_bin_edges: Vec<f64>,
    pub free_series: Option<FreeSeries>,
    pub per_time: Vec<TimeAccumulator>,
    /// Stars escaped by the last time, and of those, escaped by one kick >= the threshold.
    pub escaped: u64,
    pub single_kick_escapes: u64,
    /// Per mass bin: escaped stars whose largest kick came from that bin.
    pub escaped_by_largest_kick_bin: Vec<u64>,
    /// The largest |Delta I| of the range and its star (ties: the lowest index).
    pub largest_kick: Option<(u64, Encounter)>,
    pub encounters: u64,
}

impl EnsembleAccumulator {
    /// An empty accumulator for these output times and mass-bin edges.
    pub fn new(times: &[f64], mass_bin_edges: &[f64], free_series: Option<FreeSeries>) -> Self {
        let bins = mass_bin_edges.len().saturating_sub(1);
        let empty = TimeAccumulator {
            kick_sums: PowerSums::new(),
            bin_sums: vec![PowerSums::new(); bins],
            escaped: 0,
            untrapped: 0,
            free_survival: ExactSum::new(),
        };
        Self {
            stars: 0..0,
            times: times.to_vec(),
            mass_bin_edges: mass_bin_edges.to_vec(),
            free_series,
            per_time: vec![empty; times.len()],
            escaped: 0,
            single_kick_escapes: 0,
            escaped_by_largest_kick_bin: vec![0; bins],
            largest_kick: None,
            encounters: 0,
        }
    }

    /// Number of stars accumulated.
    pub fn star_count(&self) -> u64 {
        self.stars.end - self.stars.start
    }

    /// Record one star's state at output time `k` (its kick sums and flags then).
    pub fn record(
        &mut self,
        k: usize,
        kick_sum: f64,
        bin_sums: &[f64],
        escaped: bool,
        untrapped: bool,
    ) {
        let t = &mut self.per_time[k];
        t.kick_sums.add(kick_sum);
        for (acc, &x) in t.bin_sums.iter_mut().zip(bin_sums) {
            acc.add(x);
        }
        t.escaped += escaped as u64;
        t.untrapped += untrapped as u64;
    }

    /// Close star `last.index` (which must follow the range accumulated so far), recorded at
    /// every output time with [`record`](Self::record): its final state and initial x.
    pub fn finish_star(&mut self, initial_x: f64, last: &StarState) {
        let i = last.index;
        if self.star_count() == 0 {
            self.stars = i..i + 1;
        } else {
            assert_eq!(
                i, self.stars.end,
                "stars must be accumulated in index order"
            );
            self.stars.end += 1;
        }
        if let Some(f) = self.free_series {
            for (acc, &t) in self.per_time.iter_mut().zip(&self.times) {
                acc.free_survival.add(free_diffusion_survival(
                    f.diffusion,
                    f.half_width,
                    initial_x,
                    t,
                ));
            }
        }
        if last.escaped {
            self.escaped += 1;
            self.single_kick_escapes += last.escaped_by_single_kick as u64;
            if !self.escaped_by_largest_kick_bin.is_empty() {
                self.escaped_by_largest_kick_bin
                    [mass_bin(&self.mass_bin_edges, last.largest_kick.mass)] += 1;
            }
        }
        self.largest_kick = larger_kick(self.largest_kick, Some((i, last.largest_kick)));
        self.encounters += last.encounters;
    }

    /// Add the stars of `other`, whose range must be adjacent to this one's (either side).
    pub fn merge(&mut self, other: &Self) -> Result<(), MergeError> {
        self.compatible(other)?;
        if other.star_count() == 0 {
            return Ok(());
        }
        if self.star_count() == 0 {
            *self = other.clone();
            return Ok(());
        }
        if self.stars.end == other.stars.start {
            self.stars.end = other.stars.end;
        } else if other.stars.end == self.stars.start {
            self.stars.start = other.stars.start;
        } else {
            return Err(MergeError::NotAdjacent {
                a: self.stars.clone(),
                b: other.stars.clone(),
            });
        }
        self.add_per_time(other);
        self.escaped += other.escaped;
        self.single_kick_escapes += other.single_kick_escapes;
        for (a, b) in self
            .escaped_by_largest_kick_bin
            .iter_mut()
            .zip(&other.escaped_by_largest_kick_bin)
        {
            *a += b;
        }
        self.largest_kick = larger_kick(self.largest_kick, other.largest_kick);
        self.encounters += other.encounters;
        Ok(())
    }

    /// Add only the per-output-time sums of `other` (the power sums of X and X_bin, the escaped
    /// and untrapped counts, the free survival), leaving the star range and the per-run totals
    /// alone. This is the reduction of the time-major driver (`montecarlo::checkpoint`), whose
    /// stars [`record`](Self::record) their output times epoch by epoch into accumulators with
    /// no star closed yet, and are closed with [`finish_star`](Self::finish_star) only at the
    /// end. The sums are exact, so the order of the records changes no bit.
    pub fn merge_per_time(&mut self, other: &Self) -> Result<(), MergeError> {
        self.compatible(other)?;
        self.add_per_time(other);
        Ok(())
    }

    /// Same output times (bits), mass bins (bits) and free-series parameters?
    fn compatible(&self, other: &Self) -> Result<(), MergeError> {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        if !same(&self.times, &other.times) {
            return Err(MergeError::Incompatible {
                what: "output times",
            });
        }
        if !same(&self.mass_bin_edges, &other.mass_bin_edges) {
            return Err(MergeError::Incompatible { what: "mass bins" });
        }
        if self.free_series != other.free_series {
            return Err(MergeError::Incompatible {
                what: "free-series parameters (D_II or Delta I_half)",
            });
        }
        Ok(())
    }

    fn add_per_time(&mut self, other: &Self) {
        for (a, b) in self.per_time.iter_mut().zip(&other.per_time) {
            a.kick_sums.merge(&b.kick_sums);
            for (x, y) in a.bin_sums.iter_mut().zip(&b.bin_sums) {
                x.merge(y);
            }
            a.escaped += b.escaped;
            a.untrapped += b.untrapped;
            a.free_survival.merge(&b.free_survival);
        }
    }

    /// Is this an accumulator this run could have made? The output times and mass-bin edges
    /// (bits) and the free-series parameters must be the run's, every per-time and per-bin
    /// vector must have the length they imply, and the counts must be consistent with the
    /// recorded stars. `recorded[k]` is the number of stars recorded at output time k: for a
    /// closed accumulator (a part, a run) every star of `stars` at every time, see
    /// [`validate`](Self::validate); for the time-major driver's records, the stars that have
    /// reached time k. An accumulator read from a file (a part, a checkpoint) is checked with
    /// this before it is merged or summarised, so a forged or mismatched one is refused with a
    /// message instead of being merged into nonsense or making an index panic.
    pub fn validate_records(
        &self,
        times: &[f64],
        mass_bin_edges: &[f64],
        free_series: Option<FreeSeries>,
        recorded: &[u64],
    ) -> Result<(), String> {
        let run = Self::new(times, mass_bin_edges, free_series);
        self.compatible(&run).map_err(|e| e.to_string())?;
        let bins = run.escaped_by_largest_kick_bin.len();
        if self.per_time.len() != times.len() || recorded.len() != times.len() {
            return Err(format!(
                "{} per-time accumulators for {} output times",
                self.per_time.len(),
                times.len()
            ));
        }
        if self.escaped_by_largest_kick_bin.len() != bins {
            return Err(format!(
                "{} largest-kick mass bins for {bins} mass bins",
                self.escaped_by_largest_kick_bin.len()
            ));
        }
        if self.stars.start > self.stars.end {
            return Err(format!("a backwards star range {:?}", self.stars));
        }
        for (k, (a, &n)) in self.per_time.iter().zip(recorded).enumerate() {
            if a.bin_sums.len() != bins {
                return Err(format!(
                    "output time {k}: {} mass-bin sums for {bins} mass bins",
                    a.bin_sums.len()
                ));
            }
            if a.kick_sums.count != n || a.bin_sums.iter().any(|b| b.count != n) {
                return Err(format!(
                    "output time {k}: {} kick sums recorded, {n} stars should be",
                    a.kick_sums.count
                ));
            }
            if a.escaped > n || a.untrapped > n {
                return Err(format!(
                    "output time {k}: {} escaped, {} untrapped of {n} stars",
                    a.escaped, a.untrapped
                ));
            }
        }
        let closed = self.star_count();
        if self.escaped > closed
            || self.single_kick_escapes > self.escaped
            || (bins > 0 && self.escaped_by_largest_kick_bin.iter().sum::<u64>() != self.escaped)
        {
            return Err(format!(
                "{} escaped ({} by a single kick, {} by largest-kick bin) of {closed} stars",
                self.escaped,
                self.single_kick_escapes,
                self.escaped_by_largest_kick_bin.iter().sum::<u64>()
            ));
        }
        if let Some((star, _)) = self.largest_kick
            && !self.stars.contains(&star)
        {
            return Err(format!(
                "the largest kick's star {star} is outside the stars {:?}",
                self.stars
            ));
        }
        Ok(())
    }

    /// [`validate_records`](Self::validate_records) for a closed accumulator: every star of its
    /// range recorded at every output time, and the escaped count at the last time equal to the
    /// stars escaped by the end (a star never un-escapes).
    pub fn validate(
        &self,
        times: &[f64],
        mass_bin_edges: &[f64],
        free_series: Option<FreeSeries>,
    ) -> Result<(), String> {
        let n = self.star_count();
        self.validate_records(times, mass_bin_edges, free_series, &vec![n; times.len()])?;
        if let Some(last) = self.per_time.last()
            && last.escaped != self.escaped
        {
            return Err(format!(
                "{} stars escaped at the last output time but {} by the end",
                last.escaped, self.escaped
            ));
        }
        if (n > 0) != self.largest_kick.is_some() {
            return Err(format!(
                "{n} stars but {} largest kick",
                if self.largest_kick.is_some() {
                    "a"
                } else {
                    "no"
                }
            ));
        }
        Ok(())
    }

    /// The accumulator of collected per-star records (stars in order, consecutive indices).
    pub fn from_records(
        records: &[StarRecord],
        times: &[f64],
        mass_bin_edges: &[f64],
        free_series: Option<FreeSeries>,
    ) -> Self {
        let mut acc = Self::new(times, mass_bin_edges, free_series);
        for r in records {
            for (k, s) in r.snapshots.iter().enumerate() {
                acc.record(k, s.kick_sum, &r.bin_sums[k], s.escaped, s.untrapped);
            }
            acc.finish_star(r.initial.1, &r.last);
        }
        acc
    }

    /// The measurements at every output time.
    pub fn time_series(&self) -> Vec<TimeSample> {
        // empty without stars: no measurement at any time is defined then (`TimeSample::new`)
        self.times
            .iter()
            .zip(&self.per_time)
            .filter_map(|(&t, a)| TimeSample::new(t, &a.kick_sums, a.escaped, a.untrapped).ok())
            .collect()
    }

    /// 1 - <S_free(t)> over the stars at every output time (None without a [`FreeSeries`] or
    /// stars).
    pub fn predicted_escaped_free(&self) -> Option<Vec<f64>> {
        self.free_series?;
        let n = self.star_count();
        if n == 0 {
            return None;
        }
        Some(
            self.per_time
                .iter()
                .map(|a| 1.0 - a.free_survival.to_f64() / n as f64)
                .collect(),
        )
    }
}
