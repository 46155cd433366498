//! The paper's figures (issue 11), drawn from typed results: analytic reports of scenario
//! variants and the figure data of `report::figures`. Each figure is named after its LaTeX
//! label (`fig:separatrix` -> `fig_separatrix.png` / `.svg`). Where a curve depends on a choice
//! DESIGN.md settles (the bar normalisation, the mass-function pivot m0, the volume P(r) is
//! normalised over), the paper's choice and ours are both drawn and labelled.
//!
//! Nothing here computes physics: every number comes from a report.

use super::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series};
use crate::report::figures::{
    Curve, FigureDataError, PopulationFigure, RotationCurveFigure, SeparatrixFigure, Variant,
    population, rotation_curves, separatrix, variants,
};
use crate::scenario::Scenario;
use toml::Value;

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

fn cumulative(
    v: &Variant,
    f: impl Fn(&crate::report::analytic::CumulativePoint) -> Option<f64>,
) -> Vec<(f64, f64)> {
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

fn s(v: &str) -> Value {
    Value::String(v.into())
}

/// Every analytic figure of the paper for the base scenario (normally the embedded fiducial
/// one). `note` is drawn on each (e.g. "quick: reduced runs").
pub fn analytic_figures(base: &Scenario, note: &str) -> Result<Vec<Figure>, FigureDataError> {
    let cdm: &[(&str, Value)] = &[];
    let wdm5: &[(&str, Value)] = &[("subhaloes.wdm_mass_kev", Value::Float(5.0))];
    let wdm3: &[(&str, Value)] = &[("subhaloes.wdm_mass_kev", Value::Float(3.0))];
    let printed: &[(&str, Value)] = &[("bar.normalisation", s("as_printed"))];
    let printed5: &[(&str, Value)] = &[
        ("bar.normalisation", s("as_printed")),
        ("subhaloes.wdm_mass_kev", Value::Float(5.0)),
    ];
    let printed3: &[(&str, Value)] = &[
        ("bar.normalisation", s("as_printed")),
        ("subhaloes.wdm_mass_kev", Value::Float(3.0)),
    ];
    let models = variants(
        base,
        &[("CDM", cdm), ("WDM 5 keV", wdm5), ("WDM 3 keV", wdm3)],
    )?;
    let timescales = variants(
        base,
        &[
            ("CDM (bar normalised at co-rotation: ours)", cdm),
            ("WDM 5 keV", wdm5),
            ("WDM 3 keV", wdm3),
            ("CDM, bar as printed (paper)", printed),
            ("WDM 5 keV, bar as printed", printed5),
            ("WDM 3 keV, bar as printed", printed3),
        ],
    )?;
    let bars = variants(
        base,
        &[
            ("Omega_p = 35, A = 0.02, r_b = 1.6 (ours)", cdm),
            (
                "Omega_p = 40 km/s/kpc",
                &[("bar.pattern_speed_km_s_kpc", Value::Float(40.0))],
            ),
            ("A = 0.01", &[("bar.strength", Value::Float(0.01))]),
            ("bar as printed", printed),
        ],
    )?;
    let third: &[(&str, Value)] = &[("subhaloes.density_scale", Value::Float(1.0 / 3.0))];
    let sixth: &[(&str, Value)] = &[("subhaloes.density_scale", Value::Float(1.0 / 6.0))];
    let third_p: &[(&str, Value)] = &[
        ("subhaloes.density_scale", Value::Float(1.0 / 3.0)),
        ("bar.normalisation", s("as_printed")),
    ];
    let sixth_p: &[(&str, Value)] = &[
        ("subhaloes.density_scale", Value::Float(1.0 / 6.0)),
        ("bar.normalisation", s("as_printed")),
    ];
    let constraints = variants(
        base,
        &[
            ("CDM (ours)", cdm),
            ("CDM x 1/3 (ours)", third),
            ("CDM x 1/6 (ours)", sixth),
            ("CDM, bar as printed (paper)", printed),
            ("CDM x 1/3, bar as printed", third_p),
            ("CDM x 1/6, bar as printed", sixth_p),
        ],
    )?;
    let profiles = variants(
        base,
        &[
            ("Plummer, r_s = 1.62 kpc (M/1e8)^1/2", cdm),
            (
                "exact Hernquist impulse, r_s = 1.05 kpc (M/1e8)^1/2",
                &[("subhaloes.profile", s("hernquist"))],
            ),
            (
                "paper's Appendix A: Plummer kick, r_s = 1.05 kpc (M/1e8)^1/2",
                &[("subhaloes.scale_radius_at_1e8_kpc", Value::Float(1.05))],
            ),
        ],
    )?;
    let pivot_printed: &[(&str, Value)] =
        &[("subhaloes.mass_function_pivot_msun", Value::Float(2.25e7))];
    let population_data = population(
        base,
        &[
            ("CDM, m0 = 2.52e7 M_sun (ours, Aquarius)", cdm),
            ("WDM 5 keV", wdm5),
            ("WDM 3 keV", wdm3),
            ("CDM, m0 = 2.25e7 M_sun (as printed)", pivot_printed),
        ],
    )?;
    let bar_age = models.first().map_or(8.0, |v| v.report.bar_age_gyr);
    Ok(vec![
        fig_separatrix(&separatrix(base)?, note),
        fig_dm_properties(&population_data, note),
        fig_potential_vcirc(&rotation_curves(base)?, note),
        fig_diffusion_coefficient(&models, note),
        fig_timescale(&timescales, &bars, bar_age, note),
        fig_constraints(&constraints, bar_age, note),
        fig_subhalo_type_compare(&profiles, note),
    ])
}

// ---- Monte Carlo figures (issue 11 item 3): drawn from `RunSummary`s of `report::figures::mc_runs`.

use crate::montecarlo::summary::RunSummary;
use crate::report::figures::McRun;
use crate::units;

fn gyr(t: f64) -> f64 {
    units::to_gyr(t)
}

fn per_gyr(d: f64) -> f64 {
    units::per_time_unit_to_per_gyr(d)
}

/// Escaped and untrapped fractions of one run with their Clopper-Pearson 68% bands, and both
/// predictions of the escaped fraction (free series with walls at +-Delta I_half; J-FP).
fn escaped_panel(title: &str, s: &RunSummary, colour: usize) -> Chart {
    let t: Vec<f64> = s.series.iter().map(|p| gyr(p.time)).collect();
    let band = |f: &dyn Fn(&crate::montecarlo::statistics::TimeSample) -> Option<(f64, f64)>| {
        s.series
            .iter()
            .filter_map(|p| f(p).map(|(lo, hi)| (gyr(p.time), lo, hi)))
            .collect::<Vec<_>>()
    };
    let mut chart = Chart::new(
        title,
        Axis::linear("t [Gyr]"),
        Axis::linear("fraction of stars"),
    )
    // the legend where the curves are not: above them while few stars escape, below once most do
    .with_legend(if s.series.last().is_some_and(|p| p.escaped.value > 0.5) {
        Legend::LowerRight
    } else {
        Legend::UpperLeft
    })
    .with(
        Series::line(
            "escaped (measured, 68% CI)",
            colour,
            s.series
                .iter()
                .map(|p| (gyr(p.time), p.escaped.value))
                .collect(),
        )
        .with_band(band(&|p| p.escaped_ci68.map(|i| (i.lo, i.hi)))),
    )
    .with(
        Series::line(
            "untrapped now (measured, 68% CI)",
            6,
            s.series
                .iter()
                .map(|p| (gyr(p.time), p.untrapped.value))
                .collect(),
        )
        .with_band(band(&|p| p.untrapped_ci68.map(|i| (i.lo, i.hi)))),
    );
    let free: Vec<(f64, f64)> = t
        .iter()
        .copied()
        .zip(s.predicted_escaped_free.iter().copied())
        .filter(|(_, y)| y.is_finite())
        .collect();
    if !free.is_empty() {
        chart = chart.with(Series::dashed("free-series prediction", 7, free));
    }
    if let Some(jfp) = &s.predicted_escaped_libration {
        chart = chart.with(Series::dashed(
            "J Fokker-Planck prediction",
            4,
            t.iter().copied().zip(jfp.iter().copied()).collect(),
        ));
    }
    chart
}

fn run_title(r: &McRun) -> String {
    format!(
        "{}: {} stars, D_II = {:.3} kpc^2 (km/s)^2/Gyr, t_diff = {:.2} Gyr",
        r.label,
        r.summary.stars,
        per_gyr(r.summary.d_analytic),
        gyr(r.summary.diffusion_time)
    )
}

/// `fig_mc_escaped`: one panel per run.
pub fn fig_mc_escaped(runs: &[McRun], note: &str) -> Figure {
    Figure {
        name: "fig_mc_escaped".into(),
        note: format!("{note}Bands: Clopper-Pearson 68% intervals. Dashed: predictions."),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: runs
            .iter()
            .enumerate()
            .map(|(i, r)| escaped_panel(&run_title(r), &r.summary, i % 4))
            .collect(),
    }
}

/// `fig_mc_delta_i_rms`: Delta I_rms(t) = sqrt(<X^2>) of the per-star kick sums, +-1 standard
/// error, against sqrt(2 D_II t) with the run's analytic D_II; one panel per run.
pub fn fig_mc_delta_i_rms(runs: &[McRun], note: &str) -> Figure {
    let panels = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let s = &r.summary;
            let measured: Vec<(f64, f64)> = s
                .series
                .iter()
                .map(|p| (gyr(p.time), p.delta_i_rms.value))
                .collect();
            let band = s
                .series
                .iter()
                .map(|p| {
                    let e = p.delta_i_rms;
                    (gyr(p.time), e.value - e.stderr, e.value + e.stderr)
                })
                .collect();
            let predicted = s
                .series
                .iter()
                .map(|p| (gyr(p.time), (2.0 * s.d_analytic * p.time).sqrt()))
                .collect();
            Chart::new(
                &run_title(r),
                Axis::linear("t [Gyr]"),
                Axis::linear("Delta I_rms [kpc km/s]"),
            )
            .with_legend(Legend::UpperLeft)
            .with(Series::line("measured (+-1 standard error)", i % 6, measured).with_band(band))
            .with(Series::dashed(
                "sqrt(2 D_II t), analytic D_II",
                7,
                predicted,
            ))
            .with_horizontal(s.half_width, "Delta I_half")
        })
        .collect();
    Figure {
        name: "fig_mc_delta_i_rms".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels,
    }
}

