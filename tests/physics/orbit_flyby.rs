//! Flybys in the barred Galaxy: Jacobi conservation without a subhalo, the impulse limit of a
//! distant fast subhalo, tolerance independence, and thread-count independence of the grid.

use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::orbit::bar_fourier::bar_resonance;
use erasure::orbit::flyby::{Encounter, FlybySetup, Geometry};
use erasure::orbit::grid::{GridAxes, run_grid};
use erasure::orbit::{AnalyticBar3d, Bar3d, FerrersBar, HostGalaxy};
use erasure::resonance::{Resonance, ResonanceOrder};
use erasure::subhalo::KickFrame;
use erasure::subhalo::{ProfileKind, SubhaloProfile};
use erasure::units;

fn halo() -> CoredLogHalo {
    CoredLogHalo::new(230.0, 0.1)
}

fn analytic_bar() -> AnalyticBar {
    AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo())
}

/// The star of docs/design.md 2.6 (dv = 10 km/s) in `bar`, at rtol = atol = `tolerance`.
fn setup(bar: Bar3d, tolerance: f64) -> FlybySetup {
    let host = HostGalaxy { halo: halo(), bar };
    let resonance = match &host.bar {
        Bar3d::Analytic(_) => {
            Resonance::new(ResonanceOrder::COROTATION, &halo(), &analytic_bar()).unwrap()
        }
        _ => bar_resonance(&host, ResonanceOrder::COROTATION).unwrap(),
    };
    let r = 230.0 / 35.0;
    FlybySetup {
        host,
        resonance,
        star_radius: r,
        star_speed: halo().circular_velocity(r) + 10.0,
        duration: units::from_gyr(8.0),
        tolerance,
        frame: KickFrame::FixedCentre,
    }
}

fn delays() -> Vec<f64> {
    [0.0, 0.01, 0.025, 0.05, 0.1, 0.2]
        .iter()
        .map(|&d| units::from_gyr(d))
        .collect()
}

#[test]
fn jacobi_integral_is_conserved_over_8_gyr_in_every_rotating_bar() {
    // The requirement: < 1e-9 relative over 8 Gyr at the default tolerance (1e-12).
    let bars = [
        (
            "analytic",
            Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), None)),
        ),
        (
            "tapered analytic",
            Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), Some(1.0))),
        ),
        (
            "Ferrers",
            Bar3d::Ferrers(FerrersBar::new(10f64.powf(9.15), 3.5, 0.4, 1.0 / 3.5, 35.0).unwrap()),
        ),
    ];
    for (name, bar) in bars {
        let orbit = setup(bar, 1e-12)
            .unperturbed(units::from_gyr(2.0), 1, &[0.0])
            .unwrap();
        assert!(
            orbit.jacobi_error < 1e-9,
            "{name}: relative Jacobi error {:e}",
            orbit.jacobi_error
        );
    }
}

#[test]
fn analytic_bar_libration_period_matches_the_pendulum() {
    // dv = 10 km/s puts the star deep in the resonance, where the libration is nearly harmonic:
    // the measured period should be the pendulum's tau_lib = 0.878 Gyr within a few per cent
    // (the finite amplitude lengthens it; the flat-curve alpha is itself approximate).
    let s = setup(
        Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), None)),
        1e-10,
    );
    let orbit = s.unperturbed(units::from_gyr(2.0), 1, &[0.0]).unwrap();
    let measured = orbit.libration_period.unwrap();
    let pendulum = s.resonance.libration_period();
    assert!(
        (measured / pendulum - 1.0).abs() < 0.05,
        "measured {} Gyr vs pendulum {} Gyr",
        units::to_gyr(measured),
        units::to_gyr(pendulum)
    );
}

fn distant_fast(mass: f64, kind: ProfileKind) -> Encounter {
    Encounter {
        kind,
        mass,
        scale_radius: 0.5,
        impact_parameter: 2.0,
        speed: 3000.0,
        geometry: Geometry::Vertical,
    }
}

