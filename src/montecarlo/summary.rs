//! A run's results reduced to what a user reads: the measurements with standard errors at every
//! output time beside the analytic D_II and both predictions. Writers (JSON, HDF5, the table)
//! only observe a [`RunSummary`]. Internal units throughout.

use super::encounter::{Encounter, EncounterSampler, ExactSampler, KickModel, decade_edges};
use super::ensemble::{EnsembleSpec, StarRecord};
use super::hybrid::{HybridDiagnostics, HybridSampler, RunSampler, SamplerChoice};
use super::prediction::{InitialAction, free_survival, libration_escaped_fraction};
use super::star::{Initial, Mode, StarDynamics, single_kick_threshold};
use super::statistics::{self, Estimate, TimeSample};
use super::tidal::{self, TidalQuadrature};
use crate::diffusion;
use crate::resonance::Resonance;
use crate::subhalo::SubhaloPopulation;

/// Everything that defines a run, in internal units.
#[derive(Clone, Debug)]
pub struct RunSetup {
    pub resonance: Resonance,
    pub population: SubhaloPopulation,
    pub kick: KickModel,
    pub mode: Mode,
    pub spec: EnsembleSpec,
    pub steps_per_libration: u64,
    /// `[ensemble] sampler` and `weak_kick_limit`.
    pub sampler: SamplerChoice,
}

impl RunSetup {
    /// The sampler of this run's encounter process: the exact one, or the hybrid split with
    /// weak sums over the run's pendulum step (whose construction runs its quadratures: about
    /// 0.05 s for fixed-centre kicks, 1-2 s for tidal ones; build it once per run).
    pub fn sampler(&self) -> RunSampler {
        match self.sampler {
            SamplerChoice::Exact => RunSampler::Exact(self.exact_sampler()),
            SamplerChoice::Hybrid { weak_kick_limit } => {
                RunSampler::Hybrid(Box::new(HybridSampler::new(
                    &self.resonance,
                    &self.population,
                    self.kick,
                    weak_kick_limit,
                    self.dynamics().max_step,
                )))
            }
        }
    }

    /// The exact sampler of this run's encounter process.
    pub fn exact_sampler(&self) -> ExactSampler {
        ExactSampler::new(&self.resonance, &self.population, self.kick)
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
    /// <X_bin^2> / (2 t) at the last output time.
    pub d_measured: Estimate,
    /// The analytic D of this bin for the run's kick model.
    pub d_analytic: f64,
    /// Excess kurtosis of the per-star kick sums of this bin at the last time (0 if Gaussian,
    /// standard error ~ sqrt(24/N)).
    pub excess_kurtosis: f64,
}

/// The reduced results of a run.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub seed: u64,
    pub stars: u64,
    pub mode: Mode,
    pub kick: KickModel,
    pub encounters: u64,
    /// Gamma, per internal time.
    pub encounter_rate: f64,
    pub series: Vec<TimeSample>,
    /// 1 - S_free(t), walls at +-Delta I_half, averaged over the stars' initial x.
    pub predicted_escaped_free: Vec<f64>,
    /// The J Fokker-Planck (slow-diffusion) escaped fraction; None in free mode (no pendulum).
    pub predicted_escaped_libration: Option<Vec<f64>>,
    /// Its numerical (resolution) error, not the error of the approximation.
    pub libration_numerical_error: f64,
    /// The analytic D_II of the run's kick model over the mass range.
    pub d_analytic: f64,
    /// The paper's fixed-centre D_II (eq. `eq:diffusion`).
    pub d_analytic_fixed_centre: f64,
    /// The tidal D_II (numerical integral) and its quadrature error (standard vs fine).
    pub d_analytic_tidal: f64,
    pub d_analytic_tidal_error: f64,
    pub half_width: f64,
    pub libration_period: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D) for the run's kick model.
    pub diffusion_time: f64,
    /// Delta = (4/pi) tau_lib / t_diff.
    pub diffusion_strength: f64,
    pub single_kick_escape_share: Estimate,
    pub single_kick_threshold: f64,
    /// The ensemble's largest kick and the star that took it.
    pub largest_kick: Option<(u64, Encounter)>,
    pub bins: Vec<MassBin>,
    /// The hybrid sampler's split and checks (None for the exact sampler); `summarise` leaves it
    /// None, the caller that built the sampler fills it (`commands::run::run_scenario`).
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
    kick: KickModel,
    lo: f64,
    hi: f64,
) -> f64 {
    let p = with_mass_range(population, lo, hi);
    match kick {
        KickModel::FixedCentre => {
            diffusion::diffusion_coefficient(resonance, &p, p.mass_function.mass_max)
        }
        KickModel::Tidal => {
            tidal::diffusion_coefficient(resonance, &p, true, &TidalQuadrature::STANDARD)
        }
    }
}

