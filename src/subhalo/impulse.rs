//! The frame a subhalo's kick is taken in, and every form of the impulse beyond the star's own
//! straight-line impulse ([`ProfileKind::impulse`]): the Galactic centre's impact vector, the
//! tidal impulse (the star's minus the centre's from the same straight line, docs/design.md 2.4),
//! its e_phi component for the exact sampler, its in-plane shape F(b) . e_phi for the analytic
//! quadratures, and the Plummer closed forms of the sampler's hot loop (paper
//! `sec:single_subhalo`, docs/design.md 2.4 and 2.7). Each formula lives here once; the samplers,
//! the quadratures and the flyby orbits call it.
//!
//! Geometry: the subhalo passes the star on b_vec + u t (b_vec perpendicular to u); the star sits
//! at x from the Galactic centre, so the subhalo passes the centre on x + b_vec + u t, whose part
//! perpendicular to u is the centre's impact vector. In the Monte Carlo's local frame
//! x = r e_R and the kick is read along e_phi = (0, 1, 0).

use super::profile::{ProfileKind, SubhaloProfile};
use crate::math::geometry::perpendicular_basis;
use nalgebra::Vector3;

/// In which frame a star is kicked: one concept shared by the Monte Carlo (`[subhaloes] kick`),
/// the flyby orbits (`[flyby] frame`), the measured response table and every report.
///
/// - [`KickFrame::FixedCentre`]: the Galactic centre held fixed, as in the paper; the star's
///   kick is its own straight-line impulse, and orbits are integrated in the inertial frame.
/// - [`KickFrame::GalacticCentre`]: the rigid Galaxy accelerated by the subhalo, so that the
///   star feels the tidal kick, its impulse minus the Galactic centre's from the same straight
///   line; orbits feel a_sub(x) - a_sub(0).
///
/// The user sees two spellings, kept as they were: the Monte Carlo's ([`Self::as_kick_str`],
/// `"fixed_centre"` | `"tidal"`) and the orbits' ([`Self::as_frame_str`], `"inertial"` |
/// `"galactic_centre"`, also its serde encoding in the kick-response JSON).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KickFrame {
    /// The Galactic centre held fixed (the paper).
    #[default]
    #[serde(rename = "inertial")]
    FixedCentre,
    /// The Galactic centre accelerated by the subhalo: the tidal kick.
    #[serde(rename = "galactic_centre")]
    GalacticCentre,
}

impl KickFrame {
    /// The `[subhaloes] kick` spelling, also the runs' JSON and HDF5 value.
    pub fn as_kick_str(self) -> &'static str {
        match self {
            Self::FixedCentre => "fixed_centre",
            Self::GalacticCentre => "tidal",
        }
    }

    /// The `[flyby] frame` spelling, also the kick-response JSON and HDF5 group name.
    pub fn as_frame_str(self) -> &'static str {
        match self {
            Self::FixedCentre => "inertial",
            Self::GalacticCentre => "galactic_centre",
        }
    }

    /// The frame spelt `s` as a `[subhaloes] kick` value, None for any other string.
    pub fn from_kick_str(s: &str) -> Option<Self> {
        [Self::FixedCentre, Self::GalacticCentre]
            .into_iter()
            .find(|f| f.as_kick_str() == s)
    }

    /// The frame spelt `s` as a `[flyby] frame` value, None for any other string.
    pub fn from_frame_str(s: &str) -> Option<Self> {
        [Self::FixedCentre, Self::GalacticCentre]
            .into_iter()
            .find(|f| f.as_frame_str() == s)
    }
}

/// The part of `c` perpendicular to the unit vector `u_hat`: with c = x + b_vec, the Galactic
/// centre's impact vector (module docs), kpc.
#[inline]
pub fn centre_impact_vector(c: &Vector3<f64>, u_hat: &Vector3<f64>) -> Vector3<f64> {
    c - u_hat * c.dot(u_hat)
}

impl ProfileKind {
    /// The tidal impulse (km/s): the star's straight-line impulse minus the Galactic centre's
    /// (at the origin, the star at `x`) from the same line, both seeing the relative velocity `u`
    /// (km/s); `b_vec` (kpc) perpendicular to u from the star to the closest approach.
    pub fn tidal_impulse(
        self,
        mass: f64,
        r_s: f64,
        x: &Vector3<f64>,
        b_vec: &Vector3<f64>,
        u: &Vector3<f64>,
    ) -> Vector3<f64> {
        let u_norm = u.norm();
        let u_hat = u / u_norm;
        let c_perp = centre_impact_vector(&(x + b_vec), &u_hat);
        self.impulse(mass, r_s, b_vec, u_norm) - self.impulse(mass, r_s, &c_perp, u_norm)
    }

