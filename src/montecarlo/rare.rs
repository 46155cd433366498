//! Rare events: the encounter Monte Carlo conditioned on the number of
//! encounters of a rare class C (a mass range and an impact-parameter range, e.g.
//! M >= 1e9 M_sun within b < 5 kpc), so that "how likely is one close massive subhalo to erase a
//! star" is answered with a small relative error instead of from the few stars that happen to
//! meet one.
//!
//! # The decomposition (exact)
//! The encounters form a Poisson process on time x (M, u, direction, b_vec) with the intensity of
//! `encounter/mod.rs`. Restricted to C it is a Poisson process of rate
//! lambda = Gamma(mass_min <= M <= mass_max) (b_max,C^2 - b_min,C^2) / b_max^2
//! ([`RareClass::rate`]; b_vec is uniform on the disc of radius b_max independently of M and u,
//! eq. `eq:dGamma`), independent of the process on the complement of C. So, with
//! N_C ~ Poisson(lambda T) the number of class encounters in the run's [0, T],
//! P(escape by t) = sum_k Pois(k; lambda T) P(escape by t | N_C = k), at every t <= T.
//! Given N_C = k, the class encounters are k independent draws of the class's conditional law at
//! k independent times uniform on [0, T] (a Poisson process conditioned on its count), and the
//! rest of the process is the process on the complement, which is the full process thinned by
//! dropping every encounter in C (deterministic thinning of a Poisson process is the process on
//! the complement). The run estimates P(escape | k) for each k of a list by an ensemble of stars
//! that each get exactly k forced class encounters ([`StarState::force_encounters`]) on top of
//! the thinned process ([`WithoutClass`]), and recombines them with the Poisson weights. The ks
//! not in the list miss at most their Poisson mass (P(escape | k) <= 1): [`PoissonWeights::missing`]
//! is that bound on the truncation error (the tail beyond the largest k when the list is 0..K).
//!
//! The class's conditional law ([`ClassSampler`]): M from dN/dM S(M) restricted to
//! [mass_min, mass_max] ([`MassSampler`]), u from the flux-weighted law u f(u) / <u>
//! ([`FluxSpeedSampler`]), both independent of b as in the full process; direction from the Fisher
//! law; b_vec uniform on the annulus b_min <= |b_vec| < b_max of the plane perpendicular to u,
//! by rejection from the disc of radius b_max (exact; acceptance 1 - (b_min/b_max)^2). Direction
//! and kick by [`ExactSampler::kick_on_disc`], the exact sampler's own code (so a calibrated
//! response scales a forced kick as it scales a sampled one).
//!
//! With the hybrid sampler the thinning is applied to its strong encounters, which is exact only
//! if every class encounter is strong, b < b*(M, u) (else the weak Gaussian sums would still hold
//! class encounters). b*(M, u) is non-decreasing in M and non-increasing in u (`montecarlo::hybrid`), and
//! the hybrid samples strong encounters up to u_top = v_* + 12 sigma (it drops the rest, a
//! fraction below 1e-31), so the condition is b*(mass_min, u_top) >= b_max,C
//! ([`strong_set_radius`]); the scenario refuses a class that fails it, naming `[rare_events]`
//! and `ensemble.weak_kick_limit` and the largest limit that holds. We chose the refusal over
//! removing the class's weak part from the weak variance (which would need a second quadrature
//! of the weak set, per decade, restricted to the class): lowering the limit only costs more
//! strong draws. At the default limit 0.02 the fiducial class M >= 1e9 M_sun within 5 kpc fails
//! (a 1e9 M_sun subhalo faster than ~920 km/s kicks by less than 0.02 Delta I_half even at b = 0);
//! it holds for limits <= 6.9e-3, and `scenarios/rare_events.toml` uses 0.005.
//! Class encounters faster than u_top are in the forced draws and in lambda but not in the
//! hybrid's process: the same < 1e-31 approximation as the hybrid's own.
//!
//! # Random streams and draw order
//! Star i of the ensemble for k uses the ordinary stream `star_stream(seed, i)` exactly as an
//! unconditioned run (the same star indices for every k: the ordinary draws are common to the
//! ensembles, which correlates them; the recombination's error accounts for it, below), and
//! draws its class encounters from the separate stream [`class_stream`] (seed, i, k):
//! for j = 1..k: U (time t_j = U T), the mass draws of [`MassSampler`] (class range), the speed
//! draws of [`FluxSpeedSampler`], then the draws of [`ExactSampler::kick_on_disc`] on the disc of
//! radius b_max,C, repeated until |b| >= b_min,C. The k events are then applied in time order.
//!
//! # The recombination's error
//! The ensembles share the stars' ordinary streams, so their escape indicators E_i^k are
//! correlated across k. Per star, Y_i = sum_k w_k E_i^k; the recombination is the mean of Y over
//! the stars (independent), and its standard error is the sample standard deviation of Y over
//! sqrt(N), computed from the joint counts n_kk' (stars escaped in both ensembles k and k'),
//! sum_i Y_i^2 = sum_kk' w_k w_k' n_kk' ([`RareAccumulator`] keeps them per output time).

