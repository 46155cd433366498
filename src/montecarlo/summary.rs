//! A run from its setup to what a user reads, in three steps:
//!
//! 1. [`Predictions::new`]: everything analytic (D_II of both kick models, the tidal quadrature,
//!    per-mass-bin D and encounter rates, the J Fokker-Planck escaped fraction), computed once per
//!    scenario before any star runs, never inside the reduction;
//! 2. [`run`] (or [`run_with_stars`]): the stars of a range, streamed into an
//!    [`EnsembleAccumulator`] (memory flat in stars; bit-identical for any thread count and any
//!    partition into contiguous star ranges merged with [`EnsembleAccumulator::merge`]);
//! 3. [`summarise`]: the accumulator and the predictions reduced to a [`RunSummary`], the
//!    measurements with standard errors and 68% intervals at every output time. Writers (JSON,
//!    HDF5, the table) only observe a [`RunSummary`].
//!
//! Internal units throughout.

use super::accumulate::{EnsembleAccumulator, FreeSeries};
use super::encounter::{Encounter, ExactSampler, decade_edges};
use super::ensemble::{self, EnsembleSpec, StarRow};
use super::hybrid::{HybridDiagnostics, HybridSampler, RunSampler, SamplerChoice};
use super::prediction::{InitialAction, libration_escaped_fraction};
use super::star::{Initial, Mode, StarDynamics, single_kick_threshold};
use super::statistics::{self, Counted, Estimate, Interval, NotAvailable, Stat, TimeSample};
use crate::diffusion;
use crate::diffusion::calibrated::calibrated_diffusion_coefficient;
use crate::diffusion::tidal::{self, TidalQuadrature};
use crate::resonance::Resonance;
use crate::subhalo::KickFrame;
use crate::subhalo::SubhaloPopulation;
use crate::subhalo::response::ResponseTable;
use std::ops::Range;

/// Everything that defines a run, in internal units.
#[derive(Clone, Debug)]
pub struct RunSetup {
    pub resonance: Resonance,
    pub population: SubhaloPopulation,
    pub kick: KickFrame,
    pub mode: Mode,
    pub spec: EnsembleSpec,
    pub steps_per_libration: u64,
    /// `[ensemble] sampler` and `weak_kick_limit`.
    pub sampler: SamplerChoice,
    /// `[subhaloes] response = "calibrated"`: the measured kick-response table (the hybrid
    /// sampler takes it for fixed-centre kicks only; the scenario refuses it otherwise); None:
    /// the impulse.
    pub response: Option<ResponseTable>,
}

impl RunSetup {
    /// The sampler of this run's encounter process: the exact one, or the hybrid split with
    /// weak sums over the run's pendulum step (whose construction runs its quadratures: about
    /// 0.05 s for fixed-centre kicks, 1-2 s for tidal ones; build it once per run).
    pub fn sampler(&self) -> RunSampler {
        match self.sampler {
            SamplerChoice::Exact => RunSampler::Exact(self.exact_sampler()),
            SamplerChoice::Hybrid { weak_kick_limit } => {
                RunSampler::Hybrid(Box::new(HybridSampler::with_response(
                    &self.resonance,
                    &self.population,
                    self.kick,
                    weak_kick_limit,
                    self.dynamics().max_step,
                    self.response.as_ref(),
                )))
            }
        }
    }

    /// The exact sampler of this run's encounter process.
    pub fn exact_sampler(&self) -> ExactSampler {
        let sampler = ExactSampler::new(&self.resonance, &self.population, self.kick);
        match &self.response {
            None => sampler,
            Some(table) => sampler.with_response(table.clone()),
        }
    }

    /// The analytic D of this run's kick model over [lo, hi]: impulse, or calibrated by the
    /// response table in the kick model's frame.
    pub fn analytic_diffusion(&self, lo: f64, hi: f64) -> f64 {
        match &self.response {
            None => analytic_diffusion(&self.resonance, &self.population, self.kick, lo, hi),
            Some(table) => calibrated_diffusion_coefficient(
                &self.resonance,
                &with_mass_range(&self.population, lo, hi),
                table,
                self.kick,
            ),
        }
    }

    /// The stars' dynamics: step tau_lib / steps_per_libration.
    pub fn dynamics(&self) -> StarDynamics {
        StarDynamics {
            mode: self.mode,
            pendulum: self.resonance.pendulum(),
            max_step: self.resonance.libration_period() / self.steps_per_libration as f64,
            single_kick_threshold: single_kick_threshold(self.resonance.half_width()),
        }
    }
}

