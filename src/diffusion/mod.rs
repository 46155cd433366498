//! The analytic slow-action diffusion model (paper `sec:many_subhaloes`, eqs. `eq:D_definition`,
//! `eq:diffusion`, `eq:mass_integral`, `eq:t_diff`, `eq:total_I`,
//! `eq:dimensionless_diffusion_strength`; DESIGN.md 2.4-2.5).
//! D in kpc^2 (km/s)^2 per internal time unit; times internal.

use crate::resonance::Resonance;
use crate::subhalo::SubhaloPopulation;

/// I(<M) = integral_{mass_min}^{m_max} dN/dM' M'^2 B(M') S(M') dM', M_sun^2.
pub fn mass_integral(population: &SubhaloPopulation, m_max: f64) -> f64 {
    todo!("H1 {population:?}{m_max}")
}

/// D_II(<m_max) = 2 pi (r G / n_phi)^2 P(r) density_scale V I(<m_max), eq. `eq:diffusion`, with
/// r = r_res and the full B(M).
pub fn diffusion_coefficient(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    m_max: f64,
) -> f64 {
    todo!("H1 {resonance:?}{population:?}{m_max}")
}

/// t_diff = (2 Delta I_half)^2 / (2 D_II), eq. `eq:t_diff`.
pub fn diffusion_time(half_width: f64, d: f64) -> f64 {
    (2.0 * half_width).powi(2) / (2.0 * d)
}

/// Delta = (4/pi) tau_lib / t_diff, eq. `eq:dimensionless_diffusion_strength`.
pub fn diffusion_strength(libration_period: f64, t_diff: f64) -> f64 {
    4.0 / std::f64::consts::PI * libration_period / t_diff
}

/// Delta I_rms(t) = sqrt(2 D t), eq. `eq:total_I`.
pub fn rms_action_change(d: f64, t: f64) -> f64 {
    (2.0 * d * t).sqrt()
}
