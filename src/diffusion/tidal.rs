//! The analytic slow-action diffusion coefficient of tidal kicks (`kick = "tidal"`,
//! docs/design.md 2.4): the star's impulse minus the Galactic centre's from the same straight line.
//!
//! D = (1/2) integral dGamma Delta I^2 with dGamma = n(M) dM f(u) du p(u_hat | u) du_hat u d^2b
//! (eq. `eq:dGamma`) and Delta I = (r/n_phi)(2GM/u) F(b) . e_phi, where in the plane
//! perpendicular to u_hat, with g(b) = h(|b|) b_hat the profile's impulse shape,
//!     F(b) = g(b) - g(b + d),   d = (r e_R)_perp (the centre sits at -r e_R from the star).
//! Hence
//!     D = 2 (r G/n_phi)^2 integral dM n(M) M^2 integral_{-1}^{1} dmu W(mu)
//!         (1/2 pi) integral_0^{2 pi} dalpha G(M, mu, alpha),
//!     W(mu) = integral_0^inf f(u)/u p_Fisher(mu | xi(u)) du,
//!     G = integral_{|b| < b_max} (F(b) . e_phi)^2 d^2b,
//! with u_hat = (sqrt(1-mu^2) cos alpha, -mu, sqrt(1-mu^2) sin alpha). For the fixed centre
//! (F = g) G = (1 - mu^2)(pi/2) B(M) and this reduces to eq. `eq:diffusion`: the test
//! `outer_quadrature_reproduces_the_closed_form_fixed_centre_d` (tests/physics/montecarlo_diffusion.rs)
//! checks exactly that.
//!
//! The closed form no longer applies: F falls as r/b^2 for b >> r (the tidal field), so the
//! ln(b_max) of B is replaced by a logarithm of r/r_s, and G is computed numerically. G is split
//! along the perpendicular bisector of the two impulse centres (b = 0 and b = -d); each half is
//! integrated in polar coordinates about its own centre (Gauss-Legendre in ln rho, and in angle
//! on the two sides of the bisector), so both peaks of width r_s are resolved whatever |d|/r_s
//! (when |d| < r_s the peaks overlap, F is smooth, and one polar grid about the star is used).
//! Approximation: the half about the centre is cut at rho < b_max about the centre rather than
//! at |b| < b_max about the star; F^2 ~ r^2/b^4 there, so the relative error is ~(r/b_max)^3.

use crate::math::gauss::{panel_nodes as nodes, weighted_sum as integrate};
use crate::math::quad::gauss_legendre;
use crate::resonance::Resonance;
use crate::subhalo::impulse::TidalPlane;
use crate::subhalo::velocity::fisher_cosine_density;
use crate::subhalo::{SubhaloPopulation, SubhaloProfile};
use crate::units::G;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Panels of the 20-point rule over [u_min, v_* + 14 sigma] in the speed weight W(mu)
/// ([`speed_weight`]): ~1 sigma wide for the fiducial law. The integrand f(u)/u p_Fisher is
/// entire in u, so the rule converges geometrically; doubling the panels changes W by at most
/// 4.4e-16 relative (rounding; measured for the fiducial law, mu in [-0.99, 0.999], u_min 0 and
/// 50 km/s: test `speed_weight_is_converged_in_its_panels`).
pub const SPEED_WEIGHT_PANELS: usize = 16;

/// The relative accuracy of W(mu) with [`SPEED_WEIGHT_PANELS`] asserted by its test (measured
/// 4.4e-16).
pub const SPEED_WEIGHT_ACCURACY: f64 = 1e-14;

/// The disc rho < INNER_DISC r_s about each impulse centre is left out of G: (F . e)^2 ~
/// rho^2/r_s^4 there, so it holds ~INNER_DISC^4 ~ 1e-12 of G.
pub const INNER_DISC: f64 = 1e-3;

/// Impulse centres closer than COINCIDENT_CENTRES r_s count as one (no tidal kick): F ~ |d| h'
/// then, so the G left out is ~(1e-9)^2 of the fixed-centre one.
pub const COINCIDENT_CENTRES: f64 = 1e-9;

