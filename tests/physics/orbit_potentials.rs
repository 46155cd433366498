//! The 3-D potentials of the flyby simulations: forces against finite-difference gradients,
//! the Ferrers bar's density from Poisson's equation, its far field, its quadrature convergence.

use erasure::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use erasure::orbit::FerrersBar;
use erasure::orbit::potential::{AnalyticBar3d, MovingSubhalo, Potential};
use erasure::subhalo::ProfileKind;
use erasure::units::G;
use nalgebra::Vector3;
use std::f64::consts::PI;

fn halo() -> CoredLogHalo {
    CoredLogHalo::new(230.0, 0.1)
}

/// The authors' simulation bar (docs/design.md 2.6): 10^9.15 M_sun, a = 3.5 kpc, b/a = 0.4, c/a = 1/3.5.
fn authors_ferrers() -> FerrersBar {
    FerrersBar::new(10f64.powf(9.15), 3.5, 0.4, 1.0 / 3.5, 35.0).unwrap()
}

/// Points inside and outside a 3.5-kpc bar, in and off the plane.
fn probe_points() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(0.4, 0.3, 0.1),
        Vector3::new(1.7, -0.6, 0.4),
        Vector3::new(3.2, 0.2, -0.3),
        Vector3::new(-2.0, 1.1, 0.9),
        Vector3::new(0.0, 6.57, 0.0),
        Vector3::new(4.6, 4.6, 1.5),
        Vector3::new(-12.0, 3.0, -7.0),
    ]
}

/// max over points of |a + grad Phi| / |a|, with a 4th-order central difference (step h).
fn worst_gradient_mismatch(p: &dyn Potential, t: f64, h: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for x in probe_points() {
        let a = p.acceleration(&x, t);
        let mut grad = Vector3::zeros();
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = h;
            let f = |k: f64| p.potential(&(x + k * e), t);
            grad[i] = (8.0 * (f(1.0) - f(-1.0)) - (f(2.0) - f(-2.0))) / (12.0 * h);
        }
        worst = worst.max((a + grad).norm() / a.norm().max(1e-12));
    }
    worst
}

#[test]
fn every_potential_force_is_minus_its_finite_difference_gradient() {
    // A 4th-order difference with h = 1e-3 kpc has truncation error ~ h^4 Phi^(5) ~ 1e-12 of the
    // force at kpc scales and roundoff ~ 1e-16 |Phi| / h ~ 1e-11 relative: 1e-8 leaves margin.
    let h = 1e-3;
    let t = 0.37;
    let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo());
    let subhalo = |kind| MovingSubhalo {
        kind,
        mass: 1e8,
        scale_radius: 1.62,
        position_at_encounter: Vector3::new(0.5, 6.0, 0.7),
        velocity: Vector3::new(-30.0, 10.0, 200.0),
        encounter_time: 0.4,
    };
    let cases: Vec<(&str, Box<dyn Potential>)> = vec![
        ("halo", Box::new(halo())),
        ("analytic bar", Box::new(AnalyticBar3d::new(bar, None))),
        (
            "tapered analytic bar",
            Box::new(AnalyticBar3d::new(bar, Some(1.0))),
        ),
        ("Ferrers bar", Box::new(authors_ferrers())),
        ("Plummer subhalo", Box::new(subhalo(ProfileKind::Plummer))),
        (
            "Hernquist subhalo",
            Box::new(subhalo(ProfileKind::Hernquist)),
        ),
    ];
    for (name, p) in &cases {
        let worst = worst_gradient_mismatch(p.as_ref(), t, h);
        assert!(worst < 1e-8, "{name}: relative mismatch {worst:e}");
    }
}

#[test]
fn analytic_bar_in_3d_reduces_to_the_planar_bar_in_the_plane() {
    let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo());
    let bar3 = AnalyticBar3d::new(bar, Some(1.0));
    for &(r, phi, t) in &[(6.57, 0.3, 0.0), (2.0, 2.0, 0.5), (10.0, -1.0, 3.0)] {
        let x = Vector3::new(r * f64::cos(phi), r * f64::sin(phi), 0.0);
        let planar = bar.potential(r, phi, t);
        assert!((bar3.potential(&x, t) - planar).abs() < 1e-12 * planar.abs().max(1.0));
    }
}

