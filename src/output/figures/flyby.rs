//! The flyby and kick-response figures (`fig:DeltaI_grid`, `fig:comparison_slow`,
//! `fig_kick_response`): drawn from `report::flyby_map`, `report::flyby_grid` (through
//! `report::figures::flyby::comparison_maps`) and the shipped kick-response table.

use super::super::plot::{
    Axis, COLOUR_WHITE, Chart, ColourScale, Contours, Figure, Heatmap, Legend, ROW_HEIGHT, Series,
    cell_edges,
};
use crate::report::figures::flyby::{ComparisonFigure, KickResponseFigure};
use crate::report::flyby::FlybyMapReport;

/// `fig_kick_response`: R against b at the table's lowest, middle and highest speed, for the
/// table's middle mass, both frames, points with +-1 standard
/// error, beside the table's own orbital-frequency adiabatic fit (1 + (omega b/u)^2)^(-gamma).
pub fn fig_kick_response(d: &KickResponseFigure, note: &str) -> Figure {
    let t = &d.table;
    let (nb, nu) = (t.impact_parameters_kpc.len(), t.speeds_km_s.len());
    let im = t.masses_msun.len() / 2;
    let speeds: Vec<usize> = if nu >= 3 {
        vec![0, nu / 2, nu - 1]
    } else {
        (0..nu).collect()
    };
    let idx = |ib: usize, iu: usize| (im * nb + ib) * nu + iu;
    let panel = |frame: &str, title: &str, r: &[f64], err: &[f64]| {
        let mut chart = Chart::new(
            title,
            Axis::log("impact parameter b [kpc]"),
            Axis::log("kick response R (measured / impulse)"),
        )
        .with_legend(Legend::LowerLeft)
        .with_horizontal(1.0, "");
        let fit = d
            .fits
            .iter()
            .find(|f| f.frame == frame && f.frequency == "orbital");
        for (k, &iu) in speeds.iter().enumerate() {
            let u = t.speeds_km_s[iu];
            let pts: Vec<(f64, f64)> = (0..nb)
                .map(|ib| (t.impact_parameters_kpc[ib], r[idx(ib, iu)]))
                .collect();
            let band = (0..nb)
                .map(|ib| {
                    let (v, e) = (r[idx(ib, iu)], err[idx(ib, iu)]);
                    (t.impact_parameters_kpc[ib], (v - e).max(v * 0.01), v + e)
                })
                .collect();
            chart = chart
                .with(Series::points(&format!("u = {u:.0} km/s (table)"), k, pts).with_band(band));
            if let Some(f) = fit {
                let law = (0..=60)
                    .map(|i| {
                        let b = t.impact_parameters_kpc[0]
                            * (t.impact_parameters_kpc[nb - 1] / t.impact_parameters_kpc[0])
                                .powf(i as f64 / 60.0);
                        (b, (1.0 + (f.omega_km_s_kpc * b / u).powi(2)).powf(-f.gamma))
                    })
                    .collect();
                let label = if k == 0 {
                    format!(
                        "fit (1+(omega b/u)^2)^-gamma, omega = {:.1} km/s/kpc, gamma = {:.3}, chi2/dof = {:.0}",
                        f.omega_km_s_kpc, f.gamma, f.chi2_per_dof
                    )
                } else {
                    String::new()
                };
                chart = chart.with(Series::dashed(&label, k, law));
            }
        }
        chart
    };
    let m = t.masses_msun[im];
    Figure {
        name: "fig_kick_response".into(),
        note: format!(
            "{note}Shipped table {}, M = {m:.0e} M_sun; bands: +-1 standard error.",
            crate::report::figures::flyby::FIGURE_TABLE
        ),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![
            panel(
                "inertial",
                &format!("Inertial frame (Galactic centre fixed), M = {m:.0e} M_sun"),
                &t.response_inertial,
                &t.response_inertial_error,
            ),
            panel(
                "galactic_centre",
                &format!("Galactic-centre frame (tidal impulse), M = {m:.0e} M_sun"),
                &t.response_galactic_centre,
                &t.response_galactic_centre_error,
            ),
        ],
    }
}

fn transpose(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = rows.first().map_or(0, Vec::len);
    (0..n)
        .map(|j| rows.iter().map(|r| r[j]).collect())
        .collect()
}

