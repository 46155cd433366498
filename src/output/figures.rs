//! The paper's figures, drawn from typed results: analytic reports of scenario
//! variants and the figure data of `report::figures`. Each figure is named after its LaTeX
//! label (`fig:separatrix` -> `fig_separatrix.png` / `.svg`). Where a curve depends on a choice
//! docs/design.md settles (the bar normalisation, the mass-function pivot m0, the volume P(r) is
//! normalised over), the paper's choice and ours are both drawn and labelled.
//!
//! Nothing here computes physics: every number comes from a report.

use super::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series};
use crate::report::figures::{
    Curve, FigureDataError, PopulationFigure, RotationCurveFigure, SeparatrixFigure, Variant,
    population, rotation_curves, separatrix, variants,
};
use crate::report::variants::{AnalyticVariantSets, VariantSets};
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

/// The borrowed form `report::figures::variants` and `population` take.
fn as_slices(sets: &VariantSets) -> Vec<(&str, &[(&str, Value)])> {
    sets.iter().map(|(l, o)| (*l, o.as_slice())).collect()
}

/// Every analytic figure of the paper for the base scenario (normally the embedded fiducial
/// one). `note` is drawn on each (e.g. "quick: reduced runs").
pub fn analytic_figures(base: &Scenario, note: &str) -> Result<Vec<Figure>, FigureDataError> {
    let sets = AnalyticVariantSets::new();
    let models = variants(base, &as_slices(&sets.models))?;
    let timescales = variants(base, &as_slices(&sets.timescales))?;
    let bars = variants(base, &as_slices(&sets.bars))?;
    let constraints = variants(base, &as_slices(&sets.constraints))?;
    let profiles = variants(base, &as_slices(&sets.profiles))?;
    let population_data = population(base, &as_slices(&sets.population))?;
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

// ---- Monte Carlo figures: drawn from `RunSummary`s of `report::figures::mc_runs`.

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
        .with_band(band(&|p| Some((p.escaped_ci68.lo, p.escaped_ci68.hi)))),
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
        .with_band(band(&|p| Some((p.untrapped_ci68.lo, p.untrapped_ci68.hi)))),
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
            // no band where the error is not available (below 2 stars, before a kick)
            let band = s
                .series
                .iter()
                .filter_map(|p| {
                    let e = p.delta_i_rms;
                    let se = e.stderr.ok()?;
                    Some((gyr(p.time), e.value - se, e.value + se))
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
                        .filter_map(|b| {
                            Some((
                                decade_centre(b.mass_lo, b.mass_hi),
                                per_gyr(b.d_measured.ok()?.value),
                            ))
                        })
                        .collect(),
                )
                .with_band(
                    bins.iter()
                        .filter_map(|b| {
                            b.d_measured_ci68.ok().map(|c| {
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
/// bar as printed, Ferrers bar (fixed-centre kicks), then CDM with tidal kicks; then two runs
/// for the diffusion approximation's verdict by mass range, the printed bar with the mass
/// function cut at 1e8 and at 1e9 M_sun.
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
        (
            "CDM, bar as printed, M < 1e8 M_sun",
            vec![
                ("bar.normalisation", s("as_printed")),
                ("subhaloes.mass_max_msun", Value::Float(1e8)),
            ],
        ),
        (
            "CDM, bar as printed, M < 1e9 M_sun",
            vec![
                ("bar.normalisation", s("as_printed")),
                ("subhaloes.mass_max_msun", Value::Float(1e9)),
            ],
        ),
    ]
}

/// The four Monte Carlo figures from the runs of [`mc_run_sets`] (in its order; the first six
/// are drawn).
pub fn mc_figures(runs: &[McRun], note: &str) -> Result<Vec<Figure>, FigureDataError> {
    if runs.len() < 6 {
        return Err(FigureDataError::Report(
            crate::report::ReportError::Invalid(format!(
                "the Monte Carlo figures need the first 6 runs of mc_run_sets, got {}",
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

/// How large the runs behind the figures are. `None` for a flyby grid or map: the scenario's own
/// `[flyby]` sizes (the paper's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureSizes {
    /// Reduced runs: said on every figure whose data are reduced.
    pub quick: bool,
    /// Stars per Monte Carlo run of [`mc_run_sets`].
    pub mc_stars: u64,
    /// Stars of the 1 Gyr kick-sum distribution.
    pub distribution_stars: u64,
    /// Stars per ensemble of the (theta, x) snapshots.
    pub phase_space_stars: u64,
    /// Stars per conditioned ensemble (one per k) and in the unconditioned run of the rare-event
    /// figure.
    pub rare_event_stars: u64,
    /// (impact parameters, speeds, slow angles) of the `fig:comparison_slow` grid.
    pub flyby_grid: Option<(usize, usize, usize)>,
    /// (masses, scale radii, slow angles) of the `fig:DeltaI_grid` map.
    pub flyby_map: Option<(usize, usize, usize)>,
}

impl FigureSizes {
    /// `erasure figures --quick` (about two minutes on 2 cores): 2000 stars per run, 2e4 stars
    /// for the kick distribution, 2000 per phase-space ensemble and per rare-event ensemble, the
    /// flyby grid at 20 x 20 x 2 (the paper's 40 x 40, 4 slow angles: 8 times the orbits), the
    /// map as the scenario's.
    pub fn quick() -> Self {
        Self {
            quick: true,
            mc_stars: mc_stars(true),
            distribution_stars: 20_000,
            phase_space_stars: 2_000,
            rare_event_stars: 2_000,
            flyby_grid: Some((20, 20, 2)),
            flyby_map: None,
        }
    }

    /// Full size: 1e5 stars per run, 1e6 for the kick distribution, 5000 per phase-space
    /// ensemble (more would only hide each other), 2e4 per rare-event ensemble (nine of them, k =
    /// 0..8, each about as costly as a run of the lowered weak_kick_limit), the scenario's flyby
    /// grid and map.
    pub fn full() -> Self {
        Self {
            quick: false,
            mc_stars: mc_stars(false),
            distribution_stars: 1_000_000,
            phase_space_stars: 5_000,
            rare_event_stars: 20_000,
            flyby_grid: None,
            flyby_map: None,
        }
    }

    pub fn of(quick: bool) -> Self {
        if quick { Self::quick() } else { Self::full() }
    }
}

/// Every figure and the results behind the validation report.
pub struct AllFigures {
    pub figures: Vec<Figure>,
    pub runs: Vec<McRun>,
    pub flyby_grid: crate::report::flyby::FlybyGridReport,
    pub rare_events: crate::report::figures::RareEventRun,
}

/// The stages of [`all_figures`] after the analytic figures, as announced to `progress`.
pub fn stage_labels() -> Vec<String> {
    let mut l: Vec<String> = mc_run_sets()
        .iter()
        .map(|(label, _)| format!("Monte Carlo run: {label}"))
        .collect();
    l.extend(
        [
            "flyby grid (fig_comparison_slow, Table 2)",
            "flyby map (fig_DeltaI_grid)",
            "orbits (fig_resonance, fig_orbits, fig_orbits_more)",
            "kick-sum distribution at 1 Gyr",
            "(theta, x) snapshots",
            "rare events: P(escape | k) (fig_mc_rare_events)",
        ]
        .map(String::from),
    );
    l
}

fn orbit_case(
    mass_msun: f64,
    scale_radius_factor: f64,
    geometry: crate::orbit::flyby::Geometry,
) -> crate::report::orbits::OrbitCase {
    crate::report::orbits::OrbitCase {
        mass_msun,
        scale_radius_factor,
        b_over_rs: 1.0,
        speed_km_s: 200.0,
        geometry,
    }
}

/// Every figure: the analytic ones, the flyby ones, then the Monte Carlo ones from runs of the
/// sizes `sizes` (the note "quick: reduced ..." is drawn on each figure whose data are reduced
/// when `sizes.quick`). `progress(label, i, n)` is called before each stage of
/// [`stage_labels`].
pub fn all_figures(
    base: &Scenario,
    sizes: &FigureSizes,
    threads: Option<usize>,
    progress: &dyn Fn(&str, usize, usize),
) -> Result<AllFigures, FigureDataError> {
    use crate::orbit::flyby::Geometry;
    use crate::report::{ensemble_views, orbits};
    let labels = stage_labels();
    let n = labels.len();
    let mut stage = 0;
    let mut next = || {
        progress(&labels[stage], stage, n);
        stage += 1;
    };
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
    let mut runs = Vec::with_capacity(sets.len());
    for (label, overrides) in &sets {
        next();
        runs.extend(crate::report::figures::mc_runs(
            base,
            sizes.mc_stars,
            &[(label, overrides.as_slice())],
            threads,
            &|_, _, _| {},
        )?);
    }
    let e = &base.ensemble;
    let sampler = match e.sampler {
        crate::montecarlo::hybrid::SamplerChoice::Exact => "exact".to_string(),
        crate::montecarlo::hybrid::SamplerChoice::Hybrid { weak_kick_limit } => {
            format!("hybrid (weak_kick_limit {weak_kick_limit})")
        }
    };
    let initial = match e.initial {
        crate::montecarlo::star::Initial::Centre => "centre".to_string(),
        crate::montecarlo::star::Initial::Island => "island".to_string(),
        crate::montecarlo::star::Initial::Orbit { amplitude } => {
            format!("orbit (amplitude {amplitude})")
        }
    };
    let size = format!(
        "{} stars per run, {} Gyr, {sampler} sampler, initial {initial}",
        sizes.mc_stars,
        units::to_gyr(e.duration),
    );
    let note = if sizes.quick {
        format!("quick: reduced runs ({size}). ")
    } else {
        format!("Monte Carlo: {size}. ")
    };
    // the flyby grid and map, reduced where asked
    let mut flyby = base.clone();
    let mut grid_note = String::new();
    if let Some((nb, nw, k)) = sizes.flyby_grid {
        for (key, v) in [
            ("flyby.grid_impact_parameters", nb),
            ("flyby.grid_speeds", nw),
            ("flyby.grid_slow_angles", k),
        ] {
            flyby = flyby.with_override(key, Value::Integer(v as i64))?;
        }
        if sizes.quick {
            grid_note = format!(
                "quick: reduced grid ({nb} b x {nw} |w| x {k} slow angles per mass; the paper's 40 x 40). "
            );
        }
    }
    next();
    let grid = crate::report::flyby_grid(&flyby, &|| {})?;
    let mut map_scenario = base.clone();
    let mut map_note = String::new();
    if let Some((nm, nr, k)) = sizes.flyby_map {
        for (key, v) in [
            ("flyby.map_masses", nm),
            ("flyby.map_scale_radii", nr),
            ("flyby.grid_slow_angles", k),
        ] {
            map_scenario = map_scenario.with_override(key, Value::Integer(v as i64))?;
        }
        if sizes.quick {
            map_note = format!("quick: reduced map ({nm} M x {nr} r_s x {k} slow angles). ");
        }
    }
    next();
    let maps = [
        crate::report::flyby_map(
            &map_scenario.with_override("bar.model", s("analytic"))?,
            &|| {},
        )?,
        crate::report::flyby_map(
            &map_scenario.with_override("bar.model", s("ferrers"))?,
            &|| {},
        )?,
    ];
    figures.push(fig_delta_i_grid(&maps, &map_note));
    figures.push(fig_comparison_slow(
        &crate::report::figures::comparison_maps(&grid, 0.025),
        &grid_note,
    ));
    next();
    let ferrers = base.with_override("bar.model", s("ferrers"))?;
    let analytic_bar = base.with_override("bar.model", s("analytic"))?;
    figures.push(fig_resonance(
        &[
            orbits::resonance_orbit(&analytic_bar)?,
            orbits::resonance_orbit(&ferrers)?,
        ],
        "",
    ));
    let main: Vec<orbits::FlybyOrbit> = [
        (Geometry::Vertical, 1.0),
        (Geometry::Vertical, 0.5),
        (Geometry::InPlane, 1.0),
        (Geometry::InPlane, 0.5),
    ]
    .iter()
    .map(|&(g, f)| orbits::flyby_orbit(&ferrers, &orbit_case(1e9, f, g)))
    .collect::<Result<_, _>>()?;
    figures.push(fig_orbits(&main, ""));
    let more: Vec<orbits::FlybyOrbit> = [1e9, 1e10]
        .iter()
        .flat_map(|&m| [1.0, 0.5, 0.25, 0.1].map(|f| (m, f)))
        .map(|(m, f)| orbits::flyby_orbit(&ferrers, &orbit_case(m, f, Geometry::Vertical)))
        .collect::<Result<_, _>>()?;
    figures.push(fig_orbits_more(&more, ""));
    figures.extend(mc_figures(&runs, &note)?);
    next();
    let dist = ensemble_views::kick_distribution(base, sizes.distribution_stars, 1.0, 60, threads)?;
    let reduced = |what: &str, stars: u64| {
        if sizes.quick {
            format!("quick: reduced runs ({stars} stars{what}). ")
        } else {
            format!("Monte Carlo: {stars} stars{what}. ")
        }
    };
    figures.push(fig_mc_kick_distribution(
        &dist,
        &reduced(", free diffusion, 1 Gyr", sizes.distribution_stars),
    ));
    next();
    let times = [0.0, 1.0, 4.0, 8.0];
    let ours = ensemble_views::phase_space(base, sizes.phase_space_stars, &times, 0.5, threads)?;
    let ferrers_ps =
        ensemble_views::phase_space(&ferrers, sizes.phase_space_stars, &times, 0.5, threads)?;
    figures.push(fig_mc_phase_space(
        &[("analytic bar", &ours), ("Ferrers bar", &ferrers_ps)],
        &separatrix(base)?,
        &reduced(" per ensemble", sizes.phase_space_stars),
    ));
    next();
    let rare = crate::report::figures::rare_event_run(base, sizes.rare_event_stars, threads)?;
    let changed = if rare.overrides.is_empty() {
        "the scenario's [rare_events] section".to_string()
    } else {
        // numbers as on the axes (1e9, 0.005), not as TOML writes them (1000000000.0)
        let value = |v: &str| {
            v.parse::<f64>()
                .map_or(v.to_string(), super::plot::tick_label)
        };
        format!(
            "{} from scenarios/rare_events.toml",
            rare.overrides
                .iter()
                .map(|(k, v)| format!("{k} = {}", value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    figures.push(fig_mc_rare_events(
        &rare.report,
        &reduced(
            &format!(
                " per ensemble, one ensemble per k and the unconditioned run, {} Gyr; {changed}",
                rare.report.duration_gyr
            ),
            sizes.rare_event_stars,
        ),
    ));
    Ok(AllFigures {
        figures,
        runs,
        flyby_grid: grid,
        rare_events: rare,
    })
}

// ---- Figures from reports already computed (no Monte Carlo).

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

// ---- Flyby figures (`fig:DeltaI_grid`, `fig:comparison_slow`, `fig:resonance`, `fig:orbits`,
// `fig:orbits_more`): drawn from `report::flyby_map`, `report::flyby_grid` (through
// `report::figures::comparison_maps`) and `report::orbits`.

use super::plot::{COLOUR_WHITE, ColourScale, Contours, Heatmap, cell_edges};
use crate::report::ensemble_views::{KickDistribution, PhaseSpace};
use crate::report::figures::ComparisonFigure;
use crate::report::flyby::FlybyMapReport;
use crate::report::orbits::{FlybyOrbit, ResonancePanel, SampledOrbit};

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

fn orbit_points(o: &SampledOrbit, from_gyr: f64, to_gyr: f64) -> Vec<(f64, f64)> {
    o.times_gyr
        .iter()
        .zip(o.x_bar_kpc.iter().zip(&o.y_bar_kpc))
        .filter(|(t, _)| **t >= from_gyr && **t <= to_gyr)
        .map(|(_, (&x, &y))| (x, y))
        .collect()
}

/// `fig:resonance`: the flyby star's unperturbed orbit in the bar frame over the host's
/// equipotentials in the plane, one panel per bar.
pub fn fig_resonance(panels: &[ResonancePanel], note: &str) -> Figure {
    let charts = panels
        .iter()
        .map(|p| {
            let half = p.potential.x_kpc.last().copied().unwrap_or(10.0);
            let end = p.orbit.times_gyr.last().copied().unwrap_or(0.0);
            let bar_name = p.bar.split(" (").next().unwrap_or(&p.bar).to_string();
            Chart::new(
                &format!(
                    "{bar_name}: tau_lib = {:.2} Gyr, dv = {} km/s",
                    p.libration_period_gyr, p.speed_offset_km_s
                ),
                Axis::linear("x' along the bar's major axis [kpc]").with_range(-half, half),
                Axis::linear("y' [kpc]").with_range(-half, half),
            )
            .with_legend(Legend::LowerLeft)
            .with_contours(Contours {
                x: p.potential.x_kpc.clone(),
                y: p.potential.y_kpc.clone(),
                z: p.potential.phi_km2_s2.clone(),
                levels: p.potential.levels_km2_s2.clone(),
                label: "equipotentials of halo + bar (z = 0)".into(),
                colour: 2,
                dashed: false,
            })
            .with(Series::line(
                &format!("orbit over {end:.0} Gyr (bar frame)"),
                7,
                orbit_points(&p.orbit, 0.0, end),
            ))
        })
        .collect();
    Figure {
        name: "fig_resonance".into(),
        note: format!(
            "{note}Frame rotating with the bar (major axis along x'); the star starts at (0, r_CR, 0), r_CR = {:.2} kpc.",
            panels.first().map_or(f64::NAN, |p| p.corotation_radius_kpc)
        ),
        columns: 2,
        row_height: 640,
        panels: charts,
    }
}

fn orbit_title(o: &FlybyOrbit) -> String {
    format!(
        "{}, M = {:.0e}, f_s = {}: Delta I / width = {:.3}",
        o.geometry.replace('_', "-"),
        o.subhalo_mass_msun,
        o.scale_radius_factor,
        o.delta_i_over_width
    )
}

/// One orbit panel: the unperturbed orbit (grey), the perturbed orbit after the encounter
/// (colour) and the subhalo's position at closest approach, in the bar frame.
fn orbit_panel(o: &FlybyOrbit, colour: usize) -> Chart {
    let end = o.perturbed.times_gyr.last().copied().unwrap_or(0.0);
    let lim = 10.0;
    let (sx, sy, _) = o.subhalo_at_encounter_bar_kpc;
    Chart::new(
        &orbit_title(o),
        Axis::linear("x' (bar frame) [kpc]").with_range(-lim, lim),
        Axis::linear("y' [kpc]").with_range(-lim, lim),
    )
    .with_legend(Legend::LowerLeft)
    .with(Series::line(
        "unperturbed",
        6,
        orbit_points(&o.unperturbed, 0.0, end),
    ))
    .with(Series::line(
        &format!("after the encounter at {:.1} Gyr", o.encounter_time_gyr),
        colour,
        orbit_points(&o.perturbed, o.encounter_time_gyr, end),
    ))
    .with(Series::points(
        "subhalo at closest approach",
        7,
        vec![(sx, sy)],
    ))
}

fn time_panel(
    title: &str,
    y: &str,
    orbits: &[(&FlybyOrbit, usize)],
    f: impl Fn(&SampledOrbit) -> &Vec<f64>,
) -> Chart {
    let mut chart =
        Chart::new(title, Axis::linear("t [Gyr]"), Axis::linear(y)).with_legend(Legend::LowerLeft);
    if let Some((o, _)) = orbits.first() {
        chart = chart.with(Series::line(
            "unperturbed",
            6,
            o.unperturbed
                .times_gyr
                .iter()
                .copied()
                .zip(f(&o.unperturbed).iter().copied())
                .collect(),
        ));
    }
    for (o, c) in orbits {
        chart = chart.with(Series::line(
            &format!(
                "{}, M = {:.0e}, f_s = {}",
                o.geometry.replace('_', "-"),
                o.subhalo_mass_msun,
                o.scale_radius_factor
            ),
            *c,
            o.perturbed
                .times_gyr
                .iter()
                .copied()
                .zip(f(&o.perturbed).iter().copied())
                .collect(),
        ));
    }
    chart
}

/// `fig:orbits`: vertical (red) and in-plane (blue) encounters at b = r_s, two concentrations
/// each; then L_z(t) and E_J(t) of all four.
pub fn fig_orbits(orbits: &[FlybyOrbit], note: &str) -> Figure {
    let colour = |o: &FlybyOrbit| if o.geometry == "vertical" { 4 } else { 5 };
    let mut panels: Vec<Chart> = orbits.iter().map(|o| orbit_panel(o, colour(o))).collect();
    let all: Vec<(&FlybyOrbit, usize)> = orbits
        .iter()
        .enumerate()
        .map(|(i, o)| (o, [4, 0, 5, 1][i % 4]))
        .collect();
    panels.push(time_panel(
        "z-component of the angular momentum",
        "L_z [kpc km/s]",
        &all,
        |o| &o.lz_kpc_km_s,
    ));
    panels.push(time_panel(
        "Jacobi integral of the host, change since t = 0",
        "E_J(t) - E_J(0) [(km/s)^2]",
        &all,
        |o| &o.jacobi_change_km2_s2,
    ));
    Figure {
        name: "fig_orbits".into(),
        note: format!(
            "{note}b = r_s, |w| = {} km/s; orbits in the frame rotating with the bar; Delta I at t_enc + {} Gyr, width = 2 Delta I_half. Host: halo + {}.",
            orbits.first().map_or(f64::NAN, |o| o.subhalo_speed_km_s),
            orbits.first().map_or(f64::NAN, |o| o.reference_delay_gyr),
            orbits.first().map_or("?", |o| o.bar.as_str())
        ),
        columns: 2,
        row_height: 560,
        panels,
    }
}

/// `fig:orbits_more`: vertical encounters over masses and concentrations.
pub fn fig_orbits_more(orbits: &[FlybyOrbit], note: &str) -> Figure {
    Figure {
        name: "fig_orbits_more".into(),
        note: format!(
            "{note}Vertical encounters, b = r_s, w0 = {} km/s, r_s = f_s r_s(M); grey: unperturbed, red: after the encounter; Delta I at t_enc + {} Gyr, width = 2 Delta I_half. Host: halo + {}.",
            orbits.first().map_or(f64::NAN, |o| o.subhalo_speed_km_s),
            orbits.first().map_or(f64::NAN, |o| o.reference_delay_gyr),
            orbits.first().map_or("?", |o| o.bar.as_str())
        ),
        columns: 2,
        row_height: 520,
        panels: orbits.iter().map(|o| orbit_panel(o, 4)).collect(),
    }
}

// ---- Per-star Monte Carlo figures, from `report::ensemble_views`.

/// `fig_mc_kick_distribution`: the density of one star's Delta I at t (free diffusion) in units
/// of its sample sigma, log y, against the unit Gaussian and the Gaussian of 2 D_II t.
pub fn fig_mc_kick_distribution(d: &KickDistribution, note: &str) -> Figure {
    let width = d.edges.get(1).map_or(1.0, |e| e - d.edges[0]);
    let centres: Vec<f64> = d.edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let n = d.stars as f64;
    let measured: Vec<(f64, f64)> = centres
        .iter()
        .copied()
        .zip(d.density.iter().copied())
        .collect();
    let band = centres
        .iter()
        .zip(&d.counts)
        .filter(|(_, c)| **c > 0)
        .map(|(&x, &c)| {
            let (p, e) = (c as f64 / (n * width), (c as f64).sqrt() / (n * width));
            (x, (p - e).max(p * 0.05), p + e)
        })
        .collect();
    let tails = d
        .tail_fractions
        .iter()
        .map(|t| {
            format!(
                "P(|X| > {}s) = {:.2e} (Gaussian {:.1e})",
                t.sigmas, t.measured, t.gaussian
            )
        })
        .collect::<Vec<_>>()
        .join(", ");
    let chart = Chart::new(
        &format!(
            "One star's Delta I at {} Gyr, {} stars: sigma = {:.1} kpc km/s, excess kurtosis {:.1}",
            d.time_gyr, d.stars, d.sigma_kpc_km_s, d.excess_kurtosis
        ),
        Axis::linear("Delta I / sigma (sigma: sample standard deviation)"),
        Axis::log("probability density [per unit Delta I / sigma]"),
    )
    .with_legend(Legend::LowerMiddle)
    .with(Series::points("measured (+-1 Poisson error)", 5, measured).with_band(band))
    .with(Series::line(
        "Gaussian of the same variance",
        7,
        d.gaussian.points(),
    ))
    .with(Series::dashed(
        &format!(
            "Gaussian of variance 2 D_II t (sigma = {:.1} kpc km/s)",
            d.sigma_analytic_kpc_km_s
        ),
        4,
        d.gaussian_analytic.points(),
    ));
    Figure {
        name: "fig_mc_kick_distribution".into(),
        note: format!("{note}{tails}."),
        columns: 1,
        row_height: ROW_HEIGHT + 100,
        panels: vec![chart],
    }
}

/// `fig_mc_phase_space`: the stars in (theta, x/Delta I_half) over the separatrix at a few times,
/// one column per ensemble; trapped stars blue, escaped ones vermillion; stars beyond the axes
/// counted in the title.
pub fn fig_mc_phase_space(
    ensembles: &[(&str, &PhaseSpace)],
    separatrix: &SeparatrixFigure,
    note: &str,
) -> Figure {
    let lim = 3.0;
    let rows = ensembles
        .iter()
        .map(|(_, p)| p.snapshots.len())
        .max()
        .unwrap_or(0);
    let mut panels = Vec::new();
    for k in 0..rows {
        for (label, p) in ensembles {
            let Some(s) = p.snapshots.get(k) else {
                continue;
            };
            let inside = |x: f64| x.abs() <= lim;
            let pick = |esc: bool| -> Vec<(f64, f64)> {
                s.theta_rad
                    .iter()
                    .zip(&s.x_over_half_width)
                    .zip(&s.escaped)
                    .filter(|((_, x), e)| **e == esc && inside(**x))
                    .map(|((&t, &x), _)| (t, x))
                    .collect()
            };
            let off = s.x_over_half_width.iter().filter(|x| !inside(**x)).count();
            let mut chart = Chart::new(
                &format!(
                    "{label}, t = {:.1} Gyr: {:.1}% escaped, {off} off scale",
                    s.time_gyr,
                    100.0 * s.escaped_fraction
                ),
                Axis::linear("theta [rad]").with_range(-3.2, 3.2),
                Axis::linear("(I - I_res) / Delta I_half").with_range(-lim, lim),
            )
            .with_legend(Legend::LowerRight)
            .with(Series::dots("trapped so far", 5, pick(false)))
            .with(Series::dots("escaped", 4, pick(true)));
            for (i, c) in separatrix.separatrix.iter().enumerate() {
                chart = chart.with(Series::line(
                    if i == 0 { "separatrix" } else { "" },
                    7,
                    c.points(),
                ));
            }
            panels.push(chart);
        }
    }
    let sizes = ensembles
        .iter()
        .map(|(l, p)| {
            format!(
                "{l}: {} stars, tau_lib = {:.2} Gyr",
                p.stars, p.libration_period_gyr
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    Figure {
        name: "fig_mc_phase_space".into(),
        note: format!("{note}{sizes}."),
        columns: ensembles.len().max(1),
        row_height: 400,
        panels,
    }
}

// ---- The rare-event figure, from `report::rare::RareEventsReport`.

/// The indices of the output times nearest half and three quarters of the last one, and of the
/// last one, each once, in order.
fn rare_event_times(times: &[f64]) -> Vec<usize> {
    let Some(&end) = times.last() else {
        return Vec::new();
    };
    let mut picked: Vec<usize> = [0.5, 0.75, 1.0]
        .iter()
        .filter_map(|&f| {
            (0..times.len()).min_by(|&a, &b| {
                (times[a] - f * end)
                    .abs()
                    .total_cmp(&(times[b] - f * end).abs())
            })
        })
        .collect();
    picked.dedup();
    picked
}

/// `fig_mc_rare_events`: from the rare-event report of one run (`erasure run` with a
/// `[rare_events]` section): P(escape | k) against k at a few output times with its
/// Clopper-Pearson 68% bands; the Poisson weights Pois(k; lambda T) of the counts run, with the
/// truncation bound; and the recombination sum_k Pois(k; lambda T) P(escape | k) against time
/// beside the unconditioned run's escaped fraction, each +-1 standard error.
pub fn fig_mc_rare_events(r: &crate::report::rare::RareEventsReport, note: &str) -> Figure {
    let class = format!(
        "{:.0e} <= M <= {:.0e} M_sun, {} <= b < {} kpc",
        r.mass_min_msun, r.mass_max_msun, r.impact_parameter_min_kpc, r.impact_parameter_max_kpc
    );
    let mut conditioned = Chart::new(
        &format!("P(escape | k class encounters): {class}"),
        Axis::linear("k, class encounters forced on each star"),
        Axis::linear("P(escape by t | k)"),
    )
    .with_legend(Legend::UpperRight);
    let times = rare_event_times(&r.times_gyr);
    // room above the points for the legend: the axis to 1.6 times the highest interval
    let top = times
        .iter()
        .flat_map(|&t| r.ensembles.iter().map(move |e| (e, t)))
        .filter_map(|(e, t)| e.escaped_fraction_ci68[t].ok().map(|[_, hi]| hi))
        .fold(0.0, f64::max);
    if top > 0.0 {
        conditioned.y = conditioned.y.with_range(0.0, 1.6 * top);
    }
    for (c, &t) in times.iter().enumerate() {
        let points = r
            .ensembles
            .iter()
            .filter_map(|e| Some((e.k as f64, e.escaped_fraction[t].ok()?)))
            .collect();
        let band = r
            .ensembles
            .iter()
            .filter_map(|e| {
                e.escaped_fraction_ci68[t]
                    .ok()
                    .map(|[lo, hi]| (e.k as f64, lo, hi))
            })
            .collect();
        conditioned = conditioned.with(
            Series::points(
                &format!("t = {:.1} Gyr (68% CI)", r.times_gyr[t]),
                c % 6,
                points,
            )
            .with_band(band),
        );
    }
    if let (Some(&t), Some(&u)) = (times.last(), r.unconditioned_escaped_fraction.last()) {
        conditioned = conditioned.with_horizontal_in(
            u,
            &format!("unconditioned run, t = {:.1} Gyr: {u:.4}", r.times_gyr[t]),
            (times.len() - 1) % 6,
        );
    }
    let weights = Chart::new(
        &format!(
            "Poisson weights: lambda = {:.4} per star per Gyr, lambda T = {:.3} over {} Gyr",
            r.class_rate_per_gyr, r.expected_class_encounters, r.duration_gyr
        ),
        Axis::linear("k, class encounters"),
        Axis::log("Pois(k; lambda T)"),
    )
    .with_legend(Legend::UpperRight)
    .with(Series::points(
        "Pois(k; lambda T) of the counts run",
        5,
        r.ensembles
            .iter()
            .map(|e| (e.k as f64, e.poisson_weight))
            .collect(),
    ))
    .with_horizontal(
        r.truncation_bound,
        &format!(
            "truncation bound (Poisson mass of the k not run): {:.1e}",
            r.truncation_bound
        ),
    );
    // a line against t with its +-1 standard error band
    let with_errors = |series: Series, e: &[crate::montecarlo::statistics::Stat]| {
        // no band where the error is not available (1 star)
        let band = series
            .points
            .iter()
            .zip(e)
            .filter_map(|(&(t, v), e)| e.ok().map(|e| (t, v - e, v + e)))
            .collect();
        series.with_band(band)
    };
    let against_t = |v: &[f64]| -> Vec<(f64, f64)> {
        r.times_gyr.iter().copied().zip(v.iter().copied()).collect()
    };
    let z_last = r
        .recombined_minus_unconditioned_over_stderr
        .last()
        .map_or("n/a".into(), |&z| {
            crate::output::table::stat_cell(z, |z| format!("{z:.2}"))
        });
    let recombined = Chart::new(
        &format!(
            "Recombined against unconditioned escaped fraction: (rec. - unc.)/sigma = {z_last} at {:.1} Gyr",
            r.times_gyr.last().copied().unwrap_or(f64::NAN)
        ),
        Axis::linear("t [Gyr]"),
        Axis::linear("escaped fraction"),
    )
    .with_legend(Legend::UpperLeft)
    .with(with_errors(
        Series::line(
            "recombined sum_k Pois(k; lambda T) P(escape | k) (+-1 s.e.)",
            4,
            against_t(&r.recombined_escaped_fraction),
        ),
        &r.recombined_escaped_fraction_stderr,
    ))
    .with(with_errors(
        Series::dashed(
            "unconditioned run (+-1 s.e.)",
            5,
            against_t(&r.unconditioned_escaped_fraction),
        ),
        &r.unconditioned_escaped_fraction_stderr,
    ));
    Figure {
        name: "fig_mc_rare_events".into(),
        note: format!(
            "{note}Each k: {} stars meeting exactly k class encounters on top of the ordinary process with the class removed; bands: Clopper-Pearson 68% intervals (top), +-1 standard error (bottom){}.",
            r.stars_per_ensemble,
            r.strong_set_radius_kpc.map_or(String::new(), |b| format!(
                "; hybrid sampler, the class inside its strong set (b* = {b:.2} kpc)"
            ))
        ),
        columns: 1,
        row_height: ROW_HEIGHT,
        panels: vec![conditioned, weights, recombined],
    }
}
