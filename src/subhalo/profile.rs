//! Subhalo density profiles and their straight-line impulses (paper eqs. `eq:plummer`,
//! `eq:scale_radius`, Appendix A; DESIGN.md 2.3).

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

/// A profile and its mass-size relation r_s(M) = f_s r_8 (M / 1e8 M_sun)^(1/2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubhaloProfile {
    pub kind: ProfileKind,
    /// r_8, kpc: 1.62 for Plummer, 1.05 for Hernquist (paper).
    pub scale_radius_at_1e8: f64,
    /// f_s, the paper's concentration factor.
    pub scale_radius_factor: f64,
}

impl SubhaloProfile {
    /// r_s(M) in kpc.
    pub fn scale_radius(&self, mass: f64) -> f64 {
        todo!("H1 {mass}")
    }

    /// Potential of a subhalo of `mass` (M_sun) at distance r (kpc), (km/s)^2.
    pub fn potential(&self, mass: f64, r: f64) -> f64 {
        todo!("H1 {mass}{r}")
    }

    /// Magnitude of the attraction at distance r, -dPhi/dr > 0, (km/s)^2/kpc.
    pub fn attraction(&self, mass: f64, r: f64) -> f64 {
        todo!("H1 {mass}{r}")
    }

    /// The dimensionless-shape factor h(b; r_s) (1/kpc) of the straight-line impulse
    /// Delta v = (2 G M / u) h(b) b_hat. Plummer: h = b/(b^2 + r_s^2); Hernquist: exact
    /// (derived in the doc of the implementation). Must be fast: it is in the Monte Carlo's hot loop.
    pub fn impulse_shape(&self, b: f64, r_s: f64) -> f64 {
        todo!("H1 {b}{r_s}")
    }

    /// Delta v (km/s) on a star at rest from a subhalo of `mass` passing on the straight line
    /// b_vec + u_vec t (b_vec perpendicular to u_vec; kpc, km/s): (2GM/u) h(|b|) b_hat.
    pub fn impulse(&self, mass: f64, b_vec: &Vector3<f64>, u: f64) -> Vector3<f64> {
        todo!("H1 {mass}{b_vec}{u}")
    }

    /// B(M) = 2 * integral_0^b_max b h(b)^2 db (dimensionless), the impact-parameter integral of
    /// D_II. Plummer: ln((b_max^2 + r_s^2)/r_s^2) + r_s^2/(b_max^2 + r_s^2) - 1 (the full form).
    pub fn impact_integral(&self, mass: f64, b_max: f64) -> f64 {
        todo!("H1 {mass}{b_max}")
    }
}
