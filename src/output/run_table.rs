//! `erasure run`'s text table: a view of a `RunSummary` (and the scenario it ran), with the
//! unit of every number. A statistic the sample does not define shows as "n/a (REASON)", e.g.
//! "n/a (1 star)" for a standard error, "n/a (< 4 stars)" for a kurtosis, "n/a (0 escapes)".

use crate::montecarlo::statistics::Interval;
use crate::montecarlo::summary::RunSummary;
use crate::output::run_json::{kick_name, mode_name};
use crate::output::table::stat_cell;
use crate::scenario::Scenario;
use crate::units;
use std::fmt::Write;

/// The table of a run of `scenario` on `threads` threads.
// Writing into a String cannot fail: the `unwrap`s below never panic.
pub fn run_text(s: &RunSummary, scenario: &Scenario, threads: usize) -> String {
    let per_gyr = units::per_time_unit_to_per_gyr;
    let mut t = String::new();
    writeln!(
        t,
        "erasure run: {} ({} stars, seed {}, {} threads, mode {}, kick {})",
        scenario.source,
        s.stars,
        s.seed,
        threads,
        mode_name(s.mode),
        kick_name(s.kick)
    )
    .unwrap();
    writeln!(t, "resonance: {}", scenario.resonance_provenance()).unwrap();
    writeln!(
        t,
        "encounters: {} ({:.4e} per star per Myr); Delta I_half = {:.4} kpc km/s; tau_lib = {:.4} Gyr",
        s.encounters,
        units::per_time_unit_to_per_myr(s.encounter_rate),
        s.half_width,
        units::to_gyr(s.libration_period)
    ).unwrap();
    writeln!(
        t,
        "D_II analytic: fixed centre {:.4e}, tidal {:.4e}{} kpc^2 km^2 s^-2 / Gyr; used: {}{} = {:.4e}",
        per_gyr(s.d_analytic_fixed_centre),
        per_gyr(s.d_analytic_tidal),
        s.d_analytic_tidal_error.map_or(String::new(), |e| format!(
            " (+- {:.1e} quadrature)",
            per_gyr(e)
        )),
        kick_name(s.kick),
        if scenario.subhaloes.response == crate::scenario::ResponseModel::Calibrated {
            ", calibrated by the measured kick response (subhaloes.response)"
        } else {
            ""
        },
        per_gyr(s.d_analytic)
    )
    .unwrap();
    if let Some(table) = &scenario.response_table {
        writeln!(t, "response table: {}", table.source.describe()).unwrap();
    }
    writeln!(
        t,
        "t_diff = {:.4e} Gyr, Delta = (4/pi) tau_lib / t_diff = {:.4e}",
        units::to_gyr(s.diffusion_time),
        s.diffusion_strength
    )
    .unwrap();
    writeln!(t).unwrap();
    writeln!(
        t,
        "{:>8} {:>22} {:>26} {:>25} {:>25} {:>10} {:>10}",
        "t [Gyr]",
        "dI_rms [kpc km/s]",
        "D_meas [kpc2km2/s2/Gyr]",
        "escaped [68% CI]",
        "untrapped [68% CI]",
        "pred free",
        "pred lib"
    )
    .unwrap();
    for (k, p) in s.series.iter().enumerate() {
        let lib = s
            .predicted_escaped_libration
            .as_ref()
            .map_or("-".to_string(), |v| format!("{:.4}", v[k]));
        writeln!(
            t,
            "{:>8.3} {:>10.4} +- {:<8} {:>12.4e} +- {:<9} {:>7.4} {:<17} {:>7.4} {:<17} {:>10.4} {:>10}",
            units::to_gyr(p.time),
            p.delta_i_rms.value,
            stat_cell(p.delta_i_rms.stderr, |e| format!("{e:.2e}")),
            per_gyr(p.diffusion.value),
            stat_cell(p.diffusion.stderr, |e| format!("{:.2e}", per_gyr(e))),
            p.escaped.value,
            interval(p.escaped_ci68),
            p.untrapped.value,
            interval(p.untrapped_ci68),
            s.predicted_escaped_free[k],
            lib
        ).unwrap();
    }
    writeln!(t).unwrap();
    writeln!(
        t,
        "mass bins at the last time (D in kpc^2 km^2 s^-2 / Gyr; kurtosis 0 if Gaussian, +- sqrt(24/N) = {:.2}):",
        (24.0 / s.stars as f64).sqrt()
    ).unwrap();
    writeln!(
        t,
        "{:>10} {:>10} {:>28} {:>12} {:>10}",
        "M_lo", "M_hi", "D_meas", "D_analytic", "kurtosis"
    )
    .unwrap();
    for b in &s.bins {
        writeln!(
            t,
            "{:>10.2e} {:>10.2e} {:>14} +- {:<10} {:>12.4e} {:>10}",
            b.mass_lo,
            b.mass_hi,
            stat_cell(b.d_measured, |d| format!("{:.4e}", per_gyr(d.value))),
            stat_cell(b.d_measured.and_then(|d| d.stderr), |e| format!(
                "{:.2e}",
                per_gyr(e)
            )),
            per_gyr(b.d_analytic),
            stat_cell(b.excess_kurtosis, |k| format!("{:.2}", k.value))
        )
        .unwrap();
    }
    writeln!(t).unwrap();
    let share = s.single_kick_escape_share;
    writeln!(
        t,
        "single-kick escapes (escaping kick >= {:.3} kpc km/s): {} ",
        s.single_kick_threshold,
        stat_cell(share, |e| format!(
            "{:.3} +- {} of escapes",
            e.value,
            stat_cell(e.stderr, |x| format!("{x:.3}"))
        ))
    )
    .unwrap();
    if let Some((star, e)) = s.largest_kick {
        writeln!(
            t,
            "largest kick: star {star}, M = {:.3e} M_sun, b = {:.3} kpc, u = {:.1} km/s, Delta I = {:.4} kpc km/s ({:.3} Delta I_half)",
            e.mass,
            e.impact_parameter,
            e.speed,
            e.delta_i,
            e.delta_i / s.half_width
        ).unwrap();
    }
    if let Some(h) = &s.hybrid {
        writeln!(
            t,
            "hybrid sampler: weak kicks |Delta I| <= L = {:.4} kpc km/s ({} Delta I_half) as Gaussian sums per {:.3} Myr step; strong {:.4e} per star per Myr (proposals {:.4e}, all encounters {:.4e}); the strong set carries {:.3} of D ({} counted as encounters)",
            h.kick_limit_kpc_km_s,
            h.weak_kick_limit,
            h.step_myr,
            h.strong_rate_per_myr,
            h.proposal_rate_per_myr,
            h.total_rate_per_myr,
            h.strong_share_of_d,
            s.encounters
        )
        .unwrap();
        for d in &h.decades {
            writeln!(
                t,
                "  weak {:>9.2e}..{:<9.2e} M_sun: D_weak {:.4e} of {:.4e} kpc^2 km^2 s^-2 / Gyr, excess kurtosis per step {:.3}, per tau_lib {:.3e}",
                d.mass_lo_msun,
                d.mass_hi_msun,
                d.d_weak_kpc2_km2_s2_per_gyr,
                d.d_total_kpc2_km2_s2_per_gyr,
                d.kurtosis_step,
                d.kurtosis_libration
            )
            .unwrap();
        }
        writeln!(
            t,
            "  whole weak sum: 2 pi kappa_lib = {:.4}; escape-rate change by its fourth cumulant {:.2e} (required <= {:.0e}: {}); overshoot scale l_4 = {:.4} Delta I_half (approximation, see docs/scenario_keys.md, Hybrid sampler)",
            h.kurtosis_turn,
            h.escape_rate_correction,
            h.escape_rate_correction_bound,
            if h.kurtosis_ok {
                "ok"
            } else {
                "WARNING: above the bound, lower weak_kick_limit"
            },
            h.weak_jump_scale_over_half_width
        )
        .unwrap();
    }
    writeln!(
        t,
        "predictions: 'pred free' = free diffusion between walls at +-Delta I_half; 'pred lib' = J Fokker-Planck (slow-diffusion limit, approximate; numerical error {:.1e})",
        s.libration_numerical_error
    ).unwrap();
    t
}

/// A Clopper-Pearson 68% interval as "[lo, hi]" (never empty, also at 0/N and N/N).
fn interval(c: Interval) -> String {
    format!("[{:.4}, {:.4}]", c.lo, c.hi)
}