/// One mass bin (a decade, clipped to the mass range).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassBin {
    pub mass_lo: f64,
    pub mass_hi: f64,
    /// <X_bin^2> / (2 t) at the last output time (its error needs 2 stars).
    pub d_measured: Stat<Estimate>,
    /// Its chi-squared 68% interval (`statistics::mean_square_ci68`; needs a kick from the bin)
    /// and the effective degrees of freedom nu of that chi-squared law
    /// (`statistics::effective_degrees_of_freedom`; needs a star).
    pub d_measured_ci68: Stat<Interval>,
    pub d_measured_degrees_of_freedom: Stat,
    /// The analytic D of this bin for the run's kick model.
    pub d_analytic: f64,
    /// Fisher's G2 of the per-star kick sums of this bin at the last time (0 if Gaussian; needs
    /// 4 stars and a spread) and the standard error G2 has for a Gaussian sample (~ sqrt(24/N)).
    pub excess_kurtosis: Stat<Estimate>,
    /// Gamma_bin x duration: the encounters a star expects from this bin over the run.
    pub expected_encounters_per_star: f64,
    /// Escaped stars whose largest single kick came from this bin.
    pub escaped_with_largest_kick_here: u64,
}

/// The analytic side of one mass bin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinPrediction {
    pub mass_lo: f64,
    pub mass_hi: f64,
    /// D of the run's kick model over [mass_lo, mass_hi] (tidal: standard quadrature).
    pub d_analytic: f64,
    /// Gamma over [mass_lo, mass_hi], per internal time.
    pub encounter_rate: f64,
}

/// Everything analytic about a run, computed once per scenario before the run (internal units).
#[derive(Clone, Debug, PartialEq)]
pub struct Predictions {
    /// The output times.
    pub times: Vec<f64>,
    /// D_II of the run's kick model over the mass range (the free series and the J-FP use it).
    pub d_analytic: f64,
    /// The paper's fixed-centre D_II (eq. `eq:diffusion`).
    pub d_analytic_fixed_centre: f64,
    /// The tidal D_II (standard quadrature).
    pub d_analytic_tidal: f64,
    /// |standard - fine| tidal quadrature: computed only for tidal runs, where the tidal D is the
    /// one used (the fine quadrature costs about half a second and only estimates this error).
    pub d_analytic_tidal_error: Option<f64>,
    pub half_width: f64,
    pub libration_period: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D) for the run's kick model.
    pub diffusion_time: f64,
    /// Delta = (4/pi) tau_lib / t_diff.
    pub diffusion_strength: f64,
    /// Gamma, per internal time.
    pub encounter_rate: f64,
    pub bins: Vec<BinPrediction>,
    /// The J Fokker-Planck escaped fraction at the output times; None in free mode.
    pub libration: Option<Vec<f64>>,
    /// Its numerical (resolution) error.
    pub libration_numerical_error: f64,
}

impl Predictions {
    pub fn new(setup: &RunSetup) -> Self {
        let res = &setup.resonance;
        let pop = &setup.population;
        let mf = &pop.mass_function;
        let times = setup.spec.output_times();
        let d_fixed = diffusion::diffusion_coefficient(res, pop, mf.mass_max);
        let d_tidal = tidal::diffusion_coefficient(res, pop, true, &TidalQuadrature::STANDARD);
        let d_tidal_error = (setup.kick == KickFrame::GalacticCentre).then(|| {
            (d_tidal - tidal::diffusion_coefficient(res, pop, true, &TidalQuadrature::FINE)).abs()
        });
        let d = match (&setup.response, setup.kick) {
            (Some(_), _) => setup.analytic_diffusion(mf.mass_min, mf.mass_max),
            (None, KickFrame::FixedCentre) => d_fixed,
            (None, KickFrame::GalacticCentre) => d_tidal,
        };
        let (libration, libration_numerical_error) = match setup.mode {
            Mode::Free => (None, 0.0),
            Mode::Pendulum => {
                let initial = match setup.spec.initial {
                    Initial::Centre => InitialAction::Centre,
                    Initial::Island => InitialAction::Uniform,
                    Initial::Orbit { amplitude } => {
                        InitialAction::At(amplitude * res.pendulum().separatrix_action())
                    }
                };
                let (esc, err) = libration_escaped_fraction(&res.pendulum(), d, initial, &times);
                (Some(esc), err)
            }
        };
        let bins = decade_edges(mf.mass_min, mf.mass_max)
            .windows(2)
            .map(|w| BinPrediction {
                mass_lo: w[0],
                mass_hi: w[1],
                d_analytic: setup.analytic_diffusion(w[0], w[1]),
                encounter_rate: pop.encounter_rate_between(res.radius, w[0], w[1]),
            })
            .collect();
        let half_width = res.half_width();
        let t_diff = diffusion::diffusion_time(half_width, d);
        Self {
            times,
            d_analytic: d,
            d_analytic_fixed_centre: d_fixed,
            d_analytic_tidal: d_tidal,
            d_analytic_tidal_error: d_tidal_error,
            half_width,
            libration_period: res.libration_period(),
            diffusion_time: t_diff,
            diffusion_strength: diffusion::diffusion_strength(res.libration_period(), t_diff),
            encounter_rate: pop.encounter_rate(res.radius),
            bins,
            libration,
            libration_numerical_error,
        }
    }

