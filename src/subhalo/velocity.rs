//! Relative velocities of subhaloes and the star (paper eq. `eq:f(u)`, Appendices B-C, docs/design.md 2.4).
//! Subhalo velocities w are an isotropic Maxwellian of dispersion sigma; the star moves with
//! v_star e_phi; u = w - v_star e_phi.
//!
//! For fixed speed u, the direction of u is a von Mises-Fisher law with concentration
//! xi = u v_* / sigma^2 about **-e_phi** (the subhaloes, at rest on average, stream past the star
//! backwards; the paper's Appendix C says +v, which does not change D_II since only cos^2 enters).
//! Its density in mu = cos(angle from -e_phi) is xi exp(xi mu)/(2 sinh xi).

use crate::math::geometry::unit_disc_point;
use crate::math::quad::{gauss_legendre, tanh_sinh, tanh_sinh_to_infinity};
use crate::math::special::{erf, erf_over_x};
use nalgebra::Vector3;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp1};
use std::f64::consts::{PI, SQRT_2};

/// The relative-velocity law. `sigma` and `star_speed` (v_*) in km/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelativeVelocityLaw {
    pub sigma: f64,
    pub star_speed: f64,
}

/// The speed cut of every quadrature and table over the relative-speed law: u <= v_* + 14 sigma
/// ([`RelativeVelocityLaw::speed_cut`]). Why 14: the flux-weighted law u f(u)/<u> puts at most
/// (1 + k^2/2) exp(-k^2/2) = 99 exp(-98) = 2.72e-41 of its mass beyond k = 14 sigma above v_*
/// (the v_* -> 0 limit, where the tail is widest relative to sigma; for v_* > 0 it is smaller),
/// and every weight the program integrates (f(u)/u, lambda f(u)/u, f(u)/u^3) is lighter in the
/// tail than u f(u). So the cut changes no sum by more than ~1e-40 of it, far below f64
/// rounding, while the range stays short enough for panels of width sigma/2. The test
/// `speed_cut_neglects_less_than_its_stated_tail` (`diffusion::tidal`) computes the tail.
pub const SPEED_CUT_SIGMAS: f64 = 14.0;

/// Below v_*/sigma of this the flux-weighted CDF is integrated numerically: its closed form is a
/// difference of two terms whose sum is O(v_*/sigma) smaller, costing ~2e-16 sigma/v_* absolute.
const CDF_SLOW_STAR: f64 = 0.05;

impl RelativeVelocityLaw {
    /// (1 - exp(-2 u v_*/sigma^2)) / v_*, per km/s, finite as v_* -> 0 (limit 2u/sigma^2).
    fn shift_factor(&self, u: f64) -> f64 {
        let s2 = self.sigma * self.sigma;
        if self.star_speed * u == 0.0 {
            2.0 * u / s2
        } else {
            -(-2.0 * u * self.star_speed / s2).exp_m1() / self.star_speed
        }
    }

    /// f(u), eq. `eq:f(u)`, per km/s; integrates to 1 over u in [0, inf):
    /// f(u) = u / (sigma v_* sqrt(2 pi)) [exp(-(u - v_*)^2 / 2 sigma^2) - exp(-(u + v_*)^2 / 2 sigma^2)],
    /// evaluated as u exp(-(u - v_*)^2/2 sigma^2) (1 - exp(-2 u v_*/sigma^2)) / (sigma v_* sqrt(2 pi))
    /// so that slow stars (v_* -> 0, the Maxwellian limit) do not cancel.
    pub fn speed_density(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        u * self.inverse_speed_density(u)
    }

    /// f(u)/u, per (km/s)^2: the integrand of the inverse-speed moments (finite at u = 0).
    fn inverse_speed_density(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        let d = u - self.star_speed;
        let g = (-d * d / (2.0 * self.sigma * self.sigma)).exp();
        g * self.shift_factor(u) / (self.sigma * (2.0 * PI).sqrt())
    }

    /// <u> = integral u f(u) du for the shifted Maxwellian, km/s:
    /// <u> = sigma sqrt(2/pi) exp(-v_*^2/2 sigma^2) + (v_* + sigma^2/v_*) erf(v_*/(sqrt2 sigma))
    /// (-> 2 sqrt(2/pi) sigma, the Maxwellian mean speed, as v_* -> 0; -> v_* for v_* >> sigma).
    pub fn mean_speed(&self) -> f64 {
        let (s, v) = (self.sigma, self.star_speed);
        let x = v / (SQRT_2 * s);
        // (v + s^2/v) erf(x) = v erf(x) + (s/sqrt2) erf(x)/x
        s * (2.0 / PI).sqrt() * (-x * x).exp() + v * erf(x) + s / SQRT_2 * erf_over_x(x)
    }

