//! Subhalo density profiles and their straight-line impulses (paper eqs. `eq:plummer`,
//! `eq:scale_radius`, `eq:force_plummer`, Appendix A; docs/design.md 2.3).
//!
//! In the impulse approximation (eq. `eq:impulse`) the star is at rest and the subhalo passes
//! on the straight line r(t) = b_vec + u_vec t, b_vec perpendicular to u_vec. For any spherical
//! potential the impulse is along b_hat, Delta v = (2GM/u) h(b) b_hat, with the shape factor
//!
//! ```text
//! h(b) = (b / (2GM)) integral_{-inf}^{inf} |dPhi/dr|(r) / r dz,   r = sqrt(b^2 + z^2).
//! ```

use crate::math::quad::gauss_legendre;
use crate::units::G;
use nalgebra::Vector3;

/// The subhalo's density profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileKind {
    /// Phi = -GM / sqrt(r^2 + r_s^2).
    Plummer,
    /// Phi = -GM / (r + r_s), with the exact straight-line impulse (not the paper's Plummer kick
    /// with the Hernquist r_s: that is `Plummer` with `scale_radius_at_1e8 = 1.05`).
    Hernquist,
}

/// The one implementation of each profile's potential, attraction and straight-line impulse, as
/// functions of (M, r_s): the Monte Carlo and the analytic model reach them through
/// [`SubhaloProfile`] (which supplies r_s(M)), the orbit code's moving subhalo and the flyby's
/// impulse through [`ProfileKind`] with the encounter's own r_s.
impl ProfileKind {
    /// Phi(r) of a subhalo of `mass` (M_sun) and scale radius `r_s` (kpc) at distance r (kpc),
    /// (km/s)^2: Plummer -GM/sqrt(r^2 + r_s^2), Hernquist -GM/(r + r_s).
    #[inline]
    pub fn potential(self, mass: f64, r_s: f64, r: f64) -> f64 {
        let gm = G * mass;
        match self {
            ProfileKind::Plummer => -gm / (r * r + r_s * r_s).sqrt(),
            ProfileKind::Hernquist => -gm / (r + r_s),
        }
    }

    /// -grad Phi at `separation` = x - x_subhalo (kpc), (km/s)^2/kpc: Plummer
    /// -GM d/(d^2 + r_s^2)^(3/2), Hernquist -GM d/(|d| (|d| + r_s)^2) (0 at d = 0, where the
    /// cusp's force has no direction).
    #[inline]
    pub fn acceleration(self, mass: f64, r_s: f64, separation: &Vector3<f64>) -> Vector3<f64> {
        let gm = G * mass;
        match self {
            ProfileKind::Plummer => {
                let s2 = separation.norm_squared() + r_s * r_s;
                -gm / (s2 * s2.sqrt()) * separation
            }
            ProfileKind::Hernquist => {
                let d = separation.norm();
                if d == 0.0 {
                    return Vector3::zeros();
                }
                let s = d + r_s;
                -gm / (d * s * s) * separation
            }
        }
    }

    /// |dPhi/dr| at distance r (kpc), (km/s)^2/kpc: the magnitude of [`Self::acceleration`].
    pub fn attraction(self, mass: f64, r_s: f64, r: f64) -> f64 {
        -self.acceleration(mass, r_s, &Vector3::new(r, 0.0, 0.0)).x
    }

    /// The shape factor h(b; r_s) (1/kpc): derivation in [`SubhaloProfile::impulse_shape`].
    #[inline]
    pub fn impulse_shape(self, b: f64, r_s: f64) -> f64 {
        match self {
            // b = 0 is a head-on passage: no transverse kick (and 0/0 for a point mass)
            ProfileKind::Plummer if b == 0.0 => 0.0,
            ProfileKind::Plummer => b / (b * b + r_s * r_s),
            ProfileKind::Hernquist => hernquist_shape(b, r_s),
        }
    }