/// `fig:DeltaI_grid`: one panel per map (e.g. per bar), [`delta_i_grid_panel`].
pub fn fig_delta_i_grid(maps: &[FlybyMapReport], note: &str) -> Figure {
    Figure {
        name: "fig_DeltaI_grid".into(),
        note: format!(
            "{note}|mean over slow angles of Delta I| of the test-particle flyby (Galactic centre fixed): \
             kicks of opposite sign at different slow angles cancel along the dark streak near the \
             separatrix contour. Delta I_half = {}.",
            maps.iter()
                .map(|m| format!(
                    "{:.1} kpc km/s ({})",
                    m.half_width_kpc_km_s,
                    m.bar.split(" (").next().unwrap_or("")
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        columns: 1,
        row_height: 560,
        panels: maps.iter().map(delta_i_grid_panel).collect(),
    }
}

/// |Delta I| / (2 Delta I_half) over (M, r_s) at b = (b/r_s) r_s, with the contour
/// |Delta I| = 2 Delta I_half (the separatrix width, solid white) and the scenario's r_s(M)
/// (dashed white).
pub fn delta_i_grid_panel(d: &FlybyMapReport) -> Chart {
    let (xe, ye) = (
        cell_edges(&d.masses_msun, true),
        cell_edges(&d.scale_radii_kpc, true),
    );
    // values[j = r_s][i = M]: the report's rows are masses
    let z = transpose(&d.delta_i_over_width);
    let (r_lo, r_hi) = (ye[0], ye[ye.len() - 1]);
    let relation: Vec<(f64, f64)> = d
        .masses_msun
        .iter()
        .zip(&d.scenario_scale_radius_kpc)
        .map(|(&m, &r)| (m, r))
        .filter(|&(_, r)| (r_lo..=r_hi).contains(&r))
        .collect();
    Chart::new(
        &format!(
            "{}: {} flyby, b = {} r_s, |w| = {} km/s, at t_enc + {} Gyr",
            d.bar.split(" (").next().unwrap_or(""),
            d.geometry,
            d.impact_parameter_over_scale_radius,
            d.subhalo_speed_km_s,
            d.reference_delay_gyr
        ),
        Axis::log("subhalo mass M [M_sun]").with_range(xe[0], xe[xe.len() - 1]),
        Axis::log("scale radius r_s [kpc]").with_range(r_lo, r_hi),
    )
    .with_legend(Legend::UpperLeft)
    .with_heatmap(Heatmap {
        x_edges: xe,
        y_edges: ye,
        values: z.clone(),
        scale: ColourScale::Viridis,
        log: true,
        range: None,
        label: "|Delta I| / (2 Delta I_half)".into(),
    })
    .with_contours(Contours {
        x: d.masses_msun.clone(),
        y: d.scale_radii_kpc.clone(),
        z,
        levels: vec![1.0],
        label: "|Delta I| = 2 Delta I_half (separatrix width), white".into(),
        colour: COLOUR_WHITE,
        dashed: false,
    })
    .with(Series::dashed(
        &format!("r_s(M) of the scenario ({} profile), white", d.profile),
        COLOUR_WHITE,
        relation,
    ))
}

/// `fig:comparison_slow`: per mass, (|Delta L_z^imp| - |Delta L_z^sim|) / (|imp| + |sim|) over
/// (|w|, b): red where the impulse overestimates the simulated kick, blue where it underestimates.
pub fn fig_comparison_slow(d: &ComparisonFigure, note: &str) -> Figure {
    let xe = cell_edges(&d.subhalo_speeds_km_s, false);
    let ye = cell_edges(&d.impact_parameters_kpc, false);
    let panels = d
        .masses_msun
        .iter()
        .enumerate()
        .map(|(m, &mass)| {
            let values: Vec<Vec<f64>> = d.difference[m]
                .iter()
                .map(|row| row.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
                .collect();
            Chart::new(
                &format!("M = {mass:.0e} M_sun: R^2 = {:.2}", d.r2_per_mass[m]),
                Axis::linear("subhalo speed |w| (Galactic frame) [km/s]")
                    .with_range(xe[0], xe[xe.len() - 1]),
                Axis::linear("impact parameter b [kpc]").with_range(ye[0], ye[ye.len() - 1]),
            )
            .with_heatmap(Heatmap {
                x_edges: xe.clone(),
                y_edges: ye.clone(),
                values,
                scale: ColourScale::Diverging,
                log: false,
                range: Some((-1.0, 1.0)),
                label: "(|imp| - |sim|) / (|imp| + |sim|)".into(),
            })
        })
        .collect();
    let u = &d.relative_speeds_km_s;
    Figure {
        name: "fig_comparison_slow".into(),
        note: format!(
            "{note}{} encounters, Delta L_z at t_enc + {} Gyr, mean over {} slow angles; |u| = {:.0}..{:.0} km/s. Red: impulse overestimates; blue: underestimates.",
            d.geometry,
            d.delay_gyr,
            d.slow_angles,
            u.first().copied().unwrap_or(f64::NAN),
            u.last().copied().unwrap_or(f64::NAN)
        ),
        columns: 2,
        row_height: 400,
        panels,
    }
}
