//! The `[ensemble]` section (the Monte Carlo run, `erasure run`).

use super::error::{KeyError, positive};
use crate::montecarlo::hybrid::SamplerChoice;
use crate::montecarlo::star::{Initial, Mode};
use crate::units;
use serde::{Deserialize, Serialize};

/// The default `steps_per_libration`: pendulum steps per libration period.
pub const DEFAULT_STEPS_PER_LIBRATION: u64 = 256;

/// The largest `steps_per_libration` (see `resolve`).
pub const MAX_STEPS_PER_LIBRATION: u64 = 1 << 20;

/// The most output times a run may have (see `resolve`).
pub const MAX_OUTPUT_TIMES: u64 = 1_000_000;

/// The default `output_interval_myr` for `duration_gyr`: 250 Myr, or the whole duration when
/// that is shorter.
pub fn default_interval_myr(duration_gyr: f64) -> f64 {
    let duration_myr = duration_gyr * 1e3;
    if duration_myr.is_finite() && duration_myr > 0.0 {
        duration_myr.min(250.0)
    } else {
        250.0
    }
}

/// Raw `[ensemble]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawEnsemble {
    pub stars: Option<u64>,
    pub mode: Option<String>,
    pub initial: Option<String>,
    pub libration_amplitude: Option<f64>,
    pub duration_gyr: Option<f64>,
    pub output_interval_myr: Option<f64>,
    pub steps_per_libration: Option<u64>,
    pub sampler: Option<String>,
    pub weak_kick_limit: Option<f64>,
}

/// Validated `[ensemble]`, internal units (times in kpc/(km/s)).
#[derive(Clone, Debug, PartialEq)]
pub struct EnsembleConfig {
    pub stars: u64,
    /// `[ensemble] mode` (`"pendulum"`, `"free"`), the Monte Carlo's own type.
    pub mode: Mode,
    /// `[ensemble] initial`, where the stars start, the Monte Carlo's own type; `Orbit` holds
    /// `libration_amplitude` (fraction of J_sep).
    pub initial: Initial,
    pub duration: f64,
    pub output_interval: f64,
    pub steps_per_libration: u64,
    /// `[ensemble] sampler`, the Monte Carlo's own type; `Hybrid` holds `weak_kick_limit`,
    /// L / Delta I_half of its weak set.
    pub sampler: SamplerChoice,
}

impl RawEnsemble {
    /// Fill defaults; the result is what `resolve` validates and what outputs record.
    pub fn with_defaults(&self) -> RawEnsemble {
        RawEnsemble {
            // 10^4 stars: the escaped fraction at 8 Gyr (~0.1 for the fiducial CDM) to a binomial
            // standard error of ~0.003, in seconds with the hybrid sampler (README, "Install
            // and run"); the exact sampler needs ~1.5 s per star.
            stars: Some(self.stars.unwrap_or(10_000)),
            mode: Some(self.mode.clone().unwrap_or_else(|| "pendulum".into())),
            initial: Some(self.initial.clone().unwrap_or_else(|| "centre".into())),
            libration_amplitude: Some(self.libration_amplitude.unwrap_or(0.5)),
            duration_gyr: Some(self.duration_gyr.unwrap_or(8.0)),
            // A default that follows the key it depends on: 250 Myr, or the whole
            // duration when that is shorter, so `duration_gyr = 0.2` alone is a valid run.
            output_interval_myr: Some(
                self.output_interval_myr
                    .unwrap_or_else(|| default_interval_myr(self.duration_gyr.unwrap_or(8.0))),
            ),
            steps_per_libration: Some(
                self.steps_per_libration
                    .unwrap_or(DEFAULT_STEPS_PER_LIBRATION),
            ),
            sampler: Some(self.sampler.clone().unwrap_or_else(|| "hybrid".into())),
            // the kurtosis and overshoot this gives: `montecarlo::hybrid` docs, docs/scenario_keys.md
            weak_kick_limit: Some(
                self.weak_kick_limit
                    .unwrap_or(crate::montecarlo::hybrid::DEFAULT_WEAK_KICK_LIMIT),
            ),
        }
    }

