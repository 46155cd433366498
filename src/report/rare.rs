//! The rare-event report of `erasure run` with a `[rare_events]` section (issue 9 item 6,
//! `montecarlo::rare`): P(escape | k) and P(untrapped | k) at every output time with their
//! Clopper-Pearson 68% intervals, the class rate and expected count lambda T, the Poisson
//! weights, and the recombination sum_k Pois(k; lambda T) P(escape | k) with its standard error
//! and the truncation bound, beside the unconditioned run's escaped fraction. External units,
//! unit-suffixed names; the text table, the `--json` key `rare_events` and the HDF5 group
//! `/rare_events` (`output::rare_events`) are views of [`RareEventsReport`].

use super::ReportError;
use crate::montecarlo::rare::{self, ClassSampler, PoissonWeights, RareAccumulator};
use crate::montecarlo::statistics;
use crate::montecarlo::summary::{RunSetup, RunSummary};
use crate::scenario::RareEventsConfig;
use crate::units;
use serde::Serialize;

/// One conditioned ensemble: the stars that meet exactly `k` class encounters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionedEnsemble {
    pub k: u64,
    /// Pois(k; lambda T).
    pub poisson_weight: f64,
    /// P(escape by t | k) at the output times, its binomial standard error and Clopper-Pearson
    /// 68% interval [lo, hi].
    pub escaped_fraction: Vec<f64>,
    pub escaped_fraction_stderr: Vec<f64>,
    pub escaped_fraction_ci68: Vec<Option<[f64; 2]>>,
    pub untrapped_fraction: Vec<f64>,
    pub untrapped_fraction_stderr: Vec<f64>,
    pub untrapped_fraction_ci68: Vec<Option<[f64; 2]>>,
    /// Encounters applied per star (sampled strong or exact ones, and the k forced).
    pub encounters_per_star: f64,
}

/// The whole rare-event result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RareEventsReport {
    pub mass_min_msun: f64,
    pub mass_max_msun: f64,
    pub impact_parameter_min_kpc: f64,
    pub impact_parameter_max_kpc: f64,
    /// lambda, class encounters per star per Gyr, and lambda T over the run.
    pub class_rate_per_gyr: f64,
    pub expected_class_encounters: f64,
    pub duration_gyr: f64,
    /// Stars in each conditioned ensemble (the same star indices in each).
    pub stars_per_ensemble: u64,
    /// With the hybrid sampler, b*(mass_min, u_top) kpc (>= impact_parameter_max_kpc: the class
    /// lies in the strong set); None with the exact sampler.
    pub strong_set_radius_kpc: Option<f64>,
    pub times_gyr: Vec<f64>,
    pub ensembles: Vec<ConditionedEnsemble>,
    /// The Poisson mass of the counts not run: an upper bound on |P(escape) - recombination|
    /// (and the same for P(untrapped)).
    pub truncation_bound: f64,
    /// sum_k Pois(k; lambda T) P(escape | k) and its standard error (from the joint counts: the
    /// ensembles share the stars' ordinary streams).
    pub recombined_escaped_fraction: Vec<f64>,
    pub recombined_escaped_fraction_stderr: Vec<f64>,
    pub recombined_untrapped_fraction: Vec<f64>,
    pub recombined_untrapped_fraction_stderr: Vec<f64>,
    /// The unconditioned run's escaped fraction and standard error at the same times.
    pub unconditioned_escaped_fraction: Vec<f64>,
    pub unconditioned_escaped_fraction_stderr: Vec<f64>,
    /// (recombined - unconditioned) / sqrt(stderr_r^2 + stderr_u^2): treats the two as
    /// independent; they share the ordinary streams, which is expected to correlate them
    /// positively and then makes this combined error too large rather than too small. The
    /// truncation bound is not in it.
    pub recombined_minus_unconditioned_over_stderr: Vec<f64>,
}

