//! Three-dimensional, possibly time-dependent potentials for test-particle orbits, in the
//! inertial Galactic frame with the Galactic centre fixed at the origin (docs/design.md 2.6).
//! Positions kpc, times kpc/(km/s), potentials (km/s)^2, accelerations (km/s)^2/kpc.

use crate::galaxy::{AnalyticBar, CoredLogHalo};
use crate::subhalo::ProfileKind;
use nalgebra::Vector3;

use super::ferrers::FerrersBar;

/// A potential Phi(x, t) and its acceleration -grad Phi.
pub trait Potential {
    /// Phi(x, t), (km/s)^2.
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64;
    /// -grad Phi(x, t), (km/s)^2/kpc.
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64>;
}

/// The spherical cored logarithmic halo (paper eq. `logarithmic`) with r the spherical radius.
impl Potential for CoredLogHalo {
    fn potential(&self, x: &Vector3<f64>, _t: f64) -> f64 {
        CoredLogHalo::potential(self, x.norm())
    }
    fn acceleration(&self, x: &Vector3<f64>, _t: f64) -> Vector3<f64> {
        -self.v0 * self.v0 / (x.norm_squared() + self.r_core * self.r_core) * x
    }
}

/// Position in the frame rotating with the bar (major axis along x'), given the bar angle.
#[inline]
pub(crate) fn to_bar_frame(x: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let (s, c) = angle.sin_cos();
    Vector3::new(c * x.x + s * x.y, -s * x.x + c * x.y, x.z)
}

/// A vector in the bar frame back to the inertial frame.
#[inline]
pub(crate) fn from_bar_frame(v: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let (s, c) = angle.sin_cos();
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// The analytic bar of docs/design.md 2.1 extended to 3-D as
/// Phi = Phi_b(r) sin^2(theta) cos[2(phi - Omega_p t)] T(z), r spherical,
/// = -C (x'^2 - y'^2) T(z) / (r + r_b)^5 in the bar frame, since Phi_b(r) = -C r^2/(r + r_b)^5.
/// The sin^2(theta) = R^2/r^2 factor (as in Dehnen 2000, AJ 119, 800, and Chiba, Friske &
/// Schoenrich 2021) makes it smooth on the z axis and equals the paper's form in the plane.
/// T(z) = exp(-z^2 / (2 z_b^2)) is the optional vertical taper (1 without one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticBar3d {
    pub bar: AnalyticBar,
    /// z_b in kpc, or None for no taper.
    pub taper: Option<f64>,
    coefficient: f64,
}

impl AnalyticBar3d {
    pub fn new(bar: AnalyticBar, taper: Option<f64>) -> Self {
        let rb = bar.scale_length;
        let coefficient = -bar.radial_amplitude(1.0) * (1.0 + rb).powi(5);
        Self {
            bar,
            taper,
            coefficient,
        }
    }

    fn taper_factor(&self, z: f64) -> f64 {
        self.taper
            .map_or(1.0, |zb| (-0.5 * z * z / (zb * zb)).exp())
    }
}

impl Potential for AnalyticBar3d {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        let xb = to_bar_frame(x, self.bar.pattern_speed * t);
        let r = xb.norm();
        let q = xb.x * xb.x - xb.y * xb.y;
        -self.coefficient * q * self.taper_factor(xb.z) / (r + self.bar.scale_length).powi(5)
    }

    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        let angle = self.bar.pattern_speed * t;
        let xb = to_bar_frame(x, angle);
        let r = xb.norm();
        if r == 0.0 {
            return Vector3::zeros();
        }
        let s = r + self.bar.scale_length;
        let g = -self.coefficient / s.powi(5);
        let dg_over_r = 5.0 * self.coefficient / (s.powi(6) * r);
        let q = xb.x * xb.x - xb.y * xb.y;
        let taper = self.taper_factor(xb.z);
        let dtaper = self.taper.map_or(0.0, |zb| -xb.z / (zb * zb) * taper);
        let grad = Vector3::new(
            taper * (2.0 * xb.x * g + q * dg_over_r * xb.x),
            taper * (-2.0 * xb.y * g + q * dg_over_r * xb.y),
            q * (dg_over_r * xb.z * taper + g * dtaper),
        );
        -from_bar_frame(&grad, angle)
    }
}

