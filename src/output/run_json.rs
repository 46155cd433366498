//! The `erasure run --json` object: external units in every key name (Gyr, kpc km/s,
//! kpc^2 km^2 s^-2 per Gyr, M_sun, kpc, km/s). Only observes a `RunSummary`.
//!
//! 68% intervals are `[lo, hi]` pairs (`*_ci68`, one per output time for the time series):
//! Clopper-Pearson for fractions, chi-squared with effective degrees of freedom for D_measured
//! (`montecarlo::statistics`); null where undefined. The `*_stderr` keys are the large-N errors
//! (the binomial one is 0 at 0/N and N/N: read the interval there).
//!
//! A statistic the sample does not define (a standard error of 1 star, a kurtosis below 4
//! stars, a share of 0 escapes) is null with a sibling `<key>_na_reason` (`report::na`); the
//! sibling is there only when some value is not available.

use crate::montecarlo::star::Mode;
use crate::montecarlo::statistics::{Interval, Stat, TimeSample};
use crate::montecarlo::summary::RunSummary;
use crate::report::na;
use crate::subhalo::KickFrame;
use crate::units;
use serde_json::{Map, Value, json};

/// "pendulum" | "free".
pub fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Pendulum => "pendulum",
        Mode::Free => "free",
    }
}

/// "fixed_centre" | "tidal".
pub fn kick_name(kick: KickFrame) -> &'static str {
    kick.as_kick_str()
}

/// A JSON number, or null for NaN/inf (JSON has no NaN).
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn nums(v: impl IntoIterator<Item = f64>) -> Value {
    Value::Array(v.into_iter().map(num).collect())
}

/// [lo, hi] times `factor`.
fn interval(i: Interval, factor: f64) -> Value {
    json!([num(i.lo * factor), num(i.hi * factor)])
}

fn intervals(v: impl IntoIterator<Item = Interval>, factor: f64) -> Value {
    Value::Array(v.into_iter().map(|i| interval(i, factor)).collect())
}

/// A statistic as a JSON number (null where not available; the reason goes beside it).
fn stat(s: Stat) -> Stat<Value> {
    s.map(num)
}