    /// The encounter (flux-weighted) speed law u f(u) / <u>, per km/s.
    pub fn flux_weighted_speed_density(&self, u: f64) -> f64 {
        u * self.speed_density(u) / self.mean_speed()
    }

    /// The CDF of the flux-weighted speed law, integral_0^u' u f(u) du / <u> at u' = `u`.
    ///
    /// Closed form, with an antiderivative A of (s + v)^2 exp(-s^2/2 sigma^2):
    ///
    /// ```text
    /// A(s; v) = -sigma^2 (s + 2v) exp(-s^2/2 sigma^2) + sigma sqrt(pi/2) (sigma^2 + v^2) erf(s/(sqrt2 sigma)),
    /// integral_0^U u^2 [e^{-(u-v)^2/2 sigma^2} - e^{-(u+v)^2/2 sigma^2}] du
    ///   = A(U - v; v) - A(-v; v) - A(U + v; -v) + A(v; -v),
    /// ```
    ///
    /// divided by sigma v_* sqrt(2 pi) <u>. Absolute error of order 1e-16 (for small U the CDF,
    /// ~U^4, loses relative precision; that does not matter for chi-square or KS tests). For
    /// v_* < 0.05 sigma the difference cancels and 20-point Gauss-Legendre quadrature is used.
    pub fn flux_weighted_speed_cdf(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        let (s, v) = (self.sigma, self.star_speed);
        if v < CDF_SLOW_STAR * s {
            let hi = u.min(40.0 * s);
            let panels = (hi / (0.5 * s)).ceil() as usize;
            let q = gauss_legendre(|x| x * self.speed_density(x), 0.0, hi, panels);
            return (q / self.mean_speed()).min(1.0);
        }
        let a = |x: f64, w: f64| {
            -s * s * (x + 2.0 * w) * (-x * x / (2.0 * s * s)).exp()
                + s * (PI / 2.0).sqrt() * (s * s + w * w) * erf(x / (SQRT_2 * s))
        };
        let g = (a(u - v, v) - a(-v, v)) - (a(u + v, -v) - a(v, -v));
        (g / (s * v * (2.0 * PI).sqrt() * self.mean_speed())).clamp(0.0, 1.0)
    }

    /// The highest relative speed any integral or table considers, v_* + 14 sigma, km/s
    /// ([`SPEED_CUT_SIGMAS`] gives why).
    pub fn speed_cut(&self) -> f64 {
        self.star_speed + SPEED_CUT_SIGMAS * self.sigma
    }

    /// xi(u) = u v_* / sigma^2, the Fisher concentration of the direction of u about -e_phi.
    pub fn concentration(&self, u: f64) -> f64 {
        u * self.star_speed / (self.sigma * self.sigma)
    }

    /// integral f(u)/u du = erf(v_*/(sqrt2 sigma))/v_*, s/km (closed form; Chandrasekhar 1943,
    /// paper before eq. `eq:diffusion`; -> sqrt(2/pi)/sigma as v_* -> 0).
    pub fn inverse_speed_moment(&self) -> f64 {
        erf_over_x(self.star_speed / (SQRT_2 * self.sigma)) / (SQRT_2 * self.sigma)
    }

    /// V = integral lambda(xi(u)) f(u)/u du, s/km (paper, before eq. `eq:diffusion`).
    ///
    /// Numerical: 20-point Gauss-Legendre on panels of width sigma/2 over [0, v_* + 14 sigma]
    /// (the Gaussian tail beyond is below exp(-98)). The integrand is entire in u, so each panel
    /// converges to rounding; the result agrees with tanh-sinh on [0, inf) and with halved panels
    /// to ~1e-15 relative (tests). With lambda = 1 the same rule reproduces the erf closed form.
    pub fn velocity_integral(&self) -> f64 {
        self.velocity_integral_above(0.0)
    }

