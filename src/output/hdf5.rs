//! The `erasure run --out FILE.h5` writer: time series, per-star final state (only with
//! `--per-star`), provenance.
//!
//! Layout (every dataset has a `units` and a `description` attribute, written by
//! `h5file::write_dataset`; names carry their unit):
//! - root attributes `seed` (u64), `scenario` (the resolved TOML), `version`, `git_commit`,
//!   `mode`, `kick`;
//! - `/time_series/`: `times_gyr`, `delta_i_rms_kpc_km_s`(+`_stderr`), `escaped_fraction`(+`_stderr`),
//!   `untrapped_fraction`(+`_stderr`), `d_ii_measured_kpc2_km2_s2_per_gyr`(+`_stderr`),
//!   `predicted_escaped_fraction_free`, `predicted_escaped_fraction_libration` (free mode: absent);
//!   and the 68% intervals, shape (times, 2) = [lo, hi] per time: `escaped_fraction_ci68`,
//!   `untrapped_fraction_ci68` (Clopper-Pearson), `d_ii_measured_ci68_kpc2_km2_s2_per_gyr`
//!   (chi-squared with effective degrees of freedom; NaN where undefined, i.e. no kick yet);
//! - `/mass_bins/` (one row per mass decade, at the last time): `mass_min_msun`, `mass_max_msun`,
//!   `d_ii_measured_kpc2_km2_s2_per_gyr`(+`_stderr`, + `_ci68` of shape (bins, 2)),
//!   `d_ii_measured_degrees_of_freedom` (the nu of that interval),
//!   `d_ii_analytic_kpc2_km2_s2_per_gyr`, `kick_sum_excess_kurtosis`(+`_stderr`),
//!   `expected_encounters_per_star`, `escaped_with_largest_kick_here`;
//! - `/stars/` (only with `--per-star`): `index`, `initial_theta_rad`, `initial_x_kpc_km_s`,
//!   `theta_rad`, `x_kpc_km_s`, `kick_sum_kpc_km_s`, `escaped` (u8), `escape_time_gyr`
//!   (NaN for a star that never escaped: an HDF5 float has no missing value, and `escaped` says
//!   which stars did), `untrapped` (u8), `escaped_by_single_kick` (u8), `encounters`,
//!   `largest_kick_mass_msun`, `largest_kick_impact_parameter_kpc`, `largest_kick_speed_km_s`,
//!   `largest_kick_delta_i_kpc_km_s`.
//!
//! - `/rare_events/` (only with a `[rare_events]` section): `output::rare_events`.
//!
//! A statistic the sample does not define (a standard error of 1 star, a kurtosis below 4) is
//! NaN, and the dataset's `description` says when it can be; the JSON names the reason.
//!
//! The file is written by `output::h5file::write_atomically` (a temporary file in the same
//! directory, renamed into place), so a failure (or a crash) never leaves a partial file under
//! the requested name; see that module for what an output path may be.

use crate::montecarlo::ensemble::StarRow;
use crate::montecarlo::statistics::{Interval, Stat};
use crate::montecarlo::summary::RunSummary;
pub use crate::output::h5file::{Hdf5WriteError, check_writable};
use crate::output::h5file::{write_atomically, write_dataset, write_provenance, write_text_attr};
use crate::output::run_json::{kick_name, mode_name};
use crate::units;
use std::path::Path;

/// A 1-D dataset with its `units` and `description` (the convention of `h5file::write_dataset`).
fn dataset<T: hdf5::H5Type>(
    group: &hdf5::Group,
    name: &str,
    data: &[T],
    unit: &str,
    description: &str,
) -> hdf5::Result<()> {
    write_dataset(group, name, &[data.len()], data, unit, description)
}

/// [lo, hi] rows of a (n, 2) dataset, NaN for an interval not available, times `factor`.
fn interval_rows(intervals: impl IntoIterator<Item = Stat<Interval>>, factor: f64) -> Vec<f64> {
    intervals
        .into_iter()
        .flat_map(|i| i.map_or([f64::NAN; 2], |i| [i.lo * factor, i.hi * factor]))
        .collect()
}

/// A statistic as an HDF5 float: NaN where not available for the sample (an HDF5 float has no
/// missing value; each dataset that can hold one says when in its description, and the JSON's
/// `<key>_na_reason` says why).
fn or_nan(s: Stat) -> f64 {
    s.unwrap_or(f64::NAN)
}

