//! The read-out's dependence on K for one kick-response cell: every K given is forced on the
//! cell (min = max crossing times), on the same draws with the encounter at the same t_enc
//! (the libration phase shifted by (K_max - K) tau / tau_lib), so the star is at the same
//! phase when the subhalo passes and only the force window and the read-out delay change.
//!
//! `cargo run --release --locked --example kick_readout -- MASS_MSUN B_KPC U_KM_S SAMPLES K1,K2,...`
//! (fiducial scenario). Prints R, the libration-energy response R_E, the slope and the
//! measurement slope (the read-out of an exact impulse against the formula) in both frames.
use erasure::orbit::kick_response::{Draw, cell_statistics};
use erasure::subhalo::KickFrame;
use rayon::prelude::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let m: f64 = args[1].parse().unwrap();
    let b: f64 = args[2].parse().unwrap();
    let u: f64 = args[3].parse().unwrap();
    let n: usize = args[4].parse().unwrap();
    let ks: Vec<f64> = args[5].split(',').map(|x| x.parse().unwrap()).collect();
    let s = erasure::scenario::load(None).unwrap();
    let mut spec = erasure::report::kick_response::spec(&s).unwrap();
    spec.samples = n;
    if let Ok(t) = std::env::var("KICK_READOUT_TOLERANCE") {
        spec.tolerance = t.parse().expect("KICK_READOUT_TOLERANCE: a number");
    }
    let (tau_lib, _) = spec.libration_period().unwrap();
    let draws = spec.draws(m, b, u);
    let r_s = spec.profile.scale_radius(m);
    let tau = (b * b + r_s * r_s).sqrt() / u;
    let kmax = ks.iter().cloned().fold(0.0, f64::max);
    println!(
        "tau = {:.4} Gyr, tau_lib = {:.4} Gyr, Kmax tau/tau_lib = {:.2}",
        tau * 0.977792,
        tau_lib * 0.977792,
        kmax * tau / tau_lib
    );
    for frame in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        for &k in &ks {
            let mut sp = spec.clone();
            sp.crossing_times = k;
            sp.min_crossing_times = k;
            let samples: Vec<_> = draws
                .par_iter()
                .map(|d| {
                    let d2 = Draw {
                        phase: d.phase + (kmax - k) * tau / tau_lib,
                        ..*d
                    };
                    sp.measure(frame, m, b, u, &d2, tau_lib).unwrap()
                })
                .collect();
            let st = cell_statistics(&samples);
            let (worst, w) = samples
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    (
                        j,
                        x.delta_i_sim.abs() / x.delta_i_impulse_measured.abs().max(1e-300),
                    )
                })
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            if std::env::var("KICK_READOUT_WORST").is_ok() {
                println!(
                    "  largest |s/i| = {w:.3e} at sample {worst}: {:?}",
                    samples[worst]
                );
            }
            println!(
                "{:?} K={k:5}: R = {:.4} +- {:.4}  R_E = {:.4} +- {:.4} slope {:.3} meas_slope {:.3}",
                frame,
                st.response,
                st.response_error,
                st.response_energy,
                st.response_energy_error,
                st.slope,
                st.measurement_slope
            );
        }
    }
}