use super::encounter::{Encounter, EncounterSampler, ExactSampler};
use super::ensemble::EnsembleSpec;
use super::hybrid::WeakBoundary;
use super::star::{StarDynamics, StarState};
use super::statistics::{Counted, Estimate, NotAvailable};
use crate::resonance::Resonance;
use crate::rng::{Pcg64, splitmix64, star_stream};
use crate::subhalo::SubhaloPopulation;
use crate::subhalo::samplers::{FluxSpeedSampler, MassSampler};
use rand::{Rng, RngExt};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use statrs::distribution::{Discrete, DiscreteCDF, Poisson};
use std::ops::Range;

/// A class of encounters: mass_min <= M <= mass_max (M_sun) and impact_min <= |b| < impact_max
/// (kpc), any speed and direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RareClass {
    pub mass_min: f64,
    pub mass_max: f64,
    pub impact_min: f64,
    pub impact_max: f64,
}

impl RareClass {
    /// Is `e` in the class?
    #[inline]
    pub fn contains(&self, e: &Encounter) -> bool {
        e.mass >= self.mass_min
            && e.mass <= self.mass_max
            && e.impact_parameter >= self.impact_min
            && e.impact_parameter < self.impact_max
    }

    /// lambda, class encounters per internal time unit for a star at `radius` (module docs):
    /// Gamma(mass_min..mass_max) (b_max,C^2 - b_min,C^2) / b_max^2.
    pub fn rate(&self, population: &SubhaloPopulation, radius: f64) -> f64 {
        let b = population.max_impact_parameter;
        let area = (self.impact_max.powi(2) - self.impact_min.powi(2)) / (b * b);
        population.encounter_rate_between(radius, self.mass_min, self.mass_max) * area
    }
}

/// The process of `inner` with the class removed by thinning: every event in the class is a
/// rejected proposal (`None`: no kick, not counted). The weak part (hybrid) is left as it is:
/// it holds no class encounter when [`strong_set_radius`] >= the class's b_max.
#[derive(Clone, Copy, Debug)]
pub struct WithoutClass<'a, S> {
    pub inner: &'a S,
    pub class: RareClass,
}

impl<S: EncounterSampler> EncounterSampler for WithoutClass<'_, S> {
    #[inline]
    fn rate(&self) -> f64 {
        self.inner.rate()
    }

    /// An encounter of the thinned process (the inner one's, repeated while in the class).
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        loop {
            let e = self.inner.sample(rng);
            if !self.class.contains(&e) {
                return e;
            }
        }
    }

    #[inline]
    fn mass_bin_edges(&self) -> &[f64] {
        self.inner.mass_bin_edges()
    }

    #[inline]
    fn next_event<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Encounter> {
        self.inner
            .next_event(rng)
            .filter(|e| !self.class.contains(e))
    }

    #[inline]
    fn weak_variance_rate(&self) -> f64 {
        self.inner.weak_variance_rate()
    }

    #[inline]
    fn add_weak_sums<R: Rng + ?Sized>(&self, rng: &mut R, dt: f64, bin_sums: &mut [f64]) -> f64 {
        self.inner.add_weak_sums(rng, dt, bin_sums)
    }
}

