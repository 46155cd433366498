//! The `[kick_response]` section: the grid of `erasure kick-response`
//! (docs/design.md 2.7), the impulse calibrated from test-particle flybys.
//!
//! The star, host and bar come from `[galaxy]`, `[bar]` (the flyby star of docs/design.md 2.6); the
//! subhalo profile, r_s(M), the speed law and b_max from `[subhaloes]`.
//!
//! Why the defaults: 7 masses x 24 impact parameters x 8 speeds x 64 flybys in two frames, each
//! measured at its K and at K/2 (the read-out's convergence test), is 344064 flybys (each three
//! orbits integrated together) before the loose cells are refined. The table is interpolated
//! linearly in R (`subhalo::response`), so its nodes must be close enough that R's curvature
//! between them is small where D_II lives: read at 200000 encounters drawn from the D_II
//! integrand, the shipped table on this grid (nodes a factor 2.15 apart in M, 1.34 in b) reads
//! the encounters' own sum of squared kicks 0.7% high in the fixed-centre frame; every other b
//! node reads it 4.9% high there, every other M node 4.4% high in the Galactic-centre frame
//! (validation/README_kicks.md). The smallest b, 0.25 kpc, is below every r_s of the grid
//! (r_s(1e8 M_sun) = 1.62 kpc), since R is held below it; 64 flybys give R to ~10-20% in most
//! cells (the spread over directions and slow angles is the error). Eight speeds reach down to
//! where 0.8% of the
//! impulse D_II lies below the lowest node. DOP853 at 1e-8: rerunning at 1e-10 moves no cell's
//! R by more than 0.003 of its standard error (validation/README_kicks.md), and costs 1.8 times
//! as long. K = 40 crossing times: the tapered subhalo misses < 2/K^2 = 1.25e-3 of the kick.

use super::error::{KeyError, positive};
use serde::{Deserialize, Serialize};

/// Raw `[kick_response]` keys as written in the file.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawKickResponse {
    /// Masses, log-spaced over [mass_min_msun, mass_max_msun], ends included.
    pub masses: Option<u64>,
    pub mass_min_msun: Option<f64>,
    pub mass_max_msun: Option<f64>,
    /// Impact parameters, log-spaced from impact_parameter_min_kpc to `[subhaloes]` b_max.
    pub impact_parameters: Option<u64>,
    pub impact_parameter_min_kpc: Option<f64>,
    /// Speeds |u|, log-spaced from where the impulse D_II's speed weight lambda f/u has 0.8%
    /// of its integral below to where it has 97% (`orbit::kick_response::speed_nodes`).
    pub speeds: Option<u64>,
    /// Flybys per (M, b, u) cell: Fisher directions, impact azimuths and slow angles drawn.
    pub samples: Option<u64>,
    /// The most flybys a cell may be refined to: a cell whose error exceeds half its R and that
    /// carries more than 1% of the folded D_II gets four times its flybys, round after round.
    pub max_samples: Option<u64>,
    /// The subhalo acts from t_enc - K tau to t_enc + K tau (tapered over the outer halves)
    /// before the measurement, tau = sqrt(b^2 + r_s^2)/u: the largest K. A cell uses
    /// K = tau_lib/tau clamped to [min_crossing_times, crossing_times], so that the read-out
    /// starts within one libration period of the encounter.
    pub crossing_times: Option<f64>,
    /// The smallest K a cell may use (slow, distant encounters that last longer than a
    /// libration period).
    pub min_crossing_times: Option<f64>,
    /// rtol = atol of DOP853.
    pub tolerance: Option<f64>,
    /// dv: the star starts with speed v_c(r_res) + dv (0: close to the pendulum's stable point,
    /// where the linearised libration flow used by the measurement holds best).
    pub speed_offset_km_s: Option<f64>,
}

/// Validated `[kick_response]`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct KickResponseConfig {
    pub masses: usize,
    pub mass_min: f64,
    pub mass_max: f64,
    pub impact_parameters: usize,
    pub impact_parameter_min: f64,
    pub speeds: usize,
    pub samples: usize,
    pub max_samples: usize,
    pub crossing_times: f64,
    pub min_crossing_times: f64,
    pub tolerance: f64,
    pub speed_offset: f64,
}

fn count(key: &str, value: u64, min: u64, max: u64) -> Result<usize, KeyError> {
    if (min..=max).contains(&value) {
        Ok(value as usize)
    } else {
        Err(KeyError::new(
            key,
            value,
            format!("an integer in [{min}, {max}]"),
        ))
    }
}

