//! The analytic slow-action diffusion model (paper `sec:many_subhaloes`, eqs. `eq:D_definition`,
//! `eq:diffusion`, `eq:mass_integral`, `eq:t_diff`, `eq:total_I`,
//! `eq:dimensionless_diffusion_strength`; docs/design.md 2.4-2.5).
//! D in kpc^2 (km/s)^2 per internal time unit; times internal.
//!
//! D_II = (1/2) integral dGamma <Delta I^2> with
//! dGamma = n(M) dM f(u) du u 2 pi b db (eq. `eq:dGamma`) and
//! Delta I = (r/n_phi) (2GM/u) h(b) b_hat . e_phi. Averaging (b_hat . e_phi)^2 over the
//! encounter plane and the Fisher law of u_hat gives lambda(xi(u)) (eq. `eq:b_correction`), and
//! the integrals separate:
//!
//! ```text
//! D_II = 2 pi (r G / n_phi)^2 P(r) density_scale V I(M),
//! V = integral lambda f(u)/u du,   I = integral dN/dM S M^2 B(M) dM,   B = 2 integral_0^b_max b h^2 db.
//! ```
//!
//! Accuracy: V to ~1e-15 (see `RelativeVelocityLaw::velocity_integral`), B closed form
//! (Plummer) or to ~1e-13 (Hernquist), the mass integral by 20-point Gauss-Legendre panels of
//! width 1 in ln M, converged to ~1e-13; so D_II to ~1e-12 relative, well inside the 1e-8 target.
//! The model itself is approximate: impulse approximation, straight lines, the star's velocity
//! taken as v_* e_phi, the Galactic centre fixed (the paper's kick frame), and a homogeneous
//! Poisson bath (questionable above ~1e9 M_sun, where few subhaloes exist).

pub mod calibrated;
pub mod impact_bands;
pub mod integrand_sampler;
pub mod tidal;

use crate::resonance::Resonance;
use crate::subhalo::SubhaloPopulation;
use crate::units::G;
use std::f64::consts::PI;

/// I(<M) = integral_{mass_min}^{m_max} dN/dM' M'^2 B(M') S(M') dM', M_sun^2.
pub fn mass_integral(population: &SubhaloPopulation, m_max: f64) -> f64 {
    mass_integral_between(population, population.mass_function.mass_min, m_max)
}

/// integral_{m_lo}^{m_hi} dN/dM S M^2 B(M) dM over a mass band (clipped to the mass range),
/// M_sun^2; B is the full impact-parameter integral of the population's profile.
pub fn mass_integral_between(population: &SubhaloPopulation, m_lo: f64, m_hi: f64) -> f64 {
    let b_max = population.max_impact_parameter;
    population.mass_function.integrate(m_lo, m_hi, |m| {
        m * m * population.profile.impact_integral(m, b_max)
    })
}

/// 2 pi (r G / n_phi)^2 P(r) density_scale with r = r_res: the factor of eq. `eq:diffusion`
/// outside the speed and mass integrals, D_II = prefactor V I(M). (r/n_phi)(2 G M/u) is the scale
/// of the kick Delta I, and P(r) density_scale turns the mass function dN/dM into the local
/// number density n(M) (the mean of (b_hat . e_phi)^2 over the encounter plane is lambda, inside
/// V; the b integral is B, inside I). Units: kpc^4 (km/s)^4 M_sun^-2 times P's
/// kpc^-3, i.e. kpc (km/s)^4 M_sun^-2, so that with V in (km/s)^-1 and I in M_sun^2, D_II is in
/// kpc^2 (km/s)^2 per internal time unit. Every quadrature of D_II (closed form, calibrated, by
/// band, the hybrid's weak part) takes its prefactor from here, so that they agree to the bit
/// where they should.
pub fn diffusion_prefactor(resonance: &Resonance, population: &SubhaloPopulation) -> f64 {
    let r = resonance.radius;
    let k = r * G / resonance.order.n_phi as f64;
    2.0 * PI * k * k * population.radial.density(r) * population.density_scale
}

/// D_II(<m_max) = 2 pi (r G / n_phi)^2 P(r) density_scale V I(<m_max), eq. `eq:diffusion`, with
/// r = r_res and the full B(M).
pub fn diffusion_coefficient(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    m_max: f64,
) -> f64 {
    diffusion_coefficient_between(
        resonance,
        population,
        population.mass_function.mass_min,
        m_max,
    )
}

/// The contribution to D_II of subhaloes with m_lo <= M <= m_hi (the Monte Carlo compares per
/// mass decade), kpc^2 (km/s)^2 per internal time unit.
pub fn diffusion_coefficient_between(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    m_lo: f64,
    m_hi: f64,
) -> f64 {
    diffusion_prefactor(resonance, population)
        * population.velocities.velocity_integral()
        * mass_integral_between(population, m_lo, m_hi)
}