    /// Delta v = (2GM/u) h(|b|; r_s) b_hat (km/s) on a star at rest from a subhalo of `mass`
    /// (M_sun) and scale radius `r_s` (kpc) passing on the straight line b_vec + u_vec t (b_vec
    /// perpendicular to u_vec, pointing from the star to the closest approach; kpc, km/s).
    /// 0 for b = 0 (head-on: no transverse kick).
    #[inline]
    pub fn impulse(self, mass: f64, r_s: f64, b_vec: &Vector3<f64>, u: f64) -> Vector3<f64> {
        let b = b_vec.norm();
        if b == 0.0 {
            return Vector3::zeros();
        }
        let h = self.impulse_shape(b, r_s);
        b_vec * (2.0 * G * mass / u * h / b)
    }
}

/// A profile and its mass-size relation r_s(M) = f_s r_8 (M / 1e8 M_sun)^(1/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubhaloProfile {
    pub kind: ProfileKind,
    /// r_8, kpc: 1.62 for Plummer, 1.05 for Hernquist (paper).
    pub scale_radius_at_1e8: f64,
    /// f_s, the paper's concentration factor.
    pub scale_radius_factor: f64,
}

/// r_8 of the Plummer mass-size relation, kpc (eq. `eq:scale_radius`; Diemand et al. 2008,
/// Erkal et al. 2016).
pub const PLUMMER_SCALE_RADIUS_AT_1E8: f64 = 1.62;

/// r_8 of the Hernquist mass-size relation, kpc (Appendix A; Erkal et al. 2016).
pub const HERNQUIST_SCALE_RADIUS_AT_1E8: f64 = 1.05;

impl SubhaloProfile {
    /// The paper's Plummer subhalo, r_s = f_s 1.62 kpc (M/1e8 M_sun)^(1/2).
    pub fn plummer(scale_radius_factor: f64) -> Self {
        Self {
            kind: ProfileKind::Plummer,
            scale_radius_at_1e8: PLUMMER_SCALE_RADIUS_AT_1E8,
            scale_radius_factor,
        }
    }

    /// The exact Hernquist subhalo, r_s = f_s 1.05 kpc (M/1e8 M_sun)^(1/2).
    pub fn hernquist(scale_radius_factor: f64) -> Self {
        Self {
            kind: ProfileKind::Hernquist,
            scale_radius_at_1e8: HERNQUIST_SCALE_RADIUS_AT_1E8,
            scale_radius_factor,
        }
    }

    /// r_s(M) = f_s r_8 (M / 1e8 M_sun)^(1/2) in kpc (eq. `eq:scale_radius`), M in M_sun.
    pub fn scale_radius(&self, mass: f64) -> f64 {
        self.scale_radius_factor * self.scale_radius_at_1e8 * (mass / 1e8).sqrt()
    }

    /// Potential of a subhalo of `mass` (M_sun) at distance r (kpc), (km/s)^2
    /// ([`ProfileKind::potential`] with r_s(M)).
    pub fn potential(&self, mass: f64, r: f64) -> f64 {
        self.kind.potential(mass, self.scale_radius(mass), r)
    }

    /// Magnitude of the attraction at distance r, -dPhi/dr > 0, (km/s)^2/kpc
    /// ([`ProfileKind::attraction`] with r_s(M)).
    pub fn attraction(&self, mass: f64, r: f64) -> f64 {
        self.kind.attraction(mass, self.scale_radius(mass), r)
    }

