//! The data of the flyby and kick-response figures: `fig:comparison_slow` from a flyby grid, and
//! `fig_kick_response` from the shipped kick-response table.

use super::{FigureDataError, nearest};
use crate::report::ReportError;
use serde::Serialize;

/// One adiabatic fit R = (1 + (omega b/u)^2)^(-gamma) of the shipped table, as it records it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ShippedFit {
    /// "inertial" or "galactic_centre".
    pub frame: String,
    /// "orbital" or "epicyclic".
    pub frequency: String,
    pub omega_km_s_kpc: f64,
    pub gamma: f64,
    pub gamma_error: f64,
    pub chi2_per_dof: f64,
}

/// `fig_kick_response`: the shipped kick-response table of the fiducial host
/// ([`FIGURE_TABLE`], the analytic bar) and the adiabatic fits it records (read from the same
/// JSON; nothing is refitted here).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KickResponseFigure {
    pub table: crate::subhalo::response::ResponseTable,
    pub fits: Vec<ShippedFit>,
}

/// The shipped table `fig_kick_response` shows: the embedded fiducial scenario's host.
pub const FIGURE_TABLE: &str = "data/kick_response_analytic.json";

pub fn kick_response_shipped() -> Result<KickResponseFigure, FigureDataError> {
    use crate::scenario::response_table::SHIPPED;
    use crate::subhalo::response::ResponseTable;
    let invalid = |m: String| FigureDataError::Report(ReportError::Invalid(m));
    let text = SHIPPED
        .iter()
        .find(|s| s.path == FIGURE_TABLE)
        .ok_or_else(|| invalid(format!("{FIGURE_TABLE} is not among the shipped tables")))?
        .json;
    let table = ResponseTable::from_report_json(text)
        .map_err(|e| invalid(format!("{FIGURE_TABLE}: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(text).map_err(|e| invalid(e.to_string()))?;
    let mut fits = Vec::new();
    for frame in ["inertial", "galactic_centre"] {
        let list = json[frame]["adiabatic_fits"]
            .as_array()
            .ok_or_else(|| invalid(format!("{FIGURE_TABLE}: {frame}.adiabatic_fits missing")))?;
        for f in list {
            let num = |k: &str| {
                f[k].as_f64().ok_or_else(|| {
                    invalid(format!(
                        "{FIGURE_TABLE}: {frame}.adiabatic_fits.{k} missing"
                    ))
                })
            };
            fits.push(ShippedFit {
                frame: frame.into(),
                frequency: f["frequency"].as_str().unwrap_or("?").into(),
                omega_km_s_kpc: num("omega_km_s_kpc")?,
                gamma: num("gamma")?,
                gamma_error: num("gamma_error")?,
                chi2_per_dof: num("chi2_per_dof")?,
            });
        }
    }
    Ok(KickResponseFigure { table, fits })
}

/// `fig:comparison_slow`: per mass of a flyby grid, the normalised difference between the
/// impulse prediction and the simulated change of L_z at one delay,
/// (|Delta L_z^imp| - |Delta L_z^sim|) / (|Delta L_z^imp| + |Delta L_z^sim|), in [-1, 1]:
/// positive (red in the paper) where the toy model overestimates the kick, negative (blue) where
/// it underestimates it; None where both vanish (b = 0). Means over the slow angles, as in the
/// grid's R^2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparisonFigure {
    pub geometry: &'static str,
    pub delay_gyr: f64,
    pub masses_msun: Vec<f64>,
    pub impact_parameters_kpc: Vec<f64>,
    pub subhalo_speeds_km_s: Vec<f64>,
    /// |u| per speed at the first mass and impact parameter (km/s): for vertical encounters
    /// sqrt(|w|^2 + v_*^2).
    pub relative_speeds_km_s: Vec<f64>,
    /// `difference[mass][b][w]`.
    pub difference: Vec<Vec<Vec<Option<f64>>>>,
    /// The grid's R^2 per mass at this delay.
    pub r2_per_mass: Vec<f64>,
    pub slow_angles: usize,
}

/// The comparison maps of a flyby grid at the delay nearest `delay_gyr`.
pub fn comparison_maps(
    g: &crate::report::flyby::FlybyGridReport,
    delay_gyr: f64,
) -> ComparisonFigure {
    let d = nearest(&g.delays_gyr, delay_gyr);
    let (nb, nw) = (g.impact_parameters_kpc.len(), g.subhalo_speeds_km_s.len());
    let difference = (0..g.masses_msun.len())
        .map(|m| {
            (0..nb)
                .map(|b| {
                    (0..nw)
                        .map(|w| {
                            let p = &g.points[(m * nb + b) * nw + w];
                            let (imp, sim) = (p.delta_lz_impulse.abs(), p.delta_lz_sim[d].abs());
                            let sum = imp + sim;
                            (sum > 0.0 && sum.is_finite()).then(|| (imp - sim) / sum)
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    ComparisonFigure {
        geometry: g.geometry,
        delay_gyr: g.delays_gyr[d],
        masses_msun: g.masses_msun.clone(),
        impact_parameters_kpc: g.impact_parameters_kpc.clone(),
        subhalo_speeds_km_s: g.subhalo_speeds_km_s.clone(),
        relative_speeds_km_s: (0..nw).map(|w| g.points[w].relative_speed).collect(),
        difference,
        r2_per_mass: g.r2_per_mass.iter().map(|r| r[d]).collect(),
        slow_angles: g.slow_angles,
    }
}
