//! The direct, importance-sampled calibrated D_II (`diffusion::integrand_sampler`,
//! `report::direct_calibration`, `erasure kick-response --direct N`).

use erasure::diffusion::integrand_sampler::IntegrandSampler;
use erasure::diffusion::tidal::{TidalQuadrature, diffusion_coefficient as tidal_diffusion};
use erasure::report::direct_calibration::{direct_calibration, encounter_draw, product_of_means};
use erasure::report::kick_response::spec;
use erasure::rng::star_stream;
use erasure::subhalo::KickFrame;
use nalgebra::Vector3;
use rayon::prelude::*;

fn fiducial() -> erasure::scenario::Scenario {
    erasure::scenario::load(None).unwrap()
}

fn fiducial_sampler() -> IntegrandSampler {
    let s = fiducial();
    let sp = spec(&s).unwrap();
    let k = &s.kick_response;
    IntegrandSampler::new(&s.population(), &sp.resonance, k.mass_min, k.mass_max)
}

/// Without orbits, the exact impulse of each drawn encounter (star at r_res on the y axis, as
/// the measured star starts) weighted by 1/m must reproduce the closed-form fixed-centre D_imp
/// (E[e^2/m] = 1 by construction of q) and, in the Galactic-centre frame, the tidal D of the
/// quadrature (`diffusion::tidal`, whose quadrature error is ~1e-3 of it at STANDARD). Tolerance
/// 3 standard errors of the mean of e^2/m over 40000 encounters, estimated from the sample; a
/// proposal that missed a factor lambda, or a sampler of u with the flux weight u f(u) instead
/// of f(u)/u, moves the mean by tens of standard errors.
#[test]
fn sampled_exact_impulse_reproduces_the_closed_form_and_the_tidal_quadrature() {
    let s = fiducial();
    let sp = spec(&s).unwrap();
    let sampler = fiducial_sampler();
    let x = Vector3::new(0.0, sp.star_radius, 0.0);
    let n = 40_000;
    let weights: Vec<(f64, f64)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let (mbu, d) = encounter_draw(&sampler, &sp, j);
            let m = sampler.mean_square_impulse(mbu.0, mbu.1, mbu.2);
            let e = |frame| sp.impulse_action_change(frame, mbu, &d, &x).powi(2) / m;
            (e(KickFrame::FixedCentre), e(KickFrame::GalacticCentre))
        })
        .collect();
    let fc: Vec<f64> = weights.iter().map(|w| w.0).collect();
    let gc: Vec<f64> = weights.iter().map(|w| w.1).collect();
    let d_imp = sampler.impulse_diffusion();
    let fixed = product_of_means(&[(&fc, 1)]);
    assert!(
        (fixed.value - 1.0).abs() < 3.0 * fixed.error,
        "mean(e^2/m) = {} +- {}",
        fixed.value,
        fixed.error
    );
    let mut restricted = s.population();
    restricted.mass_function.mass_min = sampler.mass_lo;
    restricted.mass_function.mass_max = sampler.mass_hi;
    let d_tidal = tidal_diffusion(&sp.resonance, &restricted, true, &TidalQuadrature::STANDARD);
    let tidal = product_of_means(&[(&gc, 1)]);
    assert!(
        (d_imp * tidal.value - d_tidal).abs() < 3.0 * d_imp * tidal.error,
        "D_imp mean(e^2/m) = {} +- {}, quadrature {d_tidal}",
        d_imp * tidal.value,
        d_imp * tidal.error
    );
}

