//! The rare-event figure, `fig_mc_rare_events`, from `report::rare::RareEventsReport`.

use super::super::plot::{Axis, Chart, Figure, Legend, ROW_HEIGHT, Series, tick_label};
use crate::report::figures::all::FigureData;

/// The note of `fig_mc_rare_events`: the ensembles' size and duration, and what the run changed
/// in the base scenario.
pub(super) fn rare_event_note(d: &FigureData) -> String {
    let rare = &d.rare_events;
    let changed = if rare.overrides.is_empty() {
        "the scenario's [rare_events] section".to_string()
    } else {
        // numbers as on the axes (1e9, 0.005), not as TOML writes them (1000000000.0)
        let value = |v: &str| v.parse::<f64>().map_or(v.to_string(), tick_label);
        format!(
            "{} from scenarios/rare_events.toml",
            rare.overrides
                .iter()
                .map(|(k, v)| format!("{k} = {}", value(v)))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    super::reduced(
        d,
        &format!(
            " per ensemble, one ensemble per k and the unconditioned run, {} Gyr; {changed}",
            rare.report.duration_gyr
        ),
        d.sizes.rare_event_stars,
    )
}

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
