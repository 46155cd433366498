//! The rare-event report of `erasure run` with a `[rare_events]` section
//! (`montecarlo::rare`): P(escape | k) and P(untrapped | k) at every output time with their
//! Clopper-Pearson 68% intervals, the class rate and expected count lambda T, the Poisson
//! weights, and the recombination sum_k Pois(k; lambda T) P(escape | k) with its standard error
//! and the truncation bound, beside the unconditioned run's escaped fraction. External units,
//! unit-suffixed names; the text table, the `--json` key `rare_events` and the HDF5 group
//! `/rare_events` (`output::rare_events`) are views of [`RareEventsReport`].

use super::ReportError;
use super::na;
use crate::montecarlo::rare::{self, ClassSampler, PoissonWeights, RareAccumulator};
use crate::montecarlo::statistics::{self, Counted, Estimate, NotAvailable, Stat};
use crate::montecarlo::summary::{RunSetup, RunSummary};
use crate::scenario::RareEventsConfig;
use crate::units;
use serde::ser::{Serialize, SerializeMap, Serializer};

/// One conditioned ensemble: the stars that meet exactly `k` class encounters. Its serde form
/// (`--json`) writes a statistic that is not available as null with a `<key>_na_reason`
/// (`report::na`).
#[derive(Clone, Debug, PartialEq)]
pub struct ConditionedEnsemble {
    pub k: u64,
    /// Pois(k; lambda T).
    pub poisson_weight: f64,
    /// P(escape by t | k) at the output times, its binomial standard error and Clopper-Pearson
    /// 68% interval [lo, hi] (each needs a star).
    pub escaped_fraction: Vec<Stat>,
    pub escaped_fraction_stderr: Vec<Stat>,
    pub escaped_fraction_ci68: Vec<Stat<[f64; 2]>>,
    pub untrapped_fraction: Vec<Stat>,
    pub untrapped_fraction_stderr: Vec<Stat>,
    pub untrapped_fraction_ci68: Vec<Stat<[f64; 2]>>,
    /// Encounters applied per star (sampled strong or exact ones, and the k forced).
    pub encounters_per_star: f64,
}

impl Serialize for ConditionedEnsemble {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("k", &self.k)?;
        m.serialize_entry("poisson_weight", &self.poisson_weight)?;
        na::serialize_series(&mut m, "escaped_fraction", &self.escaped_fraction)?;
        na::serialize_series(
            &mut m,
            "escaped_fraction_stderr",
            &self.escaped_fraction_stderr,
        )?;
        na::serialize_series(&mut m, "escaped_fraction_ci68", &self.escaped_fraction_ci68)?;
        na::serialize_series(&mut m, "untrapped_fraction", &self.untrapped_fraction)?;
        na::serialize_series(
            &mut m,
            "untrapped_fraction_stderr",
            &self.untrapped_fraction_stderr,
        )?;
        na::serialize_series(
            &mut m,
            "untrapped_fraction_ci68",
            &self.untrapped_fraction_ci68,
        )?;
        m.serialize_entry("encounters_per_star", &self.encounters_per_star)?;
        m.end()
    }
}

/// The whole rare-event result. Its serde form (`--json`) writes a statistic that is not
/// available as null with a `<key>_na_reason` (`report::na`).
#[derive(Clone, Debug, PartialEq)]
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
    /// ensembles share the stars' ordinary streams; needs 2 stars).
    pub recombined_escaped_fraction: Vec<f64>,
    pub recombined_escaped_fraction_stderr: Vec<Stat>,
    pub recombined_untrapped_fraction: Vec<f64>,
    pub recombined_untrapped_fraction_stderr: Vec<Stat>,
    /// The unconditioned run's escaped fraction and standard error at the same times.
    pub unconditioned_escaped_fraction: Vec<f64>,
    pub unconditioned_escaped_fraction_stderr: Vec<Stat>,
    /// (recombined - unconditioned) / sqrt(stderr_r^2 + stderr_u^2): treats the two as
    /// independent; they share the ordinary streams, which is expected to correlate them
    /// positively and then makes this combined error too large rather than too small. The
    /// truncation bound is not in it. Not available where sigma is (1 star) or is 0 (no star
    /// escaped in any ensemble nor in the unconditioned run: "0 escapes").
    pub recombined_minus_unconditioned_over_stderr: Vec<Stat>,
}