    /// integral_{u_min}^inf lambda(xi(u)) f(u)/u du, s/km: V restricted to encounters with
    /// u >= u_min, the cut a Monte Carlo can apply to both itself and the analytic D_II to tame
    /// the heavy 1/u tail of the kicks (docs/design.md 2.5).
    pub fn velocity_integral_above(&self, u_min: f64) -> f64 {
        self.inverse_moment_between(u_min.max(0.0), |u| lambda(self.concentration(u)))
    }

    /// integral_{u_lo}^inf w(u) f(u)/u du on the panel rule of `velocity_integral`.
    fn inverse_moment_between(&self, u_lo: f64, w: impl Fn(f64) -> f64) -> f64 {
        let hi = self.speed_cut();
        if u_lo >= hi {
            return 0.0;
        }
        let panels = ((hi - u_lo) / (0.5 * self.sigma)).ceil() as usize;
        gauss_legendre(|u| w(u) * self.inverse_speed_density(u), u_lo, hi, panels)
    }

    /// V by tanh-sinh on [0, v_*] and [v_*, inf) (a different rule and range, for cross-checks),
    /// s/km. The `quadrature` crate's fixed node set limits this to ~1e-12 relative.
    pub fn velocity_integral_by_tanh_sinh(&self) -> f64 {
        let g = |u: f64| lambda(self.concentration(u)) * self.inverse_speed_density(u);
        let tol = 1e-17 / self.sigma;
        tanh_sinh(g, 0.0, self.star_speed, tol).value
            + tanh_sinh_to_infinity(g, self.star_speed, tol).value
    }
}

/// Below this xi, `lambda` and `langevin` use their Maclaurin series. The closed form
/// coth(xi)/xi - 1/xi^2 loses about 3e-16/xi^2 relative (the two terms are ~1/xi^2 and their
/// difference ~1/3), i.e. 3e-14 at xi = 0.1; the series, truncated after xi^10, errs by less
/// than 2e-6 xi^12 < 2e-18 there. So the hand-over costs at most ~3e-14 relative.
pub const LAMBDA_SERIES_SWITCH: f64 = 0.1;

/// The Langevin function L(xi) = coth(xi) - 1/xi = <cos theta> of the Fisher law (series near 0).
/// L -> xi/3 as xi -> 0 and L -> 1 as xi -> inf.
pub fn langevin(xi: f64) -> f64 {
    xi * lambda(xi)
}

/// lambda(xi) = coth(xi)/xi - 1/xi^2 = L(xi)/xi = <b_phi^2 | u> / b^2 (eq. `eq:b_correction`);
/// 1/3 at xi -> 0 (series there, the closed form cancels), ~1/xi - 1/xi^2 for large xi, so
/// lambda -> 0 and xi lambda = L(xi) -> 1 as xi -> inf. (The issue text's "lambda -> 1 as
/// xi -> inf" is the limit of L, not of lambda.)
///
/// Derivation: with mu = cos of the angle between u_hat and -e_phi, b uniform in direction in the
/// plane perpendicular to u gives <b_phi^2 | u> = (b^2/2)(1 - mu^2), and the Fisher average is
/// <mu^2> = 1 - 2 L(xi)/xi, so <b_phi^2>/b^2 = L(xi)/xi. (Appendix C's intermediate
/// "<cos theta> = coth(xi)/xi - 1/xi^2" is wrong, <cos theta> = L(xi); its final result is right.)
/// Series: lambda = 1/3 - xi^2/45 + 2 xi^4/945 - xi^6/4725 + 2 xi^8/93555 - 1382 xi^10/638512875.
pub fn lambda(xi: f64) -> f64 {
    let xi = xi.abs();
    if xi < LAMBDA_SERIES_SWITCH {
        let x2 = xi * xi;
        1.0 / 3.0
            + x2 * (-1.0 / 45.0
                + x2 * (2.0 / 945.0
                    + x2 * (-1.0 / 4725.0 + x2 * (2.0 / 93555.0 - x2 * 1382.0 / 638512875.0))))
    } else {
        (1.0 / xi.tanh() - 1.0 / xi) / xi
    }
}