fn decade_centre(lo: f64, hi: f64) -> f64 {
    (lo * hi).sqrt()
}

/// D measured per mass decade (points, chi-squared 68% band) against the analytic D (line).
fn decade_d_panel(title: &str, runs: &[&McRun]) -> Chart {
    let mut chart = Chart::new(
        title,
        Axis::log("subhalo mass decade (geometric centre) [M_sun]"),
        Axis::log("D_II of the decade [kpc^2 (km/s)^2 / Gyr]"),
    )
    .with_legend(Legend::LowerRight);
    for (i, r) in runs.iter().enumerate() {
        let bins = &r.summary.bins;
        chart = chart
            .with(
                Series::points(
                    &format!("{}: measured (68% CI)", r.label),
                    i,
                    bins.iter()
                        .map(|b| {
                            (
                                decade_centre(b.mass_lo, b.mass_hi),
                                per_gyr(b.d_measured.value),
                            )
                        })
                        .collect(),
                )
                .with_band(
                    bins.iter()
                        .filter_map(|b| {
                            b.d_measured_ci68.map(|c| {
                                (
                                    decade_centre(b.mass_lo, b.mass_hi),
                                    per_gyr(c.lo),
                                    per_gyr(c.hi),
                                )
                            })
                        })
                        .collect(),
                ),
            )
            .with(Series::dashed(
                &format!("{}: analytic", r.label),
                i,
                bins.iter()
                    .map(|b| (decade_centre(b.mass_lo, b.mass_hi), per_gyr(b.d_analytic)))
                    .collect(),
            ));
    }
    chart
}