/// Reduce the records of a whole run (stars in order) and compute the predictions.
pub fn summarise(setup: &RunSetup, records: &[StarRecord]) -> RunSummary {
    let res = &setup.resonance;
    let pop = &setup.population;
    let times = setup.spec.output_times();
    let series = statistics::time_series(records, &times);
    let mf = &pop.mass_function;
    let d_fixed = diffusion::diffusion_coefficient(res, pop, mf.mass_max);
    let d_tidal = tidal::diffusion_coefficient(res, pop, true, &TidalQuadrature::STANDARD);
    let d_tidal_fine = tidal::diffusion_coefficient(res, pop, true, &TidalQuadrature::FINE);
    let d = match setup.kick {
        KickModel::FixedCentre => d_fixed,
        KickModel::Tidal => d_tidal,
    };
    let half_width = res.half_width();
    let predicted_free = times
        .iter()
        .map(|&t| {
            let s: f64 = records
                .iter()
                .map(|r| free_survival(d, half_width, r.initial.1, t))
                .sum();
            1.0 - s / records.len() as f64
        })
        .collect();
    let (libration, lib_err) = match setup.mode {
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
    let last = times.len() - 1;
    let t_last = times[last];
    let edges = decade_edges(mf.mass_min, mf.mass_max);
    let measured = statistics::bin_diffusion(records, last, t_last);
    let kurtosis = statistics::bin_kurtosis(records, last);
    let bins = edges
        .windows(2)
        .enumerate()
        .map(|(i, w)| MassBin {
            mass_lo: w[0],
            mass_hi: w[1],
            d_measured: measured[i],
            d_analytic: analytic_diffusion(res, pop, setup.kick, w[0], w[1]),
            excess_kurtosis: kurtosis[i],
        })
        .collect();
    let t_diff = diffusion::diffusion_time(half_width, d);
    // the physical encounter rate (a hybrid sampler's rate() is that of its strong proposals)
    let sampler_rate = setup.exact_sampler().rate();
    RunSummary {
        seed: setup.spec.seed,
        stars: records.len() as u64,
        mode: setup.mode,
        kick: setup.kick,
        encounters: statistics::total_encounters(records),
        encounter_rate: sampler_rate,
        series,
        predicted_escaped_free: predicted_free,
        predicted_escaped_libration: libration,
        libration_numerical_error: lib_err,
        d_analytic: d,
        d_analytic_fixed_centre: d_fixed,
        d_analytic_tidal: d_tidal,
        d_analytic_tidal_error: (d_tidal - d_tidal_fine).abs(),
        half_width,
        libration_period: res.libration_period(),
        diffusion_time: t_diff,
        diffusion_strength: diffusion::diffusion_strength(res.libration_period(), t_diff),
        single_kick_escape_share: statistics::single_kick_escape_share(records),
        single_kick_threshold: single_kick_threshold(half_width),
        largest_kick: statistics::largest_kick(records),
        bins,
        hybrid: None,
    }
}