/// Density of mu = cos(angle from the mean direction) under the von Mises-Fisher law on the
/// sphere with concentration xi: xi exp(xi mu) / (2 sinh xi), mu in [-1, 1] (1/2 at xi = 0).
/// Evaluated as xi exp(xi (mu - 1)) / (1 - exp(-2 xi)), which neither overflows for large xi
/// nor cancels for small xi.
pub fn fisher_cosine_density(mu: f64, xi: f64) -> f64 {
    if !(-1.0..=1.0).contains(&mu) {
        return 0.0;
    }
    if xi == 0.0 {
        return 0.5;
    }
    xi * (xi * (mu - 1.0)).exp() / -(-2.0 * xi).exp_m1()
}

/// CDF of the Fisher cosine: (exp(xi mu) - exp(-xi)) / (2 sinh xi), mu in [-1, 1], xi >= 0,
/// evaluated as exp(-2 xi) expm1(xi (1 + mu)) / (1 - exp(-2 xi)) (no cancellation near mu = -1
/// or xi -> 0), switching to (exp(xi (mu - 1)) - exp(-2 xi)) / (1 - exp(-2 xi)) for
/// xi (1 + mu) > 600 where expm1 would overflow.
pub fn fisher_cosine_cdf(mu: f64, xi: f64) -> f64 {
    if mu <= -1.0 {
        return 0.0;
    }
    if mu >= 1.0 {
        return 1.0;
    }
    if xi == 0.0 {
        return 0.5 * (1.0 + mu);
    }
    let denom = -(-2.0 * xi).exp_m1();
    let y = xi * (1.0 + mu);
    let num = if y < 600.0 {
        (-2.0 * xi).exp() * y.exp_m1()
    } else {
        (xi * (mu - 1.0)).exp() - (-2.0 * xi).exp()
    };
    (num / denom).clamp(0.0, 1.0)
}

/// mu = cos(angle to the mean direction) from the von Mises-Fisher law on the sphere with
/// concentration `xi` >= 0, density xi exp(xi mu) / (2 sinh xi) on [-1, 1] (Fisher 1953).
/// Exact inversion of its CDF (Wood 1994): mu = 1 + ln(U + (1 - U) e^(-2 xi)) / xi, written as
/// 1 + ln1p(W expm1(-2 xi)) / xi with W = 1 - U in (0, 1], which stays accurate as xi -> 0
/// (where it tends to 1 - 2W, the uniform law) and does not overflow for large xi.
///
/// For xi >= 1e-3 the plain ln(1 - W (1 - e^{-2 xi})) is used (faster than expm1/ln1p; its
/// absolute error in mu is ~1e-16/xi <= 1e-13).
#[inline]
pub fn fisher_cosine<R: Rng + ?Sized>(rng: &mut R, xi: f64) -> f64 {
    let w = 1.0 - rng.random::<f64>();
    if xi < 1e-8 {
        return 1.0 - 2.0 * w;
    }
    let mu = if xi < 1e-3 {
        1.0 + (w * (-2.0 * xi).exp_m1()).ln_1p() / xi
    } else {
        1.0 + (1.0 - w * (1.0 - (-2.0 * xi).exp())).ln() / xi
    };
    mu.clamp(-1.0, 1.0)
}

/// Below this concentration [`fisher_gap`] inverts the CDF instead of folding an exponential.
pub const FISHER_FOLD_MIN_CONCENTRATION: f64 = 1e-3;

/// y = 1 - mu of the von Mises-Fisher law of concentration `xi` >= 0 (the law of
/// [`fisher_cosine`]): density xi e^(-xi y) / (1 - e^(-2 xi)) on [0, 2], an exponential of rate
/// xi truncated to [0, 2]. Drawn without a transcendental function by folding: if E ~ Exp(1),
/// then E/xi mod 2 has exactly that law (the exponential is memoryless: with E/xi = 2K + Y, the
/// remainder Y is independent of the integer K and has density proportional to e^(-xi y) on
/// [0, 2)). One `Exp1` draw (ziggurat) replaces the uniform, the exponential and the logarithm of
/// the inversion.
///
/// Rounding: t = E x fl(1/xi) (or, in the exact sampler, E x fl(fl(1/u) fl(sigma^2/v_*))) has
/// relative error <= 3 x 2^-53 (three roundings); K = floor(t/2) is exact (t/2 is), and t - 2K
/// is exact (2K is a multiple of ulp(t) and |t - 2K| < 2 <= t when K >= 1), so the only error
/// is that of t, |Delta y| <= 3 x 2^-53 E/xi. For xi >= 1e-3 ([`FISHER_FOLD_MIN_CONCENTRATION`])
/// and E <= 40 (P(E > 40) = e^-40 = 4e-18) that is <= 1.4e-11, a shift of the sampled CDF by at
/// most sup density x 1.4e-11 <= 1.4e-11 at xi = 1e-3, and less at larger xi, where the shift,
/// 3 x 2^-53 E/xi, is that fraction of the law's own scale 1/xi. The test
/// `fisher_gap_fold_is_exact_after_the_product` checks the exactness of the fold on a dense
/// grid. Below 1e-3 (u < 0.17 km/s for the fiducial star, probability ~1e-12 per encounter) the
/// fold would lose 2^-53 E/xi absolute, so the CDF is inverted as in [`fisher_cosine`] (one U,
/// `1 - fisher_cosine`). An infinite E (ln 0 in the ziggurat's tail, probability ~5e-20) gives
/// y = 2.
#[inline]
pub fn fisher_gap<R: Rng + ?Sized>(rng: &mut R, xi: f64) -> f64 {
    fisher_gap_given_inverse(rng, xi, 1.0 / xi)
}

