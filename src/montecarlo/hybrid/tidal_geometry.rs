//! The tidal kick shape and its ring and disc moments, for the weak quadrature.

use super::{gl_nodes, log_nodes};
use crate::subhalo::SubhaloProfile;
use crate::subhalo::impulse::TidalPlane;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// The tidal kick shape F(b) . e_phi = [g(b) - g(b + d)] . e_phi in the plane perpendicular to
/// u_hat (coordinates in the basis of `math::geometry::perpendicular_basis`; the shape itself is `subhalo::impulse::TidalPlane`).
pub(super) struct TidalGeometry<'a> {
    plane: TidalPlane<'a>,
    r_s: f64,
    d: (f64, f64),
}

impl<'a> TidalGeometry<'a> {
    pub(super) fn new(
        profile: &'a SubhaloProfile,
        mass: f64,
        u_hat: &Vector3<f64>,
        radius: f64,
    ) -> Self {
        let plane = TidalPlane::new(profile, mass, u_hat, radius);
        Self {
            plane,
            r_s: plane.scale_radius(),
            d: plane.centre_offset(),
        }
    }

    fn f(&self, bx: f64, by: f64) -> f64 {
        self.plane.tidal(bx, by)
    }

    /// integral_0^{2 pi} (F . e)^2 and ^4 dpsi at |b| = rho >= 2r: 64-point trapezoid (periodic,
    /// analytic integrand, |d|/rho <= 1/2: converged to rounding).
    pub(super) fn ring_moments(&self, rho: f64) -> (f64, f64) {
        const N: usize = 64;
        let (mut s2, mut s4) = (0.0, 0.0);
        for k in 0..N {
            let psi = 2.0 * PI * k as f64 / N as f64;
            let f = self.f(rho * psi.cos(), rho * psi.sin());
            let f2 = f * f;
            s2 += f2;
            s4 += f2 * f2;
        }
        let w = 2.0 * PI / N as f64;
        (s2 * w, s4 * w)
    }

    /// integral over |b| < b_max of (F . e)^2 and ^4: the split polar quadrature of
    /// `tidal::geometric_factor` at its STANDARD resolution (8 nodes, 3 e-folds per radial panel,
    /// one angular panel per half side), extended to the fourth power.
    pub(super) fn disc_moments(&self, b_max: f64) -> (f64, f64) {
        let r_s = self.r_s;
        let rho_min = 1e-3 * r_s;
        let radial = |rho_max: f64, ox: f64, oy: f64, c: f64, s: f64| -> (f64, f64) {
            let (mut a2, mut a4) = (0.0, 0.0);
            for (rho, w) in log_nodes(8, 3.0, rho_min, rho_max) {
                let f = self.f(ox + rho * c, oy + rho * s);
                let f2 = f * f;
                a2 += w * rho * f2;
                a4 += w * rho * f2 * f2;
            }
            (a2, a4)
        };
        let dn = (self.d.0 * self.d.0 + self.d.1 * self.d.1).sqrt();
        if dn < 1e-9 * r_s {
            return (0.0, 0.0);
        }
        if dn < r_s {
            let (mut g2, mut g4) = (0.0, 0.0);
            for (psi, w) in gl_nodes(8, 4, 0.0, 2.0 * PI) {
                let (a2, a4) = radial(b_max, 0.0, 0.0, psi.cos(), psi.sin());
                g2 += w * a2;
                g4 += w * a4;
            }
            return (g2, g4);
        }
        let front = gl_nodes(8, 1, -0.5 * PI, 0.5 * PI);
        let back = gl_nodes(8, 1, 0.5 * PI, 1.5 * PI);
        let half = |ox: f64, oy: f64, towards: f64| -> (f64, f64) {
            let (mut g2, mut g4) = (0.0, 0.0);
            for &(psi, w) in front.iter().chain(back.iter()) {
                let (c, s) = ((psi + towards).cos(), (psi + towards).sin());
                let rho_max = if psi.cos() > 0.0 {
                    (0.5 * dn / psi.cos()).min(b_max)
                } else {
                    b_max
                };
                let (a2, a4) = radial(rho_max, ox, oy, c, s);
                g2 += w * a2;
                g4 += w * a4;
            }
            (g2, g4)
        };
        let towards_centre = (-self.d.1).atan2(-self.d.0);
        let (s2, s4) = half(0.0, 0.0, towards_centre);
        let (c2, c4) = half(-self.d.0, -self.d.1, self.d.1.atan2(self.d.0));
        (s2 + c2, s4 + c4)
    }
}
