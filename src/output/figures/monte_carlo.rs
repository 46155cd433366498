//! The Monte Carlo figures: drawn from the `RunSummary`s of `report::figures::monte_carlo`
//! and the per-star views of `report::ensemble_views`.

use super::super::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series};
use crate::montecarlo::summary::RunSummary;
use crate::report::ReportError;
use crate::report::ensemble_views::{KickDistribution, PhaseSpace};
use crate::report::figures::FigureDataError;
use crate::report::figures::analytic::SeparatrixFigure;
use crate::report::figures::monte_carlo::McRun;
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

/// The four Monte Carlo figures from the runs of `report::variants::mc_run_sets` (in its order;
/// the first six are drawn).
pub fn mc_figures(runs: &[McRun], note: &str) -> Result<Vec<Figure>, FigureDataError> {
    if runs.len() < 6 {
        return Err(FigureDataError::Report(ReportError::Invalid(format!(
            "the Monte Carlo figures need the first 6 runs of mc_run_sets, got {}",
            runs.len()
        ))));
    }
    Ok(vec![
        fig_mc_escaped(&runs[..5], note),
        fig_mc_delta_i_rms(&[runs[0].clone(), runs[5].clone()], note),
        fig_mc_mass_decades(&runs[..3], note),
        fig_mc_kick_frame(&runs[0], &runs[5], note),
    ])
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
