//! What the analytic model needs from a bar in 3-D (docs/design.md 2.6): the m = 2 amplitude of its
//! potential in the plane, the monopole-corrected circular velocity, and resonance radii in the
//! full potential, so that epsilon, r_res and alpha can come from any bar (analytic or Ferrers).

use super::potential::{HostGalaxy, Potential};
use crate::math::roots::bisect;
use crate::resonance::{Resonance, ResonanceOrder, flat_curve_radius};
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Azimuthal samples of the Fourier integrals: the trapezoid rule is spectrally accurate for
/// periodic integrands, and a bar's m >= 64 harmonics are negligible at these radii.
const AZIMUTHS: usize = 128;

/// The m = 2 Fourier coefficient of a potential in the plane z = 0 at radius R (kpc), at t = 0
/// when the bar's major axis lies along x:
/// Phi_2(R) = (1/pi) int_0^{2 pi} Phi(R cos phi, R sin phi, 0) cos(2 phi) dphi, (km/s)^2.
/// For the analytic bar Phi_2 = Phi_b(R) < 0; the paper's epsilon is |Phi_2(r_res)|.
pub fn m2_amplitude<P: Potential + ?Sized>(potential: &P, radius: f64) -> f64 {
    let mut sum = 0.0;
    for k in 0..AZIMUTHS {
        let phi = 2.0 * PI * k as f64 / AZIMUTHS as f64;
        let x = Vector3::new(radius * phi.cos(), radius * phi.sin(), 0.0);
        sum += potential.potential(&x, 0.0) * (2.0 * phi).cos();
    }
    2.0 * sum / AZIMUTHS as f64
}

/// The monopole (m = 0) of the inward radial force in the plane, <-a_R>(R), (km/s)^2/kpc.
fn mean_inward_force<P: Potential + ?Sized>(potential: &P, radius: f64) -> f64 {
    let mut sum = 0.0;
    for k in 0..AZIMUTHS {
        let phi = 2.0 * PI * k as f64 / AZIMUTHS as f64;
        let (s, c) = phi.sin_cos();
        let a = potential.acceleration(&Vector3::new(radius * c, radius * s, 0.0), 0.0);
        sum -= a.x * c + a.y * s;
    }
    sum / AZIMUTHS as f64
}

/// Circular velocity of the azimuthally averaged potential, v_c^2 = R <-a_R>, km/s: the halo
/// plus the bar's monopole (which a Ferrers bar has and the analytic quadrupole lacks).
pub fn circular_velocity<P: Potential + ?Sized>(potential: &P, radius: f64) -> f64 {
    (radius * mean_inward_force(potential, radius))
        .max(0.0)
        .sqrt()
}

/// The resonance n_phi Omega + n_r kappa = n_phi Omega_p in the azimuthally averaged host
/// potential (Omega^2 = <-a_R>/R, kappa^2 = R dOmega^2/dR + 4 Omega^2 by a central difference),
/// bracketed between 0.2 and 5 times `guess` (kpc). None if there is no sign change there.
pub fn resonance_radius(host: &HostGalaxy, order: ResonanceOrder, guess: f64) -> Option<f64> {
    let omega2 = |r: f64| mean_inward_force(host, r) / r;
    let (nr, nphi) = (order.n_r as f64, order.n_phi as f64);
    let omega_p = host.bar.pattern_speed();
    let g = |r: f64| {
        let h = 1e-4 * r;
        let kappa2 = r * (omega2(r + h) - omega2(r - h)) / (2.0 * h) + 4.0 * omega2(r);
        nphi * omega2(r).sqrt() + nr * kappa2.max(0.0).sqrt() - nphi * omega_p
    };
    let (lo, hi) = (0.2 * guess, 5.0 * guess);
    let n = 200;
    let mut best: Option<f64> = None;
    for i in 0..n {
        let a = lo * (hi / lo).powf(i as f64 / n as f64);
        let b = lo * (hi / lo).powf((i + 1) as f64 / n as f64);
        if g(a).signum() != g(b).signum()
            && let Some(root) = bisect(g, a, b)
            && best.is_none_or(|r| (root - guess).abs() < (r - guess).abs())
        {
            best = Some(root);
        }
    }
    best
}

/// The resonance `order` of the host's bar, for any bar: r_res from the full (azimuthally
/// averaged) potential, epsilon = |Phi_2(r_res)| of the bar alone (docs/design.md 2.6). alpha is then
/// the paper's flat-curve form with the halo's v_c at that radius (`Resonance::from_parts`),
/// an approximation that ignores the bar monopole's (small) change to the rotation-curve slope.
/// None if there is no bar or no resonance near the flat-curve radius.
pub fn bar_resonance(host: &HostGalaxy, order: ResonanceOrder) -> Option<Resonance> {
    let omega_p = host.bar.pattern_speed();
    if omega_p <= 0.0 {
        return None;
    }
    let guess = flat_curve_radius(order, host.halo.v0, omega_p);
    if guess <= 0.0 {
        return None;
    }
    let radius = resonance_radius(host, order, guess)?;
    let epsilon = m2_amplitude(&host.bar, radius).abs();
    Some(Resonance::from_parts(
        order, &host.halo, radius, radius, epsilon,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
    use crate::orbit::potential::{AnalyticBar3d, Bar3d};

    #[test]
    fn m2_amplitude_of_the_analytic_bar_is_its_radial_profile() {
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        let host = HostGalaxy {
            halo,
            bar: Bar3d::Analytic(AnalyticBar3d::new(bar, None)),
        };
        for r in [1.0, 6.57, 12.0] {
            let phi2 = m2_amplitude(&host, r);
            assert!((phi2 - bar.radial_amplitude(r)).abs() < 1e-10 * bar.radial_amplitude(r).abs());
        }
        // The quadrupole bar has no monopole: v_c and co-rotation are the halo's.
        let r = 6.0;
        assert!((circular_velocity(&host, r) - halo.circular_velocity(r)).abs() < 1e-9);
        let rc = resonance_radius(&host, ResonanceOrder::COROTATION, 6.5).unwrap();
        let exact = ((230.0f64 / 35.0).powi(2) - 0.01).sqrt();
        assert!((rc - exact).abs() < 1e-6, "{rc} vs {exact}");
    }
}
