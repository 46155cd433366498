//! Single encounters of `erasure kick-response --direct` measured again: encounter j (its index
//! in the direct estimate's streams) in both frames at its own mass, at M/2 ... M/1000 (scaled
//! back by the same factor, so a linear response prints the same number), and with the
//! subhalo acting over K/2 (the convergence pass). The scenario is the embedded fiducial one, or
//! SCENARIO, with `kick_response.samples = 128` as the shipped direct estimate.
//!
//! `cargo run --release --locked --example direct_draw -- J[,J...] [SCENARIO]`
use erasure::diffusion::integrand_sampler::IntegrandSampler;
use erasure::subhalo::KickFrame;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 2 {
        eprintln!("usage: direct_draw J[,J...] [SCENARIO]");
        std::process::exit(2);
    }
    let s = erasure::scenario::load(a.get(2).map(std::path::Path::new))
        .and_then(|s| s.with_override("kick_response.samples", toml::Value::Integer(128)))
        .unwrap_or_else(|e| panic!("{e}"));
    let sp = erasure::report::kick_response::spec(&s).unwrap();
    let population = s.population();
    let k = &s.kick_response;
    let sampler = IntegrandSampler::new(&population, &sp.resonance, k.mass_min, k.mass_max);
    let (tau_lib, _) = sp.libration_period().unwrap();
    for js in a[1].split(',') {
        let j: usize = js.parse().expect("J: an encounter index");
        let ((m, b, u), d) = erasure::report::direct_calibration::encounter_draw(&sampler, &sp, j);
        println!("encounter {j}: M {m:e} M_sun, b {b:.3} kpc, u {u:.1} km/s");
        for frame in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            for (label, scale, fraction) in [
                ("M", 1.0, 1.0),
                ("M/2", 2.0, 1.0),
                ("M/10", 10.0, 1.0),
                ("M/100", 100.0, 1.0),
                ("M/1000", 1000.0, 1.0),
                ("K/2", 1.0, 0.5),
            ] {
                let r = sp
                    .measure_with(frame, (m / scale, b, u), &d, tau_lib, fraction)
                    .unwrap();
                println!(
                    "  {:>15} {label:>6}: Delta I_sim x {scale} = {:+.4e}, Delta I_imp,meas x {scale} = {:+.4e}, exact impulse x {scale} = {:+.4e} kpc km/s",
                    frame.as_frame_str(),
                    scale * r.delta_i_sim,
                    scale * r.delta_i_impulse_measured,
                    scale * r.delta_i_impulse
                );
            }
        }
    }
}
