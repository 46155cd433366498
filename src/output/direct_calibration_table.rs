//! The text table of `erasure kick-response --direct N` (`report::direct_calibration`).

use crate::report::direct_calibration::{DirectCalibration, Estimate, FrameEstimate, Tail};

fn pm(e: &Estimate) -> String {
    format!("{:.4} +- {:.4}", e.value, e.error)
}

fn frame_lines(f: &FrameEstimate, title: &str) -> String {
    format!(
        "{title}\n\
         \x20 D_cal (mass range)           {} kpc^2 km^2 s^-2 Gyr^-1\n\
         \x20 D_cal (all masses, R = 1 outside) {} kpc^2 km^2 s^-2 Gyr^-1\n\
         \x20 A/B with one global read-out bias {}\n\
         \x20 D_impulse sampled, D_imp mean(e^2/m) {} kpc^2 km^2 s^-2 Gyr^-1 (quadrature {:.4})\n\
         \x20 mean(e^2/m) exact impulse     {}\n\
         \x20 mean(i^2/m) measured impulse  {}\n\
         \x20 mean(s^2/m) simulated         {}\n\
         \x20 tail of the D_cal terms       {}\n{}",
        pm(&f.d_calibrated_kpc2_km2_s2_per_gyr),
        pm(&f.d_calibrated_all_masses_kpc2_km2_s2_per_gyr),
        pm(&f.response),
        pm(&f.d_impulse_sampled_kpc2_km2_s2_per_gyr),
        f.d_impulse_quadrature_kpc2_km2_s2_per_gyr,
        pm(&f.mean_exact_impulse_over_model),
        pm(&f.mean_measured_impulse_over_model),
        pm(&f.mean_simulated_over_model),
        tail_line(&f.tail),
        if f.tail.infinite_variance() {
            "  warning: tail index < 2: the terms' variance diverges, so the error of D_cal above \
             understates its real error, and D_cal is more likely low than high\n"
        } else {
            ""
        },
    )
}

fn tail_line(t: &Tail) -> String {
    let share = 100.0 * t.share_of_largest_tenth_percent;
    match (t.index, t.index_error) {
        (Some(a), Some(e)) => format!(
            "index {a:.2} +- {e:.2} (Hill, largest {} terms); the largest 0.1% carry {share:.1}% of D_cal",
            t.largest
        ),
        _ => format!(
            "index not measured (fewer than {} terms); the largest 0.1% carry {share:.1}% of D_cal",
            t.largest + 1
        ),
    }
}

/// The table of `r`, computed in `seconds` from scenario `source`.
pub fn direct_calibration_text(r: &DirectCalibration, source: &str, seconds: f64) -> String {
    let mut out = format!(
        "Direct calibrated D_II ({source}): {} encounters drawn from the D_II integrand, both frames, in {seconds:.1} s ({:.3} s per encounter)\n\
         masses {:e} - {:e} M_sun; outside them R = 1 ({:.2}% of the impulse D_II)\n\
         D_impulse (closed form) {:.4} kpc^2 km^2 s^-2 Gyr^-1 (all masses {:.4})\n\
         D_tidal (quadrature)    {:.4} kpc^2 km^2 s^-2 Gyr^-1 (all masses {:.4})\n",
        r.encounters,
        seconds / r.encounters as f64,
        r.mass_min_msun,
        r.mass_max_msun,
        100.0 * r.impulse_fraction_outside_masses,
        r.d_impulse_kpc2_km2_s2_per_gyr,
        r.d_impulse_all_masses_kpc2_km2_s2_per_gyr,
        r.d_tidal_kpc2_km2_s2_per_gyr,
        r.d_tidal_all_masses_kpc2_km2_s2_per_gyr,
    );
    out.push_str(&frame_lines(
        &r.inertial,
        "Inertial frame (Galactic centre fixed): D_cal = D_imp mean(s^2/m C_c/B_c), C_c/B_c the read-out correction of the encounter's grid cell",
    ));
    out.push_str(&frame_lines(
        &r.galactic_centre,
        "Galactic-centre frame: D_cal = D_imp mean(s_GC^2/m C_c/B_c), the fixed-centre frame's correction",
    ));
    out.push_str(
        "Share by (b, u) bin (sum of s^2/m over the bin / total; impulse: e^2/m, fixed centre)\n\
         \x20   b_lo     b_hi kpc    u_lo     u_hi km/s     N  impulse  inertial  galactic_centre\n",
    );
    for b in &r.shares {
        out.push_str(&format!(
            "{:>8.3} {:>8.3}     {:>8.1} {:>8.1}     {:>6} {:>8.4} {:>9.4} {:>16.4}\n",
            b.impact_parameter_lo_kpc,
            b.impact_parameter_hi_kpc,
            b.speed_lo_km_s,
            b.speed_hi_km_s,
            b.encounters,
            b.share_impulse,
            b.share_calibrated_inertial,
            b.share_calibrated_galactic_centre,
        ));
    }
    out
}
