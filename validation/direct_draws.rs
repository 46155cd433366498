//! The encounters of `erasure kick-response --direct N`, one CSV row each, for reading a table
//! against them (`validation/table_at_draws.py`): the same draws and measurements as the
//! shipped direct estimate (the embedded fiducial scenario, or SCENARIO, with
//! `kick_response.samples = 128` as `validation/kick_tables.sh` sets it for the analytic bar).
//!
//! Columns: M [M_sun], b [kpc], u [km/s], m = the fixed-centre impulse's mean square given
//! (M, b, u) [(kpc km/s)^2], then per frame (fc: fixed centre, gc: Galactic centre) s =
//! Delta I_sim, i = Delta I_imp,meas and e = the exact impulse's Delta I [kpc km/s], and d_c,
//! the distance of the subhalo's line from the Galactic centre with the star placed at
//! (0, r_res, 0) moving along -x [kpc] (the star's real position differs by its libration, so
//! this is approximate).
//!
//! `cargo run --release --locked --example direct_draws -- N OUT.csv [SCENARIO]` (200000
//! encounters: about 5 minutes on 2 cores).
use erasure::math::geometry::perpendicular_basis;
use erasure::report::direct_calibration::{direct_calibration, encounter_draw};
use std::io::Write;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 3 {
        eprintln!("usage: direct_draws N OUT.csv [SCENARIO]");
        std::process::exit(2);
    }
    let n: usize = a[1].parse().expect("N: a number of encounters");
    let s = erasure::scenario::load(a.get(3).map(std::path::Path::new))
        .and_then(|s| s.with_override("kick_response.samples", toml::Value::Integer(128)))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = direct_calibration(&s, n, &|| {}).unwrap_or_else(|e| panic!("{e}"));
    let sp = erasure::report::kick_response::spec(&s).unwrap();
    let k = &s.kick_response;
    let population = s.population();
    let sampler = erasure::diffusion::integrand_sampler::IntegrandSampler::new(
        &population,
        &sp.resonance,
        k.mass_min,
        k.mass_max,
    );
    let mut out = std::io::BufWriter::new(std::fs::File::create(&a[2]).expect("OUT.csv"));
    writeln!(out, "m,b,u,msq,s_fc,i_fc,e_fc,s_gc,i_gc,e_gc,d_c").unwrap();
    for (j, e) in r.samples.iter().enumerate() {
        // the line's distance from the centre, the star at (0, r_res, 0): e_R = y, e_phi = -x
        let (_, d) = encounter_draw(&sampler, &sp, j);
        let mut u_hat = d.u_hat;
        u_hat.x = -d.u_hat.y;
        u_hat.y = d.u_hat.x;
        let (e1, e2) = perpendicular_basis(&u_hat);
        let mut p = e1 * (e.impact_parameter * d.impact_direction.0)
            + e2 * (e.impact_parameter * d.impact_direction.1);
        p.y += sp.star_radius;
        let mut w = u_hat * e.speed;
        w.x -= sp.star_speed;
        let w_hat = w.normalize();
        let d_c = (p - w_hat * p.dot(&w_hat)).norm();
        writeln!(
            out,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{d_c:e}",
            e.mass,
            e.impact_parameter,
            e.speed,
            e.mean_square_impulse,
            e.inertial.delta_i_sim,
            e.inertial.delta_i_impulse_measured,
            e.inertial.delta_i_impulse,
            e.galactic_centre.delta_i_sim,
            e.galactic_centre.delta_i_impulse_measured,
            e.galactic_centre.delta_i_impulse,
        )
        .unwrap();
    }
}
