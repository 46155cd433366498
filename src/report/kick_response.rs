//! `erasure kick-response`: the impulse calibrated from test-particle flybys (the
//! measurement itself is `orbit::kick_response`). [`kick_response`] is the pure function of
//! a `Scenario`; its [`KickResponse`] is what the JSON, the table and the HDF5 file show.

use super::ReportError;
use super::flyby::flyby_host;
use super::table_fold::{
    FrameValue, LOOSE_CELL_SHARE_LIMIT, TableFold, table_fold, table_fold_values,
};
use crate::orbit::failure::ResponseFailure;
use crate::orbit::grid::log_spaced;
use crate::orbit::kick_response::{KickResponse, ResponseSpec, measure_response, speed_nodes};
use crate::orbit::kick_table::{assemble, flybys_to_measure, measure_cells};
use crate::scenario::Scenario;
use crate::scenario::error::echoed;
use crate::subhalo::response::ResponseTable;

/// The measurement set-up of `s`: the flyby star and host of docs/design.md 2.6 (with
/// `[kick_response] speed_offset_km_s`), the population's profile and speed law, the grid.
pub fn spec(s: &Scenario) -> Result<ResponseSpec, ReportError> {
    let (host, resonance) = flyby_host(s)?;
    let k = &s.kick_response;
    let r = s.halo().v0 / s.bar.pattern_speed;
    let population = s.population();
    let (speeds, quantiles) = speed_nodes(&population.velocities, k.speeds);
    let b_max = population.max_impact_parameter;
    if k.impact_parameter_min > b_max {
        return Err(ReportError::Invalid(format!(
            "kick_response.impact_parameter_min_kpc = {} is above subhaloes.max_impact_parameter_kpc = {}",
            echoed(&k.impact_parameter_min.to_string()),
            echoed(&b_max.to_string())
        )));
    }
    let star_speed = host.halo.circular_velocity(r) + k.speed_offset;
    let masses = log_spaced(k.mass_min, k.mass_max, k.masses);
    let impact_parameters = log_spaced(k.impact_parameter_min, b_max, k.impact_parameters);
    check_resolved(
        &population.profile,
        &masses,
        &impact_parameters,
        &speeds,
        star_speed,
    )?;
    Ok(ResponseSpec {
        star_speed,
        host,
        resonance,
        star_radius: r,
        profile: population.profile,
        velocities: population.velocities,
        masses,
        impact_parameters,
        speed_quantiles: quantiles,
        speeds,
        samples: k.samples,
        crossing_times: k.crossing_times,
        min_crossing_times: k.min_crossing_times,
        tolerance: k.tolerance,
        seed: s.seed,
    })
}

/// The weakest impulse |Delta v| = (2 G M/u) h(b) a cell may have, as a fraction of the star's
/// speed v_*. Numerical: R = sum Delta I_sim^2 / sum Delta I_imp^2 divides by the measured
/// change of the impulse-kicked orbit, and a kick below ~1e-16 v_* (one ulp of the star's
/// velocity) is lost when it is added, so R was inf or NaN (`mass_min_msun = 1e-300`, or
/// `impact_parameter_min_kpc = 1e-300`, where a Plummer kick vanishes as b). 1e-12 v_* keeps
/// four decades above rounding; the fiducial grid's weakest cell (1e8 M_sun at b_max = 210 kpc) kicks by ~3e-5 v_*.
pub const MIN_RESOLVED_IMPULSE: f64 = 1e-12;