impl Serialize for RareEventsReport {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(None)?;
        m.serialize_entry("mass_min_msun", &self.mass_min_msun)?;
        m.serialize_entry("mass_max_msun", &self.mass_max_msun)?;
        m.serialize_entry("impact_parameter_min_kpc", &self.impact_parameter_min_kpc)?;
        m.serialize_entry("impact_parameter_max_kpc", &self.impact_parameter_max_kpc)?;
        m.serialize_entry("class_rate_per_gyr", &self.class_rate_per_gyr)?;
        m.serialize_entry("expected_class_encounters", &self.expected_class_encounters)?;
        m.serialize_entry("duration_gyr", &self.duration_gyr)?;
        m.serialize_entry("stars_per_ensemble", &self.stars_per_ensemble)?;
        m.serialize_entry("strong_set_radius_kpc", &self.strong_set_radius_kpc)?;
        m.serialize_entry("times_gyr", &self.times_gyr)?;
        m.serialize_entry("ensembles", &self.ensembles)?;
        m.serialize_entry("truncation_bound", &self.truncation_bound)?;
        let r = self;
        m.serialize_entry(
            "recombined_escaped_fraction",
            &r.recombined_escaped_fraction,
        )?;
        na::serialize_series(
            &mut m,
            "recombined_escaped_fraction_stderr",
            &r.recombined_escaped_fraction_stderr,
        )?;
        m.serialize_entry(
            "recombined_untrapped_fraction",
            &r.recombined_untrapped_fraction,
        )?;
        na::serialize_series(
            &mut m,
            "recombined_untrapped_fraction_stderr",
            &r.recombined_untrapped_fraction_stderr,
        )?;
        m.serialize_entry(
            "unconditioned_escaped_fraction",
            &r.unconditioned_escaped_fraction,
        )?;
        na::serialize_series(
            &mut m,
            "unconditioned_escaped_fraction_stderr",
            &r.unconditioned_escaped_fraction_stderr,
        )?;
        na::serialize_series(
            &mut m,
            "recombined_minus_unconditioned_over_stderr",
            &r.recombined_minus_unconditioned_over_stderr,
        )?;
        m.end()
    }
}

/// (recombined - unconditioned) / sigma, sigma^2 the sum of the two squared errors: not available
/// where an error is, nor where sigma = 0 (then both fractions are 0 or 1 with no spread).
fn difference_over_sigma(recombined: &Estimate, unconditioned: &Estimate) -> Stat {
    let sigma = (recombined.stderr?.powi(2) + unconditioned.stderr?.powi(2)).sqrt();
    if sigma > 0.0 {
        Ok((recombined.value - unconditioned.value) / sigma)
    } else if recombined.value == 0.0 && unconditioned.value == 0.0 {
        Err(NotAvailable::too_few(0, 1, Counted::Escapes))
    } else {
        Err(NotAvailable::NoSpread)
    }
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
                let est: Vec<_> = c
                    .iter()
                    .map(|&c| statistics::fraction(c, n, Counted::Stars))
                    .collect();
                (
                    est.iter().map(|e| e.map(|e| e.value)).collect::<Vec<_>>(),
                    est.iter()
                        .map(|e| e.and_then(|e| e.stderr))
                        .collect::<Vec<_>>(),
                    c.iter()
                        .map(|&c| {
                            statistics::clopper_pearson_ci68(c, n, Counted::Stars)
                                .map(|i| [i.lo, i.hi])
                        })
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
        .map(|(r, u)| difference_over_sigma(r, u))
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
