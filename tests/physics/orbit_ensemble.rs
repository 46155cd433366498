//! The orbit ensemble (`montecarlo::orbits`): the switched window's truncation error, the escape
//! criterion on unperturbed stars (the no-subhalo control), one isolated impulsive encounter
//! against the impulse the pendulum takes, and bit-identity across thread counts.

use erasure::montecarlo::orbits::{
    self, OrbitEnsembleSpec, PlannedEncounter, draw_star, integrate_star, missed_impulse_bounds,
    phase_space_state,
};
use erasure::montecarlo::star::Initial;
use erasure::orbit::dop853::Dop853;
use erasure::orbit::potential::{MovingSubhalo, Potential, Switched, Taper, equations_of_motion};
use erasure::subhalo::{KickFrame, ProfileKind};
use erasure::units;
use nalgebra::Vector3;

fn fiducial() -> OrbitEnsembleSpec {
    let s = erasure::scenario::load(None).unwrap();
    erasure::report::orbit_ensemble::spec(&s).unwrap()
}

/// The spec without subhaloes (density 0: rate 0, no encounter drawn).
fn quiet(gyr: f64, initial: Initial) -> OrbitEnsembleSpec {
    let mut spec = fiducial();
    spec.population.density_scale = 0.0;
    spec.duration = units::from_gyr(gyr);
    spec.output_interval = units::from_gyr(1.0);
    spec.initial = initial;
    spec
}

#[test]
fn window_truncation_is_bounded() {
    // The switched force of one straight line at a fixed point, integrated over time (composite
    // Simpson, the force smooth), against the straight-line impulse: the share missed must lie
    // within `missed_impulse_bounds`, and the parallel force's impulse must cancel.
    let (mass, r_s, b, u): (f64, f64, f64, f64) = (1e9, 5.12, 3.0, 200.0);
    let tau = (b * b + r_s * r_s).sqrt() / u;
    for k in [2.0, 5.0, 10.0] {
        let switched = Switched {
            inner: MovingSubhalo {
                kind: ProfileKind::Plummer,
                mass,
                scale_radius: r_s,
                position_at_encounter: Vector3::new(b, 0.0, 0.0),
                velocity: Vector3::new(0.0, 0.0, u),
                encounter_time: 0.0,
            },
            centre: 0.0,
            full: k * tau,
            zero: 2.0 * k * tau,
            taper: Taper::Smooth,
        };
        let n = 200_000;
        let h = 4.0 * k * tau / n as f64;
        let mut impulse = Vector3::zeros();
        for i in 0..=n {
            let t = -2.0 * k * tau + i as f64 * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            impulse += w * h / 3.0 * switched.acceleration(&Vector3::zeros(), t);
        }
        let exact = ProfileKind::Plummer.impulse(mass, r_s, &Vector3::new(b, 0.0, 0.0), u);
        let missed = 1.0 - impulse.x / exact.x;
        let (lo, hi) = missed_impulse_bounds(k);
        eprintln!("K = {k}: missed {missed:.3e} in [{lo:.3e}, {hi:.3e}]");
        assert!(
            lo < missed && missed < hi,
            "K = {k}: {missed} not in [{lo}, {hi}]"
        );
        assert!(hi < 0.5 / (k * k), "the bound is below 1/(2 K^2)");
        assert!(impulse.z.abs() < 1e-9 * exact.x.abs(), "{}", impulse.z);
    }
}

#[test]
fn unperturbed_stars_inside_the_separatrix_never_escape() {
    // The no-subhalo control over 8 Gyr: the island centre and stars on the J = 0.5 J_sep
    // libration orbit at three phases stay inside (0, 2 pi).
    for (initial, stars) in [(Initial::Centre, 1), (Initial::Orbit { amplitude: 0.5 }, 3)] {
        let mut spec = quiet(8.0, initial);
        spec.stars = stars;
        let result = orbits::run(&spec, Some(2), &|| {}).unwrap().unwrap();
        for s in &result {
            assert_eq!(s.encounters, 0);
            assert_eq!(s.escape_time, None, "{initial:?}, star {}", s.index);
            assert!(s.untrapped.iter().all(|u| !u));
            assert!(s.torque_sums.iter().all(|&x| x == 0.0));
            let a = s.final_slow_angle;
            assert!(a > 0.0 && a < 2.0 * std::f64::consts::PI, "{a}");
        }
    }
}

#[test]
fn unperturbed_stars_outside_the_separatrix_escape_at_once() {
    // x = +-1.5 Delta I_half at the stable angle is outside the separatrix: the slow angle
    // circulates at about |alpha| x, ~ 20 rad/Gyr here, so it leaves (0, 2 pi) within the first
    // 0.3 Gyr (pi at that rate is 0.15 Gyr), and stays out (untrapped at every output time).
    let spec = quiet(1.0, Initial::Centre);
    let half = spec.resonance.half_width();
    for sign in [1.0, -1.0] {
        let s = integrate_star(&spec, 0, (0.0, sign * 1.5 * half), &[]).unwrap();
        let t = units::to_gyr(s.escape_time.expect("escapes"));
        eprintln!("x = {sign} 1.5 Delta I_half: escaped at {t:.3} Gyr");
        assert!(t < 0.3, "{t}");
        assert!(s.untrapped.iter().all(|&u| u));
    }
}

