//! Views of the rare-event report (`report::rare::RareEventsReport`): the text section `erasure
//! run` prints below its table, and the HDF5 group `/rare_events` of the run file. The `--json`
//! key `rare_events` is the report's serde form.
//!
//! HDF5 layout of `/rare_events` (every dataset has a `units` attribute; "1" = dimensionless):
//! one-element datasets `mass_min_msun`, `mass_max_msun`, `impact_parameter_min_kpc`,
//! `impact_parameter_max_kpc`, `class_rate_per_gyr`, `expected_class_encounters` (lambda T),
//! `duration_gyr`, `stars_per_ensemble`, `truncation_bound`, `strong_set_radius_kpc` (NaN with the
//! exact sampler); per count (K): `k`, `poisson_weight`, `encounters_per_star`; `times_gyr` (T);
//! per count and time, shape (K, T): `escaped_fraction`(+`_stderr`), `untrapped_fraction`(+`_stderr`),
//! and shape (K, T, 2) = [lo, hi]: `escaped_fraction_ci68`, `untrapped_fraction_ci68`
//! (Clopper-Pearson); per time (T): `recombined_escaped_fraction`(+`_stderr`),
//! `recombined_untrapped_fraction`(+`_stderr`), `unconditioned_escaped_fraction`(+`_stderr`),
//! `recombined_minus_unconditioned_over_stderr`. A statistic the sample does not define (the
//! recombination's error of 1 star; the z-score when no star escaped, sigma = 0) is NaN there,
//! as each dataset's description says, and "n/a (REASON)" in the table.

use crate::montecarlo::statistics::Stat;
use crate::output::h5file::write_dataset;
use crate::output::table::stat_cell;
use crate::report::rare::RareEventsReport;
use std::fmt::Write;

/// The rare-event section of `erasure run`'s table: the class, lambda T, and per k at the last
/// output time P(escape | k), P(untrapped | k) with 68% intervals; then the recombination at
/// every output time beside the unconditioned run.
// Writing into a String cannot fail: the `unwrap`s below never panic.
pub fn table(r: &RareEventsReport) -> String {
    let mut t = String::new();
    let last = r.times_gyr.len().saturating_sub(1);
    writeln!(
        t,
        "rare events: class {:.3e} <= M <= {:.3e} M_sun, {} <= b < {} kpc: rate {:.4e} per star per Gyr, lambda T = {:.4} over {} Gyr; {} stars per k{}",
        r.mass_min_msun,
        r.mass_max_msun,
        r.impact_parameter_min_kpc,
        r.impact_parameter_max_kpc,
        r.class_rate_per_gyr,
        r.expected_class_encounters,
        r.duration_gyr,
        r.stars_per_ensemble,
        r.strong_set_radius_kpc.map_or(String::new(), |b| format!(
            " (hybrid: the class lies in the strong set, b* >= {b:.3} kpc)"
        ))
    )
    .unwrap();
    writeln!(
        t,
        "{:>5} {:>12} {:>12} {:>25} {:>25} {:>14}",
        "k",
        "Pois(k)",
        "t [Gyr]",
        "P(escape|k) [68% CI]",
        "P(untrapped|k) [68% CI]",
        "enc. per star"
    )
    .unwrap();
    for e in &r.ensembles {
        writeln!(
            t,
            "{:>5} {:>12.4e} {:>12.3} {:>7.4} {:<17} {:>7.4} {:<17} {:>14.1}",
            e.k,
            e.poisson_weight,
            r.times_gyr[last],
            stat_cell(e.escaped_fraction[last], |x| format!("{x:.4}")),
            interval(e.escaped_fraction_ci68[last]),
            stat_cell(e.untrapped_fraction[last], |x| format!("{x:.4}")),
            interval(e.untrapped_fraction_ci68[last]),
            e.encounters_per_star
        )
        .unwrap();
    }
    writeln!(
        t,
        "recombination sum_k Pois(k; lambda T) P(.|k), truncation bound (Poisson mass of the k not run) {:.2e}:",
        r.truncation_bound
    )
    .unwrap();
    writeln!(
        t,
        "{:>8} {:>22} {:>22} {:>22} {:>12}",
        "t [Gyr]",
        "escaped recombined",
        "untrapped recombined",
        "escaped unconditioned",
        "diff/sigma"
    )
    .unwrap();
    for k in 0..r.times_gyr.len() {
        writeln!(
            t,
            "{:>8.3} {:>9.4} +- {:<9} {:>9.4} +- {:<9} {:>9.4} +- {:<9} {:>12}",
            r.times_gyr[k],
            r.recombined_escaped_fraction[k],
            error(r.recombined_escaped_fraction_stderr[k]),
            r.recombined_untrapped_fraction[k],
            error(r.recombined_untrapped_fraction_stderr[k]),
            r.unconditioned_escaped_fraction[k],
            error(r.unconditioned_escaped_fraction_stderr[k]),
            stat_cell(
                r.recombined_minus_unconditioned_over_stderr[k],
                |z| format!("{z:.2}")
            )
        )
        .unwrap();
    }
    t
}

