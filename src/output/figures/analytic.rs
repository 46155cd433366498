//! The paper's analytic figures (`fig:separatrix` to `fig:subhalo_type_compare`) and
//! `fig_d_ii_share_by_impact_parameter`, drawn from `report::figures::analytic`.

use super::super::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series};
use crate::report::analytic::{AnalyticReport, CumulativePoint};
use crate::report::figures::analytic::{
    AnalyticFigures, PopulationFigure, RotationCurveFigure, SeparatrixFigure,
};
use crate::report::figures::{Curve, Variant};

const MASS_AXIS: &str = "upper mass M [M_sun]";
const D_AXIS: &str = "D_II(<M) [kpc^2 (km/s)^2 / Gyr]";

fn series_of(c: &Curve, colour: usize) -> Series {
    Series::line(&c.label, colour, c.points())
}

/// `fig:separatrix`.
pub fn fig_separatrix(d: &SeparatrixFigure, note: &str) -> Figure {
    let mut chart = Chart::new(
        &format!(
            "Pendulum contours: Delta I_half = {:.1} kpc km/s, tau_lib = {:.2} Gyr",
            d.half_width_kpc_km_s, d.libration_period_gyr
        ),
        Axis::linear("slow angle theta from the stable point [rad]").with_range(-3.2, 3.2),
        Axis::linear("(I - I_res) / Delta I_half").with_range(-3.0, 3.0),
    )
    .with_legend(Legend::LowerRight);
    for c in &d.separatrix {
        chart = chart.with(Series::dashed(&c.label, 7, c.points()));
    }
    for (i, c) in d.librating.iter().enumerate() {
        let label = if i == 0 {
            "librating (trapped) orbits"
        } else {
            ""
        };
        chart = chart.with(Series::line(label, 0, c.points()));
    }
    for (i, c) in d.circulating.iter().enumerate() {
        chart = chart.with(Series::line(&c.label, 1 + (i / 2) % 2 * 4, c.points()));
    }
    Figure {
        name: "fig_separatrix".into(),
        note: format!(
            "{note}Solid orange: librating (trapped) orbits; outside the dashed separatrix stars circulate."
        ),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![chart],
    }
}

/// `fig:dm_properties`.
pub fn fig_dm_properties(d: &PopulationFigure, note: &str) -> Figure {
    let mut top = Chart::new(
        "Subhalo mass function",
        Axis::log("M [M_sun]"),
        Axis::log("dN/dlog10 M [per dex]"),
    );
    for (i, c) in d.mass_functions.iter().enumerate() {
        top = top.with(series_of(c, i));
    }
    let mut bottom = Chart::new(
        "Radial distribution of subhaloes (Einasto, Aquarius)",
        Axis::log("r [kpc]"),
        Axis::log("P(r) [kpc^-3]"),
    )
    .with_vertical(d.corotation_radius_kpc, "co-rotation radius")
    .with_legend(Legend::LowerLeft);
    for (i, c) in d.radial.iter().enumerate() {
        bottom = bottom.with(series_of(c, 5 + i));
    }
    Figure {
        name: "fig_dm_properties".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, bottom],
    }
}

/// `fig:potential_vcirc`.
pub fn fig_potential_vcirc(d: &RotationCurveFigure, note: &str) -> Figure {
    let mut chart = Chart::new(
        "Rotation curves along the bar's major axis",
        Axis::linear("x [kpc]"),
        Axis::linear("v_c [km/s] (signed: -sqrt(|x dPhi/dx|) where pushed outwards)"),
    )
    .with_vertical(d.corotation_radius_kpc, "co-rotation radius v0/Omega_p")
    .with_legend(Legend::LowerRight);
    for (i, c) in d.curves.iter().enumerate() {
        chart = chart.with(series_of(c, i));
    }
    Figure {
        name: "fig_potential_vcirc".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![chart],
    }
}

fn cumulative(v: &Variant, f: impl Fn(&CumulativePoint) -> Option<f64>) -> Vec<(f64, f64)> {
    v.report
        .cumulative
        .iter()
        .filter_map(|p| f(p).map(|y| (p.mass_max_msun, y)))
        .collect()
}

/// `fig:diffusion_coefficient`: D_II(<M) and Delta(<M) for CDM and the WDM models.
pub fn fig_diffusion_coefficient(models: &[Variant], note: &str) -> Figure {
    let mut top = Chart::new(
        "Cumulative diffusion coefficient",
        Axis::log(MASS_AXIS),
        Axis::log(D_AXIS),
    )
    .with_legend(Legend::LowerRight);
    let mut bottom = Chart::new(
        "Dimensionless diffusion strength Delta = (4/pi) tau_lib / t_diff",
        Axis::log(MASS_AXIS),
        Axis::log("Delta(<M)"),
    )
    .with_horizontal(1.0, "Delta = 1")
    .with_legend(Legend::LowerRight);
    for (i, v) in models.iter().enumerate() {
        top = top.with(Series::line(
            &v.label,
            i,
            cumulative(v, |p| Some(p.d_ii_kpc2_km2_s2_per_gyr)),
        ));
        bottom = bottom.with(Series::line(&v.label, i, cumulative(v, |p| p.delta)));
    }
    Figure {
        name: "fig_diffusion_coefficient".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, bottom],
    }
}