#[test]
fn one_impulsive_encounter_gives_the_pendulums_kick() {
    // A fast (3000 km/s), massive (1e9 M_sun) subhalo moving along e_z past the island-centre
    // star at t_enc = 0.25 internal units, b = r_s along e_phi (where the impulse
    // b/(b^2 + r_s^2) is stationary in b, so the aim's mismatch enters at second order only).
    // The orbit's torque integral X must equal the impulse Delta I = R (Delta v . e_phi) / 2 the
    // pendulum takes, with R the star's radius at t_enc (its epicycle moves it 0.16 kpc inside
    // r_res), to 2% (measured 1.2% inertial, 0.3% Galactic-centre: the window's truncation is
    // 2.3e-3 at K = 10, the rest the aim's 0.2 kpc mismatch and the star's motion during the
    // ~2 Myr crossing). And L_z / 2, against the unperturbed star, 0.05 internal units after
    // closest approach (the window ends 0.037 after it), must be X to 15%: the rest is the bar's
    // torque on the displaced star (measured 1.8% inertial, 9.8% Galactic-centre).
    for frame in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
        let mut spec = quiet(0.5, Initial::Centre);
        spec.frame = frame;
        spec.output_interval = 0.05;
        let (mass, u) = (1e9, 3000.0);
        let r_s = spec.population.profile.scale_radius(mass);
        let b = r_s;
        let mut e = PlannedEncounter {
            mass,
            scale_radius: r_s,
            speed: u,
            direction: Vector3::new(0.0, 0.0, 1.0),
            impact_vector: Vector3::new(0.0, b, 0.0),
            encounter_time: 0.25,
            half_window: 0.0,
        };
        e.half_window = 2.0 * spec.crossing_times * e.crossing_time();
        let kicked = integrate_star(&spec, 0, (0.0, 0.0), &[e]).unwrap();
        let free = integrate_star(&spec, 0, (0.0, 0.0), &[]).unwrap();
        // the lever arm is the star's radius at t_enc, which its epicycle moves off r_res
        let y0 = phase_space_state(&spec, 0.0, 0.0);
        let at_enc = Dop853::with_tolerance(1e-12)
            .integrate(equations_of_motion(&spec.host), 0.0, y0, 0.25, &[], &[])
            .unwrap()
            .y;
        let radius = at_enc[0].hypot(at_enc[1]);
        let b_vec = Vector3::new(0.0, b, 0.0);
        let dv = match frame {
            KickFrame::FixedCentre => ProfileKind::Plummer.impulse(mass, r_s, &b_vec, u),
            KickFrame::GalacticCentre => ProfileKind::Plummer.tidal_impulse(
                mass,
                r_s,
                &Vector3::new(radius, 0.0, 0.0),
                &b_vec,
                &Vector3::new(0.0, 0.0, u),
            ),
        };
        let impulse = radius * dv.y / 2.0;
        let k = 5; // t = 0.30
        let x = kicked.torque_sums[k];
        let d_lz = kicked.action_changes[k] - free.action_changes[k];
        eprintln!(
            "{frame:?}: R(t_enc) {radius:.3} kpc, impulse {impulse:.4}, torque integral {x:.4}, Delta L_z/2 {d_lz:.4}, aim mismatch {:.3} kpc",
            kicked.mismatch_max_kpc
        );
        assert!(
            kicked.mismatch_max_kpc < 0.1 * b,
            "{}",
            kicked.mismatch_max_kpc
        );
        assert!(
            (x / impulse - 1.0).abs() < 0.02,
            "{frame:?}: {x} vs {impulse}"
        );
        assert!((d_lz / x - 1.0).abs() < 0.15, "{frame:?}: {d_lz} vs {x}");
    }
}

#[test]
fn the_orbit_is_converged_in_tolerance() {
    // One star through the default population over 1 Gyr at the default tolerance 1e-8 and at
    // 1e-10: the torque sums agree to 1e-6 of their largest value (measured 9e-8).
    let mut spec = fiducial();
    spec.duration = units::from_gyr(1.0);
    spec.output_interval = units::from_gyr(0.25);
    let (initial, planned) = draw_star(&spec, 0);
    let a = integrate_star(&spec, 0, initial, &planned).unwrap();
    let mut fine = spec.clone();
    fine.tolerance = 1e-10;
    let b = integrate_star(&fine, 0, initial, &planned).unwrap();
    let scale = a.torque_sums.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (x, y) in a.torque_sums.iter().zip(&b.torque_sums) {
        eprintln!("X {x} vs {y}: {:e} of {scale}", (x - y).abs() / scale);
        assert!((x - y).abs() < 1e-6 * scale, "{x} vs {y}");
    }
    assert!(scale > 0.0 && a.encounters > 100);
}

#[test]
fn the_ensemble_is_bit_identical_on_one_and_two_threads() {
    // A few stars through the default population over 0.3 Gyr (~35 encounters each).
    let mut spec = fiducial();
    spec.stars = 3;
    spec.duration = units::from_gyr(0.3);
    spec.output_interval = units::from_gyr(0.1);
    let one = orbits::run(&spec, Some(1), &|| {}).unwrap().unwrap();
    let two = orbits::run(&spec, Some(2), &|| {}).unwrap().unwrap();
    assert!(one.iter().all(|s| s.encounters > 0));
    assert_eq!(format!("{one:?}"), format!("{two:?}"));
    // and each star is its own: star 1 alone is star 1 of the ensemble
    let (initial, planned) = draw_star(&spec, 1);
    assert_eq!(integrate_star(&spec, 1, initial, &planned).unwrap(), one[1]);
}