    /// What the accumulator averages over the stars: the free series with this D.
    pub fn free_series(&self) -> FreeSeries {
        FreeSeries {
            diffusion: self.d_analytic,
            half_width: self.half_width,
        }
    }
}

/// The reduced results of a run.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub seed: u64,
    pub stars: u64,
    pub mode: Mode,
    pub kick: KickFrame,
    pub encounters: u64,
    /// Gamma, per internal time.
    pub encounter_rate: f64,
    pub series: Vec<TimeSample>,
    /// 1 - S_free(t), walls at +-Delta I_half, averaged over the stars' initial x (NaN if the
    /// accumulator carries no free series).
    pub predicted_escaped_free: Vec<f64>,
    /// The J Fokker-Planck (slow-diffusion) escaped fraction; None in free mode (no pendulum).
    pub predicted_escaped_libration: Option<Vec<f64>>,
    /// Its numerical (resolution) error, not the error of the approximation.
    pub libration_numerical_error: f64,
    /// The analytic D_II of the run's kick model over the mass range.
    pub d_analytic: f64,
    /// The paper's fixed-centre D_II (eq. `eq:diffusion`).
    pub d_analytic_fixed_centre: f64,
    /// The tidal D_II (numerical integral) and its quadrature error (standard vs fine; computed
    /// only for tidal runs).
    pub d_analytic_tidal: f64,
    pub d_analytic_tidal_error: Option<f64>,
    pub half_width: f64,
    pub libration_period: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D) for the run's kick model.
    pub diffusion_time: f64,
    /// Delta = (4/pi) tau_lib / t_diff.
    pub diffusion_strength: f64,
    /// Of the escaped stars, the share whose escaping kick alone was >= the threshold (needs an
    /// escape), its binomial stderr, and its Clopper-Pearson 68% interval.
    pub single_kick_escape_share: Stat<Estimate>,
    pub single_kick_escape_share_ci68: Stat<Interval>,
    pub single_kick_threshold: f64,
    /// The ensemble's largest kick and the star that took it.
    pub largest_kick: Option<(u64, Encounter)>,
    pub bins: Vec<MassBin>,
    /// The hybrid sampler's split and checks (None for the exact sampler); `summarise` leaves it
    /// None, the caller that built the sampler fills it (`report::run::run_scenario`).
    pub hybrid: Option<HybridDiagnostics>,
}

fn with_mass_range(population: &SubhaloPopulation, lo: f64, hi: f64) -> SubhaloPopulation {
    let mut p = *population;
    p.mass_function.mass_min = lo;
    p.mass_function.mass_max = hi;
    p
}

/// The analytic D of `kick` over [lo, hi] (tidal: standard quadrature).
pub fn analytic_diffusion(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    kick: KickFrame,
    lo: f64,
    hi: f64,
) -> f64 {
    let p = with_mass_range(population, lo, hi);
    match kick {
        KickFrame::FixedCentre => {
            diffusion::diffusion_coefficient(resonance, &p, p.mass_function.mass_max)
        }
        KickFrame::GalacticCentre => {
            tidal::diffusion_coefficient(resonance, &p, true, &TidalQuadrature::STANDARD)
        }
    }
}

