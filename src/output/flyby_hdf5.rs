//! HDF5 files of `erasure flyby-grid` and `erasure flyby-map`: views of
//! [`FlybyGridReport`] and [`FlybyMapReport`].
//!
//! Layout, the same convention as the Monte Carlo's file: root attributes the provenance
//! (`command`, `version`, `git_commit`, `seed`, `scenario` = the resolved TOML;
//! `output::h5file::write_provenance_record`), plus what was simulated (`geometry`, `bar`,
//! `approximations`). Every dataset has a unit-suffixed name (or is dimensionless) and a `units`
//! and a `description` attribute. The file is written atomically
//! (`output::h5file::write_atomically`): a reader never sees a half-written file, and a failure
//! leaves none behind.

use crate::output::h5file::{
    Hdf5WriteError, write_atomically, write_dataset, write_provenance_record, write_text_attr,
};
use crate::provenance::Provenance;
use crate::report::flyby::{APPROXIMATIONS, FlybyGridReport, FlybyMapReport};
use std::path::Path;

/// Why an output file could not be written (shared with the Monte Carlo writer).
pub type FlybyOutputError = Hdf5WriteError;

fn dataset(
    file: &hdf5::File,
    name: &str,
    shape: Vec<usize>,
    data: &[f64],
    units_attr: &str,
    description: &str,
) -> hdf5::Result<()> {
    write_dataset(file, name, &shape, data, units_attr, description)
}

fn write_flyby_provenance(
    file: &hdf5::File,
    p: &Provenance,
    geometry: &str,
    bar: &str,
) -> hdf5::Result<()> {
    write_provenance_record(file, p)?;
    write_text_attr(file, "geometry", geometry)?;
    write_text_attr(file, "bar", bar)?;
    write_text_attr(file, "approximations", APPROXIMATIONS)
}

/// Write the (M, b, |w|) grid, its R^2 table and provenance to `path`.
pub fn write_grid(
    path: &Path,
    grid: &FlybyGridReport,
    provenance: &Provenance,
) -> Result<(), FlybyOutputError> {
    let (nm, nb, nw, nd) = (
        grid.masses_msun.len(),
        grid.impact_parameters_kpc.len(),
        grid.subhalo_speeds_km_s.len(),
        grid.delays_gyr.len(),
    );
    let pts = &grid.points;
    let sim: Vec<f64> = pts.iter().flat_map(|p| p.delta_lz_sim.clone()).collect();
    let imp: Vec<f64> = pts.iter().map(|p| p.delta_lz_impulse).collect();
    let rel: Vec<f64> = pts.iter().map(|p| p.relative_speed).collect();
    let rs: Vec<f64> = (0..nm).map(|i| pts[i * nb * nw].scale_radius).collect();
    let r2: Vec<f64> = grid.r2_per_mass.iter().flatten().copied().collect();
    write_atomically(path, |f| {
        write_flyby_provenance(f, provenance, grid.geometry, &grid.bar)?;
        dataset(
            f,
            "mass_msun",
            vec![nm],
            &grid.masses_msun,
            "M_sun",
            "subhalo mass M (axis 0)",
        )?;
        dataset(
            f,
            "impact_parameter_kpc",
            vec![nb],
            &grid.impact_parameters_kpc,
            "kpc",
            "impact parameter b (axis 1)",
        )?;
        dataset(
            f,
            "subhalo_speed_km_s",
            vec![nw],
            &grid.subhalo_speeds_km_s,
            "km/s",
            "subhalo speed |w| in the Galactic frame (axis 2)",
        )?;
        dataset(
            f,
            "delay_gyr",
            vec![nd],
            &grid.delays_gyr,
            "Gyr",
            "t - t_enc at which Delta L_z is measured (axis 3)",
        )?;
        dataset(
            f,
            "scale_radius_kpc",
            vec![nm],
            &rs,
            "kpc",
            "Plummer/Hernquist r_s(M) per mass",
        )?;
        dataset(
            f,
            "relative_speed_km_s",
            vec![nm, nb, nw],
            &rel,
            "km/s",
            "|u| = |w - v_star| at closest approach, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_lz_sim_kpc_km_s",
            vec![nm, nb, nw, nd],
            &sim,
            "kpc km/s",
            "L_z(perturbed) - L_z(unperturbed) at t_enc + delay, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_lz_impulse_kpc_km_s",
            vec![nm, nb, nw],
            &imp,
            "kpc km/s",
            "impulse approximation (x_star x Delta v)_z, mean over slow angles",
        )?;
        dataset(
            f,
            "r2_per_mass",
            vec![nm, nd],
            &r2,
            "1",
            "r2_score(sim, impulse) per mass and delay",
        )?;
        dataset(
            f,
            "r2_all_masses",
            vec![nd],
            &grid.r2_all_masses,
            "1",
            "r2_score over all masses, per delay",
        )
    })
}

/// Write the (M, r_s) map of Delta I / (2 Delta I_half) to `path`.
pub fn write_map(
    path: &Path,
    map: &FlybyMapReport,
    provenance: &Provenance,
) -> Result<(), FlybyOutputError> {
    let (nm, nr) = (map.masses_msun.len(), map.scale_radii_kpc.len());
    let flat = |rows: &[Vec<f64>]| -> Vec<f64> { rows.iter().flatten().copied().collect() };
    write_atomically(path, |f| {
        write_flyby_provenance(f, provenance, map.geometry, &map.bar)?;
        dataset(
            f,
            "mass_msun",
            vec![nm],
            &map.masses_msun,
            "M_sun",
            "subhalo mass (axis 0)",
        )?;
        dataset(
            f,
            "scale_radius_kpc",
            vec![nr],
            &map.scale_radii_kpc,
            "kpc",
            "subhalo r_s (axis 1)",
        )?;
        dataset(
            f,
            "scenario_scale_radius_kpc",
            vec![nm],
            &map.scenario_scale_radius_kpc,
            "kpc",
            "the scenario's r_s(M) per mass (axis 0)",
        )?;
        dataset(
            f,
            "delta_i_over_width",
            vec![nm, nr],
            &flat(&map.delta_i_over_width),
            "1",
            "|Delta I| / (2 Delta I_half) at the reference delay, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_i_over_half_width",
            vec![nm, nr],
            &flat(&map.delta_i_over_half_width),
            "1",
            "|Delta I| / Delta I_half at the reference delay, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_lz_sim_kpc_km_s",
            vec![nm, nr],
            &flat(&map.delta_lz_sim_kpc_km_s),
            "kpc km/s",
            "simulated Delta L_z at the reference delay, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_lz_impulse_kpc_km_s",
            vec![nm, nr],
            &flat(&map.delta_lz_impulse_kpc_km_s),
            "kpc km/s",
            "impulse approximation Delta L_z, mean over slow angles",
        )
    })
}