/// `fig:timescale`: t_diff(<M) against the bar age, and Delta I_rms(8 Gyr) against half-widths.
pub fn fig_timescale(models: &[Variant], bars: &[Variant], bar_age_gyr: f64, note: &str) -> Figure {
    let mut top = Chart::new(
        "Diffusion time",
        Axis::log(MASS_AXIS),
        Axis::log("t_diff(<M) [Gyr]"),
    )
    .with_horizontal(bar_age_gyr, "bar age")
    .with_legend(Legend::UpperRight);
    let mut bottom = Chart::new(
        "Total change of the slow action in 8 Gyr against resonance half-widths",
        Axis::log(MASS_AXIS),
        Axis::log("Delta I_rms(<M, 8 Gyr) [kpc km/s]"),
    )
    .with_legend(Legend::LowerRight);
    for (i, v) in models.iter().enumerate() {
        let style = if v.label.contains("as printed") {
            Series::dashed
        } else {
            Series::line
        };
        top = top.with(style(&v.label, i % 4, cumulative(v, |p| p.t_diff_gyr)));
        if !v.label.contains("as printed") {
            bottom = bottom.with(Series::line(
                &v.label,
                i % 4,
                cumulative(v, |p| Some(p.delta_i_rms_8gyr_kpc_km_s)),
            ));
        }
    }
    for v in bars {
        bottom = bottom.with_horizontal(
            v.report.resonance.half_width_kpc_km_s,
            &format!("Delta I_half: {}", v.label),
        );
    }
    Figure {
        name: "fig_timescale".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, bottom],
    }
}

/// `fig:constraints`: t_diff(<M) with the local density scaled by 1, 1/3 and 1/6.
pub fn fig_constraints(models: &[Variant], bar_age_gyr: f64, note: &str) -> Figure {
    let mut chart = Chart::new(
        "Diffusion time with the local subhalo density rescaled",
        Axis::log(MASS_AXIS),
        Axis::log("t_diff(<M) [Gyr]"),
    )
    .with_horizontal(bar_age_gyr, "bar age");
    for (i, v) in models.iter().enumerate() {
        let style = if v.label.contains("as printed") {
            Series::dashed
        } else {
            Series::line
        };
        chart = chart.with(style(&v.label, i % 3, cumulative(v, |p| p.t_diff_gyr)));
    }
    Figure {
        name: "fig_constraints".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![chart],
    }
}

/// `fig:subhalo_type_compare`: D_II(<M) for Plummer and Hernquist subhaloes, and the ratios.
pub fn fig_subhalo_type_compare(models: &[Variant], note: &str) -> Figure {
    let mut top = Chart::new(
        "Plummer against Hernquist subhaloes",
        Axis::log(MASS_AXIS),
        Axis::log(D_AXIS),
    )
    .with_legend(Legend::LowerRight);
    let mut bottom = Chart::new(
        "Relative to the Plummer D_II",
        Axis::log(MASS_AXIS),
        Axis::linear("D_II / D_II(Plummer)"),
    )
    .with_horizontal(1.0, "");
    let reference = models
        .first()
        .map(|v| cumulative(v, |p| Some(p.d_ii_kpc2_km2_s2_per_gyr)));
    for (i, v) in models.iter().enumerate() {
        let pts = cumulative(v, |p| Some(p.d_ii_kpc2_km2_s2_per_gyr));
        top = top.with(Series::line(&v.label, i, pts.clone()));
        if let Some(r) = &reference {
            let ratio = pts
                .iter()
                .zip(r)
                .map(|(&(m, d), &(_, d0))| (m, d / d0))
                .collect();
            bottom = bottom.with(Series::line(&v.label, i, ratio));
        }
    }
    Figure {
        name: "fig_subhalo_type_compare".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, bottom],
    }
}

// ---- Figures from reports already computed (no Monte Carlo).

/// `fig_d_ii_share_by_impact_parameter`: the share of D_II(<mass_max) from each impact-parameter
/// band, fixed-centre and tidal kicks (each normalised by its own total), drawn at the band's
/// upper edge b_hi.
pub fn fig_d_ii_share_by_impact_parameter(report: &AnalyticReport, note: &str) -> Figure {
    let bands = &report.d_ii_share_by_impact_parameter;
    let edges: Vec<String> = bands
        .iter()
        .map(|b| format!("[{:.1}, {:.1}]", b.b_lo_kpc, b.b_hi_kpc))
        .collect();
    let chart = Chart::new(
        "Share of D_II by impact-parameter band (point at the band's upper edge)",
        Axis::log("upper edge b_hi of the impact-parameter band [kpc]"),
        Axis::linear("share of D_II(<M_max) from the band").with_range(0.0, 1.0),
    )
    .with_legend(Legend::UpperRight)
    .with(Series::points(
        "fixed-centre kicks (eq. eq:diffusion)",
        0,
        bands
            .iter()
            .map(|b| (b.b_hi_kpc, b.share_fixed_centre))
            .collect(),
    ))
    .with(Series::points(
        "tidal kicks (Galactic centre's kick subtracted)",
        1,
        bands.iter().map(|b| (b.b_hi_kpc, b.share_tidal)).collect(),
    ));
    Figure {
        name: "fig_d_ii_share_by_impact_parameter".into(),
        note: format!("{note}Bands (kpc): {}.", edges.join(", ")),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![chart],
    }
}

/// Every analytic figure of the paper, from the data of `report::figures::analytic`. `note` is
/// drawn on each (e.g. "quick: reduced runs").
pub fn analytic_figures(d: &AnalyticFigures, note: &str) -> Vec<Figure> {
    vec![
        fig_separatrix(&d.separatrix, note),
        fig_dm_properties(&d.population, note),
        fig_potential_vcirc(&d.rotation_curves, note),
        fig_diffusion_coefficient(&d.models, note),
        fig_timescale(&d.timescales, &d.bars, d.bar_age_gyr, note),
        fig_constraints(&d.constraints, d.bar_age_gyr, note),
        fig_subhalo_type_compare(&d.profiles, note),
    ]
}
