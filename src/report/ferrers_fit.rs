//! [`ferrers_fit`]: a Ferrers (n = 2) bar whose bar-only force matches the scenario's analytic
//! bar along the major axis (`orbit::ferrers_fit`, Nelder-Mead), its residuals, and the
//! resonance of each bar side by side ([`FerrersFitReport`], the `erasure ferrers-fit --json`
//! object). The fit of the analytic command's comparison of bars is [`fit`] with the default
//! [`FitOptions`], and both place each bar's resonance with one definition
//! ([`super::bar::bar_resonance`]).

use super::ReportError;
use super::bar::{ResonanceBlock, bar_resonance, normalisation_name};
use crate::orbit::AnalyticBar3d;
use crate::orbit::bar_fourier::circular_velocity;
use crate::orbit::ferrers_fit::{FerrersFit, FerrersFitSpec, fit_ferrers};
use crate::orbit::{Bar3d, FerrersError, HostGalaxy};
use crate::scenario::{BarModel, Scenario};
use serde::Serialize;

/// Radii sampled along the major axis by the fit (enough to resolve the force's shape between
/// r_b and 1.5 r_CR; the fitted mass changes by < 1e-3 between 48 and 96).
pub const FIT_RADII: usize = 96;

/// The fit's free choices (the `erasure ferrers-fit` flags).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Also fit b/a and c/a (weakly constrained by a major-axis force).
    pub fit_axis_ratios: bool,
    /// Inner radius, kpc; None: r_b (outside R < 2 r_b/3, where the analytic quadrupole pushes
    /// outward and no mass can follow it).
    pub r_min: Option<f64>,
    /// Outer radius in units of r_CR = v0/Omega_p.
    pub r_max_over_corotation: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            fit_axis_ratios: false,
            r_min: None,
            r_max_over_corotation: 1.5,
        }
    }
}

/// The fit of a Ferrers bar to `scenario`'s analytic bar, starting from the `ferrers_*` keys'
/// bar (whose axis ratios are held unless `options.fit_axis_ratios`). About 0.1 s.
pub fn fit(
    scenario: &Scenario,
    options: &FitOptions,
) -> Result<(FerrersFitSpec, FerrersFit), FerrersError> {
    let analytic = scenario.bar();
    let start = scenario.ferrers_bar()?;
    let spec = FerrersFitSpec {
        r_min: options.r_min.unwrap_or(analytic.scale_length),
        r_max: options.r_max_over_corotation * analytic.corotation_radius,
        radii: FIT_RADII,
        fit_axis_ratios: options.fit_axis_ratios,
    };
    let fit = fit_ferrers(&AnalyticBar3d::new(analytic, None), &start, &spec);
    Ok((spec, fit))
}

/// The fitted bar's parameters, in `[bar]` key names.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedBar {
    pub ferrers_mass_msun: f64,
    pub ferrers_semi_major_axis_kpc: f64,
    pub ferrers_axis_ratio_y: f64,
    pub ferrers_axis_ratio_z: f64,
    pub axis_ratios_fitted: bool,
}

/// The co-rotation resonance of one bar, as the analytic model places it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitBarRow {
    /// "analytic (scenario)", "Ferrers (scenario)", "Ferrers (fitted)".
    pub bar: &'static str,
    /// None (null) when the bar places no co-rotation resonance.
    pub resonance: Option<FitResonance>,
    /// v_c at r_res in the full potential (halo + the bar's monopole), km/s.
    pub circular_velocity_at_resonance_km_s: Option<f64>,
    /// Where r_res and epsilon came from.
    pub resonance_provenance: String,
}

/// The resonance numbers of a [`FitBarRow`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitResonance {
    pub resonance_radius_kpc: f64,
    pub epsilon_km2_s2: f64,
    pub half_width_kpc_km_s: f64,
    pub libration_period_gyr: f64,
}

