//! The orbit integrators: DOP853's convergence order on the Kepler problem, adaptive accuracy,
//! energy conservation in a static potential, and the leapfrog's second order.

use erasure::galaxy::CoredLogHalo;
use erasure::orbit::dop853::{Dop853, fixed_steps};
use erasure::orbit::leapfrog::leapfrog;
use erasure::orbit::potential::{Potential, equations_of_motion};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Kepler problem with GM = 1 in the plane; state (x, y, z, vx, vy, vz).
fn kepler(_t: f64, y: &[f64; 6]) -> [f64; 6] {
    let r3 = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).powf(1.5);
    [y[3], y[4], y[5], -y[0] / r3, -y[1] / r3, -y[2] / r3]
}

/// Pericentre start of an orbit with semi-major axis 1 and eccentricity e (period 2 pi).
fn kepler_start(e: f64) -> [f64; 6] {
    [1.0 - e, 0.0, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt(), 0.0]
}

fn distance(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn dop853_fixed_step_error_falls_as_h_to_the_eighth_on_kepler() {
    // After exactly one period the exact state is the starting state. e = 0.3 and 30..120 steps
    // per orbit keep the global error between ~1e-7 and ~1e-12: inside the asymptotic range and
    // far above roundoff (which reaches ~5e-14 at 240 steps). Order 8 means each halving cuts the
    // error by 2^8 = 256; we allow a factor 2 either way for the sub-leading terms.
    let y0 = kepler_start(0.3);
    let errors: Vec<f64> = [30usize, 60, 120]
        .iter()
        .map(|&n| distance(&fixed_steps(kepler, 0.0, y0, 2.0 * PI / n as f64, n), &y0))
        .collect();
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!(
            (128.0..512.0).contains(&ratio),
            "errors {errors:?}: ratio {ratio} is not 2^8 within a factor 2"
        );
    }
}

/// Kepler's equation E - e sin E = t (mean motion 1, pericentre at t = 0), by Newton.
fn kepler_exact(e: f64, t: f64) -> [f64; 2] {
    let mut ea = t;
    for _ in 0..50 {
        ea -= (ea - e * ea.sin() - t) / (1.0 - e * ea.cos());
    }
    [ea.cos() - e, (1.0 - e * e).sqrt() * ea.sin()]
}

#[test]
fn adaptive_dop853_dense_output_follows_the_exact_eccentric_kepler_orbit() {
    // One period of an e = 0.7 orbit at tolerance 1e-12, sampled by the dense output at 97
    // times that fall inside steps. The 7th-order interpolant and the 8th-order steps should both
    // track Kepler's solution to within ~100 times the tolerance (global error accumulates over
    // the ~200 steps of the orbit).
    let e = 0.7;
    let times: Vec<f64> = (1..98).map(|i| 2.0 * PI * i as f64 / 98.0).collect();
    let sol = Dop853::with_tolerance(1e-12)
        .integrate(kepler, 0.0, kepler_start(e), 2.0 * PI, &[], &times)
        .unwrap();
    let worst = times
        .iter()
        .zip(&sol.outputs)
        .map(|(&t, y)| {
            let [x, yy] = kepler_exact(e, t);
            ((y[0] - x).powi(2) + (y[1] - yy).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "worst dense-output error {worst:e}");
}

#[test]
fn energy_is_conserved_in_the_static_halo_over_8_gyr() {
    let halo = CoredLogHalo::new(230.0, 0.1);
    let y0 = [0.0, 6.57, 0.3, -200.0, 20.0, 15.0];
    let t_end = erasure::units::from_gyr(8.0);
    // At the default flyby tolerance 1e-12 (DOP853's energy error is of order the tolerance).
    let sol = Dop853::with_tolerance(1e-12)
        .integrate(equations_of_motion(&halo), 0.0, y0, t_end, &[], &[])
        .unwrap();
    let energy = |y: &[f64; 6]| {
        let v = Vector3::new(y[3], y[4], y[5]);
        0.5 * v.norm_squared() + Potential::potential(&halo, &Vector3::new(y[0], y[1], y[2]), 0.0)
    };
    let rel = ((energy(&sol.y) - energy(&y0)) / energy(&y0)).abs();
    assert!(rel < 1e-9, "relative energy error {rel:e}");
}

#[test]
fn leapfrog_error_falls_as_h_squared() {
    // Energy error of leapfrog on Kepler after one period: a 2nd-order scheme cuts it by 4 per
    // halving (factor 2 allowance); 400..1600 steps are in the asymptotic range.
    let y0 = kepler_start(0.3);
    let acc = |x: &Vector3<f64>, _t: f64| -x / x.norm().powi(3);
    let errs: Vec<f64> = [400usize, 800, 1600]
        .iter()
        .map(|&n| {
            let (x, v) = leapfrog(
                acc,
                0.0,
                Vector3::new(y0[0], y0[1], y0[2]),
                Vector3::new(y0[3], y0[4], y0[5]),
                2.0 * PI / n as f64,
                n,
            );
            ((x - Vector3::new(y0[0], y0[1], y0[2])).norm_squared()
                + (v - Vector3::new(y0[3], y0[4], y0[5])).norm_squared())
            .sqrt()
        })
        .collect();
    for pair in errs.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((2.0..8.0).contains(&ratio), "errors {errs:?}");
    }
}