    /// The e_phi (y) component of the tidal kick's shape, h(b) b_vec.y / b - h(b_c) c_perp.y / b_c
    /// (1/kpc; Delta v = (2GM/u) times this), for the star's impact vector `b_vec` of length `b`
    /// and the centre's `c_perp` ([`centre_impact_vector`]), kpc.
    #[inline]
    pub fn tidal_shape_phi(
        self,
        r_s: f64,
        b_vec: &Vector3<f64>,
        b: f64,
        c_perp: &Vector3<f64>,
    ) -> f64 {
        let b_c = c_perp.norm();
        let star = self.impulse_shape(b, r_s) * b_vec.y / b;
        star - self.impulse_shape(b_c, r_s) * c_perp.y / b_c
    }
}

impl SubhaloProfile {
    /// r_s^2 / M = (f_s r_8)^2 / 1e8 M_sun (kpc^2/M_sun) for the Plummer profile, whose shape
    /// then has the closed forms below without a square root; None for Hernquist.
    pub fn plummer_core_per_mass(&self) -> Option<f64> {
        match self.kind {
            ProfileKind::Plummer => {
                Some((self.scale_radius_factor * self.scale_radius_at_1e8).powi(2) / 1e8)
            }
            ProfileKind::Hernquist => None,
        }
    }
}

/// The Plummer star's shape along the projection of e_phi for an impact point (p_x, p_y) of the
/// unit disc scaled by `b_max` (kpc): h(b) p_x / rho = b_max p_x / (b_max^2 rho^2 + r_s^2), with
/// `rho2` = rho^2 and `r_s2` = r_s^2 (kpc^2); 1/kpc.
#[inline]
pub fn plummer_star_shape(b_max: f64, px: f64, rho2: f64, r_s2: f64) -> f64 {
    b_max * px / (b_max * b_max * rho2 + r_s2)
}

/// The Plummer tidal shape's e_phi component over one common denominator,
/// b_y/(b^2 + r_s^2) - c_y/(|c_perp|^2 + r_s^2), with b^2 = b_max^2 rho^2 (`rho2` = rho^2) and
/// `r_s2` = r_s^2: h(rho)/rho = 1/(rho^2 + r_s^2) needs neither |b_c| nor a division by a length.
/// 1/kpc.
#[inline]
pub fn plummer_tidal_shape(
    b_y: f64,
    c_perp: &Vector3<f64>,
    b_max: f64,
    rho2: f64,
    r_s2: f64,
) -> f64 {
    let d_star = b_max * b_max * rho2 + r_s2;
    let d_centre = c_perp.norm_squared() + r_s2;
    (b_y * d_centre - c_perp.y * d_star) / (d_star * d_centre)
}

/// The tidal kick's shape in the plane perpendicular to u_hat, F(b) . e_phi =
/// [g(b) - g(b + d)] . e_phi with g(b) = h(|b|) b_hat, in the coordinates of
/// [`perpendicular_basis`]: e = (e_phi . p1, e_phi . p2) and d = (r e_R . p1, r e_R . p2) the
/// centre's offset from the star projected on the plane. The analytic tidal quadratures
/// integrate its square (and fourth power) over the disc.
#[derive(Clone, Copy, Debug)]
pub struct TidalPlane<'a> {
    profile: &'a SubhaloProfile,
    r_s: f64,
    e: (f64, f64),
    d: (f64, f64),
}

impl<'a> TidalPlane<'a> {
    /// The plane of a subhalo of `mass` (M_sun) moving along `u_hat`, the star at `radius` (kpc)
    /// from the Galactic centre. e_phi . p = p.y and (r e_R) . p = r p.x exactly.
    pub fn new(profile: &'a SubhaloProfile, mass: f64, u_hat: &Vector3<f64>, radius: f64) -> Self {
        let (p1, p2) = perpendicular_basis(u_hat);
        Self {
            profile,
            r_s: profile.scale_radius(mass),
            e: (p1.y, p2.y),
            d: (radius * p1.x, radius * p2.x),
        }
    }

    /// r_s(M), kpc.
    pub fn scale_radius(&self) -> f64 {
        self.r_s
    }

    /// d, the Galactic centre's offset in the plane (kpc): its impulse point is at b = -d.
    pub fn centre_offset(&self) -> (f64, f64) {
        self.d
    }

    /// g(b) . e_phi, the star's own impulse shape along e_phi at b = (bx, by) (kpc), 1/kpc;
    /// 0 at b = 0 (head-on).
    #[inline]
    pub fn star(&self, bx: f64, by: f64) -> f64 {
        let b = (bx * bx + by * by).sqrt();
        if b == 0.0 {
            return 0.0;
        }
        self.profile.impulse_shape(b, self.r_s) * (bx * self.e.0 + by * self.e.1) / b
    }