#[test]
fn ferrers_density_is_recovered_from_its_potential_by_poissons_equation() {
    // nabla^2 Phi = 4 pi G rho, by a 2nd-order 7-point Laplacian with h = 2e-3 kpc: truncation
    // ~ h^2 Phi''''/12 ~ 1e-6 of rho's scale and roundoff ~ 1e-16 |Phi| / h^2 ~ 1e-8 of it.
    // Points well inside the bar (the density has a kink in its 2nd derivative at m = 1).
    let bar = authors_ferrers();
    let h = 2e-3;
    let scale = 4.0 * PI * G * bar.central_density();
    for xb in [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.3, 0.2),
        Vector3::new(2.5, -0.4, 0.1),
        Vector3::new(-0.7, 0.8, -0.5),
    ] {
        let f = |d: Vector3<f64>| bar.potential_in_bar_frame(&(xb + d));
        let mut lap = -6.0 * f(Vector3::zeros());
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = h;
            lap += f(e) + f(-e);
        }
        lap /= h * h;
        let expected = 4.0 * PI * G * bar.density_in_bar_frame(&xb);
        assert!(
            (lap - expected).abs() < 1e-4 * scale,
            "at {xb:?}: Laplacian {lap:e}, 4 pi G rho {expected:e}"
        );
    }
    // Outside the bar the potential is harmonic.
    for xb in [Vector3::new(5.0, 0.5, 0.2), Vector3::new(0.5, 3.0, 1.5)] {
        let f = |d: Vector3<f64>| bar.potential_in_bar_frame(&(xb + d));
        let mut lap = -6.0 * f(Vector3::zeros());
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = h;
            lap += f(e) + f(-e);
        }
        lap /= h * h;
        assert!(
            lap.abs() < 1e-4 * scale,
            "outside at {xb:?}: Laplacian {lap:e}"
        );
    }
}

#[test]
fn ferrers_far_field_tends_to_the_point_mass_potential() {
    // Beyond the monopole the leading correction is the quadrupole, ~ (a/r)^2 relative: at
    // r = 1000 a it is < 1e-6 (the a^2 prefactor is below 1 for these axis ratios).
    let bar = authors_ferrers();
    for dir in [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.3, -0.5, 0.8).normalize(),
    ] {
        let r = 3500.0;
        let phi = bar.potential_in_bar_frame(&(r * dir));
        let point = -G * bar.mass / r;
        assert!(
            (phi / point - 1.0).abs() < 1e-6,
            "{dir:?}: {phi} vs {point}"
        );
        let f = bar.force_in_bar_frame(&(r * dir));
        assert!((f.norm() / (G * bar.mass / (r * r)) - 1.0).abs() < 1e-6);
    }
}

#[test]
fn ferrers_shell_integrals_are_converged_with_the_default_nodes() {
    // Doubling the Gauss-Legendre nodes must not change potential or force beyond 1e-12
    // relative, inside (the hardest case: c/a = 1/3.5) and outside the bar.
    let bar = authors_ferrers();
    let fine = bar
        .clone()
        .with_quadrature_nodes(2 * erasure::orbit::ferrers::FERRERS_NODES);
    for x in probe_points() {
        let (p, q) = (
            bar.potential_in_bar_frame(&x),
            fine.potential_in_bar_frame(&x),
        );
        assert!((p / q - 1.0).abs() < 1e-12, "{x:?}: {p} vs {q}");
        let (f, g) = (bar.force_in_bar_frame(&x), fine.force_in_bar_frame(&x));
        assert!((f - g).norm() < 1e-12 * g.norm(), "{x:?}");
    }
}

#[test]
fn authors_ferrers_bar_is_weak_at_corotation_as_design_states() {
    // docs/design.md 2.6: the authors' Ferrers bar has an m = 2 amplitude of "about 20 (km/s)^2" at
    // co-rotation (28 times below the A = 0.02 analytic bar's 529), its monopole moves
    // co-rotation out to "about 6.63 kpc" and its small-amplitude libration period is "about
    // 5 Gyr". Those are rounded numbers: 10% on epsilon and tau, 0.01 kpc on the radius.
    use erasure::orbit::bar_fourier::bar_resonance;
    use erasure::orbit::{Bar3d, HostGalaxy};
    use erasure::resonance::ResonanceOrder;
    let host = HostGalaxy {
        halo: halo(),
        bar: Bar3d::Ferrers(authors_ferrers()),
    };
    let res = bar_resonance(&host, ResonanceOrder::COROTATION).unwrap();
    assert!((res.radius - 6.63).abs() < 0.01, "{}", res.radius);
    assert!((res.epsilon / 20.0 - 1.0).abs() < 0.1, "{}", res.epsilon);
    let tau = erasure::units::to_gyr(res.libration_period());
    assert!((tau / 5.0 - 1.0).abs() < 0.1, "{tau}");
}
