//! Views of the orbit ensemble's report (`report::orbit_ensemble`): the text table `erasure
//! orbits` prints and its HDF5 file. Nothing here computes.
//!
//! HDF5 layout: root attributes the provenance (`output::h5file::write_provenance_record`) and
//! `frame`, `approximations`; datasets with unit-suffixed names, each with `units` and
//! `description` attributes: the output times and, per time, the escaped and untrapped
//! fractions with their 68% intervals and D (torque, and from L_z); per star the initial
//! pendulum point, the encounters, the escape time (NaN if none) and the final torque sum.

use crate::montecarlo::orbits::OrbitStar;
use crate::output::h5file::{
    Hdf5WriteError, write_atomically, write_dataset, write_provenance_record, write_text_attr,
};
use crate::provenance::Provenance;
use crate::report::orbit_ensemble::OrbitEnsembleReport;
use crate::units;
use std::fmt::Write;
use std::path::Path;

/// The report as the text `erasure orbits` prints.
pub fn orbit_ensemble_text(r: &OrbitEnsembleReport) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "orbit ensemble: {} stars ({}), seed {}, {} frame, {} subhaloes",
        r.stars, r.initial, r.seed, r.frame, r.profile
    );
    let _ = writeln!(
        t,
        "population: {:.3e} <= M <= {:.3e} M_sun, b <= {} kpc: {:.1} encounters per Gyr, {:.1} per star expected, {:.1} met",
        r.mass_min_msun,
        r.mass_max_msun,
        r.impact_parameter_max_kpc,
        r.encounter_rate_per_gyr,
        r.expected_encounters_per_star,
        r.encounters_per_star
    );
    let _ = writeln!(
        t,
        "windows: K = {} (full within K tau, off beyond 2K tau, opening at most {} Gyr before t = 0): each kick missed by {:.2e} to {:.2e}; at most {} subhaloes at once",
        r.crossing_times,
        r.lead_in_gyr,
        r.missed_impulse_bounds[0],
        r.missed_impulse_bounds[1],
        r.most_subhaloes_at_once
    );
    let _ = writeln!(
        t,
        "aim |x(t_enc) - x_pred|: rms {:.3} b, max {:.3} b; rms {:.3} kpc, max {:.3} kpc",
        r.aim_mismatch_rms, r.aim_mismatch_max, r.aim_mismatch_rms_kpc, r.aim_mismatch_max_kpc
    );
    let _ = writeln!(
        t,
        "D_II (impulse, cut population) {:.4e} (kpc km/s)^2/Gyr; Delta I_half {:.2} kpc km/s; tau_lib {:.3} Gyr; DOP853 {:e}, {:.0} evaluations per star",
        r.d_analytic,
        r.half_width_kpc_km_s,
        r.libration_period_gyr,
        r.tolerance,
        r.evaluations_per_star
    );
    let _ = writeln!(
        t,
        "{:>8} {:>9} {:>19} {:>9} {:>19} {:>11} {:>25} {:>11}",
        "t (Gyr)", "escaped", "68%", "untrapped", "68%", "D", "D 68%", "D from L_z"
    );
    for row in &r.rows {
        let ci = row.d_ci68.map_or("n/a (no kicks)".to_string(), |c| {
            format!("[{:.3e}, {:.3e}]", c[0], c[1])
        });
        let _ = writeln!(
            t,
            "{:>8.3} {:>9.4} [{:>7.4}, {:>7.4}] {:>9.4} [{:>7.4}, {:>7.4}] {:>11.4e} {:>25} {:>11.4e}",
            row.time_gyr,
            row.escaped,
            row.escaped_ci68[0],
            row.escaped_ci68[1],
            row.untrapped,
            row.untrapped_ci68[0],
            row.untrapped_ci68[1],
            row.d,
            ci,
            row.d_from_lz
        );
    }
    let _ = writeln!(
        t,
        "D in (kpc km/s)^2/Gyr; fractions with Clopper-Pearson 68% intervals"
    );
    t
}

/// Bytes of the HDF5 file of `stars` stars and `times` output times (an estimate for the
/// free-space check).
pub fn estimated_file_size(stars: u64, times: u64, scenario_bytes: u64) -> u64 {
    crate::output::h5file::estimated_size(10 * times + 5 * stars, 16, scenario_bytes + 2048)
}