impl RawKickResponse {
    /// Fill defaults; the result is what `resolve` validates and what outputs record.
    pub fn with_defaults(&self) -> RawKickResponse {
        RawKickResponse {
            masses: Some(self.masses.unwrap_or(7)),
            mass_min_msun: Some(self.mass_min_msun.unwrap_or(1e8)),
            mass_max_msun: Some(self.mass_max_msun.unwrap_or(1e10)),
            impact_parameters: Some(self.impact_parameters.unwrap_or(24)),
            impact_parameter_min_kpc: Some(self.impact_parameter_min_kpc.unwrap_or(0.25)),
            speeds: Some(self.speeds.unwrap_or(8)),
            samples: Some(self.samples.unwrap_or(64)),
            max_samples: Some(
                self.max_samples
                    .unwrap_or(self.samples.unwrap_or(64).saturating_mul(16)),
            ),
            crossing_times: Some(self.crossing_times.unwrap_or(40.0)),
            min_crossing_times: Some(self.min_crossing_times.unwrap_or(2.0)),
            tolerance: Some(self.tolerance.unwrap_or(1e-8)),
            speed_offset_km_s: Some(self.speed_offset_km_s.unwrap_or(0.0)),
        }
    }

    /// Validate (fills defaults itself).
    pub fn resolve(&self) -> Result<KickResponseConfig, KeyError> {
        let d = self.with_defaults();
        let get = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let mass_min = positive("kick_response.mass_min_msun", get(d.mass_min_msun))?;
        let mass_max = positive("kick_response.mass_max_msun", get(d.mass_max_msun))?;
        if mass_max < mass_min {
            return Err(KeyError::new(
                "kick_response.mass_max_msun",
                mass_max,
                format!("a value >= kick_response.mass_min_msun = {mass_min}"),
            ));
        }
        let tolerance = get(d.tolerance);
        if !(tolerance.is_finite() && (1e-14..=1e-4).contains(&tolerance)) {
            return Err(KeyError::new(
                "kick_response.tolerance",
                tolerance,
                "a number in [1e-14, 1e-4]",
            ));
        }
        let crossing_times = get(d.crossing_times);
        if !(crossing_times.is_finite() && (4.0..=1000.0).contains(&crossing_times)) {
            return Err(KeyError::new(
                "kick_response.crossing_times",
                crossing_times,
                "a number in [4, 1000] (the tapered subhalo misses < 2/K^2 of the kick)",
            ));
        }
        let min_crossing_times = get(d.min_crossing_times);
        if !(min_crossing_times.is_finite() && (1.0..=crossing_times).contains(&min_crossing_times))
        {
            return Err(KeyError::new(
                "kick_response.min_crossing_times",
                min_crossing_times,
                format!("a number in [1, kick_response.crossing_times = {crossing_times}]"),
            ));
        }
        let samples = count(
            "kick_response.samples",
            d.samples.unwrap_or_default(),
            2,
            100_000,
        )?;
        let max_samples = count(
            "kick_response.max_samples",
            d.max_samples.unwrap_or_default(),
            samples as u64,
            1_000_000,
        )?;
        Ok(KickResponseConfig {
            masses: count("kick_response.masses", d.masses.unwrap_or_default(), 1, 100)?,
            mass_min,
            mass_max,
            impact_parameters: count(
                "kick_response.impact_parameters",
                d.impact_parameters.unwrap_or_default(),
                1,
                100,
            )?,
            impact_parameter_min: positive(
                "kick_response.impact_parameter_min_kpc",
                get(d.impact_parameter_min_kpc),
            )?,
            speeds: count("kick_response.speeds", d.speeds.unwrap_or_default(), 1, 100)?,
            samples,
            max_samples,
            crossing_times,
            min_crossing_times,
            tolerance,
            speed_offset: super::bounds::speed_offset(
                "kick_response.speed_offset_km_s",
                get(d.speed_offset_km_s),
            )?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_and_bad_values_name_their_key() {
        let c = RawKickResponse::default().resolve().unwrap();
        assert_eq!((c.masses, c.impact_parameters, c.speeds), (7, 24, 8));
        let raw = RawKickResponse {
            samples: Some(1),
            ..Default::default()
        };
        assert_eq!(raw.resolve().unwrap_err().key, "kick_response.samples");
        let raw = RawKickResponse {
            mass_min_msun: Some(1e11),
            ..Default::default()
        };
        assert_eq!(
            raw.resolve().unwrap_err().key,
            "kick_response.mass_max_msun"
        );
        let raw = RawKickResponse {
            tolerance: Some(0.1),
            ..Default::default()
        };
        assert_eq!(raw.resolve().unwrap_err().key, "kick_response.tolerance");
    }
}
