//! The `[rare_events]` section: `erasure run` also estimates P(escape | k),
//! the escape probability of a star that meets exactly k encounters of a rare class (a mass range
//! and an impact-parameter range) in the run, for each k of a list, and recombines them with the
//! Poisson weights of the class's expected count (`montecarlo::rare`). Absent: the run is the
//! ordinary one, bit for bit, and the resolved scenario has no such section.
//!
//! The class: mass_min_msun <= M <= mass_max_msun, impact_parameter_min_kpc <= b <
//! impact_parameter_max_kpc, any speed and direction; it must lie inside `[subhaloes]`' mass range
//! and b_max. With `[ensemble] sampler = "hybrid"` it must also lie inside the hybrid's strong
//! set (checked by [`check_sampler`] once the resonance is known). Cost: one ensemble of
//! `[ensemble] stars` stars per k, on top of the ordinary run.

use super::Scenario;
use super::SubhaloConfig;
use super::error::{KeyError, non_negative, positive};
use crate::montecarlo::rare::{RareClass, strong_set_radius};
use serde::{Deserialize, Serialize};

/// At most this many counts in `k`, each at most [`MAX_COUNT`]: every count is a whole
/// ensemble, and a Poisson weight beyond a few hundred class encounters is never needed.
pub const MAX_COUNTS: usize = 64;
pub const MAX_COUNT: u64 = 10_000;

/// The default counts: 0..=8, whose Poisson tail for the default class (lambda T = 1.825 for the
/// fiducial CDM at 8 Gyr, docs/scenario_keys.md) is 1.2e-4.
pub const DEFAULT_COUNTS: [u64; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];

/// Raw `[rare_events]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawRareEvents {
    /// M_sun (1e9).
    pub mass_min_msun: Option<f64>,
    /// M_sun (default `[subhaloes] mass_max_msun`).
    pub mass_max_msun: Option<f64>,
    /// kpc (0).
    pub impact_parameter_min_kpc: Option<f64>,
    /// kpc (5).
    pub impact_parameter_max_kpc: Option<f64>,
    /// The numbers of class encounters to condition on ([0, 1, ..., 8]).
    pub k: Option<Vec<u64>>,
}

/// Validated `[rare_events]` (M_sun, kpc: the internal units).
#[derive(Clone, Debug, PartialEq)]
pub struct RareEventsConfig {
    pub class: RareClass,
    /// The counts k, increasing.
    pub counts: Vec<u64>,
}

impl RawRareEvents {
    /// Fill defaults; `mass_max` is `[subhaloes] mass_max_msun` as resolved (the default of
    /// `mass_max_msun`, a default that follows another key).
    pub fn with_defaults(&self, mass_max: Option<f64>) -> RawRareEvents {
        RawRareEvents {
            mass_min_msun: Some(self.mass_min_msun.unwrap_or(1e9)),
            mass_max_msun: self.mass_max_msun.or(mass_max),
            impact_parameter_min_kpc: Some(self.impact_parameter_min_kpc.unwrap_or(0.0)),
            impact_parameter_max_kpc: Some(self.impact_parameter_max_kpc.unwrap_or(5.0)),
            k: Some(self.k.clone().unwrap_or_else(|| DEFAULT_COUNTS.to_vec())),
        }
    }

