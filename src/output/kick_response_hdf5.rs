//! The HDF5 file of `erasure kick-response`: the response per (M, b, u) cell in both frames and
//! every flyby's measured and impulse Delta I.
//!
//! Root attributes: `seed`, `scenario` (resolved TOML), `version`, `git_commit`, `command`,
//! `definition`, `approximations`. Datasets: the axes at the root, then one group per frame
//! (`inertial`, `galactic_centre`) with arrays of shape (M, b, u) and the samples of shape
//! (M, b, u, sample). Every dataset has `units` and `description` attributes. The file is written
//! atomically (`output::h5file::write_atomically`).

use crate::orbit::kick_response::{FrameResponse, KickResponse};
use crate::output::h5file::{
    Hdf5WriteError, write_atomically, write_dataset, write_provenance_record, write_text_attr,
};
use std::path::Path;

fn frame_group(
    file: &hdf5::File,
    name: &str,
    fr: &FrameResponse,
    shape: &[usize],
) -> hdf5::Result<()> {
    let g = file.create_group(name)?;
    let col = |f: &dyn Fn(&crate::orbit::kick_response::CellResponse) -> f64| -> Vec<f64> {
        fr.cells.iter().map(f).collect()
    };
    let cells: [(&str, Vec<f64>, &str, &str); 17] = [
        (
            "slope",
            col(&|c| c.slope),
            "1",
            "regression slope of Delta I_sim on Delta I_impulse through the origin",
        ),
        (
            "slope_error",
            col(&|c| c.slope_error),
            "1",
            "standard error of slope (spread over samples)",
        ),
        (
            "scatter",
            col(&|c| c.scatter),
            "1",
            "rms residual of the regression over rms impulse",
        ),
        (
            "response",
            col(&|c| c.response),
            "1",
            "R = sum Delta I_sim^2 / sum Delta I_imp^2 (both measured): the factor entering D_II",
        ),
        (
            "response_error",
            col(&|c| c.response_error),
            "1",
            "standard error of response",
        ),
        (
            "crossing_times",
            col(&|c| c.crossing_times),
            "1",
            "the cell's K: the subhalo acts over t_enc +- K tau, the read-out starts at t_enc + K tau",
        ),
        (
            "samples",
            col(&|c| c.samples as f64),
            "1",
            "flybys measured in the cell (the per-sample datasets hold the first samples_per_cell)",
        ),
        (
            "response_half_window",
            col(&|c| c.response_half_window),
            "1",
            "R measured with K/2 on the same draws (the read-out's convergence test)",
        ),
        (
            "response_systematic",
            col(&|c| c.response_systematic),
            "1",
            "|response - response_half_window|",
        ),
        (
            "response_per_fixed_impulse",
            col(&|c| c.response_per_fixed_impulse),
            "1",
            "sum Delta I_sim^2 of this frame / sum Delta I_imp^2 of the fixed-centre frame",
        ),
        (
            "response_per_fixed_impulse_error",
            col(&|c| c.response_per_fixed_impulse_error),
            "1",
            "statistical and systematic errors of response_per_fixed_impulse in quadrature",
        ),
        (
            "response_energy",
            col(&|c| c.response_energy),
            "1",
            "sum A_sim^2 / sum A_imp^2, A^2 = delta_x0^2 + delta_y0^2: libration-energy response",
        ),
        (
            "response_energy_error",
            col(&|c| c.response_energy_error),
            "1",
            "standard error of response_energy",
        ),
        (
            "measurement_slope",
            col(&|c| c.measurement_slope),
            "1",
            "measured Delta I of the exact impulse over the impulse formula (regression slope)",
        ),
        (
            "measurement_slope_error",
            col(&|c| c.measurement_slope_error),
            "1",
            "standard error of measurement_slope",
        ),
        (
            "impulse_angle_share",
            col(&|c| c.impulse_angle_share),
            "1",
            "sum delta_y0^2 / sum delta_x0^2 of the impulse-kicked orbit",
        ),
        (
            "rms_impulse_kpc_km_s",
            col(&|c| c.rms_impulse_kpc_km_s),
            "kpc km/s",
            "sqrt(mean impulse Delta I^2) of the cell",
        ),
    ];
    for (n, data, units, description) in cells {
        write_dataset(&g, n, shape, &data, units, description)?;
    }
    let mut sample_shape = shape.to_vec();
    // the first samples_per_cell of every cell, so the datasets stay rectangular when loose
    // cells were refined to more
    let first = fr.samples.iter().map(Vec::len).min().unwrap_or(0);
    sample_shape.push(first);
    let flat = |f: &dyn Fn(&crate::orbit::kick_response::Sample) -> f64| -> Vec<f64> {
        fr.samples.iter().flat_map(|s| &s[..first]).map(f).collect()
    };
    write_dataset(
        &g,
        "delta_i_sim_kpc_km_s",
        &sample_shape,
        &flat(&|s| s.delta_i_sim),
        "kpc km/s",
        "measured Delta I = delta_x0 (back-propagated, radial-period averaged) per sample",
    )?;
    write_dataset(
        &g,
        "delta_i_angle_kpc_km_s",
        &sample_shape,
        &flat(&|s| s.delta_i_angle),
        "kpc km/s",
        "delta_y0 = (omega/|alpha|) delta_theta0, the action-scaled slow-angle change per sample",
    )?;
    write_dataset(
        &g,
        "delta_i_impulse_kpc_km_s",
        &sample_shape,
        &flat(&|s| s.delta_i_impulse),
        "kpc km/s",
        "impulse Delta I = (x x Delta v)_z / n_phi of this frame per sample",
    )?;
    write_dataset(
        &g,
        "delta_i_impulse_measured_kpc_km_s",
        &sample_shape,
        &flat(&|s| s.delta_i_impulse_measured),
        "kpc km/s",
        "delta_x0 of the orbit kicked by the exact impulse at t_enc, measured as delta_i_sim",
    )?;
    write_dataset(
        &g,
        "delta_i_angle_impulse_measured_kpc_km_s",
        &sample_shape,
        &flat(&|s| s.delta_i_angle_impulse_measured),
        "kpc km/s",
        "delta_y0 of the impulse-kicked orbit",
    )?;
    write_dataset(
        &g,
        "slow_angle_rad",
        &sample_shape,
        &flat(&|s| s.slow_angle),
        "rad",
        "slow angle 2 (phi - Omega_p t) at t_enc (stable point pi)",
    )?;
    write_text_attr(&g, "frame", name)
}