    /// The shape factor h(b; r_s) (1/kpc) of the straight-line impulse
    /// Delta v = (2 G M / u) h(b) b_hat; b and r_s in kpc.
    ///
    /// Plummer (paper, after eq. `eq:force_plummer`): h = b/(b^2 + r_s^2).
    ///
    /// Hernquist, |dPhi/dr| = GM/(r + a)^2 with a = r_s: the impulse is
    /// Delta v = (G M b / u) integral_{-inf}^{inf} dz / (r (r + a)^2), so
    /// h = b integral_0^inf dz / (r (r + a)^2). With z = b sinh(eta), dz / r = d eta:
    ///
    /// ```text
    /// h = b integral_0^inf d eta / (a + b cosh eta)^2 = -b dJ/da,
    /// J(a, b) = integral_0^inf d eta / (a + b cosh eta) = F(c) / b,   c = a/b,
    /// F(c) = arccos(c)/sqrt(1 - c^2)    (c < 1, b > a),
    ///      = 1                          (c = 1),
    ///      = arccosh(c)/sqrt(c^2 - 1)   (c > 1, b < a),
    /// F'(c) = (c F(c) - 1)/(1 - c^2), so
    /// h(b) = (1 - c F(c)) / (b (1 - c^2)).
    /// ```
    ///
    /// Limits: b >> a, h -> 1/b (point mass); b = a, h = 1/(3a); b -> 0, h ~ (b/a^2)(ln(2a/b) - 1).
    /// Numerics: near b = a the closed forms cancel (1 - cF ~ 2(1-c)/3), so for |1 - c| < 1/4 we
    /// sum the series F(c) = 2F1(1, 1; 3/2; (1 - c)/2) = sum_k k!/((3/2)_k) ((1-c)/2)^k, which
    /// gives h = sum_{k>=1} (t_{k-1} - t_k) e^{k-1} / (b (2 - e)), e = 1 - c, t_k the series'
    /// coefficients of e^k; it is analytic through c = 1. For b < a the closed form is evaluated
    /// as h = b (a arccosh(a/b)/sqrt(a^2 - b^2) - 1)/(a^2 - b^2), with
    /// arccosh(a/b) = ln(a + sqrt(a^2 - b^2)) - ln b, so tiny b neither overflows nor cancels.
    #[inline]
    pub fn impulse_shape(&self, b: f64, r_s: f64) -> f64 {
        self.kind.impulse_shape(b, r_s)
    }

    /// Delta v (km/s) on a star at rest from a subhalo of `mass` passing on the straight line
    /// b_vec + u_vec t (b_vec perpendicular to u_vec; kpc, km/s): (2GM/u) h(|b|) b_hat.
    /// The star is pulled towards the subhalo's closest approach, i.e. along +b_vec when b_vec
    /// points from the star to the subhalo.
    /// ([`ProfileKind::impulse`] with r_s(M)).
    pub fn impulse(&self, mass: f64, b_vec: &Vector3<f64>, u: f64) -> Vector3<f64> {
        self.kind.impulse(mass, self.scale_radius(mass), b_vec, u)
    }

    /// B(M) = 2 * integral_0^b_max b h(b)^2 db (dimensionless), the impact-parameter integral of
    /// D_II (paper `sec:many_subhaloes`, before eq. `eq:diffusion`). Plummer, the full form
    /// ln((b_max^2 + r_s^2)/r_s^2) + r_s^2/(b_max^2 + r_s^2) - 1, whose b_max >> r_s limit is
    /// the paper's B_P - ln M. Hernquist: 20-point Gauss-Legendre panels in ln b (relative error
    /// below 1e-12, see `hernquist_impact_integral`).
    pub fn impact_integral(&self, mass: f64, b_max: f64) -> f64 {
        let r_s = self.scale_radius(mass);
        match self.kind {
            ProfileKind::Plummer => plummer_impact_integral(b_max / r_s),
            ProfileKind::Hernquist => hernquist_impact_integral(b_max / r_s),
        }
    }

    /// The b_max >> r_s limit of the Plummer B: ln(b_max^2/r_s^2) - 1 (the paper's
    /// B_P - ln M with kappa = (f_s r_8)^2 1e-8). Independent of the profile kind.
    pub fn impact_integral_large_b_max_limit(&self, mass: f64, b_max: f64) -> f64 {
        let r_s = self.scale_radius(mass);
        (b_max * b_max / (r_s * r_s)).ln() - 1.0
    }
}