/// Run the stars of `range` (a sub-range of 0..setup.spec.stars, or all of it) on `threads`
/// worker threads (None: rayon's default) into one accumulator; `progress` is called once per
/// finished star. The same bits for any thread count; accumulators of adjacent ranges merge to
/// the bits of one run.
pub fn run(
    setup: &RunSetup,
    predictions: &Predictions,
    range: Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<EnsembleAccumulator, rayon::ThreadPoolBuildError> {
    run_inner(setup, predictions, range, threads, false, progress).map(|(a, _)| a)
}

/// [`run`], also keeping every star's final state (memory: [`StarRow::BYTES`] per star).
pub fn run_with_stars(
    setup: &RunSetup,
    predictions: &Predictions,
    range: Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<(EnsembleAccumulator, Vec<StarRow>), rayon::ThreadPoolBuildError> {
    run_inner(setup, predictions, range, threads, true, progress)
}

fn run_inner(
    setup: &RunSetup,
    predictions: &Predictions,
    range: Range<u64>,
    threads: Option<usize>,
    per_star: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<(EnsembleAccumulator, Vec<StarRow>), rayon::ThreadPoolBuildError> {
    let sampler = setup.sampler();
    run_sampled(
        setup,
        predictions,
        &sampler,
        range,
        threads,
        per_star,
        progress,
    )
}

/// [`run`] (with the per-star rows if `per_star`) with a sampler built once by the caller
/// (`setup.sampler()`), e.g. to report its diagnostics without building it twice.
pub fn run_sampled(
    setup: &RunSetup,
    predictions: &Predictions,
    sampler: &RunSampler,
    range: Range<u64>,
    threads: Option<usize>,
    per_star: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<(EnsembleAccumulator, Vec<StarRow>), rayon::ThreadPoolBuildError> {
    let dynamics = setup.dynamics();
    ensemble::accumulate_range(
        &setup.spec,
        &dynamics,
        sampler,
        Some(predictions.free_series()),
        range,
        threads,
        per_star,
        progress,
    )
}

/// Reduce a run's accumulator (all its stars, or any merged range of them) beside the
/// predictions. Pure: no prediction is computed here.
pub fn summarise(
    setup: &RunSetup,
    predictions: &Predictions,
    acc: &EnsembleAccumulator,
) -> RunSummary {
    let p = predictions;
    let series = acc.time_series();
    let predicted_free = acc
        .predicted_escaped_free()
        .unwrap_or_else(|| vec![f64::NAN; acc.times.len()]);
    let last = acc.per_time.last();
    let t_last = acc.times.last().copied().unwrap_or(f64::NAN);
    let duration = setup.spec.duration;
    let bins = p
        .bins
        .iter()
        .enumerate()
        .map(|(i, b)| {
            // no sums only without an output time or stars: then nothing of the bin is defined
            let sums = last
                .and_then(|a| a.bin_sums.get(i))
                .ok_or(NotAvailable::too_few(0, 1, Counted::Stars));
            MassBin {
                mass_lo: b.mass_lo,
                mass_hi: b.mass_hi,
                d_measured: sums.and_then(statistics::mean_square).map(|e| Estimate {
                    value: e.value / (2.0 * t_last),
                    stderr: e.stderr.map(|s| s / (2.0 * t_last)),
                }),
                d_measured_ci68: sums
                    .and_then(statistics::mean_square_ci68)
                    .map(|c| c.scaled(1.0 / (2.0 * t_last))),
                d_measured_degrees_of_freedom: sums.and_then(|p| {
                    if p.count == 0 {
                        Err(NotAvailable::too_few(0, 1, Counted::Stars))
                    } else {
                        Ok(statistics::effective_degrees_of_freedom(p))
                    }
                }),
                d_analytic: b.d_analytic,
                excess_kurtosis: sums.and_then(statistics::excess_kurtosis),
                expected_encounters_per_star: b.encounter_rate * duration,
                escaped_with_largest_kick_here: acc
                    .escaped_by_largest_kick_bin
                    .get(i)
                    .copied()
                    .unwrap_or(0),
            }
        })
        .collect();
    RunSummary {
        seed: setup.spec.seed,
        stars: acc.star_count(),
        mode: setup.mode,
        kick: setup.kick,
        encounters: acc.encounters,
        encounter_rate: p.encounter_rate,
        series,
        predicted_escaped_free: predicted_free,
        predicted_escaped_libration: p.libration.clone(),
        libration_numerical_error: p.libration_numerical_error,
        d_analytic: p.d_analytic,
        d_analytic_fixed_centre: p.d_analytic_fixed_centre,
        d_analytic_tidal: p.d_analytic_tidal,
        d_analytic_tidal_error: p.d_analytic_tidal_error,
        half_width: p.half_width,
        libration_period: p.libration_period,
        diffusion_time: p.diffusion_time,
        diffusion_strength: p.diffusion_strength,
        single_kick_escape_share: statistics::fraction(
            acc.single_kick_escapes,
            acc.escaped,
            Counted::Escapes,
        ),
        single_kick_escape_share_ci68: statistics::clopper_pearson_ci68(
            acc.single_kick_escapes,
            acc.escaped,
            Counted::Escapes,
        ),
        single_kick_threshold: single_kick_threshold(p.half_width),
        largest_kick: acc.largest_kick,
        bins,
        hybrid: None,
    }
}
