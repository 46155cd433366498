//! The Monte Carlo's diffusion coefficient against the analytic D_II, fixed-centre and tidal.
//!
//! D_measured = <X^2>/(2t) from the per-star kick sums X, with the standard error from the
//! spread of X^2 over stars (docs/design.md 2.5). A single kick's fourth moment diverges
//! logarithmically through the 1/u tail, which makes that error estimate unreliable; so both the
//! Monte Carlo and the analytic D apply the same cut u >= 50 km/s (it removes 0.1% of the
//! encounters and ~1% of D) and the mass range is 1e6..1e8 M_sun (<= 1e8, where the variance
//! converges; the lower decade is dropped only to keep the test fast: D(1e5..1e6) is 1% of D).
//! Then |D_measured - D_analytic| < 5 stderr: with 300 stars the stderr is ~8% of D.

use erasure::diffusion::tidal::{self, TidalQuadrature};
use erasure::montecarlo::encounter::ExactSampler;
use erasure::montecarlo::ensemble::{self, EnsembleSpec};
use erasure::montecarlo::star::{Initial, Mode, StarDynamics, single_kick_threshold};
use erasure::montecarlo::statistics::time_series;
use erasure::resonance::Resonance;
use erasure::subhalo::KickFrame;
use erasure::subhalo::SubhaloPopulation;
use erasure::units;

const U_MIN: f64 = 50.0;

fn fiducial(m_lo: f64, m_hi: f64) -> (Resonance, SubhaloPopulation) {
    let scenario = erasure::scenario::load(None).expect("embedded scenario");
    let resonance = scenario.resonance().expect("fiducial resonance");
    let mut population = scenario.population();
    population.mass_function.mass_min = m_lo;
    population.mass_function.mass_max = m_hi;
    (resonance, population)
}

/// D_measured and its stderr at t = duration for a free-mode ensemble (internal units).
fn measured_d(kick: KickFrame, stars: u64, duration_gyr: f64, seed: u64) -> (f64, f64, u64) {
    let (res, pop) = fiducial(1e6, 1e8);
    let sampler = ExactSampler::new(&res, &pop, kick).with_speed_cut(&pop, U_MIN);
    let dynamics = StarDynamics {
        mode: Mode::Free,
        pendulum: res.pendulum(),
        max_step: res.libration_period() / 64.0,
        single_kick_threshold: single_kick_threshold(res.half_width()),
    };
    let duration = units::from_gyr(duration_gyr);
    let spec = EnsembleSpec {
        seed,
        stars,
        initial: Initial::Centre,
        duration,
        output_interval: duration,
    };
    let records = ensemble::run(&spec, &dynamics, &sampler, Some(2), &|| {}).unwrap();
    let series = time_series(&records, &spec.output_times());
    let last = series.last().unwrap();
    let encounters = records.iter().map(|r| r.last.encounters).sum();
    (
        last.diffusion.value,
        last.diffusion.stderr.unwrap(),
        encounters,
    )
}

#[test]
fn outer_quadrature_reproduces_the_closed_form_fixed_centre_d() {
    // the tidal integral's mass/direction/speed quadrature, run with the star's impulse alone,
    // must give eq. `eq:diffusion` (the closed form in b of D_II), with and without a speed cut
    let (res, pop) = fiducial(1e5, 1e10);
    let m = pop.mass_function;
    for u_min in [0.0, U_MIN] {
        let quad = tidal::diffusion_coefficient_with_speed_cut(
            &res,
            &pop,
            false,
            &TidalQuadrature::STANDARD,
            u_min,
        );
        let closed = erasure::diffusion::diffusion_coefficient_with_speed_cut(
            &res, &pop, m.mass_min, m.mass_max, u_min,
        );
        assert!(
            (quad / closed - 1.0).abs() < 1e-4,
            "u_min {u_min}: {quad} vs {closed}"
        );
    }
}

#[test]
fn tidal_quadrature_is_converged() {
    let (res, pop) = fiducial(1e5, 1e10);
    let a = tidal::diffusion_coefficient(&res, &pop, true, &TidalQuadrature::STANDARD);
    let b = tidal::diffusion_coefficient(&res, &pop, true, &TidalQuadrature::FINE);
    assert!((a / b - 1.0).abs() < 1e-3, "{a} vs {b}");
}

#[test]
fn free_mode_diffusion_matches_analytic_d_ii_below_1e8() {
    let (res, pop) = fiducial(1e6, 1e8);
    let analytic =
        erasure::diffusion::diffusion_coefficient_with_speed_cut(&res, &pop, 1e6, 1e8, U_MIN);
    let (d, se, encounters) = measured_d(KickFrame::FixedCentre, 300, 0.5, 101);
    assert!(encounters > 300 * 100_000, "{encounters} encounters");
    let z = (d - analytic) / se;
    let g = units::per_time_unit_to_per_gyr;
    eprintln!(
        "fixed centre, 1e6..1e8 M_sun, u >= {U_MIN} km/s: D_measured {:.4e} +- {:.2e}, D_II {:.4e} kpc^2 km^2 s^-2 / Gyr (z = {z:.2})",
        g(d),
        g(se),
        g(analytic)
    );
    assert!(
        z.abs() < 5.0,
        "D_measured {d:.4e} +- {se:.2e} vs D_II {analytic:.4e} (z = {z:.2})"
    );
    // the error bar is a real one: between 2% and 30% of D for 300 stars
    assert!(se / d > 0.02 && se / d < 0.3, "relative stderr {}", se / d);
}

#[test]
fn tidal_mode_diffusion_matches_tidal_analytic_d() {
    let (res, pop) = fiducial(1e6, 1e8);
    let analytic = tidal::diffusion_coefficient_with_speed_cut(
        &res,
        &pop,
        true,
        &TidalQuadrature::STANDARD,
        U_MIN,
    );
    let (d, se, _) = measured_d(KickFrame::GalacticCentre, 300, 0.5, 202);
    let z = (d - analytic) / se;
    let g = units::per_time_unit_to_per_gyr;
    eprintln!(
        "tidal, 1e6..1e8 M_sun, u >= {U_MIN} km/s: D_measured {:.4e} +- {:.2e}, D_tidal {:.4e} kpc^2 km^2 s^-2 / Gyr (z = {z:.2})",
        g(d),
        g(se),
        g(analytic)
    );
    assert!(
        z.abs() < 5.0,
        "tidal D_measured {d:.4e} +- {se:.2e} vs tidal D {analytic:.4e} (z = {z:.2})"
    );
}
