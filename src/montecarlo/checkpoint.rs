//! A run that can stop and continue: the whole ensemble held in memory as
//! serialisable per-star states, advanced epoch by epoch of simulated time, so that its state
//! can be saved between epochs (`output::checkpoint`) and a resumed run ends with the bits of an
//! uninterrupted one.
//!
//! # Design: time-major epochs
//! `ensemble::accumulate_range` runs star-major: each star from t = 0 to the end, then the next;
//! its state lives only inside a worker. A checkpoint of that loop would hold the finished
//! prefix only and restart the stars in flight. Here instead every star of the run is a
//! [`Flight`] (its [`StarState`], which holds its `Pcg64` stream, and its initial (theta, x)),
//! and the run is a [`RunState`]: all the flights, in star order, and an accumulator of what they
//! have recorded so far. One epoch advances every star over the next output times up to the
//! epoch's end ([`RunState::advance`]), recording each into the accumulator as the star-major run
//! does. A checkpoint is then exactly what the issue asks: every star's state and stream, the
//! accumulators, and how far each star has got (`Flight::reached`).
//!
//! Why time-major rather than saving finished star blocks: the saved state is the run's own state
//! at a moment of simulated time, `--checkpoint-every-gyr X` means what it says (simulated time
//! between saves), a signal can stop the run within one star's epoch and save every star where it
//! is, and no work is redone on resume. The price is memory that grows with the stars (below).
//!
//! # Bit-identity with the star-major run
//! - A star is advanced only between output times, `StarState::advance_to(t_k)` for k in order,
//!   exactly the calls `ensemble::accumulate_star` makes; epoch ends are output times (the epoch
//!   length is rounded up to the next output time, [`epoch_ends`]). Splitting a span at another
//!   time would change the number and length of the pendulum steps, hence the bits.
//! - A star's draws come only from its own stream, in its own order; which thread advances it
//!   and when does not matter, and the stream's state is saved and restored bit for bit
//!   (`rand_pcg` serialises it).
//! - The accumulator's per-time sums are exact (`accumulate.rs`), so recording time by time
//!   across stars rather than star by star gives the same values: worker accumulators of an
//!   epoch are added with `EnsembleAccumulator::merge_per_time`. The per-star closing
//!   (`finish_star`: the per-run totals, the free-survival average, the largest kick with ties to
//!   the lowest index) is done at the end, in star order, by contiguous blocks merged in order as
//!   in `accumulate_range`.
//! - Tested end to end in `cli/tests/cli/checkpoints.rs` (SIGKILL mid-run, resume, every dataset and
//!   attribute compared with an uninterrupted run), and here against `accumulate_range`.
//!
//! # Memory
//! [`bytes_per_star`]: `size_of::<Flight>()` plus the star's per-mass-bin sums on the heap and an
//! allocator header: 208 + 8 x bins + 16 bytes, 264 bytes with the fiducial 5 mass bins, so 1e6
//! stars hold ~0.26 GB, and a save builds its columns (8 x (21 + bins) bytes a star) beside them
//! for the time of the write (measured peak: ~0.5 kB per star, docs/large_runs.md "Checkpoints"). `erasure run --checkpoint` prints the estimate and refuses a run that would not
//! fit in the memory available.

use super::accumulate::{EnsembleAccumulator, FreeSeries};
use super::encounter::EncounterSampler;
use super::ensemble::{EnsembleSpec, StarRow};
use super::star::{StarDynamics, StarState};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One star in flight in a time-major (checkpointed) run: its [`StarState`] between output
/// times, with what the run needs to resume it; a checkpoint stores one per star.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    /// Initial (theta, x), kept for the free-survival average and the per-star row.
    pub initial: (f64, f64),
    /// How many output times the star has recorded: it is at `times[reached - 1]` (t = 0 if 0).
    pub reached: usize,
    pub state: StarState,
}

/// The whole state of a time-major run (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct RunState {
    /// Stars 0..N, `flights[i].state.index == i`.
    pub flights: Vec<Flight>,
    /// The records of every star's first `reached` output times; no star closed yet (its star
    /// range is empty until [`RunState::finish`]).
    pub records: EnsembleAccumulator,
}