/// The bar of a 3-D orbit: none, the analytic bar, or a Ferrers bar.
#[derive(Clone, Debug, PartialEq)]
pub enum Bar3d {
    None,
    Analytic(AnalyticBar3d),
    Ferrers(FerrersBar),
}

impl Bar3d {
    /// Omega_p in km/s/kpc (0 without a bar).
    pub fn pattern_speed(&self) -> f64 {
        match self {
            Bar3d::None => 0.0,
            Bar3d::Analytic(b) => b.bar.pattern_speed,
            Bar3d::Ferrers(b) => b.pattern_speed,
        }
    }
}

impl Potential for Bar3d {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        match self {
            Bar3d::None => 0.0,
            Bar3d::Analytic(b) => b.potential(x, t),
            Bar3d::Ferrers(b) => b.potential(x, t),
        }
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        match self {
            Bar3d::None => Vector3::zeros(),
            Bar3d::Analytic(b) => b.acceleration(x, t),
            Bar3d::Ferrers(b) => b.acceleration(x, t),
        }
    }
}

/// The host Galaxy: the cored log halo plus a bar rotating at Omega_p about z.
#[derive(Clone, Debug, PartialEq)]
pub struct HostGalaxy {
    pub halo: CoredLogHalo,
    pub bar: Bar3d,
}

impl HostGalaxy {
    /// The Jacobi integral E_J = v^2/2 + Phi(x, t) - Omega_p L_z, (km/s)^2: conserved in the
    /// host alone, since its potential is steady in the frame rotating at Omega_p.
    pub fn jacobi(&self, x: &Vector3<f64>, v: &Vector3<f64>, t: f64) -> f64 {
        let lz = x.x * v.y - x.y * v.x;
        0.5 * v.norm_squared() + self.potential(x, t) - self.bar.pattern_speed() * lz
    }
}

impl Potential for HostGalaxy {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        Potential::potential(&self.halo, x, t) + self.bar.potential(x, t)
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        Potential::acceleration(&self.halo, x, t) + self.bar.acceleration(x, t)
    }
}

/// A subhalo moving on a straight line x_sh(t) = x_enc + w (t - t_enc) through the Galaxy,
/// with a Plummer (Phi = -GM/sqrt(d^2 + r_s^2)) or Hernquist (Phi = -GM/(d + r_s)) profile
/// (paper eq. `eq:plummer`, Appendix A). Mass M_sun, r_s kpc, w km/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingSubhalo {
    pub kind: ProfileKind,
    pub mass: f64,
    pub scale_radius: f64,
    /// Position at t_enc, kpc.
    pub position_at_encounter: Vector3<f64>,
    /// Galactic-frame velocity w, km/s.
    pub velocity: Vector3<f64>,
    /// t_enc, internal time.
    pub encounter_time: f64,
}

impl MovingSubhalo {
    pub fn position(&self, t: f64) -> Vector3<f64> {
        self.position_at_encounter + self.velocity * (t - self.encounter_time)
    }
}

/// The profile's own potential and acceleration ([`ProfileKind::potential`],
/// [`ProfileKind::acceleration`]) about the subhalo's position at t.
impl Potential for MovingSubhalo {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        let d = (x - self.position(t)).norm();
        self.kind.potential(self.mass, self.scale_radius, d)
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.kind
            .acceleration(self.mass, self.scale_radius, &(x - self.position(t)))
    }
}

/// A perturber seen from the Galactic centre held as the origin of a rigid, freely falling
/// Galaxy (the frame of the `tidal` kick, docs/design.md 2.4 and 2.7): the star feels the perturber's
/// acceleration minus the perturber's acceleration at the centre, a(x, t) - a(0, t), the tidal
/// field plus the inertial force of the accelerated frame. Its potential is
/// Phi(x, t) - Phi(0, t) + x . a(0, t), whose gradient gives exactly that; the subtraction of
/// Phi(0, t) only keeps the potential small far from the perturber.
#[derive(Clone, Debug, PartialEq)]
pub struct CentreFrame<P>(pub P);