/// Plummer B as a function of X = b_max / r_s: ln(1 + X^2) - X^2/(1 + X^2).
/// Below X^2 = 1e-3 the two terms cancel to X^4/2, so the series sum_{k>=2} (-1)^k (k-1)/k x^k
/// (x = X^2) is used there; ten terms leave a truncation below x^10 < 1e-30, far below rounding.
pub fn plummer_impact_integral(x_max: f64) -> f64 {
    let x = x_max * x_max;
    if x < 1e-3 {
        let mut sum = 0.0;
        let mut p = x;
        for k in 2..12 {
            p *= x;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * (k as f64 - 1.0) / k as f64 * p;
        }
        sum
    } else {
        x.ln_1p() - x / (1.0 + x)
    }
}

/// Below |1 - c| of this the Hernquist shape uses the series about b = a.
const HERNQUIST_SERIES_SWITCH: f64 = 0.25;

/// Coefficients t_k = k!/((3/2)_k 2^k) of F(c) = sum_k t_k (1 - c)^k; t_{k+1}/t_k = (k+1)/(2k+3).
/// With |1 - c| < 1/4 the terms fall at least as 8^-k, so 20 terms reach 1e-18.
fn hernquist_series(e: f64) -> f64 {
    // sum_{k>=1} (t_{k-1} - t_k) e^{k-1}
    let mut t_prev = 1.0;
    let mut sum = 0.0;
    let mut p = 1.0;
    for k in 1..22 {
        let t = t_prev * k as f64 / (2.0 * k as f64 + 1.0);
        sum += (t_prev - t) * p;
        p *= e;
        t_prev = t;
    }
    sum / (2.0 - e)
}

/// Hernquist impulse shape h(b; a) (1/kpc); derivation in `SubhaloProfile::impulse_shape`.
pub fn hernquist_shape(b: f64, a: f64) -> f64 {
    if b <= 0.0 {
        return 0.0;
    }
    let c = a / b;
    let e = 1.0 - c;
    if e.abs() < HERNQUIST_SERIES_SWITCH {
        hernquist_series(e) / b
    } else if c < 1.0 {
        // b > a: F = arccos(c)/sqrt(1 - c^2)
        let s = ((1.0 - c) * (1.0 + c)).sqrt();
        let f = c.acos() / s;
        (1.0 - c * f) / (b * (1.0 - c) * (1.0 + c))
    } else {
        // b < a
        let d2 = (a - b) * (a + b);
        let d = d2.sqrt();
        let acosh = (a + d).ln() - b.ln();
        b * (a * acosh / d - 1.0) / d2
    }
}

/// Hernquist B as a function of X = b_max / a: 2 integral_0^X x H(x)^2 dx with H(x) = a h(a x; a).
/// In t = ln x the integrand 2 x^2 H^2 is analytic (the series covers x = 1), falls as x^4 ln^2 x
/// below x = 1 and tends to 2 above, so panels of width 1/2 in t with 20 points each converge to
/// rounding (checked against tanh-sinh and against halved panels in the tests). The part below
/// t_lo = min(ln 1e-5, ln X - 12) is below 1e-18 of the total and is dropped.
pub fn hernquist_impact_integral(x_max: f64) -> f64 {
    if x_max <= 0.0 {
        return 0.0;
    }
    let t_hi = x_max.ln();
    let t_lo = (1e-5f64).ln().min(t_hi - 12.0);
    let panels = ((t_hi - t_lo) / 0.5).ceil() as usize;
    gauss_legendre(
        |t| {
            let x = t.exp();
            let h = hernquist_shape(x, 1.0);
            2.0 * x * x * h * h
        },
        t_lo,
        t_hi,
        panels,
    )
}