/// D_II restricted to m_lo <= M <= m_hi and relative speeds u >= u_min (km/s): the same cut a
/// Monte Carlo applies to its kicks to make a tight comparison despite the heavy 1/u tail
/// (docs/design.md 2.5). kpc^2 (km/s)^2 per internal time unit.
pub fn diffusion_coefficient_with_speed_cut(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    m_lo: f64,
    m_hi: f64,
    u_min: f64,
) -> f64 {
    diffusion_prefactor(resonance, population)
        * population.velocities.velocity_integral_above(u_min)
        * mass_integral_between(population, m_lo, m_hi)
}

/// t_diff = (2 Delta I_half)^2 / (2 D_II), eq. `eq:t_diff`.
pub fn diffusion_time(half_width: f64, d: f64) -> f64 {
    (2.0 * half_width).powi(2) / (2.0 * d)
}

/// Delta = (4/pi) tau_lib / t_diff, eq. `eq:dimensionless_diffusion_strength`.
pub fn diffusion_strength(libration_period: f64, t_diff: f64) -> f64 {
    4.0 / std::f64::consts::PI * libration_period / t_diff
}

/// Delta I_rms(t) = sqrt(2 D t), eq. `eq:total_I`.
pub fn rms_action_change(d: f64, t: f64) -> f64 {
    (2.0 * d * t).sqrt()
}

