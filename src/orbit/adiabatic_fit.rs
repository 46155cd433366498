//! The adiabatic law fitted to the kick response of `kick_response`: R(b/u) over the cells of
//! one frame, with its chi^2 per degree of freedom when there is one.

use super::kick_response::CellResponse;
use serde::Serialize;

/// A fit of R = (1 + (omega tau)^2)^(-gamma), tau = b/u, to the cells: the adiabatic
/// correction of Gnedin & Ostriker (1999, ApJ 513, 626), who take gamma = 3/2, after Weinberg
/// (1994, AJ 108, 1398), who showed that the suppression of slow perturbations is a power law in
/// omega tau rather than exponential. Weighted least squares of ln R on -ln(1 + (omega tau)^2)
/// with weights (R/sigma_R)^2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AdiabaticFit {
    /// "orbital" (Omega = v_c/r) or "epicyclic" (kappa).
    pub frequency: String,
    pub omega_km_s_kpc: f64,
    pub gamma: f64,
    pub gamma_error: f64,
    /// chi^2 per degree of freedom: ~1 if the law fits within the cells' errors. None (JSON
    /// null) without a degree of freedom, when `chi2_per_dof_note` says why.
    pub chi2_per_dof: Option<f64>,
    /// `cells_used` less the one parameter, gamma (0 if no cell is used).
    pub degrees_of_freedom: usize,
    /// Why `chi2_per_dof` is null, e.g. "0 degrees of freedom: 1 cell, 1 parameter (gamma)".
    pub chi2_per_dof_note: Option<String>,
    pub cells_used: usize,
}

/// Fit R = (1 + (omega b/u)^2)^(-gamma) to `cells` (see [`AdiabaticFit`]).
pub fn adiabatic_fit(cells: &[CellResponse], frequency: &str, omega: f64) -> AdiabaticFit {
    let points: Vec<(f64, f64, f64)> = cells
        .iter()
        .filter(|c| c.response > 0.0 && c.response_error > 0.0)
        .map(|c| {
            let tau = c.impact_parameter_kpc / c.speed_km_s;
            let x = (omega * tau).powi(2).ln_1p();
            let w = (c.response / c.response_error).powi(2);
            (x, c.response.ln(), w)
        })
        .collect();
    let sxx: f64 = points.iter().map(|(x, _, w)| w * x * x).sum();
    let sxy: f64 = points.iter().map(|(x, y, w)| w * x * y).sum();
    let gamma = -sxy / sxx;
    let chi2: f64 = points
        .iter()
        .map(|(x, y, w)| w * (y + gamma * x).powi(2))
        .sum();
    // One parameter: a single cell is fitted exactly (chi^2 = 0 over 0 degrees of freedom),
    // which says nothing about the law.
    let degrees_of_freedom = points.len().saturating_sub(1);
    let chi2_per_dof_note = (degrees_of_freedom == 0).then(|| {
        format!(
            "0 degrees of freedom: {} cell{} with R > 0 and an error > 0, 1 parameter (gamma)",
            points.len(),
            if points.len() == 1 { "" } else { "s" }
        )
    });
    AdiabaticFit {
        frequency: frequency.to_string(),
        omega_km_s_kpc: omega,
        gamma,
        gamma_error: 1.0 / sxx.sqrt(),
        chi2_per_dof: (degrees_of_freedom > 0).then(|| chi2 / degrees_of_freedom as f64),
        degrees_of_freedom,
        chi2_per_dof_note,
        cells_used: points.len(),
    }
}