fn interval(ci: Stat<[f64; 2]>) -> String {
    stat_cell(ci, |[lo, hi]| format!("[{lo:.4}, {hi:.4}]"))
}

fn error(stderr: Stat) -> String {
    stat_cell(stderr, |e| format!("{e:.2e}"))
}

/// A statistic as an HDF5 float: NaN where not available (an HDF5 float has no missing value;
/// the dataset's description says when).
fn or_nan(s: &Stat) -> f64 {
    s.unwrap_or(f64::NAN)
}

/// What the description of a dataset holding [`or_nan`] values adds.
const NAN_NOT_AVAILABLE: &str = "; NaN where not available for the sample (the JSON's     `_na_reason` says why: fewer stars than the statistic needs, or 0 escapes)";

/// Write `/rare_events` into the open run file.
pub fn write_group(file: &hdf5::File, r: &RareEventsReport) -> hdf5::Result<()> {
    let g = file.create_group("rare_events")?;
    let scalar = |name: &str, value: f64, unit: &str, description: &str| {
        write_dataset(&g, name, &[1], &[value], unit, description)
    };
    scalar(
        "mass_min_msun",
        r.mass_min_msun,
        "M_sun",
        "lower mass of the rare class",
    )?;
    scalar(
        "mass_max_msun",
        r.mass_max_msun,
        "M_sun",
        "upper mass of the rare class",
    )?;
    scalar(
        "impact_parameter_min_kpc",
        r.impact_parameter_min_kpc,
        "kpc",
        "inner impact parameter of the rare class",
    )?;
    scalar(
        "impact_parameter_max_kpc",
        r.impact_parameter_max_kpc,
        "kpc",
        "outer impact parameter of the rare class",
    )?;
    scalar(
        "class_rate_per_gyr",
        r.class_rate_per_gyr,
        "1/Gyr",
        "rate of class encounters per star, lambda",
    )?;
    scalar(
        "expected_class_encounters",
        r.expected_class_encounters,
        "1",
        "lambda T, the expected class encounters per star over the run",
    )?;
    scalar(
        "duration_gyr",
        r.duration_gyr,
        "Gyr",
        "the run's duration T",
    )?;
    scalar(
        "truncation_bound",
        r.truncation_bound,
        "1",
        "Poisson probability of more class encounters than the largest k (bound on the recombination's missing mass)",
    )?;
    scalar(
        "strong_set_radius_kpc",
        r.strong_set_radius_kpc.unwrap_or(f64::NAN),
        "kpc",
        "the hybrid's smallest strong-set radius over the class (NaN: exact sampler)",
    )?;
    write_dataset(
        &g,
        "stars_per_ensemble",
        &[1],
        &[r.stars_per_ensemble],
        "1",
        "stars in each conditioned ensemble",
    )?;
    let n = r.ensembles.len();
    let times = r.times_gyr.len();
    let ks: Vec<u64> = r.ensembles.iter().map(|e| e.k).collect();
    write_dataset(
        &g,
        "k",
        &[n],
        &ks,
        "1",
        "the forced class-encounter counts k, one per ensemble",
    )?;
    let per = |f: &dyn Fn(&crate::report::rare::ConditionedEnsemble) -> f64| -> Vec<f64> {
        r.ensembles.iter().map(f).collect()
    };
    write_dataset(
        &g,
        "poisson_weight",
        &[n],
        &per(&|e| e.poisson_weight),
        "1",
        "Poisson weight Pois(k; lambda T) of each ensemble",
    )?;
    write_dataset(
        &g,
        "encounters_per_star",
        &[n],
        &per(&|e| e.encounters_per_star),
        "1",
        "encounters per star in each ensemble, forced ones included",
    )?;
    write_dataset(
        &g,
        "times_gyr",
        &[times],
        &r.times_gyr,
        "Gyr",
        "the output times",
    )?;
    let grid = |f: &dyn Fn(&crate::report::rare::ConditionedEnsemble) -> &Vec<Stat>| -> Vec<f64> {
        r.ensembles
            .iter()
            .flat_map(|e| f(e).iter().map(or_nan))
            .collect()
    };
    let ci = |f: &dyn Fn(&crate::report::rare::ConditionedEnsemble) -> &Vec<Stat<[f64; 2]>>| -> Vec<f64> {
        r.ensembles
            .iter()
            .flat_map(|e| f(e).iter().flat_map(|c| c.unwrap_or([f64::NAN; 2])))
            .collect()
    };
    let rows = &format!("rows: the counts k; columns: the output times{NAN_NOT_AVAILABLE}");
    write_dataset(
        &g,
        "escaped_fraction",
        &[n, times],
        &grid(&|e| &e.escaped_fraction),
        "1",
        rows,
    )?;
    write_dataset(
        &g,
        "escaped_fraction_stderr",
        &[n, times],
        &grid(&|e| &e.escaped_fraction_stderr),
        "1",
        rows,
    )?;
    write_dataset(
        &g,
        "untrapped_fraction",
        &[n, times],
        &grid(&|e| &e.untrapped_fraction),
        "1",
        rows,
    )?;
    write_dataset(
        &g,
        "untrapped_fraction_stderr",
        &[n, times],
        &grid(&|e| &e.untrapped_fraction_stderr),
        "1",
        rows,
    )?;
    let ci_rows = &format!(
        "Clopper-Pearson 68% interval [lo, hi] per count k and output time{NAN_NOT_AVAILABLE}"
    );
    write_dataset(
        &g,
        "escaped_fraction_ci68",
        &[n, times, 2],
        &ci(&|e| &e.escaped_fraction_ci68),
        "1",
        ci_rows,
    )?;
    write_dataset(
        &g,
        "untrapped_fraction_ci68",
        &[n, times, 2],
        &ci(&|e| &e.untrapped_fraction_ci68),
        "1",
        ci_rows,
    )?;
    let per_time = |name: &str, data: &[f64], na: &str| {
        let description = format!("{}, per output time{na}", name.replace('_', " "));
        write_dataset(&g, name, &[times], data, "1", &description)
    };
    let stats = |v: &[Stat]| -> Vec<f64> { v.iter().map(or_nan).collect() };
    per_time(
        "recombined_escaped_fraction",
        &r.recombined_escaped_fraction,
        "",
    )?;
    per_time(
        "recombined_escaped_fraction_stderr",
        &stats(&r.recombined_escaped_fraction_stderr),
        NAN_NOT_AVAILABLE,
    )?;
    per_time(
        "recombined_untrapped_fraction",
        &r.recombined_untrapped_fraction,
        "",
    )?;
    per_time(
        "recombined_untrapped_fraction_stderr",
        &stats(&r.recombined_untrapped_fraction_stderr),
        NAN_NOT_AVAILABLE,
    )?;
    per_time(
        "unconditioned_escaped_fraction",
        &r.unconditioned_escaped_fraction,
        "",
    )?;
    per_time(
        "unconditioned_escaped_fraction_stderr",
        &stats(&r.unconditioned_escaped_fraction_stderr),
        NAN_NOT_AVAILABLE,
    )?;
    per_time(
        "recombined_minus_unconditioned_over_stderr",
        &stats(&r.recombined_minus_unconditioned_over_stderr),
        NAN_NOT_AVAILABLE,
    )?;
    Ok(())
}