/// The conditioned ensembles of `setup`'s run for `config`, reduced beside the unconditioned
/// run's `summary`; `progress` is called once per star and count.
pub fn rare_events(
    setup: &RunSetup,
    config: &RareEventsConfig,
    summary: &RunSummary,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<RareEventsReport, ReportError> {
    let class = config.class;
    let strong_set_radius_kpc = match setup.sampler {
        crate::montecarlo::hybrid::SamplerChoice::Exact => None,
        crate::montecarlo::hybrid::SamplerChoice::Hybrid { weak_kick_limit } => {
            let b_star = rare::strong_set_radius(
                &setup.resonance,
                &setup.population,
                setup.kick,
                weak_kick_limit,
                &class,
            );
            if b_star < class.impact_max {
                return Err(ReportError::Invalid(format!(
                    "[rare_events]: the class (b < {} kpc) is not inside the hybrid's strong set \
                     (b* = {b_star:.4} kpc at M = {:e} M_sun): lower ensemble.weak_kick_limit or \
                     use ensemble.sampler = \"exact\"",
                    class.impact_max, class.mass_min
                )));
            }
            Some(b_star)
        }
    };
    let sampler = setup.sampler();
    let class_sampler = ClassSampler::new(class, &setup.population, setup.exact_sampler());
    let acc = rare::run_range(
        &setup.spec,
        &setup.dynamics(),
        &sampler,
        &class_sampler,
        &config.counts,
        0..setup.spec.stars,
        threads,
        progress,
    )?;
    Ok(reduce(setup, config, &acc, summary, strong_set_radius_kpc))
}

/// The report from the conditioned ensembles' accumulator (pure).
pub fn reduce(
    setup: &RunSetup,
    config: &RareEventsConfig,
    acc: &RareAccumulator,
    summary: &RunSummary,
    strong_set_radius_kpc: Option<f64>,
) -> RareEventsReport {
    let class = config.class;
    let rate = class.rate(&setup.population, setup.resonance.radius);
    let duration = setup.spec.duration;
    let weights = PoissonWeights::new(rate * duration, &config.counts);
    let n = acc.star_count();
    let times = acc.times.len();
    let ensembles = config
        .counts
        .iter()
        .enumerate()
        .map(|(a, &k)| {
            let column = |untrapped: bool| {
                let c: Vec<u64> = (0..times).map(|t| acc.count(t, a, untrapped)).collect();
                let est: Vec<_> = c.iter().map(|&c| statistics::fraction(c, n)).collect();
                (
                    est.iter().map(|e| e.value).collect::<Vec<_>>(),
                    est.iter().map(|e| e.stderr).collect::<Vec<_>>(),
                    c.iter()
                        .map(|&c| statistics::clopper_pearson_ci68(c, n).map(|i| [i.lo, i.hi]))
                        .collect::<Vec<_>>(),
                )
            };
            let (escaped, escaped_stderr, escaped_ci) = column(false);
            let (untrapped, untrapped_stderr, untrapped_ci) = column(true);
            ConditionedEnsemble {
                k,
                poisson_weight: weights.weights[a],
                escaped_fraction: escaped,
                escaped_fraction_stderr: escaped_stderr,
                escaped_fraction_ci68: escaped_ci,
                untrapped_fraction: untrapped,
                untrapped_fraction_stderr: untrapped_stderr,
                untrapped_fraction_ci68: untrapped_ci,
                encounters_per_star: acc.encounters[a] as f64 / n as f64,
            }
        })
        .collect();
    let recombined = |untrapped: bool| -> Vec<_> {
        (0..times)
            .map(|t| acc.recombined(t, &weights.weights, untrapped))
            .collect()
    };
    let escaped = recombined(false);
    let untrapped = recombined(true);
    let unconditioned: Vec<_> = summary.series.iter().map(|p| p.escaped).collect();
    let z = escaped
        .iter()
        .zip(&unconditioned)
        .map(|(r, u)| (r.value - u.value) / (r.stderr.powi(2) + u.stderr.powi(2)).sqrt())
        .collect();
    RareEventsReport {
        mass_min_msun: class.mass_min,
        mass_max_msun: class.mass_max,
        impact_parameter_min_kpc: class.impact_min,
        impact_parameter_max_kpc: class.impact_max,
        class_rate_per_gyr: units::per_time_unit_to_per_gyr(rate),
        expected_class_encounters: rate * duration,
        duration_gyr: units::to_gyr(duration),
        stars_per_ensemble: n,
        strong_set_radius_kpc,
        times_gyr: acc.times.iter().map(|&t| units::to_gyr(t)).collect(),
        ensembles,
        truncation_bound: weights.missing,
        recombined_escaped_fraction: escaped.iter().map(|e| e.value).collect(),
        recombined_escaped_fraction_stderr: escaped.iter().map(|e| e.stderr).collect(),
        recombined_untrapped_fraction: untrapped.iter().map(|e| e.value).collect(),
        recombined_untrapped_fraction_stderr: untrapped.iter().map(|e| e.stderr).collect(),
        unconditioned_escaped_fraction: unconditioned.iter().map(|e| e.value).collect(),
        unconditioned_escaped_fraction_stderr: unconditioned.iter().map(|e| e.stderr).collect(),
        recombined_minus_unconditioned_over_stderr: z,
    }
}