/// The approximate memory one star of a [`RunState`] holds, bytes, with `bins` mass bins.
pub fn bytes_per_star(bins: usize) -> usize {
    std::mem::size_of::<Flight>() + 8 * bins + 16
}

/// The indices into `times` (exclusive ends: `times[e - 1]` is the epoch's last output time)
/// of the epochs of `every` internal time units: each ends at the first output time at least
/// `every` after the previous end (t = 0 first); the last ends at the last output time. `every`
/// <= 0 or not finite: one epoch.
pub fn epoch_ends(times: &[f64], every: f64) -> Vec<usize> {
    let mut ends = Vec::new();
    let mut start = 0.0;
    for (k, &t) in times.iter().enumerate() {
        let last = k + 1 == times.len();
        if last || (every.is_finite() && every > 0.0 && t >= start + every * (1.0 - 1e-12)) {
            ends.push(k + 1);
            start = t;
        }
    }
    ends
}

impl RunState {
    /// Every star of `spec` at t = 0 (drawn in parallel on the current rayon pool; each star's
    /// initial draws are its own stream's, as in the star-major run).
    pub fn new<S: EncounterSampler + Sync>(
        spec: &EnsembleSpec,
        dynamics: &StarDynamics,
        sampler: &S,
        free_series: Option<FreeSeries>,
    ) -> Self {
        let flights = (0..spec.stars)
            .into_par_iter()
            .map(|i| {
                let state = StarState::new(spec.seed, i, spec.initial, dynamics, sampler);
                Flight {
                    initial: (state.theta, state.x),
                    reached: 0,
                    state,
                }
            })
            .collect();
        let records =
            EnsembleAccumulator::new(&spec.output_times(), sampler.mass_bin_edges(), free_series);
        Self { flights, records }
    }

    /// The output times recorded by every star (the run's progress: all stars are at least at
    /// `times[reached - 1]`).
    pub fn reached(&self) -> usize {
        self.flights.iter().map(|f| f.reached).min().unwrap_or(0)
    }

    /// Every star at the last output time?
    pub fn is_complete(&self) -> bool {
        self.reached() == self.records.times.len()
    }

    /// Advance every star that has not reached output time `end` (exclusive index into the
    /// times) to it, recording each output time on the way, on the current rayon pool.
    /// `stop` is asked before each star: once it says true the remaining stars are left where
    /// they are (a consistent state: each star records how far it got). `progress(n)` is called
    /// after each star with the number of output times it advanced. Returns whether every star
    /// got to `end`.
    pub fn advance<S: EncounterSampler + Sync>(
        &mut self,
        end: usize,
        dynamics: &StarDynamics,
        sampler: &S,
        stop: &(dyn Fn() -> bool + Sync),
        progress: &(dyn Fn(u64) + Sync),
    ) -> bool {
        let end = end.min(self.records.times.len());
        let template = EnsembleAccumulator::new(
            &self.records.times,
            &self.records.mass_bin_edges,
            self.records.free_series,
        );
        let times = &self.records.times;
        let empty = || (template.clone(), true);
        let (records, all) = self
            .flights
            .par_iter_mut()
            .fold(empty, |(mut acc, all), f| {
                if f.reached >= end {
                    return (acc, all);
                }
                if stop() {
                    return (acc, false);
                }
                let from = f.reached;
                for (k, &t) in times.iter().enumerate().take(end).skip(from) {
                    let s = &mut f.state;
                    s.advance_to(t, dynamics, sampler);
                    acc.record(k, s.kick_sum, &s.bin_sums, s.escaped, s.untrapped);
                }
                f.reached = end;
                progress((end - from) as u64);
                (acc, all)
            })
            .reduce(empty, |(mut a, x), (b, y)| {
                a.merge_per_time(&b)
                    .expect("accumulators of one run's output times and mass bins");
                (a, x && y)
            });
        self.records
            .merge_per_time(&records)
            .expect("accumulators of one run's output times and mass bins");
        all
    }

