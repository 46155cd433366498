//! The `erasure kick-response` text: both frames' cells (with each cell's K, its K/2
//! read-out and R per fixed-centre impulse), the adiabatic fits, and the table's fold into D_II.

use super::table::Table;
use crate::orbit::kick_response::FrameResponse;
use crate::report::kick_response::KickResponseReport;
use crate::report::table_fold::TableFold;

fn frame_table(fr: &FrameResponse, title: &str) -> String {
    let mut t = Table::new(&[
        "M [M_sun]",
        "b [kpc]",
        "u [km/s]",
        "b/u [Gyr]",
        "slope",
        "+-",
        "scatter",
        "K",
        "R",
        "+-",
        "R(K/2)",
        "R/fixed imp",
        "+-",
        "R_energy",
        "+-",
        "meas/imp",
        "rms impulse [kpc km/s]",
    ])
    .titled(title);
    for c in &fr.cells {
        t.push_row([
            format!("{:.2e}", c.mass_msun),
            format!("{:.3}", c.impact_parameter_kpc),
            format!("{:.1}", c.speed_km_s),
            format!("{:.4}", c.crossing_time_gyr),
            format!("{:.4}", c.slope),
            format!("{:.4}", c.slope_error),
            format!("{:.3}", c.scatter),
            format!("{:.2}", c.crossing_times),
            format!("{:.4}", c.response),
            format!("{:.4}", c.response_error),
            format!("{:.4}", c.response_half_window),
            format!("{:.4}", c.response_per_fixed_impulse),
            format!("{:.4}", c.response_per_fixed_impulse_error),
            format!("{:.4}", c.response_energy),
            format!("{:.4}", c.response_energy_error),
            format!("{:.3}", c.measurement_slope),
            format!("{:.4e}", c.rms_impulse_kpc_km_s),
        ]);
    }
    let mut out = t.to_string();
    for f in &fr.adiabatic_fits {
        let chi2 = f.chi2_per_dof.map_or_else(
            || format!("n/a ({} degrees of freedom)", f.degrees_of_freedom),
            |x| format!("{x:.3}"),
        );
        out.push_str(&format!(
            "  (1 + (omega b/u)^2)^(-gamma), omega = {} = {:.2} km/s/kpc: gamma = {:.3} +- {:.3}, chi^2/dof = {chi2} over {} cells\n",
            f.frequency, f.omega_km_s_kpc, f.gamma, f.gamma_error, f.cells_used
        ));
    }
    out
}

/// The `erasure kick-response` table: both frames' cells and adiabatic fits.
pub fn kick_response_text(report: &KickResponseReport, source: &str, seconds: f64) -> String {
    let r = &report.response;
    let mut out = format!(
        "Kick response ({}): {} x {} x {} cells (M, b, u) x {} flybys, both frames, in {:.1} s\n\
         star r = {:.3} kpc, v = {:.2} km/s; tau_lib = {:.4} Gyr ({}); P_r = {:.4} Gyr; K = tau_lib/tau in [{}, {}] crossing times; DOP853 tolerance {:e}\n\
         share of the impulse D_II below each speed node {:?}\n",
        source,
        r.masses_msun.len(),
        r.impact_parameters_kpc.len(),
        r.speeds_km_s.len(),
        r.samples_per_cell,
        seconds,
        r.star_radius_kpc,
        r.star_speed_km_s,
        r.libration_period_gyr,
        if r.libration_period_measured {
            "measured"
        } else {
            "model"
        },
        r.radial_period_gyr,
        r.min_crossing_times,
        r.crossing_times,
        r.tolerance,
        r.speed_quantiles,
    );
    out.push_str(&frame_table(
        &r.inertial,
        "Inertial frame (Galactic centre fixed), against the star's impulse",
    ));
    out.push_str(&frame_table(
        &r.galactic_centre,
        "Galactic-centre frame, against the tidal impulse",
    ));
    out.push_str(&fold_text(&report.fold));
    out.push_str(&format!(
        "Loose cells (error > {:.0}% of R) carrying more than {:.0}% of either frame's D_cal were refined to 4x their flybys, round after round up to [kick_response] max_samples: {} round(s)\n",
        100.0 * report.fold.loose_cell_relative_error,
        100.0 * crate::report::table_fold::LOOSE_CELL_SHARE_LIMIT,
        report.refinement_rounds
    ));
    out.push_str(&format!(
        "Definition: {}\nApproximations: {}\n",
        r.definition, r.approximations
    ));
    out
}

/// The fold of the table into D_II and the share its loose cells carry.
fn fold_text(f: &TableFold) -> String {
    let mut out = format!(
        "D_II folded from this table over {:.3e} to {:.3e} M_sun (error: spread over tables drawn from the cells' errors):\n",
        f.mass_min_msun, f.mass_max_msun
    );
    for (name, x) in [
        ("fixed centre   ", &f.inertial),
        ("Galactic centre", &f.galactic_centre),
    ] {
        let largest = x.loose.first().map_or_else(String::new, |c| {
            format!(
                "; largest {:.2}% at M = {:.2e} M_sun, b = {:.3} kpc, u = {:.1} km/s",
                100.0 * c.share,
                c.mass_msun,
                c.impact_parameter_kpc,
                c.speed_km_s
            )
        });
        out.push_str(&format!(
            "  {name}: D_cal = {:.4} +- {:.4} kpc^2 km^2 s^-2 Gyr^-1, {:.4} of the impulse D ({:.4}); \
             {:.2}% of D_cal from b below the smallest b (R held there); \
             {} cells with error > {:.0}% of R carry {:.2}% of D_cal{largest}\n",
            x.d_calibrated_kpc2_km2_s2_per_gyr,
            x.d_calibrated_error_kpc2_km2_s2_per_gyr,
            x.d_calibrated_kpc2_km2_s2_per_gyr / x.d_impulse_kpc2_km2_s2_per_gyr,
            x.d_impulse_kpc2_km2_s2_per_gyr,
            100.0 * x.share_below_smallest_impact_parameter,
            x.loose_cells,
            100.0 * f.loose_cell_relative_error,
            100.0 * x.loose_share,
        ));
    }
    out
}
