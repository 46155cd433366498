//! The `erasure run --out FILE.h5` writer: time series, per-star final state, provenance.
//!
//! Layout (every dataset has a `units` attribute; names carry their unit):
//! - root attributes `seed` (u64), `scenario` (the resolved TOML), `version`, `git_commit`,
//!   `mode`, `kick`;
//! - `/time_series/`: `times_gyr`, `delta_i_rms_kpc_km_s`(+`_stderr`), `escaped_fraction`(+`_stderr`),
//!   `untrapped_fraction`(+`_stderr`), `d_ii_measured_kpc2_km2_s2_per_gyr`(+`_stderr`),
//!   `predicted_escaped_fraction_free`, `predicted_escaped_fraction_libration` (free mode: absent);
//! - `/stars/`: `theta_rad`, `x_kpc_km_s`, `kick_sum_kpc_km_s`, `escaped` (u8), `escape_time_gyr`
//!   (NaN for a star that never escaped: an HDF5 float has no missing value, and `escaped` says
//!   which stars did), `untrapped` (u8), `escaped_by_single_kick` (u8), `encounters`,
//!   `largest_kick_mass_msun`, `largest_kick_impact_parameter_kpc`, `largest_kick_speed_km_s`,
//!   `largest_kick_delta_i_kpc_km_s`.
//!
//! The file is written by `output::h5file::write_atomically` (a temporary file in the same
//! directory, renamed into place), so a failure (or a crash) never leaves a partial file under
//! the requested name; see that module for what an output path may be.

use crate::montecarlo::ensemble::StarRecord;
use crate::montecarlo::summary::RunSummary;
pub use crate::output::h5file::{Hdf5WriteError, check_writable};
use crate::output::h5file::{write_atomically, write_dataset, write_provenance, write_text_attr};
use crate::output::run_json::{kick_name, mode_name};
use crate::units;
use std::path::Path;

fn dataset<T: hdf5::H5Type>(
    group: &hdf5::Group,
    name: &str,
    data: &[T],
    unit: &str,
) -> hdf5::Result<()> {
    write_dataset(group, name, &[data.len()], data, unit, None)
}

fn write_contents(
    file: &hdf5::File,
    summary: &RunSummary,
    records: &[StarRecord],
    scenario_toml: &str,
) -> hdf5::Result<()> {
    write_provenance(file, summary.seed, scenario_toml)?;
    write_text_attr(file, "mode", mode_name(summary.mode))?;
    write_text_attr(file, "kick", kick_name(summary.kick))?;

    let ts = file.create_group("time_series")?;
    let s = &summary.series;
    let col = |f: &dyn Fn(&crate::montecarlo::statistics::TimeSample) -> f64| -> Vec<f64> {
        s.iter().map(f).collect()
    };
    let per_gyr = units::per_time_unit_to_per_gyr;
    dataset(&ts, "times_gyr", &col(&|p| units::to_gyr(p.time)), "Gyr")?;
    dataset(
        &ts,
        "delta_i_rms_kpc_km_s",
        &col(&|p| p.delta_i_rms.value),
        "kpc km/s",
    )?;
    dataset(
        &ts,
        "delta_i_rms_stderr_kpc_km_s",
        &col(&|p| p.delta_i_rms.stderr),
        "kpc km/s",
    )?;
    dataset(&ts, "escaped_fraction", &col(&|p| p.escaped.value), "1")?;
    dataset(
        &ts,
        "escaped_fraction_stderr",
        &col(&|p| p.escaped.stderr),
        "1",
    )?;
    dataset(&ts, "untrapped_fraction", &col(&|p| p.untrapped.value), "1")?;
    dataset(
        &ts,
        "untrapped_fraction_stderr",
        &col(&|p| p.untrapped.stderr),
        "1",
    )?;
    let d_unit = "kpc^2 km^2 s^-2 Gyr^-1";
    dataset(
        &ts,
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        &col(&|p| per_gyr(p.diffusion.value)),
        d_unit,
    )?;
    dataset(
        &ts,
        "d_ii_measured_stderr_kpc2_km2_s2_per_gyr",
        &col(&|p| per_gyr(p.diffusion.stderr)),
        d_unit,
    )?;
    dataset(
        &ts,
        "predicted_escaped_fraction_free",
        &summary.predicted_escaped_free,
        "1",
    )?;
    if let Some(lib) = &summary.predicted_escaped_libration {
        dataset(&ts, "predicted_escaped_fraction_libration", lib, "1")?;
    }
    ts.new_attr::<f64>()
        .create("d_ii_analytic_kpc2_km2_s2_per_gyr")?
        .write_scalar(&per_gyr(summary.d_analytic))?;

    let st = file.create_group("stars")?;
    let f = |g: &dyn Fn(&StarRecord) -> f64| -> Vec<f64> { records.iter().map(g).collect() };
    let flag = |g: &dyn Fn(&StarRecord) -> bool| -> Vec<u8> {
        records.iter().map(|r| g(r) as u8).collect()
    };
    dataset(&st, "theta_rad", &f(&|r| r.last.theta), "rad")?;
    dataset(&st, "x_kpc_km_s", &f(&|r| r.last.x), "kpc km/s")?;
    dataset(
        &st,
        "kick_sum_kpc_km_s",
        &f(&|r| r.last.kick_sum),
        "kpc km/s",
    )?;
    dataset(&st, "escaped", &flag(&|r| r.last.escaped), "1 (boolean)")?;
    dataset(
        &st,
        "escape_time_gyr",
        &f(&|r| r.last.escape_time.map_or(f64::NAN, units::to_gyr)),
        "Gyr",
    )?;
    dataset(
        &st,
        "untrapped",
        &flag(&|r| r.last.untrapped),
        "1 (boolean)",
    )?;
    dataset(
        &st,
        "escaped_by_single_kick",
        &flag(&|r| r.last.escaped_by_single_kick),
        "1 (boolean)",
    )?;
    let enc: Vec<u64> = records.iter().map(|r| r.last.encounters).collect();
    dataset(&st, "encounters", &enc, "1")?;
    dataset(
        &st,
        "largest_kick_mass_msun",
        &f(&|r| r.last.largest_kick.mass),
        "M_sun",
    )?;
    dataset(
        &st,
        "largest_kick_impact_parameter_kpc",
        &f(&|r| r.last.largest_kick.impact_parameter),
        "kpc",
    )?;
    dataset(
        &st,
        "largest_kick_speed_km_s",
        &f(&|r| r.last.largest_kick.speed),
        "km/s",
    )?;
    dataset(
        &st,
        "largest_kick_delta_i_kpc_km_s",
        &f(&|r| r.last.largest_kick.delta_i),
        "kpc km/s",
    )?;
    Ok(())
}

/// Write the run to `path` (via a temporary file in the same directory, then rename).
pub fn write_run(
    path: &Path,
    summary: &RunSummary,
    records: &[StarRecord],
    scenario_toml: &str,
) -> Result<(), Hdf5WriteError> {
    write_atomically(path, |file| {
        write_contents(file, summary, records, scenario_toml)
    })
}