/// [`fisher_gap`] with 1/xi computed by the caller (`inverse` = 1/xi to a few roundings).
#[inline]
pub(crate) fn fisher_gap_given_inverse<R: Rng + ?Sized>(rng: &mut R, xi: f64, inverse: f64) -> f64 {
    if xi < FISHER_FOLD_MIN_CONCENTRATION {
        return 1.0 - fisher_cosine(rng, xi);
    }
    let e: f64 = Exp1.sample(rng);
    fold_by_two(e * inverse)
}

/// t mod 2 for 0 <= t < 2^53, exactly (see [`fisher_gap`]); 2 for t = +inf. The truncating
/// conversion is the floor for t >= 0 and, unlike `f64::floor` on baseline x86-64, one
/// instruction.
#[inline]
pub fn fold_by_two(t: f64) -> f64 {
    (t - 2.0 * ((0.5 * t) as i64) as f64).min(2.0)
}

/// The unit direction of u in the local frame (e_R, e_phi, e_z): cosine mu about -e_phi from the
/// Fisher law of concentration `xi`, azimuth about e_phi uniform (from a uniform disc point,
/// normalised: no trigonometry).
#[inline]
pub fn relative_velocity_direction<R: Rng + ?Sized>(rng: &mut R, xi: f64) -> Vector3<f64> {
    let mu = fisher_cosine(rng, xi);
    direction_with_cosine(rng, mu)
}