/// Write `result` with its provenance to `path`.
pub fn write(
    path: &Path,
    result: &KickResponse,
    provenance: &crate::provenance::Provenance,
) -> Result<(), Hdf5WriteError> {
    let shape = [
        result.masses_msun.len(),
        result.impact_parameters_kpc.len(),
        result.speeds_km_s.len(),
    ];
    write_atomically(path, |f| {
        write_provenance_record(f, provenance)?;
        write_text_attr(f, "definition", &result.definition)?;
        write_text_attr(f, "approximations", &result.approximations)?;
        write_dataset(
            f,
            "mass_msun",
            &[shape[0]],
            &result.masses_msun,
            "M_sun",
            "subhalo mass M (axis 0)",
        )?;
        write_dataset(
            f,
            "scale_radius_kpc",
            &[shape[0]],
            &result.scale_radii_kpc,
            "kpc",
            "Plummer/Hernquist r_s(M) (axis 0)",
        )?;
        write_dataset(
            f,
            "impact_parameter_kpc",
            &[shape[1]],
            &result.impact_parameters_kpc,
            "kpc",
            "impact parameter b (axis 1)",
        )?;
        write_dataset(
            f,
            "speed_km_s",
            &[shape[2]],
            &result.speeds_km_s,
            "km/s",
            "relative speed |u| (axis 2)",
        )?;
        write_dataset(
            f,
            "speed_quantile",
            &[shape[2]],
            &result.speed_quantiles,
            "1",
            "share of the impulse D_II below each speed (axis 2)",
        )?;
        frame_group(f, "inertial", &result.inertial, &shape)?;
        frame_group(f, "galactic_centre", &result.galactic_centre, &shape)?;
        table_group(f, &result.table, &shape)
    })
}

/// `/table`: R(M, b, u) as `diffusion::calibrated` and the samplers read it (errors with the
/// read-out's systematic in quadrature), so that `[subhaloes] response_table` can load it.
fn table_group(
    f: &hdf5::File,
    t: &crate::subhalo::response::ResponseTable,
    shape: &[usize],
) -> hdf5::Result<()> {
    let g = f.create_group("table")?;
    for (name, data, description) in [
        (
            "response_inertial",
            &t.response_inertial,
            "R, fixed centre, against the star's impulse",
        ),
        (
            "response_inertial_error",
            &t.response_inertial_error,
            "its statistical and systematic errors in quadrature",
        ),
        (
            "response_galactic_centre",
            &t.response_galactic_centre,
            "R, Galactic centre, against the tidal impulse",
        ),
        (
            "response_galactic_centre_error",
            &t.response_galactic_centre_error,
            "its statistical and systematic errors in quadrature",
        ),
        (
            "response_galactic_centre_per_fixed_impulse",
            &t.response_galactic_centre_per_fixed_impulse,
            "R'_GC: the Galactic-centre kick's mean square per fixed-centre impulse",
        ),
        (
            "response_galactic_centre_per_fixed_impulse_error",
            &t.response_galactic_centre_per_fixed_impulse_error,
            "its statistical and systematic errors in quadrature",
        ),
    ] {
        if !data.is_empty() {
            write_dataset(&g, name, shape, data, "1", description)?;
        }
    }
    write_dataset(
        &g,
        "low_speed_exponent",
        &[],
        &[t.low_speed_exponent],
        "1",
        "p of R(u) = R(u_0) (u/u_0)^p below the lowest speed node u_0",
    )
}