/// Quadrature resolution of the tidal integral: Gauss-Legendre nodes per panel and panels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TidalQuadrature {
    /// Nodes per panel in every direction.
    pub nodes: usize,
    /// Mass panels per decade (in ln M).
    pub mass_panels_per_decade: usize,
    /// Panels over mu in [-1, 1].
    pub cosine_panels: usize,
    /// Panels over alpha in [0, pi] (the integrand is even in alpha -> -alpha).
    pub azimuth_panels: usize,
    /// e-folds of in-plane radius per panel (ln rho from 1e-3 r_s to the edge).
    pub radial_efolds_per_panel: f64,
    /// Panels on each side of the bisector, in the in-plane angle.
    pub angle_panels: usize,
}

impl TidalQuadrature {
    /// The resolution `erasure run` uses; `FINE` doubles every direction (their difference is
    /// reported as the quadrature error).
    pub const STANDARD: Self = Self {
        nodes: 8,
        mass_panels_per_decade: 1,
        cosine_panels: 2,
        azimuth_panels: 1,
        radial_efolds_per_panel: 3.0,
        angle_panels: 1,
    };
    pub const FINE: Self = Self {
        nodes: 8,
        mass_panels_per_decade: 2,
        cosine_panels: 4,
        azimuth_panels: 2,
        radial_efolds_per_panel: 1.5,
        angle_panels: 2,
    };
}

/// G(M, u_hat) = integral over the disc of (F(b) . e_phi)^2 d^2b (kpc^-0: dimensionless), for
/// the tidal kick (`tidal = true`) or the star's impulse alone.
pub fn geometric_factor(
    profile: &SubhaloProfile,
    b_max: f64,
    mass: f64,
    u_hat: &Vector3<f64>,
    radius: f64,
    tidal: bool,
    q: &TidalQuadrature,
) -> f64 {
    let r_s = profile.scale_radius(mass);
    let plane = TidalPlane::new(profile, mass, u_hat, radius);
    let d = plane.centre_offset();
    let g_dot_e = |bx: f64, by: f64| plane.star(bx, by);
    // (F . e)^2 ~ rho^2 / r_s^4 below r_s, so the disc rho < 1e-3 r_s adds ~1e-12 of G
    let rho_min = INNER_DISC * r_s;
    let radial = |rho_max: f64, f: &dyn Fn(f64) -> f64| -> f64 {
        if rho_max <= rho_min {
            return 0.0;
        }
        let (ta, tb) = (rho_min.ln(), rho_max.ln());
        let panels = ((tb - ta) / q.radial_efolds_per_panel).ceil() as usize;
        integrate(&nodes(q.nodes, panels, ta, tb), |t| {
            let rho = t.exp();
            f(rho) * rho * rho
        })
    };
    let full_circle = nodes(q.nodes, 4 * q.angle_panels, 0.0, 2.0 * PI);
    let front = nodes(q.nodes, q.angle_panels, -0.5 * PI, 0.5 * PI);
    let back = nodes(q.nodes, q.angle_panels, 0.5 * PI, 1.5 * PI);
    if !tidal {
        // star only: polar about b = 0, full circle
        let inner = |psi: f64| {
            let (c, s) = (psi.cos(), psi.sin());
            radial(b_max, &|rho| g_dot_e(rho * c, rho * s).powi(2))
        };
        return integrate(&full_circle, inner);
    }
    let dn = (d.0 * d.0 + d.1 * d.1).sqrt();
    let f_sq = |bx: f64, by: f64| (g_dot_e(bx, by) - g_dot_e(bx + d.0, by + d.1)).powi(2);
    if dn < COINCIDENT_CENTRES * r_s {
        return 0.0; // the two impulses coincide: no tidal kick
    }
    if dn < r_s {
        // both peaks lie within one scale radius: F is smooth on the scale |d|, no split needed
        let inner = |psi: f64| {
            let (c, s) = (psi.cos(), psi.sin());
            radial(b_max, &|rho| f_sq(rho * c, rho * s))
        };
        return integrate(&full_circle, inner);
    }
    // half about the star: b = rho (cos, sin)(psi + angle of -d); the bisector is at
    // rho cos psi = |d|/2 (towards the centre's impulse point).
    let towards_centre = (-d.1).atan2(-d.0);
    let half = |origin: (f64, f64), towards: f64| {
        let inner = |psi: f64| {
            let (c, s) = ((psi + towards).cos(), (psi + towards).sin());
            let rho_max = if psi.cos() > 0.0 {
                (0.5 * dn / psi.cos()).min(b_max)
            } else {
                b_max
            };
            radial(rho_max, &|rho| f_sq(origin.0 + rho * c, origin.1 + rho * s))
        };
        integrate(&front, inner) + integrate(&back, inner)
    };
    // the other half, about b = -d, looking back towards the star (angle of +d)
    half((0.0, 0.0), towards_centre) + half((-d.0, -d.1), d.1.atan2(d.0))
}