/// The chi-square of 20 equiprobable bins (the CDF of each draw binned), 19 degrees of freedom:
/// below 60 holds with probability 1 - 3e-6 for a correct sampler; with 20000 draws a sampler
/// off by 3% of the probability in any one bin (6 standard deviations of its count) fails.
fn chi_square(cdf_values: &[f64]) -> f64 {
    let bins = 20;
    let mut counts = vec![0usize; bins];
    for &p in cdf_values {
        counts[((p * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let expected = cdf_values.len() as f64 / bins as f64;
    counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum()
}

/// q_M, q_b(. | M) and q_u drawn by inversion follow their CDFs: M against
/// `diffusion::mass_integral_between` (n M^2 B), b against the closed-form B(M; b)/B(M; b_max),
/// u against the quadrature of lambda f/u.
#[test]
fn integrand_samplers_follow_their_distributions() {
    let sampler = fiducial_sampler();
    let n = 20_000;
    let draws: Vec<(f64, f64, f64)> = (0..n)
        .map(|j| sampler.encounter(&mut star_stream(7, j)))
        .collect();
    let mass: Vec<f64> = draws.iter().map(|d| sampler.mass_cdf(d.0)).collect();
    let b: Vec<f64> = draws.iter().map(|d| sampler.impact_cdf(d.0, d.1)).collect();
    let u: Vec<f64> = draws.iter().map(|d| sampler.speed_cdf(d.2)).collect();
    for (name, values) in [("M", &mass), ("b", &b), ("u", &u)] {
        let c = chi_square(values);
        assert!(c < 60.0, "{name}: chi-square {c} with 19 dof");
    }
    // the CDF of M is n M^2 B from the diffusion model itself, not the sampler's table
    let m_mid = 1e9;
    let expected = erasure::diffusion::mass_integral_between(&sampler.population, 1e8, m_mid)
        / erasure::diffusion::mass_integral_between(&sampler.population, 1e8, 1e10);
    assert!((sampler.mass_cdf(m_mid) - expected).abs() < 1e-12);
}

/// A scenario where the impulse holds: b_max = 0.5 kpc << r_res and an isotropic, fast speed
/// law (sigma = 20000 km/s: encounters last sqrt(b^2 + r_s^2)/u ~ 0.1 Myr against a 180 Myr
/// orbit), masses 1e8-1e9 M_sun, 24 encounters.
fn impulsive() -> erasure::scenario::Scenario {
    let set = |k: &str, v: toml::Value| (k.to_string(), v);
    fiducial()
        .with_overrides(&[
            set(
                "subhaloes.max_impact_parameter_kpc",
                toml::Value::Float(0.5),
            ),
            set(
                "subhaloes.velocity_dispersion_km_s",
                toml::Value::Float(20000.0),
            ),
            set(
                "kick_response.impact_parameter_min_kpc",
                toml::Value::Float(0.1),
            ),
            set("kick_response.mass_max_msun", toml::Value::Float(1e9)),
            set("kick_response.impact_parameters", toml::Value::Integer(2)),
            set("kick_response.speeds", toml::Value::Integer(2)),
        ])
        .unwrap()
}

/// In the impulsive scenario the direct estimate must give D_cal/D_imp = R = 1 in both frames,
/// within 5 of its standard errors plus the bias the kick-response module bounds (the truncated
/// kick, 4/K^2, and the star's motion during the encounter, ~6e-3:
/// `response_is_one_in_the_impulsive_corner_and_not_for_slow_encounters`); and the result must
/// be bit-identical on 1 and 2 threads.
#[test]
fn direct_estimate_is_the_impulse_where_it_holds_and_independent_of_threads() {
    let s = impulsive();
    let n = 24;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| direct_calibration(&s, n, &|| {}).unwrap())
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one, two, "1 vs 2 threads");
    let bias = 4.0 / s.kick_response.crossing_times.powi(2) + 6e-3;
    for f in [&one.inertial, &one.galactic_centre] {
        let r = f.response;
        assert!(
            (r.value - 1.0).abs() < 5.0 * r.error + bias,
            "{:?}: R = {} +- {}",
            f.frame,
            r.value,
            r.error
        );
        assert!(
            r.error > 0.0 && r.error < 0.1,
            "{:?}: error {}",
            f.frame,
            r.error
        );
    }
}

/// A `[kick_response]` mass range that holds no subhalo of the population (a point, or outside
/// the mass function's range) leaves nothing to draw from: refused, naming the keys.
#[test]
fn direct_estimate_refuses_a_mass_range_without_subhaloes() {
    for (lo, hi) in [(1e9, 1e9), (1e11, 1e12)] {
        let s = fiducial()
            .with_overrides(&[
                ("kick_response.mass_min_msun".into(), toml::Value::Float(lo)),
                ("kick_response.mass_max_msun".into(), toml::Value::Float(hi)),
            ])
            .unwrap();
        let e = direct_calibration(&s, 4, &|| {}).unwrap_err().to_string();
        assert!(
            e.contains("kick_response.mass_min_msun") && e.contains("subhaloes.mass_min_msun"),
            "{e}"
        );
    }
}
