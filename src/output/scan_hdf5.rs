//! The `erasure scan --out FILE.h5` writer: one file, a group per point holding that point's
//! run exactly as `erasure run --out` lays out a run file (`output::hdf5::write_run_datasets`),
//! and the summary table.
//!
//! Layout (every dataset has a `units` attribute; names carry their unit):
//! - root attributes: the provenance of every file (`command`, `version`, `git_commit`, `seed`
//!   and `scenario` of the **base** scenario, i.e. the file's scenario with the `--set`
//!   overrides), and the scan's definition: `vary` (JSON text, `[{"key": K, "values": [V,
//!   ...]}, ...]`, the axes in order), `vary_keys` (a 1-D string array of the keys), `points`
//!   (u64);
//! - `/point_NNN/` for point NNN (zero-padded to at least 3 digits, the point's index,
//!   row-major over the axes with the last fastest: `report::scan`): attributes `index` (u64),
//!   `overrides` (TOML text, one `key = value` line per varied key), `scenario` (the point's
//!   resolved TOML: loading it reruns the point), `seed` (u64), `mode`, `kick`; groups
//!   `time_series/` and `mass_bins/` as in a run file (`output::hdf5`);
//! - `/summary/`, one row per point in point order: `index`, `stars` (u64), `seed` (u64),
//!   `d_ii_analytic_kpc2_km2_s2_per_gyr`, `t_diff_gyr`, `erasure_mass_msun`, `last_time_gyr`,
//!   `escaped_fraction`, `escaped_fraction_ci68` (points, 2), `d_ii_measured_kpc2_km2_s2_per_gyr`,
//!   `d_ii_measured_ci68_kpc2_km2_s2_per_gyr` (points, 2). An HDF5 float has no missing value:
//!   NaN stands for the JSON's null (no erasure mass below mass_max, infinite t_diff, no D
//!   measured yet), as `escape_time_gyr` does in a run file. The varied values are in `vary`
//!   and in each point's `overrides`.
//!
//! Written by `output::h5file::write_atomically` (a temporary file renamed into place), so a
//! failure never leaves a partial file under the requested name.

use crate::montecarlo::summary::RunSummary;
use crate::output::h5file::{
    Hdf5WriteError, text, write_atomically, write_dataset, write_provenance_record, write_text_attr,
};
use crate::provenance::Provenance;
use crate::report::scan::{ScanPoint, ScanResult};
use std::path::Path;

/// One point's run for the file: its resolved scenario (TOML) and its summary.
pub struct PointRun<'a> {
    pub scenario_toml: &'a str,
    pub summary: &'a RunSummary,
}

/// The group name of point `index` of `count` (`point_007`).
pub fn group_name(index: usize, count: usize) -> String {
    let width = count.saturating_sub(1).to_string().len().max(3);
    format!("point_{index:0width$}")
}

fn u64_attr(location: &hdf5::Location, name: &str, value: u64) -> hdf5::Result<()> {
    location
        .new_attr::<u64>()
        .create(name)?
        .write_scalar(&value)
}

fn column<T: hdf5::H5Type>(
    group: &hdf5::Group,
    name: &str,
    data: &[T],
    unit: &str,
    description: &str,
) -> hdf5::Result<()> {
    write_dataset(group, name, &[data.len()], data, unit, description)
}

fn pairs(
    group: &hdf5::Group,
    name: &str,
    rows: &[Option<[f64; 2]>],
    unit: &str,
    description: &str,
) -> hdf5::Result<()> {
    let flat: Vec<f64> = rows
        .iter()
        .flat_map(|r| r.unwrap_or([f64::NAN; 2]))
        .collect();
    write_dataset(group, name, &[rows.len(), 2], &flat, unit, description)
}

