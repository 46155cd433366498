//! The Ferrers (n = 2) bar: a triaxial inhomogeneous ellipsoid of density
//! rho = rho_c (1 - m^2)^2 for m < 1 (zero outside), m^2 = x^2/a1^2 + y^2/a2^2 + z^2/a3^2,
//! rotating rigidly at Omega_p about z with its major axis along x at t = 0.
//!
//! Potential and forces from the ellipsoidal-shell integrals (Binney & Tremaine 2008,
//! "Galactic Dynamics", 2nd ed., sec. 2.5.2, eq. 2.140; Pfenniger 1984, A&A 134, 373, eqs. 3-5):
//!
//! Phi(x) = -pi G a1 a2 a3 rho_c / (n + 1) * int_lambda^inf [1 - m^2(u)]^(n+1) du / Delta(u),
//! F_i(x) = -2 pi G a1 a2 a3 rho_c x_i * int_lambda^inf [1 - m^2(u)]^n du / ((a_i^2 + u) Delta(u)),
//!
//! with m^2(u) = sum_i x_i^2 / (a_i^2 + u), Delta(u) = prod_i sqrt(a_i^2 + u), lambda = 0 inside
//! the bar and the root of m^2(lambda) = 1 outside. The force is the exact derivative of the
//! potential (the boundary term vanishes because the integrand is zero at u = lambda). The mass
//! is M = 32 pi a1 a2 a3 rho_c / 105 for n = 2.
//!
//! Numerics. With a3 the smallest axis, the substitution a3^2 + u = (a3^2 + lambda)/s^2 maps
//! [lambda, inf) onto s in (0, 1] and turns both integrands into smooth rational functions of s,
//! du/Delta = 2 sqrt(A) ds / sqrt((A + d1 s^2)(A + d2 s^2)), A = a3^2 + lambda, d_i = a_i^2 - a3^2,
//! whose singularities lie off the real axis at s = +-i sqrt(A/d_i) (on [0, 1] the worst case,
//! inside a bar with a3/a1 = 1/3.5, still gives Gauss-Legendre a convergence factor ~ 2.2 per
//! node). A fixed Gauss-Legendre rule of [`FERRERS_NODES`] nodes then gives the integrals to
//! ~1e-14 relative; inside the bar (lambda = 0, nodes fixed) the computed force is the exact
//! gradient of the computed potential, so energy and Jacobi conservation are not limited by the
//! quadrature. lambda is found by Newton's method from the left (f is convex and decreasing).

use super::potential::{Potential, from_bar_frame, to_bar_frame};
use crate::units::G;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Gauss-Legendre nodes of the shell integrals (see the module docs for the accuracy).
pub const FERRERS_NODES: usize = 24;

/// Quadrature nodes are processed in blocks of this many independent lanes (the compiler turns
/// each block into vector divisions and square roots instead of a serial chain).
const LANES: usize = 4;

/// Why a Ferrers bar cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FerrersError {
    #[error(
        "Ferrers bar needs mass > 0, semi-major axis > 0 and axis ratios 0 < c/a <= b/a <= 1 (got M = {mass}, a = {a}, b/a = {q_y}, c/a = {q_z})"
    )]
    BadParameters {
        mass: f64,
        a: f64,
        q_y: f64,
        q_z: f64,
    },
}

/// A rotating Ferrers n = 2 bar. Mass M_sun, semi-axes kpc, Omega_p km/s/kpc.
#[derive(Clone, Debug, PartialEq)]
pub struct FerrersBar {
    pub mass: f64,
    /// a1 >= a2 >= a3, kpc.
    pub semi_axes: [f64; 3],
    pub pattern_speed: f64,
    central_density: f64,
    /// s_k^2 and w_k of the rule on [0, 1], in blocks of [`LANES`] (padded with w = 0), so the
    /// node loop runs as independent SIMD lanes.
    nodes: Vec<([f64; LANES], [f64; LANES])>,
}

impl FerrersBar {
    /// A bar of `mass` with semi-major axis `a` and axis ratios b/a = `q_y`, c/a = `q_z`.
    pub fn new(
        mass: f64,
        a: f64,
        q_y: f64,
        q_z: f64,
        pattern_speed: f64,
    ) -> Result<Self, FerrersError> {
        let ok = mass.is_finite()
            && mass > 0.0
            && a.is_finite()
            && a > 0.0
            && q_z > 0.0
            && q_z <= q_y
            && q_y <= 1.0;
        if !ok {
            return Err(FerrersError::BadParameters { mass, a, q_y, q_z });
        }
        let semi_axes = [a, a * q_y, a * q_z];
        let central_density = 105.0 * mass / (32.0 * PI * semi_axes.iter().product::<f64>());
        Ok(Self {
            mass,
            semi_axes,
            pattern_speed,
            central_density,
            nodes: Vec::new(),
        }
        .with_quadrature_nodes(FERRERS_NODES))
    }

    /// The same bar with an n-node Gauss-Legendre rule for the shell integrals (for
    /// convergence checks; the default is [`FERRERS_NODES`]).
    pub fn with_quadrature_nodes(mut self, n: usize) -> Self {
        let pairs: Vec<(f64, f64)> = crate::math::gauss::rule(n)
            .iter()
            .map(|&(x, w)| ((0.5 * (x + 1.0)).powi(2), 0.5 * w))
            .collect();
        self.nodes = pairs
            .chunks(LANES)
            .map(|chunk| {
                let (mut s2, mut w) = ([0.0; LANES], [0.0; LANES]);
                for (l, &(a, b)) in chunk.iter().enumerate() {
                    s2[l] = a;
                    w[l] = b;
                }
                (s2, w)
            })
            .collect();
        self
    }