    /// Validate (call on `with_defaults()`'s result).
    pub fn resolve(&self) -> Result<EnsembleConfig, KeyError> {
        let d = self.with_defaults();
        let stars = d.stars.unwrap_or_default();
        if stars == 0 {
            return Err(KeyError::new("ensemble.stars", stars, "an integer >= 1"));
        }
        let mode = match d.mode.as_deref().unwrap_or_default() {
            "pendulum" => Mode::Pendulum,
            "free" => Mode::Free,
            other => {
                return Err(KeyError::new(
                    "ensemble.mode",
                    format!("{other:?}"),
                    "\"pendulum\" or \"free\"",
                ));
            }
        };
        let amplitude = d.libration_amplitude.unwrap_or_default();
        if !(amplitude.is_finite() && (0.0..1.0).contains(&amplitude)) {
            return Err(KeyError::new(
                "ensemble.libration_amplitude",
                amplitude,
                "a fraction of the separatrix action in [0, 1)",
            ));
        }
        let initial = match d.initial.as_deref().unwrap_or_default() {
            "centre" => Initial::Centre,
            "island" => Initial::Island,
            "orbit" => Initial::Orbit { amplitude },
            other => {
                return Err(KeyError::new(
                    "ensemble.initial",
                    format!("{other:?}"),
                    "\"centre\", \"island\" or \"orbit\"",
                ));
            }
        };
        let duration = d.duration_gyr.unwrap_or_default();
        if !(duration.is_finite() && duration >= super::bounds::DURATION_MIN_GYR) {
            return Err(KeyError::new(
                "ensemble.duration_gyr",
                duration,
                format!(
                    "a finite number >= {:e} Gyr (1 kyr; physical: a fiducial star meets ~2 \
                     subhaloes per kyr and librates in 0.88 Gyr, so a shorter run measures nothing)",
                    super::bounds::DURATION_MIN_GYR
                ),
            ));
        }
        let interval = positive(
            "ensemble.output_interval_myr",
            d.output_interval_myr.unwrap_or_default(),
        )?;
        if interval > duration * 1e3 {
            return Err(KeyError::new(
                "ensemble.output_interval_myr",
                interval,
                format!("at most duration_gyr x 1000 = {} Myr", duration * 1e3),
            ));
        }
        // At most 2^20 steps per libration: the leapfrog's phase error per libration,
        // ~(2 pi/steps)^2, is then ~4e-11, below any statistical error, and more steps only
        // add work (2^64 - 1 would never finish).
        let steps = d.steps_per_libration.unwrap_or_default();
        if !(8..=MAX_STEPS_PER_LIBRATION).contains(&steps) {
            return Err(KeyError::new(
                "ensemble.steps_per_libration",
                steps,
                format!("an integer in [8, {MAX_STEPS_PER_LIBRATION}]"),
            ));
        }
        // The output times are held per star; 1e6 of them is far past any useful time series.
        let times = (duration * 1e3 / interval).ceil();
        if times > MAX_OUTPUT_TIMES as f64 {
            // Name the key the user set: the default interval follows the duration.
            let (key, value) = if interval == default_interval_myr(duration) {
                ("ensemble.duration_gyr", duration)
            } else {
                ("ensemble.output_interval_myr", interval)
            };
            return Err(KeyError::new(
                key,
                value,
                format!(
                    "output_interval_myr at least duration_gyr x 1000 / {MAX_OUTPUT_TIMES} = {} Myr (at most {MAX_OUTPUT_TIMES} output times); this one gives {times:.3e}",
                    duration * 1e3 / MAX_OUTPUT_TIMES as f64
                ),
            ));
        }
        let limit = d.weak_kick_limit.unwrap_or_default();
        let limit_min = super::bounds::WEAK_KICK_LIMIT_MIN;
        if !(limit.is_finite() && limit >= limit_min && limit <= 1.0) {
            return Err(KeyError::new(
                "ensemble.weak_kick_limit",
                limit,
                format!(
                    "a fraction of Delta I_half in [{limit_min:e}, 1] (numerical: the hybrid's \
                     all-weak speed K M h / L overflows as L -> 0; at 1e-6 the fiducial hybrid \
                     already draws 785 of the 1833 encounters per star per Myr one by one, \
                     no cheaper than sampler = \"exact\")"
                ),
            ));
        }
        let sampler = match d.sampler.as_deref().unwrap_or_default() {
            "exact" => SamplerChoice::Exact,
            "hybrid" => SamplerChoice::Hybrid {
                weak_kick_limit: limit,
            },
            other => {
                return Err(KeyError::new(
                    "ensemble.sampler",
                    format!("{other:?}"),
                    "\"exact\" or \"hybrid\"",
                ));
            }
        };
        Ok(EnsembleConfig {
            stars,
            mode,
            initial,
            duration: units::from_gyr(duration),
            output_interval: units::from_myr(interval),
            steps_per_libration: steps,
            sampler,
        })
    }
}