/// Write the report and the stars to `path` (atomically, with provenance).
pub fn write_orbit_ensemble(
    path: &Path,
    r: &OrbitEnsembleReport,
    stars: &[OrbitStar],
    provenance: &Provenance,
) -> Result<(), Hdf5WriteError> {
    let col = |f: &dyn Fn(&crate::report::orbit_ensemble::OrbitRow) -> f64| -> Vec<f64> {
        r.rows.iter().map(f).collect()
    };
    let per_star = |f: &dyn Fn(&OrbitStar) -> f64| -> Vec<f64> { stars.iter().map(f).collect() };
    let nt = r.rows.len();
    let ns = stars.len();
    write_atomically(path, |file| {
        write_provenance_record(file, provenance)?;
        write_text_attr(file, "frame", r.frame)?;
        write_text_attr(file, "approximations", r.approximations)?;
        let d = |name: &str, n: usize, data: &[f64], unit: &str, what: &str| {
            write_dataset(file, name, &[n], data, unit, what)
        };
        d("time_gyr", nt, &col(&|p| p.time_gyr), "Gyr", "output times")?;
        d(
            "escaped",
            nt,
            &col(&|p| p.escaped),
            "1",
            "escaped fraction (first passage out of (0, 2 pi))",
        )?;
        d(
            "escaped_ci68_lo",
            nt,
            &col(&|p| p.escaped_ci68[0]),
            "1",
            "Clopper-Pearson 68% lower end",
        )?;
        d(
            "escaped_ci68_hi",
            nt,
            &col(&|p| p.escaped_ci68[1]),
            "1",
            "Clopper-Pearson 68% upper end",
        )?;
        d(
            "untrapped",
            nt,
            &col(&|p| p.untrapped),
            "1",
            "untrapped fraction (outside (0, 2 pi) at the time)",
        )?;
        d(
            "untrapped_ci68_lo",
            nt,
            &col(&|p| p.untrapped_ci68[0]),
            "1",
            "Clopper-Pearson 68% lower end",
        )?;
        d(
            "untrapped_ci68_hi",
            nt,
            &col(&|p| p.untrapped_ci68[1]),
            "1",
            "Clopper-Pearson 68% upper end",
        )?;
        d(
            "d_kpc2_km2_s2_per_gyr",
            nt,
            &col(&|p| p.d),
            "(kpc km/s)^2/Gyr",
            "<X^2>/(2t), X the subhaloes' torque integral / n_phi",
        )?;
        d(
            "d_ci68_lo_kpc2_km2_s2_per_gyr",
            nt,
            &col(&|p| p.d_ci68.map_or(f64::NAN, |c| c[0])),
            "(kpc km/s)^2/Gyr",
            "chi-squared 68% lower end (NaN before a kick)",
        )?;
        d(
            "d_ci68_hi_kpc2_km2_s2_per_gyr",
            nt,
            &col(&|p| p.d_ci68.map_or(f64::NAN, |c| c[1])),
            "(kpc km/s)^2/Gyr",
            "chi-squared 68% upper end (NaN before a kick)",
        )?;
        d(
            "d_from_lz_kpc2_km2_s2_per_gyr",
            nt,
            &col(&|p| p.d_from_lz),
            "(kpc km/s)^2/Gyr",
            "<Delta I^2>/(2t), Delta I = (L_z(t) - L_z(0))/n_phi",
        )?;
        d(
            "star_initial_theta_rad",
            ns,
            &per_star(&|s| s.initial.0),
            "rad",
            "initial pendulum angle from the stable point",
        )?;
        d(
            "star_initial_x_kpc_km_s",
            ns,
            &per_star(&|s| s.initial.1),
            "kpc km/s",
            "initial I - I_res",
        )?;
        d(
            "star_encounters",
            ns,
            &per_star(&|s| s.encounters as f64),
            "1",
            "encounters sampled with t_enc in the run",
        )?;
        d(
            "star_escape_time_gyr",
            ns,
            &per_star(&|s| s.escape_time.map_or(f64::NAN, units::to_gyr)),
            "Gyr",
            "first sample outside (0, 2 pi) (NaN: never)",
        )?;
        d(
            "star_final_torque_sum_kpc_km_s",
            ns,
            &per_star(&|s| s.torque_sums.last().copied().unwrap_or(f64::NAN)),
            "kpc km/s",
            "X at the last output time",
        )?;
        Ok(())
    })
}