/// Survival probability S(t) of free diffusion (coefficient `d`, action^2 per time; no
/// pendulum) of x = I - I_res started at `x0` between absorbing walls at x = +-L, L =
/// `half_width` = Delta I_half (docs/design.md 2.5), t in the same time unit; dimensionless, and
/// 1 - S is the escaped fraction. With rate = pi^2 D t / (4 L^2), the sine series
///
/// ```text
/// S = sum_{n odd} (4 / (n pi)) sin(n pi (x0 + L) / (2L)) exp(-n^2 rate)        (rate > 0.05),
/// S = sum_{k=-4}^{4} (-1)^k [Phi((L - x_k)/s) - Phi((-L - x_k)/s)]              (rate <= 0.05),
/// ```
///
/// x_k = (-1)^k x0 + 2 k L, s = sqrt(2 D t), Phi the normal CDF: the second is the method of
/// images, the same function by Jacobi's theta transformation, which converges fast at early
/// times where the first does not (s < 0.2 L there, so images beyond |k| = 4 lie more than
/// 35 s away). For x0 = 0 the first is docs/design.md's (4/pi) sum_k (-1)^k/(2k+1)
/// exp(-(2k+1)^2 pi^2 D t/(4 L^2)). The series stops where exp(-n^2 rate) < 1e-18. At the
/// paper's t_diff (D t / L^2 = 2) S is already 0.0092. Phi is built on `math::special::erf`
/// (libm's, < 1 ulp), so the image sum is as accurate as its terms.
pub fn free_diffusion_survival(d: f64, half_width: f64, x0: f64, t: f64) -> f64 {
    let l = half_width;
    if x0.abs() >= l {
        return 0.0;
    }
    if t <= 0.0 || d <= 0.0 {
        return 1.0;
    }
    let rate = PI * PI * d * t / (4.0 * l * l);
    if rate > 0.05 {
        let mut s = 0.0;
        let mut n = 1u64;
        loop {
            let nf = n as f64;
            let decay = (-nf * nf * rate).exp();
            if decay < 1e-18 {
                break;
            }
            s += 4.0 / (nf * PI) * (nf * PI * (x0 + l) / (2.0 * l)).sin() * decay;
            n += 2;
        }
        s.clamp(0.0, 1.0)
    } else {
        let sigma = (2.0 * d * t).sqrt();
        let cdf = |z: f64| 0.5 * (1.0 + crate::math::special::erf(z / std::f64::consts::SQRT_2));
        let mut s = 0.0;
        for k in -4i64..=4 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let xk = sign * x0 + 2.0 * k as f64 * l;
            s += sign * (cdf((l - xk) / sigma) - cdf((-l - xk) / sigma));
        }
        s.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
    use crate::resonance::ResonanceOrder;
    use crate::subhalo::SubhaloProfile;

    fn fiducial() -> (Resonance, SubhaloPopulation) {
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        let res = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap();
        let pop =
            SubhaloPopulation::paper_fiducial(SubhaloProfile::plummer(1.0), res.circular_velocity);
        (res, pop)
    }

    #[test]
    fn cdm_plummer_mass_integral_in_the_large_b_max_limit_has_a_closed_form() {
        // With B ~ B_P' - ln M (b_max >> r_s), I = a0 m0^alpha integral M^(2-alpha) (c - ln M) dM
        // is elementary. The full B exceeds that limit by ln(1 + X^-2) + 1/(1 + X^2) = 2/X^2 +
        // O(X^-4), X = b_max/r_s, i.e. by 2 kappa M / b_max^2; with that term added the residual
        // is O(X^-4), at most 3e-5 of B at the top of the range, where I is dominated.
        let (_, pop) = fiducial();
        let mf = pop.mass_function;
        let p = 3.0 - mf.slope;
        let k = mf.amplitude * mf.pivot.powf(mf.slope);
        let c = (210.0f64 / (1.62 * 1e-4)).powi(2).ln() - 1.0; // B = c - ln M
        let prim = |m: f64| k * m.powf(p) / p * (c - m.ln() + 1.0 / p);
        let kappa = 1.62f64.powi(2) * 1e-8;
        let correction = |m: f64| 2.0 * kappa / 210f64.powi(2) * k * m.powf(p + 1.0) / (p + 1.0);
        let closed = prim(1e10) - prim(1e5);
        let corrected = closed + correction(1e10) - correction(1e5);
        let got = mass_integral(&pop, 1e10);
        assert!(
            (got / corrected - 1.0).abs() < 3e-5,
            "{got:e} vs {corrected:e}"
        );
        assert!(got > closed, "the full B is above its large-b_max limit");
    }

    #[test]
    fn mass_integral_is_additive_over_bands_and_converged_in_its_panels() {
        let (_, pop) = fiducial();
        let total = mass_integral(&pop, 1e10);
        let bands: f64 = (5..10)
            .map(|d| mass_integral_between(&pop, 10f64.powi(d), 10f64.powi(d + 1)))
            .sum();
        assert!((bands / total - 1.0).abs() < 1e-13);
        let fine = crate::math::quad::gauss_legendre_log(
            |m| pop.mass_function.density(m) * m * m * pop.profile.impact_integral(m, 210.0),
            1e5,
            1e10,
            0.125,
        );
        assert!((total / fine - 1.0).abs() < 1e-13);
    }

    #[test]
    fn diffusion_coefficient_scales_with_density_and_inverse_azimuthal_order_squared() {
        let (res, pop) = fiducial();
        let d = diffusion_coefficient(&res, &pop, 1e10);
        let half = SubhaloPopulation {
            density_scale: 1.0 / 6.0,
            ..pop
        };
        assert!((diffusion_coefficient(&res, &half, 1e10) * 6.0 / d - 1.0).abs() < 1e-14);
        let cut = diffusion_coefficient_with_speed_cut(&res, &pop, 1e5, 1e10, 0.0);
        assert!((cut / d - 1.0).abs() < 1e-15);
        assert!(diffusion_coefficient_with_speed_cut(&res, &pop, 1e5, 1e10, 50.0) < d);
        let d8 = diffusion_coefficient(&res, &pop, 1e8);
        let upper = diffusion_coefficient_between(&res, &pop, 1e8, 1e10);
        assert!(((d8 + upper) / d - 1.0).abs() < 1e-13);
    }

    #[test]
    fn free_diffusion_survival_matches_the_eigen_series_on_both_sides_of_the_switch() {
        let (d, l) = (2.0, 3.0);
        for &tau in &[0.01, 0.02, 0.03, 0.05, 0.2, 0.25, 0.3, 1.0] {
            let t = tau * l * l / d;
            let s = free_diffusion_survival(d, l, 0.0, t);
            // reference: the eigen series summed to 2000 terms, valid (if slow) at every tau
            let mut e = 0.0;
            for k in 0..2000 {
                let n = (2 * k + 1) as f64;
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                e += sign / n * (-n * n * PI * PI * tau / 4.0).exp();
            }
            let e = 4.0 / PI * e;
            assert!((s - e).abs() < 1e-12, "tau = {tau}: {s} vs {e}");
        }
        assert_eq!(free_diffusion_survival(d, l, 0.0, 0.0), 1.0);
        assert_eq!(free_diffusion_survival(d, l, l, 1.0), 0.0);
        // at t_diff = (2L)^2/(2D), tau = 2: S = (4/pi) exp(-pi^2/2) + ... ~ 0.0092
        let s = free_diffusion_survival(d, l, 0.0, diffusion_time(l, d));
        assert!((s - 4.0 / PI * (-PI * PI / 2.0).exp()).abs() < 1e-9);
    }

    #[test]
    fn free_diffusion_series_and_images_agree_off_centre_where_both_converge() {
        // at rate = 0.05 both forms are accurate; evaluate just either side of the switch
        let (d, l) = (1.0, 1.0);
        for &x0 in &[0.0, 0.3, -0.7] {
            let t = 0.05 * 4.0 / (PI * PI);
            let a = free_diffusion_survival(d, l, x0, t * (1.0 - 1e-9));
            let b = free_diffusion_survival(d, l, x0, t * (1.0 + 1e-9));
            assert!((a - b).abs() < 1e-8, "x0 {x0}: {a} vs {b}");
        }
    }

    #[test]
    fn free_diffusion_survival_decays_with_the_slowest_mode() {
        // late times: S -> (4/pi) exp(-pi^2 D t / (4 L^2))
        let (d, l) = (2.0, 3.0);
        let t = 20.0 * 4.0 * l * l / (PI * PI * d) / 10.0;
        let s = free_diffusion_survival(d, l, 0.0, t);
        let lead = 4.0 / PI * (-PI * PI * d * t / (4.0 * l * l)).exp();
        assert!((s / lead - 1.0).abs() < 1e-6);
    }
}
