//! Quadrature. Thin wrappers so physics code reads as the integral it computes.
//!
//! Two families, chosen by the integrand:
//! - `tanh_sinh` (double exponential, `quadrature` crate, after Takahasi & Mori 1974 and
//!   J. D. Cook's implementation): adaptive up to about 350 evaluations, tolerant of integrable
//!   endpoint singularities (r^{2+alpha} at r = 0 in the Einasto normalisation) and, through
//!   `tanh_sinh_to_infinity`, of semi-infinite ranges. It stops at a requested *absolute* error.
//! - `gauss_legendre` (fixed 20-point rule of `math::gauss`, cached, on equal panels): for the
//!   smooth, analytic nested integrals of the diffusion model (over ln M, ln b, u). The error of
//!   an n-point rule on a panel of width w for an integrand analytic in a Bernstein ellipse of
//!   parameter rho decays as rho^{-2n}; callers pick panels so that rho >= 3, i.e. relative error
//!   below 1e-18 per panel, and verify it by halving the panels in their tests.

/// Points of the fixed Gauss-Legendre rule used on each panel.
pub const GAUSS_LEGENDRE_ORDER: usize = 20;

/// Result of an adaptive integral: the value, the routine's own error estimate (absolute) and the
/// number of integrand evaluations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integral {
    pub value: f64,
    pub error_estimate: f64,
    pub evaluations: u32,
}

/// integral_a^b f(x) dx by tanh-sinh quadrature to the absolute error `abs_tol`.
/// Non-finite integrand values at the nodes nearest the endpoints are taken as zero (the
/// `quadrature` crate's convention), so an integrable endpoint singularity is harmless.
pub fn tanh_sinh(f: impl Fn(f64) -> f64, a: f64, b: f64, abs_tol: f64) -> Integral {
    let out = quadrature::double_exponential::integrate(f, a, b, abs_tol);
    Integral {
        value: out.integral,
        error_estimate: out.error_estimate,
        evaluations: out.num_function_evaluations,
    }
}

/// integral_a^inf f(x) dx by tanh-sinh after the map x = a + t/(1 - t), t in [0, 1),
/// dx = dt/(1 - t)^2. Suits integrands that decay at least like x^{-2}.
pub fn tanh_sinh_to_infinity(f: impl Fn(f64) -> f64, a: f64, abs_tol: f64) -> Integral {
    tanh_sinh(
        |t| {
            let s = 1.0 - t;
            f(a + t / s) / (s * s)
        },
        0.0,
        1.0,
        abs_tol,
    )
}

/// integral_a^b f(x) dx with the 20-point Gauss-Legendre rule on `panels` equal panels (the
/// cached rule of [`crate::math::gauss`]).
pub fn gauss_legendre(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    crate::math::gauss::integrate_panels(f, a, b, GAUSS_LEGENDRE_ORDER, panels)
}

/// integral_a^b f(x) dx (0 < a < b) on a logarithmic grid: x = e^t, dx = x dt, with 20-point
/// Gauss-Legendre panels of width at most `max_log_width` in t. For integrands that are smooth
/// in ln x (power laws times logarithms, mass functions, impact-parameter integrals).
pub fn gauss_legendre_log(f: impl Fn(f64) -> f64, a: f64, b: f64, max_log_width: f64) -> f64 {
    debug_assert!(
        a > 0.0 && b >= a,
        "log grid needs 0 < a <= b (a = {a}, b = {b})"
    );
    let (ta, tb) = (a.ln(), b.ln());
    let panels = ((tb - ta) / max_log_width).ceil().max(1.0) as usize;
    gauss_legendre(
        |t| {
            let x = t.exp();
            f(x) * x
        },
        ta,
        tb,
        panels,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_polynomials_of_degree_39() {
        let f = |x: f64| x.powi(39) + 3.0 * x.powi(10);
        let exact = (2f64.powi(40) - 1.0) / 40.0 + 3.0 * (2f64.powi(11) - 1.0) / 11.0;
        let got = gauss_legendre(f, 1.0, 2.0, 1);
        assert!((got / exact - 1.0).abs() < 1e-14, "{got} vs {exact}");
    }

    #[test]
    fn log_grid_integrates_a_power_law() {
        // integral_1e5^1e10 M^-0.9 dM = (1e10^0.1 - 1e5^0.1)/0.1
        let got = gauss_legendre_log(|m| m.powf(-0.9), 1e5, 1e10, 1.0);
        let exact = (1e10f64.powf(0.1) - 1e5f64.powf(0.1)) / 0.1;
        assert!((got / exact - 1.0).abs() < 1e-14);
    }

    #[test]
    fn tanh_sinh_handles_endpoint_singularity_and_infinite_range() {
        // integral_0^1 x^0.678 dx = 1/1.678: the Einasto-type r^alpha endpoint behaviour.
        let a = tanh_sinh(|x| x.powf(0.678), 0.0, 1.0, 1e-14);
        assert!((a.value - 1.0 / 1.678).abs() < 1e-13, "{a:?}");
        // A strong singularity, x^-1/2, exceeds the crate's fixed node set (about 350 nodes):
        // its estimate then says so, which callers must check.
        let s = tanh_sinh(|x| x.powf(-0.5), 0.0, 1.0, 1e-12);
        assert!(
            (s.value - 2.0).abs() < 1e-6 && s.error_estimate > 1e-12,
            "{s:?}"
        );
        // integral_0^inf exp(-x) x^3 dx = 6
        let b = tanh_sinh_to_infinity(|x| (-x).exp() * x.powi(3), 0.0, 1e-12);
        assert!((b.value - 6.0).abs() < 1e-10, "{b:?}");
    }
}