/// Every cell's impulse at least [`MIN_RESOLVED_IMPULSE`] v_*, or an error naming the keys.
fn check_resolved(
    profile: &crate::subhalo::SubhaloProfile,
    masses: &[f64],
    impact_parameters: &[f64],
    speeds: &[f64],
    star_speed: f64,
) -> Result<(), ReportError> {
    if !(star_speed.is_finite() && star_speed > 0.0) {
        return Err(ReportError::Invalid(format!(
            "kick_response.speed_offset_km_s: the star's speed v_c(r_res) + speed_offset_km_s is \
             {star_speed} km/s; allowed: an offset that leaves it > 0"
        )));
    }
    for &m in masses {
        let r_s = profile.scale_radius(m);
        for &b in impact_parameters {
            for &u in speeds {
                let dv = 2.0 * crate::units::G * m / u * profile.impulse_shape(b, r_s);
                if !(dv.is_finite() && dv >= MIN_RESOLVED_IMPULSE * star_speed) {
                    return Err(ReportError::Invalid(format!(
                        "kick_response.mass_min_msun, kick_response.impact_parameter_min_kpc, \
                         kick_response.speed_offset_km_s or subhaloes.max_impact_parameter_kpc: \
                         the cell M = {m:e} M_sun, b = {b:e} \
                         kpc, |u| = {u:e} km/s kicks by |Delta v| = {dv:e} km/s; allowed: a grid \
                         whose every impulse is at least {MIN_RESOLVED_IMPULSE:e} of the star's \
                         speed {star_speed:.4} km/s (numerical: a smaller kick is lost in the \
                         rounding of the star's velocity and R = 0/0)"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// The response of scenario `s` (pure; `tick` once per flyby, for a progress bar). A failed
/// orbit is reported with its cell and the keys that would let it be integrated.
pub fn kick_response(s: &Scenario, tick: &(dyn Fn() + Sync)) -> Result<KickResponse, ReportError> {
    measure_response(&spec(s)?, tick).map_err(|failure| orbit_failure(s, failure, true))
}

/// The measured table and what it gives folded into D_II over its own masses.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct KickResponseReport {
    #[serde(flatten)]
    pub response: KickResponse,
    pub fold: TableFold,
    /// Rounds of refinement the loose cells took.
    pub refinement_rounds: usize,
}

/// Rounds of refinement at most (each multiplies a loose cell's flybys by 4).
pub const REFINEMENT_ROUNDS: usize = 4;

/// [`kick_response`] with its cells refined, and the fold of its table (`report::table_fold`):
/// while a cell whose error exceeds half its R carries more than 1% of either frame's folded
/// D_II, or a cell carrying share f of it has fewer than f n_cells samples / 2 flybys, that cell
/// gets four times its flybys (up to `[kick_response] max_samples`, at most
/// [`REFINEMENT_ROUNDS`] rounds); `tick` once per flyby, `grow(n)` before a round that adds n
/// flybys. Why by share: the real kicks are heavy-tailed (in the fiducial model 0.1% of the
/// encounters drawn from the D_II integrand carry 10% of D_cal), and a cell of few flybys where
/// D_cal lives misses the tail that the direct estimate samples.
pub fn kick_response_report(
    s: &Scenario,
    tick: &(dyn Fn() + Sync),
    grow: &dyn Fn(u64),
) -> Result<KickResponseReport, ReportError> {
    let sp = spec(s)?;
    let failed = |failure| orbit_failure(s, failure, true);
    let n_cells = sp.masses.len() * sp.impact_parameters.len() * sp.speeds.len();
    let mut counts = vec![sp.samples; n_cells];
    let mut measured = measure_cells(&sp, &counts, None, tick).map_err(failed)?;
    let mut response = assemble(&sp, &measured);
    let mut fold = fold_of(s, &response.table)?;
    let mut rounds = 0;
    while rounds < REFINEMENT_ROUNDS {
        let mut refined = false;
        // flybys by share: a cell carrying share f of either frame's D_cal is due at least
        // f n_cells samples / 2 flybys (a cell of average share keeps its own), so the cells where
        // D_cal lives sample its heavy tail as densely as the direct estimate does
        let due = |f: f64| (f * (n_cells * sp.samples) as f64 / 2.0).ceil() as usize;
        let mut wanted: Vec<usize> = (0..n_cells)
            .map(|c| due(fold.inertial.cell_shares[c].max(fold.galactic_centre.cell_shares[c])))
            .collect();
        for c in fold
            .inertial
            .loose_above(LOOSE_CELL_SHARE_LIMIT)
            .chain(fold.galactic_centre.loose_above(LOOSE_CELL_SHARE_LIMIT))
        {
            wanted[c.index] = usize::MAX;
        }
        for c in 0..n_cells {
            if counts[c] < wanted[c] && counts[c] < s.kick_response.max_samples {
                counts[c] = (4 * counts[c]).min(s.kick_response.max_samples);
                refined = true;
            }
        }
        if !refined {
            break;
        }
        rounds += 1;
        grow(flybys_to_measure(&counts, Some(&measured)) as u64);
        measured = measure_cells(&sp, &counts, Some(measured), tick).map_err(failed)?;
        response = assemble(&sp, &measured);
        fold = fold_of(s, &response.table)?;
    }
    Ok(KickResponseReport {
        response,
        fold,
        refinement_rounds: rounds,
    })
}

/// The fold of `table` in the host of scenario `s`, over the `[kick_response]` masses.
pub fn fold_of(s: &Scenario, table: &ResponseTable) -> Result<TableFold, ReportError> {
    let (_, resonance) = flyby_host(s)?;
    let k = &s.kick_response;
    Ok(table_fold(
        &resonance,
        &s.population(),
        table,
        (k.mass_min, k.mass_max),
        s.seed,
    ))
}

/// D_cal and its spread of both frames of `table` in the host of scenario `s`, as [`fold_of`]
/// reports them, without the cells' shares.
pub fn fold_values_of(s: &Scenario, table: &ResponseTable) -> Result<[FrameValue; 2], ReportError> {
    let (_, resonance) = flyby_host(s)?;
    let k = &s.kick_response;
    Ok(table_fold_values(
        &resonance,
        &s.population(),
        table,
        (k.mass_min, k.mass_max),
        s.seed,
    ))
}

/// A failed flyby orbit of scenario `s`, with the keys that would let it be integrated; with
/// `grid_impact_parameters`, the grid's smallest b among them (the direct estimate draws b
/// from the whole disc, so it has no such key).
pub(super) fn orbit_failure(
    s: &Scenario,
    failure: ResponseFailure,
    grid_impact_parameters: bool,
) -> ReportError {
    let tolerance = format!(
        "a looser kick_response.tolerance (now {:e})",
        s.kick_response.tolerance
    );
    let larger = if grid_impact_parameters {
        "kick_response.impact_parameter_min_kpc or subhaloes.scale_radius_factor"
    } else {
        "subhaloes.scale_radius_factor"
    };
    let help = match failure {
        ResponseFailure::Libration(_) => format!("try {tolerance}"),
        // A close, compact subhalo: its pulse is short (the step is capped at a tenth of
        // tau = sqrt(b^2 + r_s^2)/u) and its force steep.
        ResponseFailure::Cell(_) => format!(
            "the subhalo passes too close or is too compact for the integrator: try a larger \
             {larger}, a smaller kick_response.mass_max_msun, or {tolerance}"
        ),
    };
    ReportError::KickResponse {
        failure: Box::new(failure),
        help,
    }
}