fn intervals(
    group: &hdf5::Group,
    name: &str,
    rows: &[f64],
    unit: &str,
    description: &str,
) -> hdf5::Result<()> {
    write_dataset(group, name, &[rows.len() / 2, 2], rows, unit, description)
}

fn write_contents(
    file: &hdf5::File,
    summary: &RunSummary,
    stars: Option<&[StarRow]>,
    scenario_toml: &str,
) -> hdf5::Result<()> {
    write_provenance(file, summary.seed, scenario_toml)?;
    write_run_datasets(file, summary, stars)
}

/// A run's results under `group` (a file's root, or a group of `erasure scan`'s file): the
/// attributes `mode` and `kick`, the groups `time_series/`, `mass_bins/` and, if `stars` is
/// given, `stars/`, exactly as the module docs lay out a run file (provenance aside).
pub fn write_run_datasets(
    group: &hdf5::Group,
    summary: &RunSummary,
    stars: Option<&[StarRow]>,
) -> hdf5::Result<()> {
    write_text_attr(group, "mode", mode_name(summary.mode))?;
    write_text_attr(group, "kick", kick_name(summary.kick))?;

    let ts = group.create_group("time_series")?;
    let s = &summary.series;
    let col = |f: &dyn Fn(&crate::montecarlo::statistics::TimeSample) -> f64| -> Vec<f64> {
        s.iter().map(f).collect()
    };
    let per_gyr = units::per_time_unit_to_per_gyr;
    dataset(
        &ts,
        "times_gyr",
        &col(&|p| units::to_gyr(p.time)),
        "Gyr",
        "output times t since the start of the run",
    )?;
    dataset(
        &ts,
        "delta_i_rms_kpc_km_s",
        &col(&|p| p.delta_i_rms.value),
        "kpc km/s",
        "root mean square over stars of the summed slow-action kicks X = sum Delta I up to t, sqrt(<X^2>)",
    )?;
    dataset(
        &ts,
        "delta_i_rms_stderr_kpc_km_s",
        &col(&|p| or_nan(p.delta_i_rms.stderr)),
        "kpc km/s",
        "standard error of delta_i_rms (delta method from the spread of X^2; NaN where not available: below 2 stars, or before the first kick)",
    )?;
    dataset(
        &ts,
        "escaped_fraction",
        &col(&|p| p.escaped.value),
        "1",
        "fraction of stars that have left the resonance (crossed the separatrix, or |x| > Delta I_half in free mode) by t",
    )?;
    dataset(
        &ts,
        "escaped_fraction_stderr",
        &col(&|p| or_nan(p.escaped.stderr)),
        "1",
        "binomial standard error of escaped_fraction",
    )?;
    dataset(
        &ts,
        "untrapped_fraction",
        &col(&|p| p.untrapped.value),
        "1",
        "fraction of stars outside the island at t (escaped stars may be re-trapped)",
    )?;
    dataset(
        &ts,
        "untrapped_fraction_stderr",
        &col(&|p| or_nan(p.untrapped.stderr)),
        "1",
        "binomial standard error of untrapped_fraction",
    )?;
    let d_unit = "kpc^2 km^2 s^-2 Gyr^-1";
    dataset(
        &ts,
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        &col(&|p| per_gyr(p.diffusion.value)),
        d_unit,
        "measured slow-action diffusion coefficient <X^2>/(2t)",
    )?;
    dataset(
        &ts,
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        &col(&|p| or_nan(p.diffusion.stderr.map(per_gyr))),
        d_unit,
        "standard error of the measured diffusion coefficient (NaN where not available: below 2 stars)",
    )?;
    dataset(
        &ts,
        "predicted_escaped_fraction_free",
        &summary.predicted_escaped_free,
        "1",
        "escaped fraction predicted by free diffusion with the analytic D_II (absorbing |x| = Delta I_half)",
    )?;
    if let Some(lib) = &summary.predicted_escaped_libration {
        dataset(
            &ts,
            "predicted_escaped_fraction_libration",
            lib,
            "1",
            "escaped fraction predicted by the libration-averaged Fokker-Planck equation in J with the analytic D_II",
        )?;
    }
    ts.new_attr::<f64>()
        .create("d_ii_analytic_kpc2_km2_s2_per_gyr")?
        .write_scalar(&per_gyr(summary.d_analytic))?;
    intervals(
        &ts,
        "escaped_fraction_ci68",
        &interval_rows(s.iter().map(|p| Ok(p.escaped_ci68)), 1.0),
        "1",
        "Clopper-Pearson 68% interval [lo, hi] of escaped_fraction per row (NaN where undefined)",
    )?;
    intervals(
        &ts,
        "untrapped_fraction_ci68",
        &interval_rows(s.iter().map(|p| Ok(p.untrapped_ci68)), 1.0),
        "1",
        "Clopper-Pearson 68% interval [lo, hi] of untrapped_fraction per row (NaN where undefined)",
    )?;
    intervals(
        &ts,
        "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
        &interval_rows(s.iter().map(|p| p.diffusion_ci68), per_gyr(1.0)),
        d_unit,
        "chi-squared 68% interval [lo, hi] of the measured diffusion coefficient per output time (NaN where undefined)",
    )?;

    let mb = group.create_group("mass_bins")?;
    let bins = &summary.bins;
    let bcol = |f: &dyn Fn(&crate::montecarlo::summary::MassBin) -> f64| -> Vec<f64> {
        bins.iter().map(f).collect()
    };
    dataset(
        &mb,
        "mass_min_msun",
        &bcol(&|b| b.mass_lo),
        "M_sun",
        "lower edge of each subhalo mass bin (decades)",
    )?;
    dataset(
        &mb,
        "mass_max_msun",
        &bcol(&|b| b.mass_hi),
        "M_sun",
        "upper edge of each subhalo mass bin (decades)",
    )?;
    dataset(
        &mb,
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        &bcol(&|b| or_nan(b.d_measured.map(|d| per_gyr(d.value)))),
        d_unit,
        "measured diffusion coefficient <X_bin^2>/(2t) of the kicks from each bin at the last output time (NaN where not available: without stars)",
    )?;
    dataset(
        &mb,
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        &bcol(&|b| or_nan(b.d_measured.and_then(|d| d.stderr).map(per_gyr))),
        d_unit,
        "standard error of each bin's measured diffusion coefficient (NaN where not available: below 2 stars)",
    )?;
    intervals(
        &mb,
        "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
        &interval_rows(bins.iter().map(|b| b.d_measured_ci68), per_gyr(1.0)),
        d_unit,
        "chi-squared 68% interval [lo, hi] of each bin's measured diffusion coefficient at the last output time (NaN where undefined)",
    )?;
    dataset(
        &mb,
        "d_ii_measured_degrees_of_freedom",
        &bcol(&|b| or_nan(b.d_measured_degrees_of_freedom)),
        "1",
        "effective degrees of freedom of the chi-squared law behind each bin's 68% interval (NaN without stars)",
    )?;
    dataset(
        &mb,
        "d_ii_analytic_kpc2_km2_s2_per_gyr",
        &bcol(&|b| per_gyr(b.d_analytic)),
        d_unit,
        "analytic D_II of each mass bin for the run's kick model",
    )?;
    dataset(
        &mb,
        "kick_sum_excess_kurtosis",
        &bcol(&|b| or_nan(b.excess_kurtosis.map(|k| k.value))),
        "1",
        "Fisher G2 of the per-star kick sums from each bin at the last output time (0 for a Gaussian; NaN where not available: below 4 stars, or no spread)",
    )?;
    dataset(
        &mb,
        "kick_sum_excess_kurtosis_stderr",
        &bcol(&|b| or_nan(b.excess_kurtosis.and_then(|k| k.stderr))),
        "1",
        "standard error G2 has for a Gaussian sample of the same size (NaN where G2 is)",
    )?;
    dataset(
        &mb,
        "expected_encounters_per_star",
        &bcol(&|b| b.expected_encounters_per_star),
        "1",
        "encounters a star expects from each bin over the run (rate x duration)",
    )?;
    let largest_here: Vec<u64> = bins
        .iter()
        .map(|b| b.escaped_with_largest_kick_here)
        .collect();
    dataset(
        &mb,
        "escaped_with_largest_kick_here",
        &largest_here,
        "1",
        "escaped stars whose largest single kick came from this bin",
    )?;

    if let Some(rows) = stars {
        write_stars(group, rows)?;
    }
    Ok(())
}