/// The class's conditional law (module docs) and the forced encounters of a star.
#[derive(Clone, Debug)]
pub struct ClassSampler {
    pub class: RareClass,
    mass: MassSampler,
    speed: FluxSpeedSampler,
    exact: ExactSampler,
}

impl ClassSampler {
    /// `exact` is the run's exact sampler (its kick code and response).
    pub fn new(class: RareClass, population: &SubhaloPopulation, exact: ExactSampler) -> Self {
        let mut mf = population.mass_function;
        mf.mass_min = class.mass_min;
        mf.mass_max = class.mass_max;
        let v = &population.velocities;
        Self {
            class,
            mass: MassSampler::new(&mf),
            speed: FluxSpeedSampler::new(v.star_speed, v.sigma),
            exact,
        }
    }

    /// One class encounter.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        let mass = self.mass.sample(rng);
        let u = self.speed.sample(rng);
        loop {
            let e = self.exact.kick_on_disc(rng, mass, u, self.class.impact_max);
            if e.impact_parameter >= self.class.impact_min {
                return e;
            }
        }
    }

    /// The `k` class encounters of star `star` of a run with `seed` and duration `duration`
    /// (internal time): (time, encounter), in draw order (module docs).
    pub fn forced(&self, seed: u64, star: u64, k: u64, duration: f64) -> Vec<(f64, Encounter)> {
        let mut rng = class_stream(seed, star, k);
        (0..k)
            .map(|_| {
                let t = rng.random::<f64>() * duration;
                (t, self.sample(&mut rng))
            })
            .collect()
    }
}

/// A tag that keeps the class streams apart from the ordinary ones ("rare" in ASCII).
const CLASS_STREAM_TAG: u64 = 0x7261_7265;

/// The stream of the forced class encounters of star `star` in the ensemble for count `k`:
/// `star_stream(s_k, star)` with s_k = splitmix64(splitmix64(seed) ^ splitmix64(TAG + k)),
/// TAG = 0x72617265 (`crate::rng` derives the PCG state from s_k and the increment from the
/// star, so for a given k the stars' streams are distinct, and they are unrelated to the ordinary
/// streams of `seed`).
pub fn class_stream(seed: u64, star: u64, k: u64) -> Pcg64 {
    let s = splitmix64(splitmix64(seed) ^ splitmix64(CLASS_STREAM_TAG.wrapping_add(k)));
    star_stream(s, star)
}

/// b*(mass_min, u_top) of the hybrid's split with L = `weak_kick_limit` x Delta I_half (kpc):
/// the smallest strong-disc radius over the class (module docs). The class lies in the strong
/// set iff this is >= its b_max.
pub fn strong_set_radius(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    kick: crate::subhalo::KickFrame,
    weak_kick_limit: f64,
    class: &RareClass,
) -> f64 {
    let exact = ExactSampler::new(resonance, population, kick);
    let boundary = WeakBoundary::new(
        kick,
        population.profile,
        exact.kick_scale(),
        weak_kick_limit * resonance.half_width(),
        resonance.radius,
        population.max_impact_parameter,
    );
    // the top of the hybrid's strong speed table (`HybridSampler::new`)
    let v = &population.velocities;
    let u_top = v.star_speed + 12.0 * v.sigma;
    boundary.radius(class.mass_min, u_top)
}

/// Pois(k; mu) for each k of a list, and the Poisson mass of the counts not in it.
#[derive(Clone, Debug, PartialEq)]
pub struct PoissonWeights {
    pub mean: f64,
    pub weights: Vec<f64>,
    /// sum over k not in the list of Pois(k; mu): the tail beyond the largest k plus any gaps,
    /// an upper bound on |P(escape) - recombination| (P(escape | k) <= 1).
    pub missing: f64,
}