/// W(mu) = integral_0^inf f(u)/u p_Fisher(mu | xi(u)) du, s/km: the speed average of the kick's
/// 1/u^2 with the Fisher weight of the direction (f(u) ~ u^2 at 0, so the integrand is finite).
pub fn speed_weight(population: &SubhaloPopulation, mu: f64, u_min: f64) -> f64 {
    speed_weight_on_panels(population, mu, u_min, SPEED_WEIGHT_PANELS)
}

/// [`speed_weight`] on `panels` panels (convergence checks).
pub fn speed_weight_on_panels(
    population: &SubhaloPopulation,
    mu: f64,
    u_min: f64,
    panels: usize,
) -> f64 {
    let v = &population.velocities;
    let u_max = v.speed_cut();
    if u_min >= u_max {
        return 0.0;
    }
    gauss_legendre(
        |u| {
            if u <= 0.0 {
                return 0.0;
            }
            v.speed_density(u) / u * fisher_cosine_density(mu, v.concentration(u))
        },
        u_min.max(0.0),
        u_max,
        panels,
    )
}

/// D_II of the kick model (`tidal`: star minus centre; otherwise the star alone, the paper's
/// eq. `eq:diffusion` by quadrature) over the population's mass range, kpc^2 (km/s)^2 per
/// internal time unit.
pub fn diffusion_coefficient(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    tidal: bool,
    q: &TidalQuadrature,
) -> f64 {
    diffusion_coefficient_with_speed_cut(resonance, population, tidal, q, 0.0)
}