/// The exact Hernquist B(M) beside the paper's Appendix A approximation (the Plummer kick with
/// the Hernquist mass-size relation, r_8 = 1.05 kpc), both with the same r_s(M) of `profile`
/// (its kind is ignored). For the validation report: the paper's "the difference is minimal"
/// (Fig. `fig:subhalo_type_compare`) can be checked against the exact straight-line impulse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HernquistComparison {
    /// r_s(M), kpc.
    pub scale_radius: f64,
    /// Exact straight-line Hernquist B(M).
    pub exact: f64,
    /// The paper's approximation: the full Plummer B with the same r_s.
    pub plummer_approximation: f64,
}

impl HernquistComparison {
    /// (exact - approximation) / approximation: the relative change in each mass's
    /// contribution to D_II from using the exact Hernquist impulse.
    pub fn relative_difference(&self) -> f64 {
        self.exact / self.plummer_approximation - 1.0
    }
}

/// Compare the exact Hernquist B with the paper's Plummer-kick approximation at `mass` (M_sun)
/// and b_max (kpc), for the mass-size relation of `profile`.
pub fn hernquist_impact_integral_comparison(
    profile: &SubhaloProfile,
    mass: f64,
    b_max: f64,
) -> HernquistComparison {
    let r_s = profile.scale_radius(mass);
    HernquistComparison {
        scale_radius: r_s,
        exact: hernquist_impact_integral(b_max / r_s),
        plummer_approximation: plummer_impact_integral(b_max / r_s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quad::{tanh_sinh, tanh_sinh_to_infinity};

    /// The impulse by direct quadrature of the perpendicular force along the straight line:
    /// Delta v_perp = (1/u) integral_{-inf}^{inf} |F|(r) b / r dz. Returns h = Delta v u / (2GM).
    fn shape_by_force_quadrature(profile: &SubhaloProfile, mass: f64, b: f64) -> f64 {
        // Split at z = b and z = a to keep the tanh-sinh nodes where the integrand varies.
        let a = profile.scale_radius(mass);
        let integrand = |z: f64| {
            let r = (b * b + z * z).sqrt();
            profile.attraction(mass, r) * b / r
        };
        let z1 = b.max(a);
        let scale = 2.0 * G * mass / b.max(a);
        let inner = tanh_sinh(integrand, 0.0, z1, 1e-15 * scale).value;
        let outer = tanh_sinh_to_infinity(integrand, z1, 1e-15 * scale).value;
        (inner + outer) / (G * mass)
    }

    #[test]
    fn impulse_shape_matches_quadrature_of_the_force_for_both_profiles() {
        let mass = 1e8;
        for profile in [SubhaloProfile::plummer(1.0), SubhaloProfile::hernquist(1.0)] {
            let a = profile.scale_radius(mass);
            // b < a, b = a (and either side of the series switch), b > a, b >> a
            for &ratio in &[
                1e-4, 0.01, 0.3, 0.74, 0.8, 0.999, 1.0, 1.001, 1.3, 1.34, 3.0, 30.0, 1e3,
            ] {
                let b = ratio * a;
                let exact = profile.impulse_shape(b, a);
                let quad = shape_by_force_quadrature(&profile, mass, b);
                assert!(
                    (exact / quad - 1.0).abs() < 1e-10,
                    "{:?} b/a = {ratio}: closed form {exact:e} vs quadrature {quad:e}",
                    profile.kind
                );
            }
        }
    }

    #[test]
    fn attraction_is_minus_the_gradient_of_the_potential() {
        for prof in [SubhaloProfile::plummer(0.5), SubhaloProfile::hernquist(1.0)] {
            let m = 3e8;
            let a = prof.scale_radius(m);
            for &r in &[1e-3 * a, 0.3 * a, a, 4.0 * a, 300.0 * a] {
                // central difference: truncation (h^2/6) Phi'''/Phi' ~ 1e-8 relative with
                // h = 1e-4 r, plus rounding ~1e-16 |Phi| / (h |Phi'|), large where the Plummer
                // core is flat
                let h = 1e-4 * r;
                // attraction = |dPhi/dr| = +dPhi/dr (Phi rises outwards)
                let fd = (prof.potential(m, r + h) - prof.potential(m, r - h)) / (2.0 * h);
                let f = prof.attraction(m, r);
                let tol = 1e-8 + 1e-15 * prof.potential(m, r).abs() / (h * f);
                assert!(
                    (f / fd - 1.0).abs() < tol,
                    "{:?} r/a = {}: {f:e} vs {fd:e}, tol {tol:e}",
                    prof.kind,
                    r / a
                );
            }
            // far away both are point masses
            let r = 1e6 * a;
            assert!((prof.potential(m, r) * r / (-G * m) - 1.0).abs() < 2e-6);
        }
        assert_eq!(SubhaloProfile::plummer(0.0).impulse_shape(0.0, 0.0), 0.0);
    }

    #[test]
    fn hernquist_shape_has_its_analytic_limits() {
        let a = 2.0;
        // b = a: h = 1/(3a) exactly
        assert!((hernquist_shape(a, a) * 3.0 * a - 1.0).abs() < 1e-15);
        // b >> a: h -> 1/b - (pi/2) a / b^2 + O(b^-3)
        let b = 1e6 * a;
        let h = hernquist_shape(b, a);
        assert!((h * b - (1.0 - std::f64::consts::FRAC_PI_2 * a / b)).abs() < 1e-11);
        // b -> 0: h ~ (b/a^2)(ln(2a/b) - 1), relative correction O((b/a)^2 ln)
        let b = 1e-7 * a;
        let h = hernquist_shape(b, a);
        let lim = b / (a * a) * ((2.0 * a / b).ln() - 1.0);
        assert!((h / lim - 1.0).abs() < 1e-12, "{h} vs {lim}");
        assert_eq!(hernquist_shape(0.0, a), 0.0);
        assert!(hernquist_shape(1e-300, a) > 0.0);
    }

    #[test]
    fn hernquist_shape_is_continuous_where_the_series_hands_over() {
        let a = 1.0;
        for &c in &[1.0 - HERNQUIST_SERIES_SWITCH, 1.0 + HERNQUIST_SERIES_SWITCH] {
            let b = a / c;
            let below = hernquist_shape(b * (1.0 - 1e-13), a);
            let above = hernquist_shape(b * (1.0 + 1e-13), a);
            assert!((below / above - 1.0).abs() < 1e-12, "c = {c}");
        }
    }

    #[test]
    fn impulse_scales_with_mass_and_inversely_with_size() {
        let p = SubhaloProfile::plummer(1.0);
        let h = SubhaloProfile::hernquist(1.0);
        let b = Vector3::new(0.3, -1.1, 0.4);
        for prof in [p, h] {
            // Delta v proportional to M at fixed r_s: (2GM/u) h(b; r_s), with r_s fixed by
            // holding r_s(M) fixed through f_s ~ M^-1/2.
            let m = 1e7;
            let fixed = |m: f64| SubhaloProfile {
                scale_radius_factor: (1e7 / m).sqrt(),
                ..prof
            };
            let dv1 = fixed(m).impulse(m, &b, 200.0);
            let dv2 = fixed(2.0 * m).impulse(2.0 * m, &b, 200.0);
            assert!((dv2 - 2.0 * dv1).norm() < 1e-14 * dv1.norm());
            // b and r_s scaled by k => Delta v / k
            let k = 3.7;
            let big = SubhaloProfile {
                scale_radius_factor: k,
                ..prof
            };
            let dvk = big.impulse(m, &(b * k), 200.0);
            assert!((dvk * k - prof.impulse(m, &b, 200.0)).norm() < 1e-14 * dv1.norm());
            // along b_hat, pulling the star towards the subhalo
            assert!(dv1.normalize().dot(&b.normalize()) > 1.0 - 1e-15);
        }
    }

    #[test]
    fn plummer_impact_integral_has_the_papers_constants() {
        // B_P = ln(b_max^2/kappa) - 1, kappa = r_8^2 1e-8 (paper: 27.15 Plummer, 28.02 Hernquist).
        let b_max: f64 = 210.0;
        let bp = |r8: f64| (b_max * b_max / (r8 * r8 * 1e-8)).ln() - 1.0;
        assert_eq!(format!("{:.2}", bp(1.62)), "27.15");
        assert_eq!(format!("{:.2}", bp(1.05)), "28.02");
        // The full B at 1e8 M_sun tends to the same limit: B(1e8) = B_P - ln(1e8) + O(r_s^2/b_max^2)
        for (r8, b_p) in [(1.62, bp(1.62)), (1.05, bp(1.05))] {
            let prof = SubhaloProfile {
                scale_radius_at_1e8: r8,
                ..SubhaloProfile::plummer(1.0)
            };
            let full = prof.impact_integral(1e8, b_max);
            let limit = b_p - 1e8f64.ln();
            let x2 = (r8 / b_max).powi(2);
            // full - limit = ln(1 + x^2) + x^2/(1 + x^2) ~ 2 x^2
            assert!(
                (full - limit - 2.0 * x2).abs() < 2.0 * x2 * x2,
                "{full} {limit}"
            );
            assert!((prof.impact_integral_large_b_max_limit(1e8, b_max) - limit).abs() < 1e-12);
        }
    }

    #[test]
    fn impact_integrals_match_direct_quadrature_of_b_h_squared() {
        for prof in [SubhaloProfile::plummer(1.0), SubhaloProfile::hernquist(1.0)] {
            for &(m, b_max) in &[
                (1e5, 210.0),
                (1e8, 210.0),
                (1e10, 210.0),
                (1e8, 0.3),
                (1e8, 1e-3),
            ] {
                let a = prof.scale_radius(m);
                let f = |b: f64| 2.0 * b * prof.impulse_shape(b, a).powi(2);
                // split at b = a where the integrand turns over
                let q = if b_max > a {
                    tanh_sinh(f, 0.0, a, 1e-17).value + tanh_sinh(f, a, b_max, 1e-15).value
                } else {
                    tanh_sinh(f, 0.0, b_max, 1e-17 * (b_max / a).powi(4)).value
                };
                let got = prof.impact_integral(m, b_max);
                assert!(
                    (got / q - 1.0).abs() < 1e-10,
                    "{:?} M = {m:e}, b_max = {b_max}: {got} vs {q}",
                    prof.kind
                );
            }
        }
    }

    #[test]
    fn hernquist_impact_integral_is_converged_in_its_panels() {
        // Same integral with panels of width 1/8 instead of 1/2: agreement to rounding.
        for &x_max in &[1e-2, 1.0, 50.0, 6.3e3, 6e4] {
            let t_hi = f64::ln(x_max);
            let t_lo = (1e-5f64).ln().min(t_hi - 12.0);
            let fine = gauss_legendre(
                |t| {
                    let x = t.exp();
                    2.0 * (x * hernquist_shape(x, 1.0)).powi(2)
                },
                t_lo - 6.0,
                t_hi,
                ((t_hi - t_lo + 6.0) * 8.0) as usize,
            );
            let got = hernquist_impact_integral(x_max);
            assert!(
                (got / fine - 1.0).abs() < 1e-13,
                "X = {x_max}: {got} vs {fine}"
            );
        }
    }

    #[test]
    fn hernquist_comparison_reports_exact_and_approximate_b() {
        let prof = SubhaloProfile::hernquist(1.0);
        let c = hernquist_impact_integral_comparison(&prof, 1e8, 210.0);
        assert!((c.scale_radius - 1.05).abs() < 1e-15);
        assert_eq!(c.exact, prof.impact_integral(1e8, 210.0));
        assert_eq!(
            c.plummer_approximation,
            SubhaloProfile {
                kind: ProfileKind::Plummer,
                ..prof
            }
            .impact_integral(1e8, 210.0)
        );
        // The Hernquist kick is weaker inside r_s (h ~ b ln b rather than b): B is smaller.
        assert!(c.relative_difference() < 0.0);
    }
}
