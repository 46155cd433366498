//! `erasure kick-response`: the impulse calibrated from test-particle flybys (issue 10 item 3;
//! the measurement itself is `orbit::kick_response`). [`kick_response`] is the pure function of
//! a `Scenario`; its [`KickResponse`] is what the JSON, the table and the HDF5 file show.

use super::ReportError;
use super::flyby::flyby_host;
use crate::orbit::failure::ResponseFailure;
use crate::orbit::grid::log_spaced;
use crate::orbit::kick_response::{
    KickResponse, ResponseSpec, flux_weighted_speed_quantile, measure_response, speed_quantiles,
};
use crate::scenario::Scenario;
use crate::scenario::error::echoed;

/// The measurement set-up of `s`: the flyby star and host of DESIGN.md 2.6 (with
/// `[kick_response] speed_offset_km_s`), the population's profile and speed law, the grid.
pub fn spec(s: &Scenario) -> Result<ResponseSpec, ReportError> {
    let (host, resonance) = flyby_host(s)?;
    let k = &s.kick_response;
    let r = s.halo().v0 / s.bar.pattern_speed;
    let population = s.population();
    let quantiles = speed_quantiles(k.speeds);
    let speeds = quantiles
        .iter()
        .map(|&p| flux_weighted_speed_quantile(&population.velocities, p))
        .collect();
    let b_max = population.max_impact_parameter;
    if k.impact_parameter_min > b_max {
        return Err(ReportError::Invalid(format!(
            "kick_response.impact_parameter_min_kpc = {} is above subhaloes.max_impact_parameter_kpc = {}",
            echoed(&k.impact_parameter_min.to_string()),
            echoed(&b_max.to_string())
        )));
    }
    Ok(ResponseSpec {
        star_speed: host.halo.circular_velocity(r) + k.speed_offset,
        host,
        resonance,
        star_radius: r,
        profile: population.profile,
        velocities: population.velocities,
        masses: log_spaced(k.mass_min, k.mass_max, k.masses),
        impact_parameters: log_spaced(k.impact_parameter_min, b_max, k.impact_parameters),
        speed_quantiles: quantiles,
        speeds,
        samples: k.samples,
        crossing_times: k.crossing_times,
        tolerance: k.tolerance,
        seed: s.seed,
    })
}

/// The response of scenario `s` (pure; `tick` once per flyby, for a progress bar). A failed
/// orbit is reported with its cell and the keys that would let it be integrated.
pub fn kick_response(s: &Scenario, tick: &(dyn Fn() + Sync)) -> Result<KickResponse, ReportError> {
    measure_response(&spec(s)?, tick).map_err(|failure| {
        let tolerance = format!(
            "a looser kick_response.tolerance (now {:e})",
            s.kick_response.tolerance
        );
        let help = match failure {
            ResponseFailure::Libration(_) => format!("try {tolerance}"),
            // A close, compact subhalo: its pulse is short (the step is capped at a tenth of
            // tau = sqrt(b^2 + r_s^2)/u) and its force steep.
            ResponseFailure::Cell(_) => format!(
                "the subhalo passes too close or is too compact for the integrator: try a \
                 larger kick_response.impact_parameter_min_kpc or subhaloes.scale_radius_factor, \
                 a smaller kick_response.mass_max_msun, or {tolerance}"
            ),
        };
        ReportError::KickResponse {
            failure: Box::new(failure),
            help,
        }
    })
}