fn write_summary(file: &hdf5::File, points: &[ScanPoint]) -> hdf5::Result<()> {
    let g = file.create_group("summary")?;
    let f = |get: &dyn Fn(&ScanPoint) -> f64| -> Vec<f64> { points.iter().map(get).collect() };
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let index: Vec<u64> = points.iter().map(|p| p.index as u64).collect();
    column(
        &g,
        "index",
        &index,
        "1",
        "point index (row-major, last --vary fastest)",
    )?;
    let stars: Vec<u64> = points.iter().map(|p| p.stars).collect();
    column(&g, "stars", &stars, "1", "stars in the point's ensemble")?;
    let seeds: Vec<u64> = points.iter().map(|p| p.seed).collect();
    column(&g, "seed", &seeds, "1", "the point's seed")?;
    let d_unit = "kpc^2 km^2 s^-2 Gyr^-1";
    column(
        &g,
        "d_ii_analytic_kpc2_km2_s2_per_gyr",
        &f(&|p| p.d_ii_analytic_kpc2_km2_s2_per_gyr),
        d_unit,
        "analytic D_II of the run's kick model",
    )?;
    column(
        &g,
        "t_diff_gyr",
        &f(&|p| nan(p.t_diff_gyr)),
        "Gyr",
        "diffusion time t_diff (NaN where undefined)",
    )?;
    column(
        &g,
        "erasure_mass_msun",
        &f(&|p| nan(p.erasure_mass_msun)),
        "M_sun",
        "mass at which t_diff(<M) equals the bar age (NaN: none up to mass_max_msun)",
    )?;
    column(
        &g,
        "last_time_gyr",
        &f(&|p| p.last_time_gyr),
        "Gyr",
        "the last output time, at which the fractions are taken",
    )?;
    column(
        &g,
        "escaped_fraction",
        &f(&|p| p.escaped_fraction),
        "1",
        "escaped fraction at the last output time",
    )?;
    let escaped: Vec<_> = points.iter().map(|p| p.escaped_fraction_ci68).collect();
    pairs(
        &g,
        "escaped_fraction_ci68",
        &escaped,
        "1",
        "Clopper-Pearson 68% interval [lo, hi] of the escaped fraction per point",
    )?;
    column(
        &g,
        "d_ii_measured_kpc2_km2_s2_per_gyr",
        &f(&|p| nan(p.d_ii_measured_kpc2_km2_s2_per_gyr)),
        d_unit,
        "D_II measured from the ensemble at the last output time (NaN where undefined)",
    )?;
    let measured: Vec<_> = points
        .iter()
        .map(|p| p.d_ii_measured_ci68_kpc2_km2_s2_per_gyr.ok())
        .collect();
    pairs(
        &g,
        "d_ii_measured_ci68_kpc2_km2_s2_per_gyr",
        &measured,
        d_unit,
        "68% interval [lo, hi] of the measured D_II per point (NaN where not available: no kick yet)",
    )
}

fn write_contents(
    file: &hdf5::File,
    provenance: &Provenance,
    result: &ScanResult,
    runs: &[PointRun],
) -> hdf5::Result<()> {
    write_provenance_record(file, provenance)?;
    let vary = serde_json::to_string(&result.vary).expect("TOML values serialise to JSON");
    write_text_attr(file, "vary", &vary)?;
    let keys: Vec<_> = result.vary.iter().map(|a| text(&a.key)).collect();
    file.new_attr::<hdf5::types::VarLenUnicode>()
        .shape([keys.len()])
        .create("vary_keys")?
        .write_raw(&keys)?;
    u64_attr(file, "points", result.points.len() as u64)?;
    let count = result.points.len();
    for (point, run) in result.points.iter().zip(runs) {
        let group = file.create_group(&group_name(point.index, count))?;
        u64_attr(&group, "index", point.index as u64)?;
        let overrides: String = point
            .values
            .iter()
            .map(|v| format!("{} = {}\n", v.key, v.value))
            .collect();
        write_text_attr(&group, "overrides", &overrides)?;
        write_text_attr(&group, "scenario", run.scenario_toml)?;
        u64_attr(&group, "seed", run.summary.seed)?;
        crate::output::hdf5::write_run_datasets(&group, run.summary, None)?;
    }
    write_summary(file, &result.points)
}

/// Write the scan to `path` (atomically: module docs). `runs` are the points' runs in the
/// order of `result.points`.
pub fn write_scan(
    path: &Path,
    provenance: &Provenance,
    result: &ScanResult,
    runs: &[PointRun],
) -> Result<(), Hdf5WriteError> {
    assert_eq!(
        result.points.len(),
        runs.len(),
        "one run per point of the scan"
    );
    write_atomically(path, |file| write_contents(file, provenance, result, runs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn group_names_sort_in_point_order() {
        assert_eq!(group_name(7, 4), "point_007");
        assert_eq!(group_name(7, 12345), "point_00007");
        assert_eq!(group_name(999, 1000), "point_999");
        assert_eq!(group_name(1000, 1001), "point_1000");
    }
}