fn stat_interval(s: Stat<Interval>, factor: f64) -> Stat<Value> {
    s.map(|i| interval(i, factor))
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
            let mut o = Map::new();
            o.insert("mass_min_msun".into(), num(b.mass_lo));
            o.insert("mass_max_msun".into(), num(b.mass_hi));
            let d = b.d_measured;
            let key = "d_ii_measured_kpc2_km2_s2_per_gyr";
            na::insert(&mut o, key, stat(d.map(|d| d_gyr(d.value))));
            let key = "d_ii_measured_stderr_kpc2_km2_s2_per_gyr";
            na::insert(&mut o, key, stat(d.and_then(|d| d.stderr).map(d_gyr)));
            let key = "d_ii_measured_ci68_kpc2_km2_s2_per_gyr";
            na::insert(&mut o, key, stat_interval(b.d_measured_ci68, d_gyr(1.0)));
            let key = "d_ii_measured_degrees_of_freedom";
            na::insert(&mut o, key, stat(b.d_measured_degrees_of_freedom));
            o.insert(
                "d_ii_analytic_kpc2_km2_s2_per_gyr".into(),
                num(d_gyr(b.d_analytic)),
            );
            let k = b.excess_kurtosis;
            na::insert(&mut o, "kick_sum_excess_kurtosis", stat(k.map(|k| k.value)));
            let key = "kick_sum_excess_kurtosis_stderr";
            na::insert(&mut o, key, stat(k.and_then(|k| k.stderr)));
            o.insert(
                "expected_encounters_per_star".into(),
                num(b.expected_encounters_per_star),
            );
            o.insert(
                "escaped_with_largest_kick_here".into(),
                b.escaped_with_largest_kick_here.into(),
            );
            Value::Object(o)
        })
        .collect();
    let mut o = Map::new();
    let per_time = |f: &dyn Fn(&TimeSample) -> f64| nums(series.iter().map(f));
    let stats = |f: &dyn Fn(&TimeSample) -> Stat| -> Vec<Stat<Value>> {
        series.iter().map(|p| stat(f(p))).collect()
    };
    o.insert("seed".into(), s.seed.into());
    o.insert("stars".into(), s.stars.into());
    o.insert("threads".into(), threads.into());
    o.insert("mode".into(), mode_name(s.mode).into());
    o.insert("kick".into(), kick_name(s.kick).into());
    o.insert("encounters".into(), s.encounters.into());
    let rate = num(units::per_time_unit_to_per_myr(s.encounter_rate));
    o.insert("encounter_rate_per_myr".into(), rate);
    o.insert("times_gyr".into(), per_time(&|p| units::to_gyr(p.time)));
    o.insert(
        "delta_i_rms_kpc_km_s".into(),
        per_time(&|p| p.delta_i_rms.value),
    );
    let key = "delta_i_rms_stderr_kpc_km_s";
    na::insert_series(&mut o, key, &stats(&|p| p.delta_i_rms.stderr));
    let analytic = per_time(&|p| (2.0 * s.d_analytic * p.time).sqrt());
    o.insert("delta_i_rms_analytic_kpc_km_s".into(), analytic);
    o.insert("escaped_fraction".into(), per_time(&|p| p.escaped.value));
    let key = "escaped_fraction_stderr";
    na::insert_series(&mut o, key, &stats(&|p| p.escaped.stderr));
    let ci = intervals(series.iter().map(|p| p.escaped_ci68), 1.0);
    o.insert("escaped_fraction_ci68".into(), ci);
    o.insert(
        "untrapped_fraction".into(),
        per_time(&|p| p.untrapped.value),
    );
    let key = "untrapped_fraction_stderr";
    na::insert_series(&mut o, key, &stats(&|p| p.untrapped.stderr));
    let ci = intervals(series.iter().map(|p| p.untrapped_ci68), 1.0);
    o.insert("untrapped_fraction_ci68".into(), ci);
    let free = nums(s.predicted_escaped_free.iter().copied());
    o.insert("predicted_escaped_fraction_free".into(), free);
    let lib = s
        .predicted_escaped_libration
        .as_ref()
        .map_or(Value::Null, |v| nums(v.iter().copied()));
    o.insert("predicted_escaped_fraction_libration".into(), lib);
    o.insert(
        "predicted_escaped_fraction_libration_numerical_error".into(),
        num(s.libration_numerical_error),
    );
    let d = per_time(&|p| d_gyr(p.diffusion.value));
    o.insert("d_ii_measured_kpc2_km2_s2_per_gyr".into(), d);
    let key = "d_ii_measured_stderr_kpc2_km2_s2_per_gyr";
    na::insert_series(&mut o, key, &stats(&|p| p.diffusion.stderr.map(d_gyr)));
    let ci: Vec<Stat<Value>> = series
        .iter()
        .map(|p| stat_interval(p.diffusion_ci68, d_gyr(1.0)))
        .collect();
    na::insert_series(&mut o, "d_ii_measured_ci68_kpc2_km2_s2_per_gyr", &ci);
    for (key, d) in [
        ("d_ii_analytic_kpc2_km2_s2_per_gyr", s.d_analytic),
        (
            "d_ii_analytic_fixed_centre_kpc2_km2_s2_per_gyr",
            s.d_analytic_fixed_centre,
        ),
        (
            "d_ii_analytic_tidal_kpc2_km2_s2_per_gyr",
            s.d_analytic_tidal,
        ),
    ] {
        o.insert(key.into(), num(d_gyr(d)));
    }
    let err = s
        .d_analytic_tidal_error
        .map_or(Value::Null, |e| num(d_gyr(e)));
    o.insert(
        "d_ii_analytic_tidal_quadrature_error_kpc2_km2_s2_per_gyr".into(),
        err,
    );
    o.insert("half_width_kpc_km_s".into(), num(s.half_width));
    let tau = num(units::to_gyr(s.libration_period));
    o.insert("libration_period_gyr".into(), tau);
    o.insert("t_diff_gyr".into(), num(units::to_gyr(s.diffusion_time)));
    o.insert("diffusion_strength".into(), num(s.diffusion_strength));
    let share = s.single_kick_escape_share;
    na::insert(
        &mut o,
        "single_kick_escape_share",
        stat(share.map(|e| e.value)),
    );
    let key = "single_kick_escape_share_stderr";
    na::insert(&mut o, key, stat(share.and_then(|e| e.stderr)));
    let key = "single_kick_escape_share_ci68";
    na::insert(
        &mut o,
        key,
        stat_interval(s.single_kick_escape_share_ci68, 1.0),
    );
    let threshold = num(s.single_kick_threshold);
    o.insert("single_kick_threshold_kpc_km_s".into(), threshold);
    o.insert("largest_kick".into(), largest.unwrap_or(Value::Null));
    o.insert("mass_bins".into(), Value::Array(bins));
    let hybrid = serde_json::to_value(&s.hybrid).unwrap_or(Value::Null);
    o.insert("hybrid".into(), hybrid);
    o.insert("version".into(), crate::provenance::VERSION.into());
    o.insert("git_commit".into(), crate::provenance::git_commit().into());
    o.insert("scenario".into(), scenario);
    Value::Object(o)
}
