//! An ensemble of stars run in parallel (rayon, on a local thread pool), star by star, each on
//! its own stream.
//!
//! Two ways to reduce it:
//! - [`accumulate_range`] (what `erasure run` uses): each star streams its state at the output
//!   times into an [`EnsembleAccumulator`] and is dropped, so memory is flat in stars and in
//!   encounters; worker accumulators are merged exactly (`accumulate.rs`), so any thread count and
//!   any partition of the stars into contiguous ranges give the same bits. Per-star final rows
//!   ([`StarRow`]) are kept only when asked for.
//! - [`run_range`]: every star's [`StarRecord`] (its state at every output time) collected by star
//!   index, for tests that look at individual stars.
//!
//! A star range [start, end) can be run alone (for sharding a run across processes) and the
//! results merged (accumulators) or concatenated (records) in order.

use super::accumulate::{EnsembleAccumulator, FreeSeries};
use super::encounter::{Encounter, EncounterSampler};
use super::star::{Initial, StarDynamics, StarState};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// What to run: internal time units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnsembleSpec {
    pub seed: u64,
    pub stars: u64,
    pub initial: Initial,
    pub duration: f64,
    pub output_interval: f64,
}

impl EnsembleSpec {
    /// The output times: k * interval for k = 1, 2, ... below the duration, then the duration.
    pub fn output_times(&self) -> Vec<f64> {
        output_times(self.duration, self.output_interval)
    }
}

/// k * interval (k >= 1) up to `duration`, which is always the last time.
pub fn output_times(duration: f64, interval: f64) -> Vec<f64> {
    let mut times = Vec::new();
    let mut k = 1u64;
    loop {
        let t = k as f64 * interval;
        if t >= duration * (1.0 - 1e-12) {
            break;
        }
        times.push(t);
        k += 1;
    }
    times.push(duration);
    times
}

/// One star sampled at one output time: an entry of a [`StarRecord`]'s history, from which the
/// time series of the run's statistics are built.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub kick_sum: f64,
    /// Libration angle from the stable point, wrapped to (-pi, pi] (`StarState::theta`).
    pub theta: f64,
    pub x: f64,
    pub escaped: bool,
    pub untrapped: bool,
}

/// The record kept per star by a star-major run ([`run_star`]): its history at the output times
/// ([`Snapshot`]s and per-bin kick sums) and its final [`StarState`], reduced into the run's
/// accumulator in star order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StarRecord {
    /// Initial (theta, x).
    pub initial: (f64, f64),
    pub snapshots: Vec<Snapshot>,
    /// Per-mass-bin kick sums at each output time.
    pub bin_sums: Vec<Vec<f64>>,
    pub last: StarState,
}

/// Run star `index` through all output times.
pub fn run_star<S: EncounterSampler>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    index: u64,
) -> StarRecord {
    let mut star = StarState::new(spec.seed, index, spec.initial, dynamics, sampler);
    let initial = (star.theta, star.x);
    let times = spec.output_times();
    let mut snapshots = Vec::with_capacity(times.len());
    let mut bin_sums = Vec::with_capacity(times.len());
    for &t in &times {
        star.advance_to(t, dynamics, sampler);
        snapshots.push(Snapshot {
            kick_sum: star.kick_sum,
            theta: star.theta,
            x: star.x,
            escaped: star.escaped,
            untrapped: star.untrapped,
        });
        bin_sums.push(star.bin_sums.clone());
    }
    StarRecord {
        initial,
        snapshots,
        bin_sums,
        last: star,
    }
}

/// The row written per star: a star's final state as the HDF5 `/stars/` group of
/// `erasure run --per-star` holds it (internal units), made from its final [`StarState`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StarRow {
    pub index: u64,
    /// Initial (theta, x).
    pub initial: (f64, f64),
    pub theta: f64,
    pub x: f64,
    pub kick_sum: f64,
    pub escaped: bool,
    pub escape_time: Option<f64>,
    pub escaped_by_single_kick: bool,
    pub untrapped: bool,
    pub encounters: u64,
    pub largest_kick: Encounter,
}

