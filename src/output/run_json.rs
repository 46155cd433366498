//! The `erasure run --json` object: external units in every key name (Gyr, kpc km/s,
//! kpc^2 km^2 s^-2 per Gyr, M_sun, kpc, km/s). Only observes a `RunSummary`.
//!
//! 68% intervals are `[lo, hi]` pairs (`*_ci68`, one per output time for the time series):
//! Clopper-Pearson for fractions, chi-squared with effective degrees of freedom for D_measured
//! (`montecarlo::statistics`); null where undefined. The `*_stderr` keys are the large-N errors
//! (the binomial one is 0 at 0/N and N/N: read the interval there).

use crate::montecarlo::encounter::KickModel;
use crate::montecarlo::star::Mode;
use crate::montecarlo::statistics::Interval;
use crate::montecarlo::summary::RunSummary;
use crate::units;
use serde_json::{Value, json};

/// "pendulum" | "free".
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Pendulum => "pendulum",
        Mode::Free => "free",
    }
}

/// "fixed_centre" | "tidal".
pub fn kick_name(kick: KickModel) -> &'static str {
    match kick {
        KickModel::FixedCentre => "fixed_centre",
        KickModel::Tidal => "tidal",
    }
}

/// A JSON number, or null for NaN/inf (JSON has no NaN).
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn nums(v: impl IntoIterator<Item = f64>) -> Value {
    Value::Array(v.into_iter().map(num).collect())
}

/// [lo, hi] times `factor`, or null when undefined.
fn interval(i: Option<Interval>, factor: f64) -> Value {
    i.map_or(Value::Null, |i| {
        json!([num(i.lo * factor), num(i.hi * factor)])
    })
}

fn intervals(v: impl IntoIterator<Item = Option<Interval>>, factor: f64) -> Value {
    Value::Array(v.into_iter().map(|i| interval(i, factor)).collect())
}

fn d_gyr(d: f64) -> f64 {
    units::per_time_unit_to_per_gyr(d)
}

/// The run as one JSON object. `threads` is recorded as given (it changes no other value).
pub fn run_json(s: &RunSummary, threads: usize, scenario: Value) -> Value {
    let series = &s.series;
    let largest = s.largest_kick.map(|(star, e)| {
        json!({
            "star": star,
            "mass_msun": num(e.mass),
            "impact_parameter_kpc": num(e.impact_parameter),
            "speed_km_s": num(e.speed),
            "delta_i_kpc_km_s": num(e.delta_i),
            "delta_i_over_half_width": num(e.delta_i / s.half_width),
        })
    });
    let bins: Vec<Value> = s
        .bins
        .iter()
        .map(|b| {
            json!({
                "mass_min_msun": num(b.mass_lo),
                "mass_max_msun": num(b.mass_hi),
                "d_ii_measured_kpc2_km2_s2_per_gyr": num(d_gyr(b.d_measured.value)),
                "d_ii_measured_stderr_kpc2_km2_s2_per_gyr": num(d_gyr(b.d_measured.stderr)),
                "d_ii_measured_ci68_kpc2_km2_s2_per_gyr": interval(b.d_measured_ci68, d_gyr(1.0)),
                "d_ii_measured_degrees_of_freedom": num(b.d_measured_degrees_of_freedom),
                "d_ii_analytic_kpc2_km2_s2_per_gyr": num(d_gyr(b.d_analytic)),
                "kick_sum_excess_kurtosis": num(b.excess_kurtosis),
                "kick_sum_excess_kurtosis_stderr": num(b.excess_kurtosis_stderr),
                "expected_encounters_per_star": num(b.expected_encounters_per_star),
                "escaped_with_largest_kick_here": b.escaped_with_largest_kick_here,
            })
        })
        .collect();
    json!({
        "seed": s.seed,
        "stars": s.stars,
        "threads": threads,
        "mode": mode_name(s.mode),
        "kick": kick_name(s.kick),
        "encounters": s.encounters,
        "encounter_rate_per_myr": num(units::per_time_unit_to_per_myr(s.encounter_rate)),
        "times_gyr": nums(series.iter().map(|p| units::to_gyr(p.time))),
        "delta_i_rms_kpc_km_s": nums(series.iter().map(|p| p.delta_i_rms.value)),
        "delta_i_rms_stderr_kpc_km_s": nums(series.iter().map(|p| p.delta_i_rms.stderr)),
        "delta_i_rms_analytic_kpc_km_s": nums(series.iter().map(|p| (2.0 * s.d_analytic * p.time).sqrt())),
        "escaped_fraction": nums(series.iter().map(|p| p.escaped.value)),
        "escaped_fraction_stderr": nums(series.iter().map(|p| p.escaped.stderr)),
        "escaped_fraction_ci68": intervals(series.iter().map(|p| p.escaped_ci68), 1.0),
        "untrapped_fraction": nums(series.iter().map(|p| p.untrapped.value)),
        "untrapped_fraction_stderr": nums(series.iter().map(|p| p.untrapped.stderr)),
        "untrapped_fraction_ci68": intervals(series.iter().map(|p| p.untrapped_ci68), 1.0),
        "predicted_escaped_fraction_free": nums(s.predicted_escaped_free.iter().copied()),
        "predicted_escaped_fraction_libration": s
            .predicted_escaped_libration
            .as_ref()
            .map_or(Value::Null, |v| nums(v.iter().copied())),
        "predicted_escaped_fraction_libration_numerical_error": num(s.libration_numerical_error),
        "d_ii_measured_kpc2_km2_s2_per_gyr": nums(series.iter().map(|p| d_gyr(p.diffusion.value))),
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr": nums(series.iter().map(|p| d_gyr(p.diffusion.stderr))),
        "d_ii_measured_ci68_kpc2_km2_s2_per_gyr": intervals(series.iter().map(|p| p.diffusion_ci68), d_gyr(1.0)),
        "d_ii_analytic_kpc2_km2_s2_per_gyr": num(d_gyr(s.d_analytic)),
        "d_ii_analytic_fixed_centre_kpc2_km2_s2_per_gyr": num(d_gyr(s.d_analytic_fixed_centre)),
        "d_ii_analytic_tidal_kpc2_km2_s2_per_gyr": num(d_gyr(s.d_analytic_tidal)),
        "d_ii_analytic_tidal_quadrature_error_kpc2_km2_s2_per_gyr": s.d_analytic_tidal_error.map_or(Value::Null, |e| num(d_gyr(e))),
        "half_width_kpc_km_s": num(s.half_width),
        "libration_period_gyr": num(units::to_gyr(s.libration_period)),
        "t_diff_gyr": num(units::to_gyr(s.diffusion_time)),
        "diffusion_strength": num(s.diffusion_strength),
        "single_kick_escape_share": num(s.single_kick_escape_share.value),
        "single_kick_escape_share_stderr": num(s.single_kick_escape_share.stderr),
        "single_kick_escape_share_ci68": interval(s.single_kick_escape_share_ci68, 1.0),
        "single_kick_threshold_kpc_km_s": num(s.single_kick_threshold),
        "largest_kick": largest.unwrap_or(Value::Null),
        "mass_bins": bins,
        "hybrid": serde_json::to_value(&s.hybrid).unwrap_or(Value::Null),
        "version": crate::provenance::VERSION,
        "git_commit": crate::provenance::GIT_COMMIT,
        "scenario": scenario,
    })
}
