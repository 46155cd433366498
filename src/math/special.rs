//! Special functions not in std.
//!
//! erf and erfc come from `libm` (the FreeBSD msun algorithms, error below 1 ulp), not from
//! statrs: statrs 0.19.1's erf is off by up to 9e-11 relative near x = 0.5 and its erfc by up to
//! 1e-10 relative for every x >= 0.5 (measured here against CPython's math.erf/erfc), which would
//! cap every closed form in the velocity law at 1e-10. The gamma functions come from statrs
//! (Lanczos approximation and Boost-style incomplete gamma; checked against quadrature below).

use std::f64::consts::PI;

/// The error function erf(x) = (2/sqrt pi) integral_0^x exp(-t^2) dt.
pub fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// The complementary error function erfc(x) = 1 - erf(x), accurate in the tail.
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// erf(x)/x, continuous at x = 0 (value 2/sqrt(pi)); the limit v_* -> 0 of the velocity moments.
pub fn erf_over_x(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        // erf(x)/x = (2/sqrt pi)(1 - x^2/3 + ...): the x^2 term is below 1e-16 here.
        2.0 / PI.sqrt()
    } else {
        erf(x) / x
    }
}

/// The gamma function Gamma(a), a > 0.
pub fn gamma(a: f64) -> f64 {
    statrs::function::gamma::gamma(a)
}

/// The regularised lower incomplete gamma function P(a, x) = gamma(a, x)/Gamma(a), a > 0, x >= 0.
///
/// Never panics: statrs's `gamma_lr` panics outside a in (0, inf), x in (0, inf), so its
/// limits are taken here, P(a, 0) = 0 and P(a, inf) = 1 (an Einasto argument y(r) that
/// underflows or overflows), and NaN is returned for a outside (0, inf) or x < 0, for the
/// caller's finiteness checks (`scenario::limits`) to refuse.
pub fn regularized_lower_gamma(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && a < f64::INFINITY) || x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return 0.0;
    }
    if x == f64::INFINITY {
        return 1.0;
    }
    statrs::function::gamma::checked_gamma_lr(a, x).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quad::{gauss_legendre, tanh_sinh};

    #[test]
    fn erf_matches_its_defining_integral() {
        for &x in &[1e-3, 0.3, 0.813, 2.0, 4.5] {
            let q = gauss_legendre(|t| (-t * t).exp(), 0.0, x, 8) * 2.0 / PI.sqrt();
            assert!((erf(x) - q).abs() < 1e-14, "x = {x}: {} vs {q}", erf(x));
            assert!((erf(x) + erfc(x) - 1.0).abs() < 1e-15);
            assert!((erf_over_x(x) - erf(x) / x).abs() < 1e-15);
        }
        assert!((erf_over_x(1e-9) - erf(1e-6) / 1e-6).abs() < 1e-12);
    }

    #[test]
    fn incomplete_gamma_matches_quadrature() {
        let a = 3.0 / 0.678;
        for &x in &[0.5, 3.4, 20.0] {
            let q = tanh_sinh(|t| t.powf(a - 1.0) * (-t).exp(), 0.0, x, 1e-14).value / gamma(a);
            assert!((regularized_lower_gamma(a, x) - q).abs() < 1e-12, "x = {x}");
        }
    }
}