/// `fig_mc_mass_decades`: the escaped stars counted by the mass decade their largest single kick
/// came from, and D measured per decade against the analytic D.
pub fn fig_mc_mass_decades(runs: &[McRun], note: &str) -> Figure {
    let mut top = Chart::new(
        "Escaped stars by the mass decade of the star's largest kick",
        Axis::log("subhalo mass decade (geometric centre) [M_sun]"),
        Axis::linear("escaped stars [count]"),
    )
    .with_legend(Legend::UpperLeft);
    for (i, r) in runs.iter().enumerate() {
        let total: u64 = r
            .summary
            .bins
            .iter()
            .map(|b| b.escaped_with_largest_kick_here)
            .sum();
        top = top.with(Series::points(
            &format!(
                "{} ({} of {} stars escaped)",
                r.label, total, r.summary.stars
            ),
            i,
            r.summary
                .bins
                .iter()
                .map(|b| {
                    (
                        decade_centre(b.mass_lo, b.mass_hi),
                        b.escaped_with_largest_kick_here as f64,
                    )
                })
                .collect(),
        ));
    }
    let all: Vec<&McRun> = runs.iter().collect();
    Figure {
        name: "fig_mc_mass_decades".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![top, decade_d_panel("D_II per mass decade", &all)],
    }
}

/// `fig_mc_kick_frame`: fixed-centre against tidal kicks, the escaped fraction (with both
/// predictions) and D per mass decade.
pub fn fig_mc_kick_frame(fixed: &McRun, tidal: &McRun, note: &str) -> Figure {
    Figure {
        name: "fig_mc_kick_frame".into(),
        note: note.into(),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![
            escaped_panel(&run_title(fixed), &fixed.summary, 0),
            escaped_panel(&run_title(tidal), &tidal.summary, 1),
            decade_d_panel(
                "D_II per mass decade: fixed-centre against tidal kicks",
                &[fixed, tidal],
            ),
        ],
    }
}

