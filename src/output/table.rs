//! Plain-text tables for the terminal: aligned columns, a unit on every number (in the column
//! header, or in a `unit` column), numbers formatted to a fixed count of significant digits.

use crate::report::format::number;
use std::fmt;

/// A table of text cells. The first column is left-aligned (names), the others right-aligned
/// (numbers); a header rule separates the header from the rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub title: Option<String>,
    pub headers: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headers (put the unit in the header: `t_diff [Gyr]`).
    pub fn new<S: AsRef<str>>(headers: &[S]) -> Self {
        Self {
            title: None,
            headers: headers.iter().map(|h| h.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// The same table with a title line above it.
    pub fn titled(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Append a row (missing cells are blank, extra cells are kept and widen the table).
    pub fn push_row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    fn widths(&self) -> Vec<usize> {
        let columns = self
            .rows
            .iter()
            .map(Vec::len)
            .chain([self.headers.len()])
            .max()
            .unwrap_or(0);
        (0..columns)
            .map(|c| {
                self.rows
                    .iter()
                    .chain([&self.headers])
                    .filter_map(|row| row.get(c))
                    .map(|cell| cell.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect()
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let widths = self.widths();
        if let Some(title) = &self.title {
            writeln!(f, "{title}")?;
        }
        let line = |f: &mut fmt::Formatter<'_>, row: &[String]| -> fmt::Result {
            let mut out = String::new();
            for (c, width) in widths.iter().enumerate() {
                let cell = row.get(c).map_or("", String::as_str);
                let pad = width - cell.chars().count();
                if c > 0 {
                    out.push_str("  ");
                }
                if c == 0 {
                    out.push_str(cell);
                    out.push_str(&" ".repeat(pad));
                } else {
                    out.push_str(&" ".repeat(pad));
                    out.push_str(cell);
                }
            }
            writeln!(f, "  {}", out.trim_end())
        };
        line(f, &self.headers)?;
        let rule: usize = widths.iter().sum::<usize>() + 2 * widths.len().saturating_sub(1);
        writeln!(f, "  {}", "-".repeat(rule))?;
        for row in &self.rows {
            line(f, row)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The commands' text reports: views of the report structs (no computation beyond formatting).

pub use crate::montecarlo::statistics::stat_cell;
use crate::report::analytic::{AnalyticReport, BarKind, BarRow};
use crate::report::ferrers_fit::FerrersFitReport;
use crate::report::flyby::{FlybyGridReport, FlybyMapReport, FlybyReport};
use crate::report::paper::{TABLE2_R2, is_table2_layout};

/// `erasure analytic`'s readable report (units on every number).
pub fn analytic_text(r: &AnalyticReport) -> String {
    let res = &r.resonance;
    let ferrers = r
        .bars
        .iter()
        .any(|b| b.scenario_bar && b.bar == BarKind::Ferrers);
    let mut out = format!("erasure analytic: {}\n", r.scenario_source);
    for line in &r.description {
        out.push_str(&format!("  {line}\n"));
    }
    out.push('\n');

    let mut t = Table::new(&["quantity", "value", "unit"]).titled(format!(
        "Resonance n_r = {}, n_phi = {} (paper sec:mathe_background)",
        res.n_r, res.n_phi
    ));
    let (radius_label, exact_label, epsilon_label) = if ferrers {
        (
            "r_res, root in the halo + Ferrers potential",
            "r_res, exact root (the same)",
            "epsilon = |m = 2 amplitude of Phi_Ferrers(r_res)|",
        )
    } else {
        (
            "r_res, flat curve (eq. res_radius)",
            "r_res, exact root in the cored halo",
            "epsilon = |Phi_b(r_res)| (eq. epsilon)",
        )
    };
    let rows = [
        (radius_label, number(res.radius_kpc, 5), "kpc"),
        (exact_label, number(res.radius_exact_kpc, 5), "kpc"),
        (
            "v_c(r_res), halo",
            number(res.circular_velocity_km_s, 5),
            "km/s",
        ),
        (
            "|alpha| (eq. alpha)",
            number(res.alpha_per_kpc2, 4),
            "kpc^-2",
        ),
        (epsilon_label, number(res.epsilon_km2_s2, 4), "(km/s)^2"),
        (
            "Delta I_half = sqrt(4 epsilon/|alpha|)",
            number(res.half_width_kpc_km_s, 4),
            "kpc km/s",
        ),
        (
            "tau_lib = 2 pi/sqrt(|alpha| epsilon)",
            number(res.libration_period_gyr, 4),
            "Gyr",
        ),
    ];
    for (name, value, unit) in rows {
        t.push_row([name.to_string(), value, unit.to_string()]);
    }
    out.push_str(&format!("{t}\n"));

    let mut t = Table::new(&[
        "resonance",
        "n_r",
        "n_phi",
        "r_res [kpc]",
        "Delta I_half / Delta I_CR",
    ])
    .titled(
        "Half-widths relative to co-rotation (Table tab:resonances; analytic bar, any \
         normalisation)",
    );
    for h in &r.half_width_ratios {
        t.push_row([
            h.resonance.to_string(),
            h.n_r.to_string(),
            h.n_phi.to_string(),
            number(h.radius_kpc, 4),
            format!("{:.3}", h.ratio),
        ]);
    }
    out.push_str(&format!("{t}\n"));

    let p = &r.population;
    let mut t = Table::new(&["quantity", "value", "unit"])
        .titled("Subhaloes seen by a star at r_res (sec:many_subhaloes)");
    let rows = [
        (
            "N_loc(r_res), whole mass range",
            number(p.local_density_per_kpc3, 4),
            "kpc^-3",
        ),
        ("P(r_res)", number(p.radial_density_per_kpc3, 4), "kpc^-3"),
        (
            "V = int lambda f/u du",
            number(p.velocity_integral_s_per_km, 4),
            "s/km",
        ),
        ("<u>", number(p.mean_relative_speed_km_s, 4), "km/s"),
        (
            "encounter rate per star (b < b_max)",
            number(p.encounter_rate_per_myr, 4),
            "per Myr",
        ),
        (
            "B(1e8 M_sun), full form",
            number(p.impact_integral_at_1e8, 4),
            "(dimensionless)",
        ),
    ];
    for (name, value, unit) in rows {
        t.push_row([name.to_string(), value, unit.to_string()]);
    }
    out.push_str(&format!("{t}\n"));

    let optional = |x: Option<f64>, digits| x.map_or("inf".to_string(), |x| number(x, digits));
    let age = number(r.bar_age_gyr, 3);
    let mut t = Table::new(&[
        "M_max [M_sun]",
        "D_II(<M) [kpc^2 (km/s)^2/Gyr]",
        "t_diff [Gyr]",
        "Delta",
        &format!("Delta I_rms({age} Gyr) [kpc km/s]"),
        "/ Delta I_half",
    ])
    .titled(format!(
        "Cumulative over subhalo mass from {} M_sun (eqs. diffusion, t_diff, total_I)",
        number(p.mass_min_msun, 3)
    ));
    for c in &r.cumulative {
        t.push_row([
            number(c.mass_max_msun, 3),
            number(c.d_ii_kpc2_km2_s2_per_gyr, 4),
            optional(c.t_diff_gyr, 4),
            c.delta.map_or("0".to_string(), |d| number(d, 3)),
            number(c.delta_i_rms_8gyr_kpc_km_s, 4),
            number(c.delta_i_rms_8gyr_kpc_km_s / res.half_width_kpc_km_s, 3),
        ]);
    }
    out.push_str(&t.to_string());
    out.push_str(&match r.erasure_mass_msun {
        Some(m) => format!(
            "  erasure mass: t_diff(<M) falls to the bar age ({age} Gyr) at M = {} M_sun \
             (JSON erasure_mass_msun).\n",
            number(m, 3)
        ),
        None => format!(
            "  erasure mass: none; t_diff(<M) stays above the bar age ({age} Gyr) up to \
             M = {} M_sun (JSON erasure_mass_msun = null).\n",
            number(p.mass_max_msun, 3)
        ),
    });
    let tidal = &r.tidal;
    out.push_str(&format!(
        "  tidal kick (star minus Galactic centre, same straight line; numerical integral): \
         D_II(<{} M_sun) = {} kpc^2 (km/s)^2/Gyr, {:.3} of the fixed-centre {}; t_diff = {} Gyr \
         (the same quadrature on the fixed-centre kick is within {:.1e} of its closed form)\n",
        number(tidal.mass_max_msun, 3),
        number(tidal.d_ii_kpc2_km2_s2_per_gyr, 4),
        tidal.d_ii_kpc2_km2_s2_per_gyr / tidal.d_ii_fixed_centre_kpc2_km2_s2_per_gyr,
        number(tidal.d_ii_fixed_centre_kpc2_km2_s2_per_gyr, 4),
        optional(tidal.t_diff_gyr, 4),
        tidal.quadrature_relative_check,
    ));
    out.push_str(
        "  where D_II(<mass_max) comes from, by impact parameter b (share of each kick model's total; \
         JSON d_ii_share_by_impact_parameter):\n",
    );
    for band in &r.d_ii_share_by_impact_parameter {
        out.push_str(&format!(
            "    b in [{:>7.3}, {:>7.3}] kpc: fixed centre {:.3}, tidal {:.3}\n",
            band.b_lo_kpc, band.b_hi_kpc, band.share_fixed_centre, band.share_tidal
        ));
    }
    out.push('\n');
    out.push_str(&bar_comparison_text(&r.bars));
    out
}

/// The row's name; the fitted Ferrers bar names the normalisation of the bar it was fitted to.
fn bar_label(row: &BarRow) -> String {
    match row.bar {
        BarKind::AnalyticCorotation => "analytic, corotation".to_string(),
        BarKind::AnalyticAsPrinted => "analytic, as_printed".to_string(),
        BarKind::Ferrers => "Ferrers (ferrers_* keys)".to_string(),
        BarKind::FerrersFitted => format!(
            "Ferrers fitted to {}",
            row.fitted_to_normalisation.unwrap_or("the analytic bar")
        ),
    }
}

/// The bars side by side (docs/design.md 2.6), with a line per bar saying what it is; `*` marks
/// the scenario's own bar.
pub fn bar_comparison_text(rows: &[BarRow]) -> String {
    let mass_max_value = rows.first().map_or(f64::NAN, |r| r.mass_max_msun);
    let mass_max = number(mass_max_value, 3);
    let below = number(
        crate::report::analytic::COMPARISON_MASS.min(mass_max_value),
        3,
    );
    let h_dii = format!("D_II(<{mass_max}) [kpc^2 (km/s)^2/Gyr]");
    let h_below = format!("t_diff(<{below}) [Gyr]");
    let h_tdiff = format!("t_diff(<{mass_max}) [Gyr]");
    let h_delta = format!("Delta(<{mass_max})");
    let mut t = Table::new(&[
        "bar",
        "r_res [kpc]",
        "epsilon [(km/s)^2]",
        "Delta I_half [kpc km/s]",
        "tau_lib [Gyr]",
        &h_dii,
        &h_below,
        &h_tdiff,
        &h_delta,
    ])
    .titled(
        "The bars side by side (docs/design.md 2.6: they are not the same bar); * = this scenario's bar"
            .to_string(),
    );
    let cell = |x: Option<f64>, digits| x.map_or("-".to_string(), |x| number(x, digits));
    for row in rows {
        let mark = if row.scenario_bar { "* " } else { "  " };
        let mut cells = vec![format!("{mark}{}", bar_label(row))];
        if row.unavailable.is_some() {
            cells.extend(std::iter::repeat_n("-".to_string(), 8));
        } else {
            let inf = |x: Option<f64>, digits| x.map_or("inf".to_string(), |x| number(x, digits));
            cells.extend([
                cell(row.radius_kpc, 4),
                cell(row.epsilon_km2_s2, 4),
                cell(row.half_width_kpc_km_s, 4),
                cell(row.libration_period_gyr, 3),
                cell(row.d_ii_kpc2_km2_s2_per_gyr, 4),
                inf(row.t_diff_below_1e8_msun_gyr, 4),
                inf(row.t_diff_gyr, 4),
                cell(row.delta, 3),
            ]);
        }
        t.push_row(cells);
    }
    let mut out = t.to_string();
    for row in rows {
        let what = match (&row.unavailable, row.ferrers_mass_msun) {
            (Some(reason), _) => format!("unavailable: {reason}"),
            (None, Some(mass)) => {
                let fit = row.fit_relative_rms_residual.map_or(String::new(), |r| {
                    format!(
                        " (fit as `erasure ferrers-fit`: R from r_b to 1.5 r_CR, axis ratios held; \
                         rms force residual {} of the analytic force)",
                        number(r, 3)
                    )
                });
                format!(
                    "M = {} M_sun, a = {} kpc, b/a = {}, c/a = {}{fit}; r_res from the full \
                     potential, epsilon from its m = 2 component",
                    number(mass, 4),
                    cell(row.ferrers_semi_major_axis_kpc, 4),
                    cell(row.ferrers_axis_ratio_y, 3),
                    cell(row.ferrers_axis_ratio_z, 3)
                )
            }
            (None, None) => row.provenance.clone(),
        };
        out.push_str(&format!("  {}: {what}\n", bar_label(row)));
    }
    out.push_str(
        "  Everything but the bar (halo, resonance order, subhaloes, v_*) is this scenario's.\n",
    );
    out
}

/// `erasure flyby`'s readable report.
pub fn flyby_text(r: &FlybyReport) -> String {
    let res = &r.resonance;
    let u = &r.unperturbed;
    let e = &r.subhalo;
    let mut out = format!("Flyby ({}), {}\n", r.scenario_source, r.bar);
    out.push_str(&format!(
        "Star: r = {:.4} kpc, v = {:.3} km/s; resonance: r_res = {:.4} kpc, epsilon = {:.3} (km/s)^2, \
         Delta I_half = {:.3} kpc km/s, tau_lib = {:.3} Gyr (pendulum)\n",
        r.star.radius_kpc,
        r.star.speed_km_s,
        res.resonance_radius_kpc,
        res.epsilon_km2_s2,
        res.half_width_kpc_km_s,
        res.libration_period_gyr
    ));
    out.push_str(&format!(
        "Unperturbed orbit: libration period {}, L_z amplitude {:.3} kpc km/s, relative Jacobi error {:.2e} over {:.2} Gyr\n",
        u.libration_period_gyr
            .map_or("not measurable (< 1 cycle)".into(), |p| format!("{p:.4} Gyr")),
        u.libration_amplitude_lz_kpc_km_s,
        u.jacobi_relative_error,
        r.duration_gyr
    ));
    out.push_str(&format!(
        "Subhalo: {} M = {:.3e} M_sun, r_s = {:.4} kpc, b = {:.4} kpc, |w| = {:.2} km/s, {}; tolerance {:.1e}; {:.2} ms per perturbed orbit\n",
        e.profile,
        e.subhalo_mass_msun,
        e.scale_radius_kpc,
        e.impact_parameter_kpc,
        e.subhalo_speed_km_s,
        e.geometry,
        r.tolerance,
        1e3 * r.seconds_per_perturbed_orbit
    ));
    let mut headers: Vec<String> = vec![
        "t_enc [Gyr]".into(),
        "slow angle [rad]".into(),
        "|u| [km/s]".into(),
    ];
    headers.extend(
        r.delays_gyr
            .iter()
            .map(|d| format!("dLz_sim(+{d} Gyr) [kpc km/s]")),
    );
    headers.extend([
        "dLz_impulse [kpc km/s]".into(),
        format!("dI/(2 dI_half) at +{} Gyr", r.reference_delay_gyr),
        "E_J before [(km/s)^2]".into(),
        "E_J after [(km/s)^2]".into(),
    ]);
    let mut table = Table::new(&headers);
    for o in &r.slow_angles {
        let mut row = vec![
            format!("{:.4}", o.encounter_time_gyr),
            format!("{:.4}", o.slow_angle_at_encounter_rad),
            format!("{:.2}", o.relative_speed_km_s),
        ];
        row.extend(o.delta_lz_sim_kpc_km_s.iter().map(|v| format!("{v:.4}")));
        row.extend([
            format!("{:.4}", o.delta_lz_impulse_kpc_km_s),
            format!("{:.4}", o.delta_i_over_width),
            format!("{:.6}", o.jacobi_before_km2_s2),
            format!("{:.6}", o.jacobi_after_km2_s2),
        ]);
        table.push_row(row);
    }
    out.push_str(&table.to_string());
    out.push_str(&format!("Approximations: {}\n", r.approximations));
    out
}

/// The grid's R^2 table, beside the paper's Table `tab:r2_scores` when the grid has its layout.
fn r2_text(r: &FlybyGridReport) -> String {
    let paper_layout = is_table2_layout(&r.masses_msun, &r.delays_gyr);
    let mut headers = vec!["M [M_sun]".to_string()];
    for d in &r.delays_gyr {
        headers.push(format!("R2 dt={d} Gyr"));
        if paper_layout {
            headers.push("(paper)".into());
        }
    }
    let mut t = Table::new(&headers);
    let mut push = |label: String, ours: &[f64], paper: Option<&[f64; 6]>| {
        let mut row = vec![label];
        for (d, v) in ours.iter().enumerate() {
            row.push(format!("{v:.3}"));
            if let Some(p) = paper {
                row.push(format!("{:.2}", p[d]));
            }
        }
        t.push_row(row);
    };
    for (i, m) in r.masses_msun.iter().enumerate() {
        push(
            format!("{m:.2e}"),
            &r.r2_per_mass[i],
            paper_layout.then(|| &TABLE2_R2[i]),
        );
    }
    push(
        "all".into(),
        &r.r2_all_masses,
        paper_layout.then(|| &TABLE2_R2[6]),
    );
    t.to_string()
}

/// `erasure flyby-grid`'s readable report.
pub fn flyby_grid_text(r: &FlybyGridReport) -> String {
    let mut out = format!(
        "Flyby grid ({}), {} encounters, {} profile; {}\n",
        r.scenario_source, r.geometry, r.profile, r.bar
    );
    out.push_str(&format!(
        "{} x {} x {} points (M log-spaced {:.1e}..{:.1e} M_sun, b 0..{} kpc, |w| 0..{} km/s) x {} slow angles = {} orbits in {:.1} s\n",
        r.masses_msun.len(),
        r.impact_parameters,
        r.subhalo_speeds,
        r.masses_msun.first().copied().unwrap_or(f64::NAN),
        r.masses_msun.last().copied().unwrap_or(f64::NAN),
        r.impact_parameter_max_kpc,
        r.subhalo_speed_max_km_s,
        r.slow_angles,
        r.perturbed_orbits,
        r.wall_seconds
    ));
    out.push_str("R^2 = r2_score(Delta L_z^sim, Delta L_z^impulse), slow-angle means:\n");
    out.push_str(&r2_text(r));
    if let Some(path) = &r.out {
        out.push_str(&format!("Writing {path}\n"));
    }
    out.push_str(&format!("Approximations: {}\n", r.approximations));
    out
}

/// `erasure flyby-map`'s readable report.
pub fn flyby_map_text(r: &FlybyMapReport) -> String {
    let mut out = format!(
        "Flyby map ({}): |Delta I| / (2 Delta I_half) at t_enc + {} Gyr, b = {} r_s, |w| = {} km/s, {}; {}\n",
        r.scenario_source,
        r.reference_delay_gyr,
        r.impact_parameter_over_scale_radius,
        r.subhalo_speed_km_s,
        r.geometry,
        r.bar
    );
    out.push_str(&format!(
        "2 Delta I_half = {:.3} kpc km/s. '*' marks values >= 1 (one kick can unbind); the last column is the scenario's r_s(M).\n",
        2.0 * r.half_width_kpc_km_s
    ));
    let mut headers = vec!["M [M_sun] \\ r_s [kpc]".to_string()];
    headers.extend(r.scale_radii_kpc.iter().map(|x| format!("{x:.3}")));
    headers.push("r_s(M) [kpc]".into());
    let mut t = Table::new(&headers);
    for (i, m) in r.masses_msun.iter().enumerate() {
        let mut row = vec![format!("{m:.2e}")];
        row.extend(r.delta_i_over_width[i].iter().map(|v| {
            if *v >= 1.0 {
                format!("{v:.2}*")
            } else {
                format!("{v:.3}")
            }
        }));
        row.push(format!("{:.3}", r.scenario_scale_radius_kpc[i]));
        t.push_row(row);
    }
    out.push_str(&t.to_string());
    if let Some(path) = &r.out {
        out.push_str(&format!("Writing {path}\n"));
    }
    out
}

/// `erasure ferrers-fit`'s readable report.
pub fn ferrers_fit_text(r: &FerrersFitReport) -> String {
    let f = &r.fitted;
    let mut out = format!(
        "Ferrers n = 2 fit to the analytic bar ({} normalisation) along the major axis, R in [{:.3}, {:.3}] kpc ({} radii), {} Nelder-Mead iterations\n",
        r.analytic_normalisation,
        r.fit_r_min_kpc,
        r.fit_r_max_kpc,
        r.radii_kpc.len(),
        r.nelder_mead_iterations
    );
    out.push_str(&format!(
        "Fitted: ferrers_mass_msun = {:.5e} (log10 = {:.4}), ferrers_semi_major_axis_kpc = {:.4}, ferrers_axis_ratio_y = {:.4}, ferrers_axis_ratio_z = {:.4}{}\n",
        f.ferrers_mass_msun,
        f.ferrers_mass_msun.log10(),
        f.ferrers_semi_major_axis_kpc,
        f.ferrers_axis_ratio_y,
        f.ferrers_axis_ratio_z,
        if f.axis_ratios_fitted {
            ""
        } else {
            " (axis ratios held at the scenario's)"
        }
    ));
    out.push_str(&format!(
        "Residual: rms(F_Ferrers - F_analytic) / rms(F_analytic) = {:.4}\n",
        r.relative_rms_residual
    ));
    let mut t = Table::new(&[
        "R [kpc]",
        "F_analytic [(km/s)^2/kpc]",
        "F_Ferrers [(km/s)^2/kpc]",
        "residual [(km/s)^2/kpc]",
    ]);
    for k in (0..r.radii_kpc.len()).step_by(8) {
        let (a, b) = (
            r.analytic_force_km2_s2_per_kpc[k],
            r.ferrers_force_km2_s2_per_kpc[k],
        );
        t.push_row([
            format!("{:.3}", r.radii_kpc[k]),
            format!("{a:.3}"),
            format!("{b:.3}"),
            format!("{:.3}", b - a),
        ]);
    }
    out.push_str(&t.to_string());
    out.push_str(
        "The bars side by side (co-rotation placed as the analytic model does, \
         `erasure analytic`'s comparison of bars):\n",
    );
    let mut t = Table::new(&[
        "bar",
        "r_res [kpc]",
        "v_c(r_res), full potential [km/s]",
        "epsilon [(km/s)^2]",
        "Delta I_half [kpc km/s]",
        "tau_lib [Gyr]",
    ]);
    for row in &r.bars {
        match &row.resonance {
            Some(res) => t.push_row([
                row.bar.to_string(),
                format!("{:.4}", res.resonance_radius_kpc),
                row.circular_velocity_at_resonance_km_s
                    .map_or("-".to_string(), |v| format!("{v:.3}")),
                format!("{:.3}", res.epsilon_km2_s2),
                format!("{:.3}", res.half_width_kpc_km_s),
                format!("{:.3}", res.libration_period_gyr),
            ]),
            None => t.push_row([
                row.bar.to_string(),
                "none".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ]),
        }
    }
    out.push_str(&t.to_string());
    for row in &r.bars {
        out.push_str(&format!("  {}: {}\n", row.bar, row.resonance_provenance));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_line_up_whatever_the_cell_widths() {
        let mut table = Table::new(&["quantity", "value [kpc]"]).titled("T");
        table.push_row(["r", "6.571"]);
        table.push_row(["a much longer name", "10"]);
        let text = table.to_string();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "T");
        // Every row (header, rule, data) ends at the same column: numbers are right-aligned.
        let ends: Vec<usize> = lines[1..].iter().map(|l| l.chars().count()).collect();
        assert!(ends.iter().all(|&e| e == ends[0]), "{text}");
        assert!(
            lines[3].ends_with("6.571") && lines[4].ends_with("10"),
            "{text}"
        );
    }
}
