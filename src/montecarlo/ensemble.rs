//! An ensemble of stars run in parallel (rayon, on a local thread pool), star by star, each on
//! its own stream; results are collected by star index, so any thread count gives the same bits.
//! A star range [start, end) can be run alone (for sharding a run across processes) and the
//! ranges concatenated in order.

use super::encounter::EncounterSampler;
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

/// A star's state at one output time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub kick_sum: f64,
    pub x: f64,
    pub escaped: bool,
    pub untrapped: bool,
}

/// One star's history at the output times and its final state.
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