/// The unit direction of u with cosine `mu` about -e_phi and its azimuth about e_phi uniform,
/// from one uniform disc point (normalised: no trigonometry).
#[inline]
pub fn direction_with_cosine<R: Rng + ?Sized>(rng: &mut R, mu: f64) -> Vector3<f64> {
    let (cx, cy, r2) = unit_disc_point(rng);
    let s = ((1.0 - mu * mu).max(0.0) / r2).sqrt();
    Vector3::new(s * cx, -mu, s * cy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quad::gauss_legendre;
    use crate::rng::star_stream;

    fn fiducial() -> RelativeVelocityLaw {
        // sigma = 200 km/s, v_* = v_c(r_CR) of the fiducial halo, 229.97 km/s (docs/design.md 2.6)
        RelativeVelocityLaw {
            sigma: 200.0,
            star_speed: 229.97,
        }
    }

    fn laws() -> Vec<RelativeVelocityLaw> {
        let mut v = vec![fiducial()];
        for &(s, vs) in &[(160.0, 230.0), (200.0, 20.0), (50.0, 300.0), (200.0, 1e-3)] {
            v.push(RelativeVelocityLaw {
                sigma: s,
                star_speed: vs,
            });
        }
        v
    }

    /// integral_0^inf g(u) du on a panel rule fine enough for every law here.
    fn moment(law: &RelativeVelocityLaw, g: impl Fn(f64) -> f64) -> f64 {
        let hi = law.star_speed + 15.0 * law.sigma;
        gauss_legendre(g, 0.0, hi, (hi / (0.25 * law.sigma)).ceil() as usize)
    }

    #[test]
    fn speed_density_normalises_and_has_the_closed_form_mean() {
        for law in laws() {
            let norm = moment(&law, |u| law.speed_density(u));
            assert!((norm - 1.0).abs() < 1e-14, "{law:?}: {norm}");
            let mean = moment(&law, |u| u * law.speed_density(u));
            assert!((mean / law.mean_speed() - 1.0).abs() < 1e-14, "{law:?}");
        }
        // Maxwellian limit: <u> = 2 sqrt(2/pi) sigma
        let slow = RelativeVelocityLaw {
            sigma: 200.0,
            star_speed: 0.0,
        };
        assert!((slow.mean_speed() / (2.0 * (2.0 / PI).sqrt() * 200.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn inverse_speed_moment_is_the_erf_closed_form() {
        for law in laws() {
            let q = moment(&law, |u| law.speed_density(u) / u);
            assert!(
                (q / law.inverse_speed_moment() - 1.0).abs() < 1e-14,
                "{law:?}"
            );
            // the paper's formula literally
            let v = law.star_speed;
            let paper = erf(v / (SQRT_2 * law.sigma)) / v;
            assert!(
                (paper / law.inverse_speed_moment() - 1.0).abs() < 1e-9,
                "{law:?}"
            );
        }
    }

    #[test]
    fn velocity_integral_agrees_between_two_quadrature_rules() {
        for law in laws() {
            let gl = law.velocity_integral();
            let ts = law.velocity_integral_by_tanh_sinh();
            let fine = moment(&law, |u| {
                lambda(law.concentration(u)) * law.speed_density(u) / u
            });
            assert!((gl / fine - 1.0).abs() < 1e-14, "{law:?}: {gl} vs {fine}");
            assert!((gl / ts - 1.0).abs() < 1e-12, "{law:?}: {gl} vs {ts}");
            // lambda <= 1/3, so V <= (1/3) integral f/u
            assert!(gl < law.inverse_speed_moment() / 3.0);
        }
        // slow star: lambda -> 1/3, V -> (1/3) sqrt(2/pi)/sigma
        let slow = RelativeVelocityLaw {
            sigma: 200.0,
            star_speed: 1e-6,
        };
        let lim = (2.0 / PI).sqrt() / 200.0 / 3.0;
        assert!((slow.velocity_integral() / lim - 1.0).abs() < 1e-12);
        // the cut version is monotone and reaches the full value at u_min = 0
        let law = fiducial();
        assert_eq!(law.velocity_integral_above(0.0), law.velocity_integral());
        assert!(law.velocity_integral_above(100.0) < law.velocity_integral());
        assert_eq!(law.velocity_integral_above(1e6), 0.0);
    }

    #[test]
    fn flux_weighted_cdf_matches_quadrature_of_its_density() {
        for law in laws() {
            let top = law.star_speed + 15.0 * law.sigma;
            let fd = moment(&law, |u| law.flux_weighted_speed_density(u));
            assert!((fd - 1.0).abs() < 1e-14);
            for &frac in &[0.01, 0.2, 0.5, 1.0, 2.0, 4.0] {
                let u = frac * (law.star_speed + law.sigma);
                let q = gauss_legendre(|x| law.flux_weighted_speed_density(x), 0.0, u, 64);
                let c = law.flux_weighted_speed_cdf(u);
                assert!((c - q).abs() < 1e-14, "{law:?} u = {u}: {c} vs {q}");
            }
            assert!((law.flux_weighted_speed_cdf(top) - 1.0).abs() < 1e-14);
            assert_eq!(law.flux_weighted_speed_cdf(0.0), 0.0);
        }
    }

    #[test]
    fn lambda_tends_to_one_third_for_slow_stars() {
        assert_eq!(lambda(0.0), 1.0 / 3.0);
        assert!((lambda(1e-8) - 1.0 / 3.0).abs() < 1e-17);
        assert!((langevin(1e-3) / 1e-3 - 1.0 / 3.0).abs() < 1e-7);
    }

    #[test]
    fn xi_lambda_tends_to_one_for_fast_encounters() {
        // L(xi) = coth xi - 1/xi = 1 - 1/xi + O(exp(-2 xi)): so lambda -> 0, not 1.
        for &xi in &[30.0, 1e3, 1e8] {
            assert!((langevin(xi) - (1.0 - 1.0 / xi)).abs() < 1e-15, "xi = {xi}");
            assert!((xi * lambda(xi) - 1.0).abs() <= 1.0 / xi + 1e-15);
        }
        assert!(lambda(1e3) < 1.001e-3);
    }

    /// lambda by direct quadrature of the Fisher average <(1 - mu^2)/2> (eq. `eq:b_correction`).
    fn lambda_by_quadrature(xi: f64) -> f64 {
        gauss_legendre(
            |mu| 0.5 * (1.0 - mu * mu) * fisher_cosine_density(mu, xi),
            -1.0,
            1.0,
            16,
        )
    }

    #[test]
    fn lambda_is_continuous_where_the_series_hands_over_and_matches_the_fisher_average() {
        let s = LAMBDA_SERIES_SWITCH;
        let closed = |x: f64| (1.0 / x.tanh() - 1.0 / x) / x;
        let x2 = |x: f64| x * x;
        let series = |x: f64| {
            1.0 / 3.0 - x2(x) / 45.0 + 2.0 * x2(x).powi(2) / 945.0 - x2(x).powi(3) / 4725.0
                + 2.0 * x2(x).powi(4) / 93555.0
        };
        for &x in &[s * (1.0 - 1e-12), s, s * (1.0 + 1e-12), 0.5 * s] {
            // both forms agree on either side of the switch to the closed form's rounding (the
            // test's series stops at xi^8: its truncation, 2e-6 xi^10, is 2e-16 here)
            let d = (closed(x) / series(x) - 1.0).abs();
            assert!(
                d < 1e-13,
                "xi = {x}: {} vs {} ({d:e})",
                closed(x),
                series(x)
            );
            // 1e-13: the closed form's rounding, 3e-16/xi^2 = 3e-14 at the switch, with margin
            assert!(
                (lambda(x) / lambda_by_quadrature(x) - 1.0).abs() < 1e-13,
                "xi = {x}"
            );
        }
        for &x in &[1e-6, 0.03, 0.3, 1.0, 3.0, 10.0, 50.0] {
            let q = lambda_by_quadrature(x);
            assert!(
                (lambda(x) / q - 1.0).abs() < 1e-13,
                "xi = {x}: {} vs {q}",
                lambda(x)
            );
        }
    }

    #[test]
    fn fisher_cosine_density_normalises_and_its_cdf_is_its_integral() {
        // integral_{-1}^{mu} in y = 1 - mu on geometric panels refined towards the peak at y = 0
        let integral_to = |mu: f64, xi: f64| {
            let y_hi = 1.0 - mu;
            let mut edges = vec![2.0];
            let mut e = 2.0;
            while e > 1e-3 / xi.max(1e-3) {
                e *= 0.5;
                edges.push(e);
            }
            edges.push(0.0);
            edges
                .windows(2)
                .filter(|w| w[0] > y_hi)
                .map(|w| {
                    let lo = w[1].max(y_hi);
                    gauss_legendre(|y| fisher_cosine_density(1.0 - y, xi), lo, w[0], 1)
                })
                .sum::<f64>()
        };
        for &xi in &[0.0, 1e-9, 0.05, 1.0, 7.0, 300.0, 1e4] {
            let n = integral_to(1.0, xi);
            assert!((n - 1.0).abs() < 1e-12, "xi = {xi}: {n}");
            for &mu in &[-0.999, -0.5, 0.0, 0.7, 0.9999] {
                let q = integral_to(mu, xi);
                let c = fisher_cosine_cdf(mu, xi);
                assert!((c - q).abs() < 1e-13, "xi = {xi} mu = {mu}: {c} vs {q}");
            }
            assert_eq!(fisher_cosine_cdf(-1.0, xi), 0.0);
            assert_eq!(fisher_cosine_cdf(1.0, xi), 1.0);
        }
        // mean cosine is the Langevin function
        for &xi in &[0.05, 2.0, 40.0] {
            let m = gauss_legendre(|mu| mu * fisher_cosine_density(mu, xi), -1.0, 1.0, 32);
            assert!((m - langevin(xi)).abs() < 1e-14, "xi = {xi}");
        }
    }

    #[test]
    fn fisher_cosine_is_stable_at_extreme_concentrations() {
        let mut rng = star_stream(2, 0);
        for &xi in &[0.0, 1e-12, 1e-6, 1.0, 50.0, 1e4] {
            for _ in 0..1000 {
                let mu = fisher_cosine(&mut rng, xi);
                assert!(
                    mu.is_finite() && (-1.0..=1.0).contains(&mu),
                    "xi {xi}: {mu}"
                );
            }
        }
    }
}