fn write_stars(group: &hdf5::Group, rows: &[StarRow]) -> hdf5::Result<()> {
    let st = group.create_group("stars")?;
    let f = |g: &dyn Fn(&StarRow) -> f64| -> Vec<f64> { rows.iter().map(g).collect() };
    let flag =
        |g: &dyn Fn(&StarRow) -> bool| -> Vec<u8> { rows.iter().map(|r| g(r) as u8).collect() };
    let index: Vec<u64> = rows.iter().map(|r| r.index).collect();
    dataset(
        &st,
        "index",
        &index,
        "1",
        "star index (its random stream is derived from the seed and this index)",
    )?;
    dataset(
        &st,
        "initial_theta_rad",
        &f(&|r| r.initial.0),
        "rad",
        "initial slow angle theta of the star",
    )?;
    dataset(
        &st,
        "initial_x_kpc_km_s",
        &f(&|r| r.initial.1),
        "kpc km/s",
        "initial slow-action offset x = I - I_res of the star",
    )?;
    dataset(
        &st,
        "theta_rad",
        &f(&|r| r.theta),
        "rad",
        "slow angle theta at the end of the run",
    )?;
    dataset(
        &st,
        "x_kpc_km_s",
        &f(&|r| r.x),
        "kpc km/s",
        "slow-action offset x = I - I_res at the end of the run",
    )?;
    dataset(
        &st,
        "kick_sum_kpc_km_s",
        &f(&|r| r.kick_sum),
        "kpc km/s",
        "sum of all slow-action kicks Delta I the star received",
    )?;
    dataset(
        &st,
        "escaped",
        &flag(&|r| r.escaped),
        "1 (boolean)",
        "1 if the star escaped the resonance during the run, else 0",
    )?;
    dataset(
        &st,
        "escape_time_gyr",
        &f(&|r| r.escape_time.map_or(f64::NAN, units::to_gyr)),
        "Gyr",
        "time of the first escape (NaN if the star never escaped)",
    )?;
    dataset(
        &st,
        "untrapped",
        &flag(&|r| r.untrapped),
        "1 (boolean)",
        "1 if the star is outside the island at the end, else 0",
    )?;
    dataset(
        &st,
        "escaped_by_single_kick",
        &flag(&|r| r.escaped_by_single_kick),
        "1 (boolean)",
        "1 if the escape came from one kick of at least Delta I_half / 2, else 0",
    )?;
    let enc: Vec<u64> = rows.iter().map(|r| r.encounters).collect();
    dataset(
        &st,
        "encounters",
        &enc,
        "1",
        "subhalo encounters drawn for the star (the hybrid's weak ones not counted one by one)",
    )?;
    dataset(
        &st,
        "largest_kick_mass_msun",
        &f(&|r| r.largest_kick.mass),
        "M_sun",
        "subhalo mass of the star's largest single kick |Delta I|",
    )?;
    dataset(
        &st,
        "largest_kick_impact_parameter_kpc",
        &f(&|r| r.largest_kick.impact_parameter),
        "kpc",
        "impact parameter of the star's largest single kick",
    )?;
    dataset(
        &st,
        "largest_kick_speed_km_s",
        &f(&|r| r.largest_kick.speed),
        "km/s",
        "relative speed of the star's largest single kick",
    )?;
    dataset(
        &st,
        "largest_kick_delta_i_kpc_km_s",
        &f(&|r| r.largest_kick.delta_i),
        "kpc km/s",
        "the star's largest single kick Delta I (signed)",
    )?;
    Ok(())
}

/// Write the run to `path` (via a temporary file in the same directory, then rename), with the
/// `/stars/` group if `stars` is given.
pub fn write_run(
    path: &Path,
    summary: &RunSummary,
    stars: Option<&[StarRow]>,
    scenario_toml: &str,
) -> Result<(), Hdf5WriteError> {
    write_atomically(path, |file| {
        write_contents(file, summary, stars, scenario_toml)
    })
}

/// [`write_run`] with the rare-event group `/rare_events` (`output::rare_events`) when `rare` is
/// given (a run with a `[rare_events]` section).
pub fn write_run_with_rare_events(
    path: &Path,
    summary: &RunSummary,
    stars: Option<&[StarRow]>,
    scenario_toml: &str,
    rare: Option<&crate::report::rare::RareEventsReport>,
) -> Result<(), Hdf5WriteError> {
    write_atomically(path, |file| {
        write_contents(file, summary, stars, scenario_toml)?;
        match rare {
            Some(r) => crate::output::rare_events::write_group(file, r),
            None => Ok(()),
        }
    })
}