    /// rho_c = 105 M / (32 pi a1 a2 a3), M_sun/kpc^3.
    pub fn central_density(&self) -> f64 {
        self.central_density
    }

    /// m^2 = sum x_i^2 / a_i^2 in the bar frame.
    fn m_squared(&self, xb: &Vector3<f64>) -> f64 {
        let [a1, a2, a3] = self.semi_axes;
        (xb.x / a1).powi(2) + (xb.y / a2).powi(2) + (xb.z / a3).powi(2)
    }

    /// Density at a bar-frame position, M_sun/kpc^3.
    pub fn density_in_bar_frame(&self, xb: &Vector3<f64>) -> f64 {
        let m2 = self.m_squared(xb);
        if m2 >= 1.0 {
            0.0
        } else {
            self.central_density * (1.0 - m2).powi(2)
        }
    }

    /// lambda: 0 inside, else the root of sum x_i^2/(a_i^2 + lambda) = 1.
    fn lambda(&self, xb: &Vector3<f64>) -> f64 {
        if self.m_squared(xb) <= 1.0 {
            return 0.0;
        }
        let x2 = [xb.x * xb.x, xb.y * xb.y, xb.z * xb.z];
        let a2: [f64; 3] = self.semi_axes.map(|a| a * a);
        // f(lambda) = sum x_i^2/(a_i^2 + lambda) - 1 is convex and decreasing with its root in
        // [max(0, r^2 - a1^2), r^2 - a3^2]. Start from the far-field expansion
        // lambda ~ r^2 - sum x_i^2 a_i^2 / r^2 (exact to O(a^4/r^2)), clamped into the bracket;
        // a Newton step from the right lands left of the root (convexity), after which Newton
        // converges monotonically. Far from the bar this takes 2-3 steps.
        let r2: f64 = x2.iter().sum();
        let lo = (r2 - a2[0]).max(0.0);
        let hi = r2 - a2[2];
        let guess = r2 - (x2[0] * a2[0] + x2[1] * a2[1] + x2[2] * a2[2]) / r2;
        let mut lam = guess.clamp(lo, hi);
        for _ in 0..100 {
            let (mut f, mut df) = (-1.0, 0.0);
            for i in 0..3 {
                let inv = 1.0 / (a2[i] + lam);
                f += x2[i] * inv;
                df -= x2[i] * inv * inv;
            }
            let step = -f / df;
            lam = (lam + step).max(lo);
            // Quadratic convergence: after a step of 1e-10 relative the error is ~1e-20, far
            // below rounding (a tighter test could loop forever on rounding noise).
            if step.abs() <= 1e-10 * (lam + a2[2]) {
                break;
            }
        }
        lam
    }

    /// Quadrature of the shell integrals at a bar-frame position: returns
    /// (int (1-m^2)^3 du/Delta, [int (1-m^2)^2 du/((a_i^2+u) Delta)]_i), kpc^-1 and kpc^-3.
    #[inline]
    fn shell_integrals<const WITH_POTENTIAL: bool>(&self, xb: &Vector3<f64>) -> (f64, [f64; 3]) {
        let lam = self.lambda(xb);
        let [a1, a2, a3] = self.semi_axes;
        let big_a = a3 * a3 + lam;
        let d1 = a1 * a1 - a3 * a3;
        let d2 = a2 * a2 - a3 * a3;
        let sqrt_a2 = 2.0 * big_a.sqrt();
        let (x2, y2, z2) = (xb.x * xb.x, xb.y * xb.y, xb.z * xb.z);
        let inv_a = 1.0 / big_a;
        let (mut pot, mut fx, mut fy, mut fz) =
            ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (s2v, wv) in &self.nodes {
            for l in 0..LANES {
                let (s2, w) = (s2v[l], wv[l]);
                // One division and one square root per node: 1/(e1 e2) gives p1, p2 and the
                // Jacobian.
                let (e1, e2) = (big_a + d1 * s2, big_a + d2 * s2);
                let inv = 1.0 / (e1 * e2);
                let (p1, p2) = (e2 * inv, e1 * inv);
                let jac = w * sqrt_a2 * inv.sqrt();
                let q = 1.0 - s2 * (x2 * p1 + y2 * p2 + z2 * inv_a);
                let q2 = q * q;
                if WITH_POTENTIAL {
                    pot[l] += jac * q2 * q;
                }
                let c = jac * q2 * s2;
                fx[l] += c * p1;
                fy[l] += c * p2;
                fz[l] += c * inv_a;
            }
        }
        let sum = |v: [f64; LANES]| v.iter().sum::<f64>();
        let (pot, fx, fy, fz) = (sum(pot), sum(fx), sum(fy), sum(fz));
        (pot, [fx, fy, fz])
    }

    /// Potential at a bar-frame position, (km/s)^2.
    pub fn potential_in_bar_frame(&self, xb: &Vector3<f64>) -> f64 {
        let abc: f64 = self.semi_axes.iter().product();
        let (pot, _) = self.shell_integrals::<true>(xb);
        -PI * G * abc * self.central_density / 3.0 * pot
    }

    /// Force per unit mass at a bar-frame position, (km/s)^2/kpc.
    pub fn force_in_bar_frame(&self, xb: &Vector3<f64>) -> Vector3<f64> {
        let abc: f64 = self.semi_axes.iter().product();
        let (_, w) = self.shell_integrals::<false>(xb);
        let k = -2.0 * PI * G * abc * self.central_density;
        Vector3::new(k * xb.x * w[0], k * xb.y * w[1], k * xb.z * w[2])
    }
}

impl Potential for FerrersBar {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        self.potential_in_bar_frame(&to_bar_frame(x, self.pattern_speed * t))
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        let angle = self.pattern_speed * t;
        from_bar_frame(&self.force_in_bar_frame(&to_bar_frame(x, angle)), angle)
    }
}