/// The Monte Carlo runs every `fig_mc_*` figure reads, in this order: CDM, WDM 5 keV, WDM 3 keV,
/// bar as printed, Ferrers bar (fixed-centre kicks), then CDM with tidal kicks.
pub fn mc_run_sets() -> Vec<(&'static str, Vec<(&'static str, Value)>)> {
    vec![
        ("CDM", vec![]),
        (
            "WDM 5 keV",
            vec![("subhaloes.wdm_mass_kev", Value::Float(5.0))],
        ),
        (
            "WDM 3 keV",
            vec![("subhaloes.wdm_mass_kev", Value::Float(3.0))],
        ),
        (
            "CDM, bar as printed",
            vec![("bar.normalisation", s("as_printed"))],
        ),
        ("CDM, Ferrers bar", vec![("bar.model", s("ferrers"))]),
        ("CDM, tidal kicks", vec![("subhaloes.kick", s("tidal"))]),
    ]
}

/// The four Monte Carlo figures from the runs of [`mc_run_sets`] (in its order).
pub fn mc_figures(runs: &[McRun], note: &str) -> Result<Vec<Figure>, FigureDataError> {
    if runs.len() != 6 {
        return Err(FigureDataError::Report(
            crate::report::ReportError::Invalid(format!(
                "the Monte Carlo figures need the 6 runs of mc_run_sets, got {}",
                runs.len()
            )),
        ));
    }
    Ok(vec![
        fig_mc_escaped(&runs[..5], note),
        fig_mc_delta_i_rms(&[runs[0].clone(), runs[5].clone()], note),
        fig_mc_mass_decades(&runs[..3], note),
        fig_mc_kick_frame(&runs[0], &runs[5], note),
    ])
}

/// The Monte Carlo run size of `erasure figures`: `quick` (2e3 stars per run, about two minutes
/// for all figures on 2 cores) or full (1e5 stars per run).
pub fn mc_stars(quick: bool) -> u64 {
    if quick { 2_000 } else { 100_000 }
}

/// Every figure: the analytic ones, then the Monte Carlo ones from runs of `stars` stars (the
/// note "quick: reduced runs (...)" is drawn on each Monte Carlo figure when `quick`).
/// `progress(label, i, n)` is called before each Monte Carlo run.
pub fn all_figures(
    base: &Scenario,
    stars: u64,
    quick: bool,
    threads: Option<usize>,
    progress: &dyn Fn(&str, usize, usize),
) -> Result<(Vec<Figure>, Vec<McRun>), FigureDataError> {
    let mut figures = analytic_figures(base, "")?;
    figures.push(fig_d_ii_share_by_impact_parameter(
        &crate::report::analytic::analytic(base).map_err(FigureDataError::Report)?,
        "",
    ));
    figures.push(fig_kick_response(
        &crate::report::figures::kick_response_shipped()?,
        "",
    ));
    let sets = mc_run_sets();
    let borrowed: Vec<(&str, &[(&str, Value)])> =
        sets.iter().map(|(l, o)| (*l, o.as_slice())).collect();
    let runs = crate::report::figures::mc_runs(base, stars, &borrowed, threads, progress)?;
    let e = &base.ensemble;
    let size = format!(
        "{stars} stars per run, {} Gyr, {:?} sampler, initial {:?}",
        units::to_gyr(e.duration),
        e.sampler,
        e.initial
    );
    let note = if quick {
        format!("quick: reduced runs ({size}). ")
    } else {
        format!("Monte Carlo: {size}. ")
    };
    figures.extend(mc_figures(&runs, &note)?);
    Ok((figures, runs))
}

// ---- Figures from reports already computed (issue 11 item 3, no Monte Carlo).

/// `fig_d_ii_share_by_impact_parameter`: the share of D_II(<mass_max) from each impact-parameter
/// band, fixed-centre and tidal kicks (each normalised by its own total), drawn at the band's
/// upper edge b_hi.
pub fn fig_d_ii_share_by_impact_parameter(
    report: &crate::report::analytic::AnalyticReport,
    note: &str,
) -> Figure {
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

/// `fig_kick_response`: R against b at the table's lowest, middle and highest speed, for the
/// table's middle mass, both frames, points with +-1 standard
/// error, beside the table's own orbital-frequency adiabatic fit (1 + (omega b/u)^2)^(-gamma).
pub fn fig_kick_response(d: &crate::report::figures::KickResponseFigure, note: &str) -> Figure {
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
            "{note}Shipped table data/kick_response_fiducial.json, M = {m:.0e} M_sun; bands: +-1 standard error."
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