    /// Close the run (every star at the last output time): the accumulator of all the stars,
    /// bit-identical to `ensemble::accumulate_range` over 0..N, and the per-star rows if
    /// `per_star` (star order).
    pub fn finish(&self, per_star: bool) -> (EnsembleAccumulator, Vec<StarRow>) {
        assert!(self.is_complete(), "finish() needs every star at the end");
        let empty = || {
            (
                EnsembleAccumulator::new(
                    &self.records.times,
                    &self.records.mass_bin_edges,
                    self.records.free_series,
                ),
                Vec::new(),
            )
        };
        // contiguous blocks reduced in order (as in accumulate_range): adjacent star ranges
        let (mut closed, rows) = self
            .flights
            .par_iter()
            .fold(empty, |(mut acc, mut rows), f| {
                acc.finish_star(f.initial.1, &f.state);
                if per_star {
                    rows.push(StarRow::new(f.initial, &f.state));
                }
                (acc, rows)
            })
            .reduce(empty, |(mut a, mut ra), (b, rb)| {
                a.merge(&b)
                    .expect("rayon reduces adjacent star ranges of one run");
                ra.extend(rb);
                (a, ra)
            });
        closed
            .merge_per_time(&self.records)
            .expect("accumulators of one run's output times and mass bins");
        (closed, rows)
    }

    /// Is this a state `spec` (with these mass-bin edges and free series) could be in? Every
    /// star in order with index = position, each at the output time it has reached, with the
    /// right number of mass-bin sums, the escape time set exactly when it has escaped; the
    /// records valid for the stars that reached each time (`validate_records`). A state read
    /// from a checkpoint is checked with this before the run continues from it.
    pub fn validate(
        &self,
        spec: &EnsembleSpec,
        mass_bin_edges: &[f64],
        free_series: Option<FreeSeries>,
    ) -> Result<(), String> {
        let times = spec.output_times();
        if self.flights.len() as u64 != spec.stars {
            return Err(format!(
                "{} stars held, the scenario's [ensemble] stars is {}",
                self.flights.len(),
                spec.stars
            ));
        }
        let bins = mass_bin_edges.len().saturating_sub(1);
        let mut recorded = vec![0u64; times.len()];
        for (i, f) in self.flights.iter().enumerate() {
            let s = &f.state;
            let fail = |what: String| Err(format!("star {i}: {what}"));
            if s.index != i as u64 {
                return fail(format!("its index is {}", s.index));
            }
            if f.reached > times.len() {
                return fail(format!(
                    "it has reached output time {} of {}",
                    f.reached,
                    times.len()
                ));
            }
            let t = if f.reached == 0 {
                0.0
            } else {
                times[f.reached - 1]
            };
            if s.time.to_bits() != t.to_bits() {
                return fail(format!(
                    "its time is {} but it has recorded {} output times (t = {t})",
                    s.time, f.reached
                ));
            }
            if s.bin_sums.len() != bins {
                return fail(format!(
                    "{} mass-bin sums for {bins} mass bins",
                    s.bin_sums.len()
                ));
            }
            if s.escaped != s.escape_time.is_some() || (s.escaped_by_single_kick && !s.escaped) {
                return fail("its escape flags disagree".into());
            }
            recorded[..f.reached].iter_mut().for_each(|n| *n += 1);
        }
        if self.records.star_count() != 0 {
            return Err("the records have closed stars".into());
        }
        self.records
            .validate_records(&times, mass_bin_edges, free_series, &recorded)
            .map_err(|e| format!("the accumulator: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn epochs_end_at_output_times() {
        let times = [0.25, 0.5, 0.75, 1.0];
        assert_eq!(epoch_ends(&times, 0.5), vec![2, 4]);
        assert_eq!(epoch_ends(&times, 0.3), vec![2, 4]);
        assert_eq!(epoch_ends(&times, 0.1), vec![1, 2, 3, 4]);
        assert_eq!(epoch_ends(&times, 5.0), vec![4]);
        assert_eq!(epoch_ends(&times, 0.0), vec![4]);
        assert_eq!(epoch_ends(&times, f64::NAN), vec![4]);
    }
}