/// `erasure ferrers-fit`'s result, external units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FerrersFitReport {
    pub command: &'static str,
    pub scenario_source: String,
    /// The normalisation of the analytic bar fitted to.
    pub analytic_normalisation: &'static str,
    pub fitted: FittedBar,
    /// rms(F_Ferrers - F_analytic) / rms(F_analytic) along the major axis.
    pub relative_rms_residual: f64,
    pub fit_r_min_kpc: f64,
    pub fit_r_max_kpc: f64,
    pub nelder_mead_iterations: usize,
    pub radii_kpc: Vec<f64>,
    pub analytic_force_km2_s2_per_kpc: Vec<f64>,
    pub ferrers_force_km2_s2_per_kpc: Vec<f64>,
    /// Co-rotation in the scenario's analytic bar, its Ferrers bar and the fitted one.
    pub bars: Vec<FitBarRow>,
}

/// Fit, then place co-rotation in each bar with the analytic model's definition
/// ([`bar_resonance`] of the scenario with that bar and `[resonance]` co-rotation).
pub fn ferrers_fit(
    scenario: &Scenario,
    options: &FitOptions,
) -> Result<FerrersFitReport, ReportError> {
    let (spec, fit) = fit(scenario, options)?;
    let [a1, a2, a3] = fit.bar.semi_axes;
    let corotation = super::flyby::corotation(scenario);
    let analytic = corotation.with_bar(BarModel::Analytic, scenario.bar.normalisation);
    let ferrers = corotation.with_bar(BarModel::Ferrers, scenario.bar.normalisation);
    let fitted = ferrers.with_ferrers(fit.bar.mass, a1, a2 / a1, a3 / a1);
    let halo = scenario.halo();
    let bars = [
        ("analytic (scenario)", &analytic),
        ("Ferrers (scenario)", &ferrers),
        ("Ferrers (fitted)", &fitted),
    ]
    .into_iter()
    .map(|(name, s)| {
        let res = bar_resonance(s).ok();
        let host = HostGalaxy {
            halo,
            bar: match s.bar.model {
                BarModel::Analytic => Bar3d::Analytic(AnalyticBar3d::new(s.bar(), None)),
                BarModel::Ferrers => Bar3d::Ferrers(s.ferrers_bar()?),
            },
        };
        Ok(FitBarRow {
            bar: name,
            resonance: res.map(|r| {
                let b = ResonanceBlock::of(&r);
                FitResonance {
                    resonance_radius_kpc: b.radius_kpc,
                    epsilon_km2_s2: b.epsilon_km2_s2,
                    half_width_kpc_km_s: b.half_width_kpc_km_s,
                    libration_period_gyr: b.libration_period_gyr,
                }
            }),
            circular_velocity_at_resonance_km_s: res.map(|r| circular_velocity(&host, r.radius)),
            resonance_provenance: s.resonance_provenance(),
        })
    })
    .collect::<Result<Vec<_>, FerrersError>>()?;
    Ok(FerrersFitReport {
        command: "ferrers-fit",
        scenario_source: scenario.source.clone(),
        analytic_normalisation: normalisation_name(scenario.bar.normalisation),
        fitted: FittedBar {
            ferrers_mass_msun: fit.bar.mass,
            ferrers_semi_major_axis_kpc: a1,
            ferrers_axis_ratio_y: a2 / a1,
            ferrers_axis_ratio_z: a3 / a1,
            axis_ratios_fitted: options.fit_axis_ratios,
        },
        relative_rms_residual: fit.relative_rms_residual,
        fit_r_min_kpc: spec.r_min,
        fit_r_max_kpc: spec.r_max,
        nelder_mead_iterations: fit.iterations,
        radii_kpc: fit.radii,
        analytic_force_km2_s2_per_kpc: fit.analytic_force,
        ferrers_force_km2_s2_per_kpc: fit.ferrers_force,
        bars,
    })
}