    /// F(b) . e_phi = g(b) . e_phi - g(b + d) . e_phi, the tidal shape, 1/kpc.
    #[inline]
    pub fn tidal(&self, bx: f64, by: f64) -> f64 {
        self.star(bx, by) - self.star(bx + self.d.0, by + self.d.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::G;

    #[test]
    fn kick_and_frame_spellings_round_trip() {
        for f in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            assert_eq!(KickFrame::from_kick_str(f.as_kick_str()), Some(f));
            assert_eq!(KickFrame::from_frame_str(f.as_frame_str()), Some(f));
        }
        assert_eq!(KickFrame::from_kick_str("inertial"), None);
        assert_eq!(KickFrame::from_frame_str("tidal"), None);
    }

    #[test]
    fn serde_encoding_is_the_frame_spelling() {
        // the kick-response JSON wrote the orbits' frame enum as "inertial" / "galactic_centre"
        for f in [KickFrame::FixedCentre, KickFrame::GalacticCentre] {
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", f.as_frame_str()));
            assert_eq!(serde_json::from_str::<KickFrame>(&json).unwrap(), f);
        }
    }

    #[test]
    fn tidal_impulse_vanishes_when_the_centre_sits_on_the_star() {
        let (m, r_s) = (1e8, 0.5);
        let b_vec = Vector3::new(0.3, 0.4, 0.0);
        let u = Vector3::new(0.0, 0.0, 200.0);
        let dv = ProfileKind::Plummer.tidal_impulse(m, r_s, &Vector3::zeros(), &b_vec, &u);
        assert_eq!(dv, Vector3::zeros());
    }

    #[test]
    fn plummer_closed_forms_agree_with_the_general_shapes() {
        let p = SubhaloProfile::plummer(1.0);
        let (m, b_max, r) = (3e7, 2.0, 8.0);
        let r_s2 = p.plummer_core_per_mass().unwrap() * m;
        assert!((r_s2 - p.scale_radius(m).powi(2)).abs() < 1e-14 * r_s2);
        let r_s = r_s2.sqrt();
        let u_hat = Vector3::new(0.3, -0.8, 0.52).normalize();
        let (e1, e2) = perpendicular_basis(&u_hat);
        for &(px, py) in &[(0.3, -0.4), (-0.9, 0.1), (0.05, 0.02)] {
            let rho2: f64 = px * px + py * py;
            let b = b_max * rho2.sqrt();
            let star = p.impulse_shape(b, r_s) * px / rho2.sqrt();
            let closed = plummer_star_shape(b_max, px, rho2, r_s2);
            assert!(
                (closed - star).abs() < 1e-13 * star.abs(),
                "{closed} {star}"
            );
            let b_vec = (e1 * px + e2 * py) * b_max;
            let c_perp = centre_impact_vector(&(b_vec + Vector3::new(r, 0.0, 0.0)), &u_hat);
            let general = ProfileKind::Plummer.tidal_shape_phi(r_s, &b_vec, b, &c_perp);
            let closed = plummer_tidal_shape(b_vec.y, &c_perp, b_max, rho2, r_s2);
            assert!(
                (closed - general).abs() < 1e-12 * general.abs(),
                "{closed} {general}"
            );
            // the 3-D tidal impulse's e_phi component is (2GM/u) times the same shape
            let u = u_hat * 150.0;
            let dv =
                ProfileKind::Plummer.tidal_impulse(m, r_s, &Vector3::new(r, 0.0, 0.0), &b_vec, &u);
            let want = 2.0 * G * m / 150.0 * general;
            assert!((dv.y - want).abs() < 1e-12 * want.abs(), "{} {want}", dv.y);
        }
    }

    #[test]
    fn tidal_plane_is_the_in_plane_form_of_the_tidal_shape() {
        let p = SubhaloProfile::hernquist(1.0);
        let (m, r) = (1e8, 8.0);
        let u_hat = Vector3::new(-0.2, -0.9, 0.38).normalize();
        let plane = TidalPlane::new(&p, m, &u_hat, r);
        let (e1, e2) = perpendicular_basis(&u_hat);
        let r_s = p.scale_radius(m);
        for &(bx, by) in &[(0.7, -0.2), (-1.5, 2.5), (0.01, 0.3)] {
            let b_vec = e1 * bx + e2 * by;
            let c_perp = centre_impact_vector(&(b_vec + Vector3::new(r, 0.0, 0.0)), &u_hat);
            let want = ProfileKind::Hernquist.tidal_shape_phi(r_s, &b_vec, b_vec.norm(), &c_perp);
            let got = plane.tidal(bx, by);
            assert!(
                (got - want).abs() < 1e-12 * want.abs().max(1e-3),
                "{got} {want}"
            );
        }
        assert_eq!(plane.star(0.0, 0.0), 0.0);
    }
}