impl StarRow {
    pub(crate) fn new(initial: (f64, f64), s: &StarState) -> Self {
        Self {
            index: s.index,
            initial,
            theta: s.theta,
            x: s.x,
            kick_sum: s.kick_sum,
            escaped: s.escaped,
            escape_time: s.escape_time,
            escaped_by_single_kick: s.escaped_by_single_kick,
            untrapped: s.untrapped,
            encounters: s.encounters,
            largest_kick: s.largest_kick,
        }
    }

    /// Bytes held per star while a `--per-star` run collects its rows (the rows are kept in star
    /// order until the file is written).
    pub const BYTES: usize = std::mem::size_of::<StarRow>();
}

/// Run star `index` through all output times, streaming its state into `acc`; returns its
/// initial (theta, x) and its final state.
pub fn accumulate_star<S: EncounterSampler>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    index: u64,
    acc: &mut EnsembleAccumulator,
) -> ((f64, f64), StarState) {
    let mut star = StarState::new(spec.seed, index, spec.initial, dynamics, sampler);
    let initial = (star.theta, star.x);
    for k in 0..acc.times.len() {
        star.advance_to(acc.times[k], dynamics, sampler);
        acc.record(
            k,
            star.kick_sum,
            &star.bin_sums,
            star.escaped,
            star.untrapped,
        );
    }
    acc.finish_star(initial.1, &star);
    (initial, star)
}

/// The stars of `range` on `threads` worker threads (None: rayon's default), reduced into one
/// accumulator (bit-identical for any thread count), with the per-star rows in star order if
/// `per_star` (else an empty vector). `free_series` is the free-diffusion prediction to average
/// over the stars' initial x (computed once, before the run). `progress` is called once per
/// finished star, from any thread.
#[allow(clippy::too_many_arguments)]
pub fn accumulate_range<S: EncounterSampler + Sync>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    free_series: Option<FreeSeries>,
    range: Range<u64>,
    threads: Option<usize>,
    per_star: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<(EnsembleAccumulator, Vec<StarRow>), rayon::ThreadPoolBuildError> {
    let times = spec.output_times();
    let edges = sampler.mass_bin_edges().to_vec();
    let empty = || {
        (
            EnsembleAccumulator::new(&times, &edges, free_series),
            Vec::new(),
        )
    };
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    Ok(pool.install(|| {
        range
            .into_par_iter()
            .fold(empty, |(mut acc, mut rows), i| {
                let (initial, last) = accumulate_star(spec, dynamics, sampler, i, &mut acc);
                if per_star {
                    rows.push(StarRow::new(initial, &last));
                }
                progress();
                (acc, rows)
            })
            .reduce(empty, |(mut a, mut ra), (b, rb)| {
                // rayon folds contiguous pieces and reduces neighbours in order, so the ranges
                // are adjacent; the sums are exact, so the grouping changes no bit
                a.merge(&b)
                    .expect("rayon reduces adjacent star ranges of one run");
                ra.extend(rb);
                (a, ra)
            })
    }))
}

/// Run the stars in `range` on `threads` worker threads (None: rayon's default), calling
/// `progress` once per finished star (from any thread). Returned in star order.
pub fn run_range<S: EncounterSampler + Sync>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    range: Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StarRecord>, rayon::ThreadPoolBuildError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    Ok(pool.install(|| {
        range
            .into_par_iter()
            .map(|i| {
                let r = run_star(spec, dynamics, sampler, i);
                progress();
                r
            })
            .collect()
    }))
}

/// The whole ensemble, stars 0..spec.stars.
pub fn run<S: EncounterSampler + Sync>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StarRecord>, rayon::ThreadPoolBuildError> {
    run_range(spec, dynamics, sampler, 0..spec.stars, threads, progress)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_times_end_at_the_duration() {
        assert_eq!(output_times(1.0, 0.25), vec![0.25, 0.5, 0.75, 1.0]);
        assert_eq!(
            output_times(1.0, 0.3),
            vec![0.3, 0.6, 0.8999999999999999, 1.0]
        );
        assert_eq!(output_times(1.0, 2.0), vec![1.0]);
    }
}