impl<P: Potential> Potential for CentreFrame<P> {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        let origin = Vector3::zeros();
        self.0.potential(x, t) - self.0.potential(&origin, t)
            + x.dot(&self.0.acceleration(&origin, t))
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.0.acceleration(x, t) - self.0.acceleration(&Vector3::zeros(), t)
    }
}

/// How a [`Switched`] potential's strength falls from 1 to 0 over its taper, s in (0, 1) the
/// distance into the taper as a fraction of its length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taper {
    /// cos^2(pi s / 2): its second derivative jumps at both ends of the taper. The kick
    /// response measures one flyby with it (`orbit::kick_response`), and its shipped table
    /// was measured with it, so it stays.
    CosSquared,
    /// The C-infinity step 1 - S(s), S(s) = 1/(1 + exp(1/s - 1/(1 - s))): every derivative
    /// is continuous at both ends, which matters where a star meets thousands of tapers (the
    /// orbit ensemble, `montecarlo::orbits`).
    Smooth,
}

impl Taper {
    /// The strength `into` the taper of length `length` (0 < into < length). Each form keeps
    /// the order of operations it was measured with, so its results stay bit for bit the same
    /// (the kick response's shipped table depends on the cos^2 form's).
    #[inline]
    pub fn factor(self, into: f64, length: f64) -> f64 {
        match self {
            Taper::CosSquared => (0.5 * std::f64::consts::PI * into / length).cos().powi(2),
            Taper::Smooth => {
                let s = into / length;
                1.0 - 1.0 / (1.0 + (1.0 / s - 1.0 / (1.0 - s)).exp())
            }
        }
    }
}

/// A potential switched on and off smoothly about `centre`: full strength for
/// |t - centre| <= `full`, the taper to zero over `full` < |t - centre| < `zero`, nothing
/// beyond. Symmetric about `centre`, so a straight line's parallel force has no impulse, as on
/// the infinite line; smooth, so switching a distant, slowly moving subhalo on and off does not
/// itself kick the star (an abrupt switch does, by up to ~100 times the impulse's mean square in
/// the kick response's slowest cells).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switched<P> {
    pub inner: P,
    pub centre: f64,
    pub full: f64,
    pub zero: f64,
    pub taper: Taper,
}

impl<P> Switched<P> {
    /// The switch's factor at t, in [0, 1].
    #[inline]
    pub fn factor(&self, t: f64) -> f64 {
        let d = (t - self.centre).abs();
        if d <= self.full {
            1.0
        } else if d >= self.zero {
            0.0
        } else {
            self.taper.factor(d - self.full, self.zero - self.full)
        }
    }

    /// The end of the window: the force is 0 from then on.
    pub fn end(&self) -> f64 {
        self.centre + self.zero
    }
}

impl<P: Potential> Potential for Switched<P> {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        let f = self.factor(t);
        if f == 0.0 {
            0.0
        } else {
            f * self.inner.potential(x, t)
        }
    }
    #[inline]
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        let f = self.factor(t);
        if f == 0.0 {
            Vector3::zeros()
        } else {
            f * self.inner.acceleration(x, t)
        }
    }
}

/// The sum of two potentials.
#[derive(Clone, Debug, PartialEq)]
pub struct Sum<A, B>(pub A, pub B);

impl<A: Potential, B: Potential> Potential for Sum<A, B> {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        self.0.potential(x, t) + self.1.potential(x, t)
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.0.acceleration(x, t) + self.1.acceleration(x, t)
    }
}

impl<P: Potential> Potential for Option<P> {
    fn potential(&self, x: &Vector3<f64>, t: f64) -> f64 {
        self.as_ref().map_or(0.0, |p| p.potential(x, t))
    }
    fn acceleration(&self, x: &Vector3<f64>, t: f64) -> Vector3<f64> {
        self.as_ref()
            .map_or_else(Vector3::zeros, |p| p.acceleration(x, t))
    }
}

/// The right-hand side (x, v)' = (v, a(x, t)) of an orbit in `potential`, state (x, v).
pub fn equations_of_motion<P: Potential + ?Sized>(
    potential: &P,
) -> impl Fn(f64, &[f64; 6]) -> [f64; 6] + '_ {
    move |t, y| {
        let a = potential.acceleration(&Vector3::new(y[0], y[1], y[2]), t);
        [y[3], y[4], y[5], a.x, a.y, a.z]
    }
}