impl PoissonWeights {
    /// The weights of `counts` (distinct) for mean `mean` > 0.
    pub fn new(mean: f64, counts: &[u64]) -> Self {
        let p = Poisson::new(mean).expect("a finite Poisson mean > 0");
        let weights: Vec<f64> = counts.iter().map(|&k| p.pmf(k)).collect();
        let top = counts.iter().copied().max().unwrap_or(0);
        // the tail from the survival function (no cancellation), plus the gaps below the top
        let gaps: f64 = (0..=top)
            .filter(|k| !counts.contains(k))
            .map(|k| p.pmf(k))
            .sum();
        let tail = if counts.is_empty() { 1.0 } else { p.sf(top) };
        Self {
            mean,
            weights,
            missing: tail + gaps,
        }
    }
}

/// The ensembles' escaped and untrapped counts for a contiguous range of stars: per output time
/// the K x K matrices (row-major, K = number of counts) of stars escaped (untrapped) in both the
/// ensemble of counts[a] and of counts[b] (diagonal: in a); integers, so merging adjacent ranges
/// in any grouping gives the same bits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RareAccumulator {
    pub stars: Range<u64>,
    pub counts: Vec<u64>,
    pub times: Vec<f64>,
    pub escaped: Vec<Vec<u64>>,
    pub untrapped: Vec<Vec<u64>>,
    /// Per ensemble: all encounters applied (sampled and forced).
    pub encounters: Vec<u64>,
}

impl RareAccumulator {
    pub fn new(counts: &[u64], times: &[f64]) -> Self {
        let n = counts.len();
        Self {
            stars: 0..0,
            counts: counts.to_vec(),
            times: times.to_vec(),
            escaped: vec![vec![0; n * n]; times.len()],
            untrapped: vec![vec![0; n * n]; times.len()],
            encounters: vec![0; n],
        }
    }

    pub fn star_count(&self) -> u64 {
        self.stars.end - self.stars.start
    }

    /// Add the accumulator of the adjacent range that follows (or precedes) this one.
    pub fn merge(&mut self, other: &Self) -> Result<(), super::accumulate::MergeError> {
        use super::accumulate::MergeError;
        if self.counts != other.counts || self.times != other.times {
            return Err(MergeError::Incompatible {
                what: "counts or output times",
            });
        }
        if other.stars.is_empty() {
            return Ok(());
        }
        if self.stars.is_empty() {
            *self = other.clone();
            return Ok(());
        }
        self.stars = if self.stars.end == other.stars.start {
            self.stars.start..other.stars.end
        } else if other.stars.end == self.stars.start {
            other.stars.start..self.stars.end
        } else {
            return Err(MergeError::NotAdjacent {
                a: self.stars.clone(),
                b: other.stars.clone(),
            });
        };
        for (a, b) in self.escaped.iter_mut().zip(&other.escaped) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        for (a, b) in self.untrapped.iter_mut().zip(&other.untrapped) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        for (a, b) in self.encounters.iter_mut().zip(&other.encounters) {
            *a += b;
        }
        Ok(())
    }

    /// Record one star: `flags[a][t]` = (escaped, untrapped) in ensemble a at output time t.
    fn record(&mut self, index: u64, flags: &[Vec<(bool, bool)>], encounters: &[u64]) {
        let n = self.counts.len();
        for (t, (escaped, untrapped)) in self
            .escaped
            .iter_mut()
            .zip(self.untrapped.iter_mut())
            .enumerate()
        {
            for a in 0..n {
                for b in 0..n {
                    let (ea, ua) = flags[a][t];
                    let (eb, ub) = flags[b][t];
                    escaped[a * n + b] += u64::from(ea && eb);
                    untrapped[a * n + b] += u64::from(ua && ub);
                }
            }
        }
        for (acc, e) in self.encounters.iter_mut().zip(encounters) {
            *acc += e;
        }
        self.stars = if self.stars.is_empty() {
            index..index + 1
        } else {
            self.stars.start..index + 1
        };
    }