/// As [`diffusion_coefficient`], counting only encounters with u >= `u_min` (km/s).
pub fn diffusion_coefficient_with_speed_cut(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    tidal: bool,
    q: &TidalQuadrature,
    u_min: f64,
) -> f64 {
    let r = resonance.radius;
    let mf = &population.mass_function;
    let decades = (mf.mass_max / mf.mass_min).log10();
    let mass_panels = ((decades * q.mass_panels_per_decade as f64).ceil() as usize).max(1);
    // mu nodes: 20-point panels; the outer integrals are sums over these nodes
    let mu_nodes = nodes(q.nodes, q.cosine_panels, -1.0, 1.0);
    let alpha_nodes = nodes(q.nodes, q.azimuth_panels, 0.0, PI);
    // W(mu) does not depend on the mass: once per node
    let weights: Vec<f64> = mu_nodes
        .iter()
        .map(|&(mu, _)| speed_weight(population, mu, u_min))
        .collect();
    // mass integrand: n(M) M^2 <G>
    let per_mass = |mass: f64| {
        let angular: f64 = mu_nodes
            .iter()
            .zip(&weights)
            .map(|(&(mu, wmu), &w)| {
                let s = (1.0 - mu * mu).max(0.0).sqrt();
                let az = integrate(&alpha_nodes, |alpha| {
                    let u_hat = Vector3::new(s * alpha.cos(), -mu, s * alpha.sin());
                    geometric_factor(
                        &population.profile,
                        population.max_impact_parameter,
                        mass,
                        &u_hat,
                        r,
                        tidal,
                        q,
                    )
                }) / PI;
                wmu * w * az
            })
            .sum();
        population.local_mass_density(r, mass) * mass * mass * angular
    };
    // integrate over ln M; evaluate the mass nodes in parallel, sum in node order
    let (ta, tb) = (mf.mass_min.ln(), mf.mass_max.ln());
    let mass_nodes = nodes(q.nodes, mass_panels, ta, tb);
    let values: Vec<f64> = mass_nodes
        .par_iter()
        .map(|&(t, w)| {
            let m = t.exp();
            w * per_mass(m) * m
        })
        .collect();
    let integral: f64 = values.iter().sum();
    let kick = r * G / resonance.order.n_phi as f64;
    2.0 * kick * kick * integral
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quad::tanh_sinh_to_infinity;
    use crate::math::special::erfc;
    use crate::subhalo::ProfileKind;
    use crate::subhalo::velocity::{RelativeVelocityLaw, SPEED_CUT_SIGMAS};

    /// The flux-weighted law's mass beyond U, integral_U^inf u f(u) du / <u>, in closed form
    /// without the cancellation of 1 - CDF: with
    /// T(s0; w) = integral_{s0}^inf (s + w)^2 exp(-s^2/2 sigma^2) ds
    ///          = sigma^2 (s0 + 2w) exp(-s0^2/2 sigma^2)
    ///            + sigma sqrt(pi/2) (sigma^2 + w^2) erfc(s0/(sqrt2 sigma)),
    /// the tail is [T(U - v; v) - T(U + v; -v)] / (sigma v sqrt(2 pi) <u>); as v -> 0 it tends
    /// to the Maxwellian's (1 + x^2/2) exp(-x^2/2), x = U/sigma.
    fn flux_weighted_tail(law: &RelativeVelocityLaw, cut: f64) -> f64 {
        let (s, v) = (law.sigma, law.star_speed);
        if v == 0.0 {
            let x = cut / s;
            return (1.0 + 0.5 * x * x) * (-0.5 * x * x).exp();
        }
        let t = |s0: f64, w: f64| {
            s * s * (s0 + 2.0 * w) * (-s0 * s0 / (2.0 * s * s)).exp()
                + s * (PI / 2.0).sqrt() * (s * s + w * w) * erfc(s0 / (2f64.sqrt() * s))
        };
        (t(cut - v, v) - t(cut + v, -v)) / (s * v * (2.0 * PI).sqrt() * law.mean_speed())
    }

    #[test]
    fn speed_weight_is_converged_in_its_panels() {
        let pop = SubhaloPopulation::paper_fiducial(plummer(), 229.97);
        for mu in [-0.99, -0.5, 0.0, 0.7, 0.999] {
            for u_min in [0.0, 50.0] {
                let w = speed_weight(&pop, mu, u_min);
                let fine = speed_weight_on_panels(&pop, mu, u_min, 2 * SPEED_WEIGHT_PANELS);
                eprintln!("mu {mu} u_min {u_min}: {:e}", (w / fine - 1.0).abs());
                assert!(
                    (w / fine - 1.0).abs() < SPEED_WEIGHT_ACCURACY,
                    "mu = {mu}, u_min = {u_min}: {w} vs {fine}"
                );
            }
        }
    }

    #[test]
    fn speed_cut_neglects_less_than_its_stated_tail() {
        // SPEED_CUT_SIGMAS's doc: at most 99 exp(-98) = 2.72e-41 beyond v_* + 14 sigma, the
        // largest at v_* -> 0.
        let bound = 2.75e-41;
        assert_eq!(SPEED_CUT_SIGMAS, 14.0);
        for v_over_sigma in [0.0, 0.05, 0.3, 1.15, 3.0, 10.0] {
            let law = RelativeVelocityLaw {
                sigma: 200.0,
                star_speed: 200.0 * v_over_sigma,
            };
            let tail = flux_weighted_tail(&law, law.speed_cut());
            assert!(
                tail > 0.0 && tail < bound,
                "v_*/sigma = {v_over_sigma}: tail {tail:e}"
            );
            // The closed form against quadrature of the density itself (v_* > 0; the density's
            // own closed form holds there), at the cut and at a cut of 3 sigma, where the tail
            // (~1e-2) is also 1 - CDF: the closed form is what the assertion above measures.
            if v_over_sigma > 0.0 {
                for cut in [law.speed_cut(), law.star_speed + 3.0 * law.sigma] {
                    let want = flux_weighted_tail(&law, cut);
                    let q = tanh_sinh_to_infinity(
                        |u| law.flux_weighted_speed_density(u),
                        cut,
                        1e-9 * want / law.sigma,
                    )
                    .value;
                    assert!(
                        (q / want - 1.0).abs() < 1e-6,
                        "v_*/sigma = {v_over_sigma}, cut {cut}: {q:e} vs {want:e}"
                    );
                }
                let cut = law.star_speed + 3.0 * law.sigma;
                let one_minus_cdf = 1.0 - law.flux_weighted_speed_cdf(cut);
                assert!((one_minus_cdf - flux_weighted_tail(&law, cut)).abs() < 1e-12);
            }
        }
        // Control: a 3 sigma cut would neglect far more than the bound (so the test can fail).
        let law = RelativeVelocityLaw {
            sigma: 200.0,
            star_speed: 230.0,
        };
        assert!(flux_weighted_tail(&law, law.star_speed + 3.0 * law.sigma) > 1e-3);
    }

    fn plummer() -> SubhaloProfile {
        SubhaloProfile {
            kind: ProfileKind::Plummer,
            scale_radius_at_1e8: 1.62,
            scale_radius_factor: 1.0,
        }
    }

    #[test]
    fn star_only_geometric_factor_matches_closed_form() {
        // G = (1 - mu^2)(pi/2) B(M) for the fixed centre
        let p = plummer();
        for &(mass, mu) in &[(1e5, 0.3), (1e8, -0.8), (1e10, 0.95)] {
            let s = (1.0f64 - mu * mu).sqrt();
            let u_hat = Vector3::new(s * 0.4f64.cos(), -mu, s * 0.4f64.sin());
            let g = geometric_factor(
                &p,
                210.0,
                mass,
                &u_hat,
                6.57,
                false,
                &TidalQuadrature::STANDARD,
            );
            let closed = (1.0 - mu * mu) * 0.5 * PI * p.impact_integral(mass, 210.0);
            assert!(
                (g / closed - 1.0).abs() < 1e-6,
                "M {mass:e}: {g} vs {closed}"
            );
        }
    }

    #[test]
    fn tidal_geometric_factor_is_converged_and_below_fixed_centre() {
        let p = plummer();
        for &(mass, mu, alpha) in &[
            (1e5, 0.3, 0.4),
            (1e7, 0.9, 2.0),
            (1e9, -0.5, 1.0),
            (1e10, 0.1, 0.05),
        ] {
            let s = (1.0f64 - mu * mu).sqrt();
            let u_hat = Vector3::new(s * f64::cos(alpha), -mu, s * f64::sin(alpha));
            let a = geometric_factor(
                &p,
                210.0,
                mass,
                &u_hat,
                6.57,
                true,
                &TidalQuadrature::STANDARD,
            );
            let b = geometric_factor(&p, 210.0, mass, &u_hat, 6.57, true, &TidalQuadrature::FINE);
            let fixed = geometric_factor(
                &p,
                210.0,
                mass,
                &u_hat,
                6.57,
                false,
                &TidalQuadrature::STANDARD,
            );
            assert!((a / b - 1.0).abs() < 1e-3, "M {mass:e}: {a} vs {b}");
            assert!(a < fixed, "tidal {a} >= fixed {fixed}");
        }
    }

    #[test]
    fn tidal_factor_vanishes_when_centre_and_star_share_the_line() {
        // u along e_R: d = 0, the two impulses are identical
        let p = plummer();
        let u_hat = Vector3::new(1.0, 0.0, 0.0);
        let g = geometric_factor(
            &p,
            210.0,
            1e8,
            &u_hat,
            6.57,
            true,
            &TidalQuadrature::STANDARD,
        );
        assert_eq!(g, 0.0);
    }
}