#[test]
fn distant_fast_subhalo_gives_the_impulse_approximation() {
    // |u| ~ 3000 km/s and b = 2 kpc: the encounter lasts b/u ~ 0.7 Myr, 1/250 of an orbital
    // period, so the impulse approximation's errors (star motion during the passage, the bar's
    // torque on the kicked orbit over the 10 Myr delay, the Galactic centre held fixed while the
    // subhalo pulls the star from far away) are each well below 2% of Delta L_z. M = 1e7 keeps
    // the response linear. Three slow angles, the second with a Hernquist subhalo (its exact
    // straight-line impulse from `SubhaloProfile::impulse_shape`).
    let s = setup(
        Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), None)),
        1e-12,
    );
    let orbit = s.unperturbed(units::from_gyr(2.0), 3, &delays()).unwrap();
    for (k, kind) in [
        ProfileKind::Plummer,
        ProfileKind::Hernquist,
        ProfileKind::Plummer,
    ]
    .into_iter()
    .enumerate()
    {
        let enc = distant_fast(1e7, kind);
        let t_end = orbit.encounter_times[k] + units::from_gyr(0.2);
        let out = s.perturbed(&enc, &orbit, k, t_end).unwrap();
        let (sim, imp) = (out.delta_lz_sim[1], out.delta_lz_impulse);
        assert!(
            (sim - imp).abs() < 0.02 * imp.abs(),
            "slow angle {k}, {kind:?}: sim {sim} vs impulse {imp} kpc km/s"
        );
        // At closest approach only half of the impulse has been delivered.
        let half = out.delta_lz_sim[0];
        assert!(
            (half - 0.5 * imp).abs() < 0.05 * imp.abs(),
            "{half} vs {imp}/2"
        );
    }
}

#[test]
fn flyby_delta_lz_does_not_depend_on_the_tolerance_once_converged() {
    // Between rtol = 1e-10 and 1e-12 the orbits' own errors (~ tol x L_z x the growth over
    // 2 Gyr, ~ 1e-10 x 1500 x 10 kpc km/s) change Delta L_z ~ 4 kpc km/s by ~ 1e-6 relative;
    // 1e-5 allows for it, while a stepped-over encounter would be off by order unity.
    let enc = Encounter {
        kind: ProfileKind::Plummer,
        mass: 1e8,
        scale_radius: 1.62,
        impact_parameter: 1.62,
        speed: 200.0,
        geometry: Geometry::InPlane,
    };
    let run = |tol: f64| {
        let s = setup(
            Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), None)),
            tol,
        );
        let orbit = s.unperturbed(units::from_gyr(2.0), 1, &delays()).unwrap();
        s.perturbed(
            &enc,
            &orbit,
            0,
            orbit.encounter_times[0] + units::from_gyr(0.2),
        )
        .unwrap()
        .delta_lz_sim
    };
    let (coarse, fine) = (run(1e-10), run(1e-12));
    for (c, f) in coarse.iter().zip(&fine) {
        assert!(
            (c - f).abs() < 1e-5 * f.abs().max(1.0),
            "{coarse:?} vs {fine:?}"
        );
    }
}

#[test]
fn grid_results_are_bit_identical_for_one_and_two_threads() {
    let s = setup(
        Bar3d::Analytic(AnalyticBar3d::new(analytic_bar(), None)),
        1e-9,
    );
    let orbit = s
        .unperturbed(units::from_gyr(1.0), 1, &[units::from_gyr(0.025)])
        .unwrap();
    let axes = GridAxes {
        masses: vec![1e6, 1e9],
        impact_parameters: vec![0.5, 3.0],
        speeds: vec![50.0, 400.0],
    };
    let profile = SubhaloProfile {
        kind: ProfileKind::Plummer,
        scale_radius_at_1e8: 1.62,
        scale_radius_factor: 1.0,
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_grid(&s, &orbit, &profile, &axes, Geometry::Vertical, &|| {}))
            .unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
}
