//! HDF5 files of `erasure flyby-grid` and `erasure flyby-map`.
//!
//! Root attributes (provenance, as in the Monte Carlo output): `seed`, `scenario` (the resolved
//! TOML), `version`, `git_commit`, `command`, plus what was simulated (`geometry`, `bar`,
//! `approximations`). Every dataset carries a `units` attribute and a unit-suffixed name. The
//! file is written atomically (`output::h5file::write_atomically`): a reader never sees a
//! half-written file, and a failure leaves none behind.

use crate::orbit::flyby::Geometry;
use crate::orbit::grid::{GridPoint, GridResult};
use crate::output::h5file::{
    Hdf5WriteError, write_atomically, write_dataset, write_provenance, write_text_attr,
};
use crate::units;
use std::path::Path;

/// Why an output file could not be written (shared with the Monte Carlo writer).
pub type FlybyOutputError = Hdf5WriteError;

/// What every flyby file records besides its data.
#[derive(Clone, Debug, PartialEq)]
pub struct Provenance {
    pub seed: u64,
    pub scenario_toml: String,
    pub command: String,
    pub bar_description: String,
    pub approximations: String,
}

fn geometry_name(g: Geometry) -> &'static str {
    match g {
        Geometry::Vertical => "vertical",
        Geometry::InPlane => "in_plane",
    }
}

fn dataset(
    file: &hdf5::File,
    name: &str,
    shape: Vec<usize>,
    data: &[f64],
    units_attr: &str,
    description: &str,
) -> hdf5::Result<()> {
    write_dataset(file, name, &shape, data, units_attr, Some(description))
}

fn write_flyby_provenance(
    file: &hdf5::File,
    p: &Provenance,
    geometry: Geometry,
) -> hdf5::Result<()> {
    write_provenance(file, p.seed, &p.scenario_toml)?;
    write_text_attr(file, "command", &p.command)?;
    write_text_attr(file, "geometry", geometry_name(geometry))?;
    write_text_attr(file, "bar", &p.bar_description)?;
    write_text_attr(file, "approximations", &p.approximations)
}

/// Write the (M, b, |w|) grid, its R^2 table and provenance to `path`.
pub fn write_grid(
    path: &Path,
    grid: &GridResult,
    delays: &[f64],
    provenance: &Provenance,
) -> Result<(), FlybyOutputError> {
    let (nm, nb, nw, nd) = (
        grid.axes.masses.len(),
        grid.axes.impact_parameters.len(),
        grid.axes.speeds.len(),
        delays.len(),
    );
    let pts = &grid.points;
    let sim: Vec<f64> = pts.iter().flat_map(|p| p.delta_lz_sim.clone()).collect();
    let imp: Vec<f64> = pts.iter().map(|p| p.delta_lz_impulse).collect();
    let rel: Vec<f64> = pts.iter().map(|p| p.relative_speed).collect();
    let rs: Vec<f64> = (0..nm).map(|i| pts[i * nb * nw].scale_radius).collect();
    let r2: Vec<f64> = grid.r2_per_mass.iter().flatten().copied().collect();
    let delays_gyr: Vec<f64> = delays.iter().map(|&d| units::to_gyr(d)).collect();
    write_atomically(path, |f| {
        write_flyby_provenance(f, provenance, grid.geometry)?;
        dataset(
            f,
            "mass_msun",
            vec![nm],
            &grid.axes.masses,
            "M_sun",
            "subhalo mass M (axis 0)",
        )?;
        dataset(
            f,
            "impact_parameter_kpc",
            vec![nb],
            &grid.axes.impact_parameters,
            "kpc",
            "impact parameter b (axis 1)",
        )?;
        dataset(
            f,
            "subhalo_speed_km_s",
            vec![nw],
            &grid.axes.speeds,
            "km/s",
            "subhalo speed |w| in the Galactic frame (axis 2)",
        )?;
        dataset(
            f,
            "delay_gyr",
            vec![nd],
            &delays_gyr,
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
            &grid.r2_all,
            "1",
            "r2_score over all masses, per delay",
        )
    })
}

/// Write the (M, r_s) map of Delta I / (2 Delta I_half) to `path`.
#[allow(clippy::too_many_arguments)]
pub fn write_map(
    path: &Path,
    masses: &[f64],
    scale_radii: &[f64],
    points: &[GridPoint],
    delta_i_over_width: &[f64],
    geometry: Geometry,
    provenance: &Provenance,
) -> Result<(), FlybyOutputError> {
    let (nm, nr) = (masses.len(), scale_radii.len());
    let sim: Vec<f64> = points.iter().map(|p| p.delta_lz_sim[0]).collect();
    let imp: Vec<f64> = points.iter().map(|p| p.delta_lz_impulse).collect();
    write_atomically(path, |f| {
        write_flyby_provenance(f, provenance, geometry)?;
        dataset(
            f,
            "mass_msun",
            vec![nm],
            masses,
            "M_sun",
            "subhalo mass (axis 0)",
        )?;
        dataset(
            f,
            "scale_radius_kpc",
            vec![nr],
            scale_radii,
            "kpc",
            "subhalo r_s (axis 1)",
        )?;
        dataset(
            f,
            "delta_i_over_width",
            vec![nm, nr],
            delta_i_over_width,
            "1",
            "|Delta I| / (2 Delta I_half) at the reference delay, mean over slow angles",
        )?;
        let half: Vec<f64> = delta_i_over_width.iter().map(|v| 2.0 * v).collect();
        dataset(
            f,
            "delta_i_over_half_width",
            vec![nm, nr],
            &half,
            "1",
            "|Delta I| / Delta I_half at the reference delay, mean over slow angles",
        )?;
        dataset(
            f,
            "delta_lz_sim_kpc_km_s",
            vec![nm, nr],
            &sim,
            "kpc km/s",
            "simulated Delta L_z at the reference delay",
        )?;
        dataset(
            f,
            "delta_lz_impulse_kpc_km_s",
            vec![nm, nr],
            &imp,
            "kpc km/s",
            "impulse approximation Delta L_z",
        )
    })
}