    /// Stars escaped (untrapped if `untrapped`) in ensemble `a` by output time `t`.
    pub fn count(&self, t: usize, a: usize, untrapped: bool) -> u64 {
        let n = self.counts.len();
        let m = if untrapped {
            &self.untrapped
        } else {
            &self.escaped
        };
        m[t][a * n + a]
    }

    /// sum_a w_a p_a at output time `t` and its standard error from the joint counts (module
    /// docs): the sample variance of Y_i = sum_a w_a E_i^a over the stars, divided by N.
    pub fn recombined(&self, t: usize, weights: &[f64], untrapped: bool) -> Estimate {
        let n = self.counts.len();
        let stars = self.star_count() as f64;
        let m = if untrapped {
            &self.untrapped[t]
        } else {
            &self.escaped[t]
        };
        let mean: f64 = (0..n)
            .map(|a| weights[a] * m[a * n + a] as f64)
            .sum::<f64>()
            / stars;
        let mut sum_sq = 0.0;
        for a in 0..n {
            for b in 0..n {
                sum_sq += weights[a] * weights[b] * m[a * n + b] as f64;
            }
        }
        // the sample variance of Y needs 2 stars
        let stderr = if stars > 1.0 {
            let variance = ((sum_sq - stars * mean * mean) / (stars - 1.0)).max(0.0);
            Ok((variance / stars).sqrt())
        } else {
            Err(NotAvailable::too_few(self.star_count(), 2, Counted::Stars))
        };
        Estimate {
            value: mean,
            stderr,
        }
    }
}

/// The conditioned ensembles of stars `range` (one per count of `counts`; every star index runs
/// in each) on `threads` worker threads (None: rayon's default), `progress` called once per star
/// and count. `sampler` is the run's sampler; it is thinned by the class here. The same bits for
/// any thread count.
#[allow(clippy::too_many_arguments)]
pub fn run_range<S: EncounterSampler + Sync>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    sampler: &S,
    class: &ClassSampler,
    counts: &[u64],
    range: Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<RareAccumulator, rayon::ThreadPoolBuildError> {
    let thinned = WithoutClass {
        inner: sampler,
        class: class.class,
    };
    run_conditioned(
        spec, dynamics, &thinned, class, counts, range, threads, progress,
    )
}

/// [`run_range`] with `process` as the ordinary process as it is (not thinned here): the
/// decomposition needs [`WithoutClass`]; the unthinned process double-counts the class (the
/// control of `cli/tests/cli/rare_events.rs`).
#[allow(clippy::too_many_arguments)]
pub fn run_conditioned<S: EncounterSampler + Sync>(
    spec: &EnsembleSpec,
    dynamics: &StarDynamics,
    process: &S,
    class: &ClassSampler,
    counts: &[u64],
    range: Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<RareAccumulator, rayon::ThreadPoolBuildError> {
    let times = spec.output_times();
    let empty = || RareAccumulator::new(counts, &times);
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    Ok(pool.install(|| {
        range
            .into_par_iter()
            .fold(empty, |mut acc, i| {
                let mut flags = Vec::with_capacity(counts.len());
                let mut encounters = Vec::with_capacity(counts.len());
                for &k in counts {
                    let mut star = StarState::new(spec.seed, i, spec.initial, dynamics, process);
                    star.force_encounters(class.forced(spec.seed, i, k, spec.duration));
                    let mut row = Vec::with_capacity(times.len());
                    for &t in &times {
                        star.advance_to(t, dynamics, process);
                        row.push((star.escaped, star.untrapped));
                    }
                    flags.push(row);
                    encounters.push(star.encounters);
                    progress();
                }
                acc.record(i, &flags, &encounters);
                acc
            })
            .reduce(empty, |mut a, b| {
                a.merge(&b)
                    .expect("rayon reduces adjacent star ranges of one run");
                a
            })
    }))
}
