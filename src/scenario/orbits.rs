//! The `[orbits]` section: the orbit ensemble of `erasure orbits` (`montecarlo::orbits`,
//! docs/design.md 2.8), resonant stars integrated through a sampled subhalo population.
//!
//! The stars' initial conditions, the run's duration and output times come from `[ensemble]`
//! (so an orbit ensemble and a pendulum run of one scenario are read at the same times); the
//! host and bar from `[galaxy]` and `[bar]`; the population, its profile, speeds and the frame
//! (`kick`) from `[subhaloes]`, with the cuts below.
//!
//! Why the defaults: M >= 1e8 M_sun and b <= 50 kpc keep the subhaloes that carry the kicks a
//! resonant star feels (docs/design.md 2.7) at a cost of about 1630 encounters per star over
//! 8 Gyr (0.17 CPU s per star, docs/validation.md); K = 10 misses at most 1 - 10/sqrt(101) = 5.0e-3 of each kick; DOP853 at 1e-8 as
//! `[kick_response]`; slow-angle samples every 5 Myr, far below the fastest change of a
//! circulating star's slow angle near the resonance; windows may open up to 2 Gyr before t = 0
//! (the orbit before t = 0 integrated backwards), beyond which the orbits' <X^2> no longer
//! changes (`montecarlo::orbits`, "Before t = 0").

use super::error::{KeyError, positive};
use crate::units;
use serde::{Deserialize, Serialize};

/// Raw `[orbits]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawOrbits {
    pub stars: Option<u64>,
    /// Only subhaloes with M >= this (and >= `[subhaloes] mass_min_msun`).
    pub mass_min_msun: Option<f64>,
    /// Only encounters with b <= this (and <= `[subhaloes] max_impact_parameter_kpc`).
    pub impact_parameter_max_kpc: Option<f64>,
    /// K: a subhalo acts at full strength within K tau of closest approach and is tapered off
    /// by 2 K tau, tau = sqrt(b^2 + r_s^2)/u.
    pub crossing_times: Option<f64>,
    /// rtol = atol of DOP853.
    pub tolerance: Option<f64>,
    /// The longest gap between slow-angle samples (escape detection).
    pub sample_interval_myr: Option<f64>,
    /// How long before t = 0 a window may open: the star's orbit is integrated backwards from
    /// its initial state through the subhaloes already acting, so the encounters near t = 0
    /// keep their whole window (0: every window is shortened to open at t = 0).
    pub lead_in_gyr: Option<f64>,
}

/// Validated `[orbits]`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct OrbitsConfig {
    pub stars: u64,
    pub mass_min: f64,
    pub impact_parameter_max: f64,
    pub crossing_times: f64,
    pub tolerance: f64,
    pub sample_interval: f64,
    /// Internal time.
    pub lead_in: f64,
}

/// The default `lead_in_gyr` (module docs: why).
pub const LEAD_IN_GYR: f64 = 2.0;

/// The most stars an orbit ensemble may have (each costs about a second).
pub const MAX_STARS: u64 = 10_000_000;

impl RawOrbits {
    /// Fill defaults; the result is what `resolve` validates and what outputs record.
    pub fn with_defaults(&self) -> RawOrbits {
        RawOrbits {
            stars: Some(self.stars.unwrap_or(200)),
            mass_min_msun: Some(self.mass_min_msun.unwrap_or(1e8)),
            impact_parameter_max_kpc: Some(self.impact_parameter_max_kpc.unwrap_or(50.0)),
            crossing_times: Some(self.crossing_times.unwrap_or(10.0)),
            tolerance: Some(self.tolerance.unwrap_or(1e-8)),
            sample_interval_myr: Some(self.sample_interval_myr.unwrap_or(5.0)),
            lead_in_gyr: Some(self.lead_in_gyr.unwrap_or(LEAD_IN_GYR)),
        }
    }

    /// Validate (fills defaults itself).
    pub fn resolve(&self) -> Result<OrbitsConfig, KeyError> {
        let d = self.with_defaults();
        let get = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let stars = d.stars.unwrap_or_default();
        if !(1..=MAX_STARS).contains(&stars) {
            return Err(KeyError::new(
                "orbits.stars",
                stars,
                format!("an integer in [1, {MAX_STARS}]"),
            ));
        }
        let tolerance = get(d.tolerance);
        if !(tolerance.is_finite() && (1e-14..=1e-4).contains(&tolerance)) {
            return Err(KeyError::new(
                "orbits.tolerance",
                tolerance,
                "a number in [1e-14, 1e-4]",
            ));
        }
        let crossing_times = get(d.crossing_times);
        if !(crossing_times.is_finite() && (2.0..=1000.0).contains(&crossing_times)) {
            return Err(KeyError::new(
                "orbits.crossing_times",
                crossing_times,
                "a number in [2, 1000] (the switched subhalo misses < 1/(2 K^2) of each kick)",
            ));
        }
        let sample = get(d.sample_interval_myr);
        if !(sample.is_finite() && (0.01..=100.0).contains(&sample)) {
            return Err(KeyError::new(
                "orbits.sample_interval_myr",
                sample,
                "a number of Myr in [0.01, 100] (the slow angle is unwrapped between samples)",
            ));
        }
        let lead_in = get(d.lead_in_gyr);
        if !(lead_in.is_finite() && (0.0..=100.0).contains(&lead_in)) {
            return Err(KeyError::new(
                "orbits.lead_in_gyr",
                lead_in,
                "a number of Gyr in [0, 100] (how long before t = 0 a window may open)",
            ));
        }
        Ok(OrbitsConfig {
            stars,
            mass_min: positive("orbits.mass_min_msun", get(d.mass_min_msun))?,
            impact_parameter_max: positive(
                "orbits.impact_parameter_max_kpc",
                get(d.impact_parameter_max_kpc),
            )?,
            crossing_times,
            tolerance,
            sample_interval: units::from_gyr(sample * 1e-3),
            lead_in: units::from_gyr(lead_in),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_and_bad_values_name_their_key() {
        let c = RawOrbits::default().resolve().unwrap();
        assert_eq!(
            (c.stars, c.mass_min, c.impact_parameter_max),
            (200, 1e8, 50.0)
        );
        for (raw, key) in [
            (
                RawOrbits {
                    stars: Some(0),
                    ..Default::default()
                },
                "orbits.stars",
            ),
            (
                RawOrbits {
                    crossing_times: Some(1.0),
                    ..Default::default()
                },
                "orbits.crossing_times",
            ),
            (
                RawOrbits {
                    mass_min_msun: Some(-1.0),
                    ..Default::default()
                },
                "orbits.mass_min_msun",
            ),
        ] {
            assert_eq!(raw.resolve().unwrap_err().key, key);
        }
    }
}