    /// Validate (call on `with_defaults()`'s result) against the validated `[subhaloes]`.
    pub fn resolve(&self, subhaloes: &SubhaloConfig) -> Result<RareEventsConfig, KeyError> {
        let s = subhaloes;
        let mass_min = positive(
            "rare_events.mass_min_msun",
            self.mass_min_msun.unwrap_or(f64::NAN),
        )?;
        let mass_max = positive(
            "rare_events.mass_max_msun",
            self.mass_max_msun.unwrap_or(f64::NAN),
        )?;
        if !(mass_min >= s.mass_min && mass_min < s.mass_max) {
            return Err(KeyError::new(
                "rare_events.mass_min_msun",
                mass_min,
                format!(
                    "a mass in [subhaloes.mass_min_msun, subhaloes.mass_max_msun) = [{:e}, {:e}) M_sun",
                    s.mass_min, s.mass_max
                ),
            ));
        }
        if !(mass_max > mass_min && mass_max <= s.mass_max) {
            return Err(KeyError::new(
                "rare_events.mass_max_msun",
                mass_max,
                format!(
                    "a mass in (rare_events.mass_min_msun, subhaloes.mass_max_msun] = ({mass_min:e}, {:e}] M_sun",
                    s.mass_max
                ),
            ));
        }
        let b_min = non_negative(
            "rare_events.impact_parameter_min_kpc",
            self.impact_parameter_min_kpc.unwrap_or(f64::NAN),
        )?;
        let b_max = positive(
            "rare_events.impact_parameter_max_kpc",
            self.impact_parameter_max_kpc.unwrap_or(f64::NAN),
        )?;
        if b_max > s.max_impact_parameter {
            return Err(KeyError::new(
                "rare_events.impact_parameter_max_kpc",
                b_max,
                format!(
                    "an impact parameter in (0, subhaloes.max_impact_parameter_kpc = {}] kpc",
                    s.max_impact_parameter
                ),
            ));
        }
        // an annulus whose rejection sampling accepts at least 1e-6 of the disc's points
        if !(b_min < b_max && 1.0 - (b_min / b_max).powi(2) >= 1e-6) {
            return Err(KeyError::new(
                "rare_events.impact_parameter_min_kpc",
                b_min,
                format!(
                    "an impact parameter in [0, rare_events.impact_parameter_max_kpc = {b_max}) kpc with 1 - (min/max)^2 >= 1e-6"
                ),
            ));
        }
        let counts = self.k.clone().unwrap_or_default();
        let shown = format!("{counts:?}");
        let increasing = counts.windows(2).all(|w| w[0] < w[1]);
        if counts.is_empty()
            || counts.len() > MAX_COUNTS
            || !increasing
            || counts.iter().any(|&k| k > MAX_COUNT)
        {
            return Err(KeyError::new(
                "rare_events.k",
                shown,
                format!(
                    "a list of 1 to {MAX_COUNTS} integers in [0, {MAX_COUNT}], increasing (e.g. [0, 1, 2, 3])"
                ),
            ));
        }
        Ok(RareEventsConfig {
            class: RareClass {
                mass_min,
                mass_max,
                impact_min: b_min,
                impact_max: b_max,
            },
            counts,
        })
    }
}

/// With the hybrid sampler, the class must lie inside the strong set (`montecarlo::rare`):
/// b*(mass_min, u_top) >= impact_parameter_max_kpc; else the error names `[rare_events]` and
/// `ensemble.weak_kick_limit`. Nothing to check with the exact sampler.
pub fn check_sampler(scenario: &Scenario) -> Result<(), KeyError> {
    let Some(rare) = &scenario.rare_events else {
        return Ok(());
    };
    let crate::montecarlo::hybrid::SamplerChoice::Hybrid { weak_kick_limit } =
        scenario.ensemble.sampler
    else {
        return Ok(());
    };
    let Ok(resonance) = scenario.resonance() else {
        // resolve reports the missing resonance itself
        return Ok(());
    };
    let limit = weak_kick_limit;
    let b_star = strong_set_radius(
        &resonance,
        &scenario.population(),
        scenario.subhaloes.kick,
        limit,
        &rare.class,
    );
    if b_star >= rare.class.impact_max {
        return Ok(());
    }
    // b* falls as the limit rises: the largest limit that holds, by bisection in ln(limit)
    let holds = |l: f64| {
        strong_set_radius(
            &resonance,
            &scenario.population(),
            scenario.subhaloes.kick,
            l,
            &rare.class,
        ) >= rare.class.impact_max
    };
    let (mut lo, mut hi) = (1e-9_f64, limit);
    let suggestion = if holds(lo) {
        for _ in 0..60 {
            let mid = (lo * hi).sqrt();
            if holds(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        format!("weak_kick_limit <= {lo:.4e} would hold; ")
    } else {
        String::new()
    };
    Err(KeyError::new(
        "ensemble.weak_kick_limit",
        limit,
        format!(
            "a limit whose hybrid strong set holds every [rare_events] class encounter, or \
             ensemble.sampler = \"exact\": at M = rare_events.mass_min_msun = {:e} M_sun and the \
             fastest strong speed the hybrid samples, its strong disc has b* = {b_star:.4} kpc < \
             rare_events.impact_parameter_max_kpc = {} kpc, so the weak Gaussian sums would still \
             hold class encounters ({suggestion}or raise mass_min_msun, or lower \
             impact_parameter_max_kpc)",
            rare.class.mass_min, rare.class.impact_max
        ),
    ))
}
