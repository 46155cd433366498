//! The data of the paper's analytic figures: the pendulum contours, the subhalo population,
//! the rotation curves, and the analytic reports of the scenario variants of
//! [`AnalyticVariantSets`] that the D_II, Delta and t_diff figures draw.

use super::{Curve, FigureDataError, Variant, as_slices, variants};
use crate::orbit::Potential;
use crate::report::ReportError;
use crate::report::analytic::{AnalyticReport, analytic};
use crate::report::variants::AnalyticVariantSets;
use crate::scenario::Scenario;
use crate::units;
use nalgebra::Vector3;
use serde::Serialize;
use std::f64::consts::PI;

/// `fig:separatrix`: contours of H = |alpha| x^2/2 - epsilon cos(theta) in (theta, x), x in
/// units of Delta I_half = sqrt(4 epsilon/|alpha|): the separatrix x = +-cos(theta/2), librating contours
/// (H = -epsilon + f 2 epsilon, f < 1) and circulating ones (H > epsilon).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SeparatrixFigure {
    pub half_width_kpc_km_s: f64,
    pub libration_period_gyr: f64,
    pub separatrix: Vec<Curve>,
    pub librating: Vec<Curve>,
    pub circulating: Vec<Curve>,
}

pub fn separatrix(s: &Scenario) -> Result<SeparatrixFigure, FigureDataError> {
    let res = s.resonance().map_err(ReportError::from)?;
    let p = res.pendulum();
    let hw = p.half_width();
    let n = 721;
    let thetas: Vec<f64> = (0..n)
        .map(|i| -PI + 2.0 * PI * i as f64 / (n - 1) as f64)
        .collect();
    // x(theta) at energy h, in units of the half-width
    let branch = |h: f64, sign: f64, label: &str| -> Curve {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for &t in &thetas {
            if let Some(momentum) = p.contour_momentum(t, h) {
                x.push(t);
                y.push(sign * momentum / hw);
            }
        }
        Curve {
            label: label.into(),
            x,
            y,
        }
    };
    let eps = p.epsilon;
    let mut librating = Vec::new();
    for f in [0.15, 0.5, 0.85] {
        let h = -eps + f * 2.0 * eps;
        // a closed contour: the upper branch then the lower one back
        let up = branch(h, 1.0, "");
        let down = branch(h, -1.0, "");
        let mut x = up.x.clone();
        let mut y = up.y.clone();
        x.extend(down.x.iter().rev());
        y.extend(down.y.iter().rev());
        if let (Some(&x0), Some(&y0)) = (x.first(), y.first()) {
            x.push(x0);
            y.push(y0);
        }
        librating.push(Curve {
            label: format!("librating, H = {:.2} epsilon", h / eps),
            x,
            y,
        });
    }
    let circulating = [1.6, 3.0]
        .iter()
        .flat_map(|&f| {
            let h = f * eps;
            [
                branch(h, 1.0, &format!("circulating, H = {f:.1} epsilon")),
                branch(h, -1.0, ""),
            ]
        })
        .collect();
    Ok(SeparatrixFigure {
        half_width_kpc_km_s: hw,
        libration_period_gyr: units::to_gyr(res.libration_period()),
        separatrix: vec![
            branch(eps, 1.0, "separatrix (H = epsilon)"),
            branch(eps, -1.0, ""),
        ],
        librating,
        circulating,
    })
}

/// `fig:dm_properties`: dN/dlog10 M (M dN/dM ln 10, per dex) for each variant's mass function,
/// and P(r) (kpc^-3) for both normalisation volumes, with r_CR.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PopulationFigure {
    pub mass_functions: Vec<Curve>,
    pub radial: Vec<Curve>,
    pub corotation_radius_kpc: f64,
}

pub fn population(
    base: &Scenario,
    sets: &[(&str, &[(&str, toml::Value)])],
) -> Result<PopulationFigure, FigureDataError> {
    let masses: Vec<f64> = (0..=100)
        .map(|i| 10f64.powf(5.0 + 5.0 * i as f64 / 100.0))
        .collect();
    let mut mass_functions = Vec::new();
    for (label, overrides) in sets {
        let mut s = base.clone();
        for (key, value) in overrides.iter() {
            s = s.with_override(key, value.clone())?;
        }
        let mf = s.population().mass_function;
        let xs: Vec<f64> = masses
            .iter()
            .copied()
            .filter(|&m| (mf.mass_min..=mf.mass_max).contains(&m))
            .collect();
        mass_functions.push(Curve {
            label: label.to_string(),
            y: xs
                .iter()
                .map(|&m| m * mf.density(m) * std::f64::consts::LN_10)
                .collect(),
            x: xs,
        });
    }
    let radii: Vec<f64> = (0..=120)
        .map(|i| 10f64.powf(-0.5 + 3.0 * i as f64 / 120.0))
        .collect();
    let mut radial = Vec::new();
    for (label, norm) in [
        ("P(r), normalised within r200 (ours)", "within_r200"),
        ("P(r), normalised over all space", "all_space"),
    ] {
        let s = base.with_override(
            "subhaloes.radial_normalisation",
            toml::Value::String(norm.into()),
        )?;
        let p = s.population().radial;
        let xs: Vec<f64> = radii
            .iter()
            .copied()
            .filter(|&r| p.density(r) > 0.0)
            .collect();
        radial.push(Curve {
            label: label.into(),
            y: xs.iter().map(|&r| p.density(r)).collect(),
            x: xs,
        });
    }
    let res = base.resonance().map_err(ReportError::from)?;
    Ok(PopulationFigure {
        mass_functions,
        radial,
        corotation_radius_kpc: res.radius,
    })
}

/// `fig:potential_vcirc`: the rotation-curve contribution sqrt(|x dPhi/dx|) (signed: negative
/// where the component pushes outwards) along the bar's major axis (x, 0, 0) at t = 0, km/s, for
/// the halo, the analytic bar, the Ferrers bar, and halo + each bar.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RotationCurveFigure {
    pub curves: Vec<Curve>,
    pub corotation_radius_kpc: f64,
}

pub fn rotation_curves(s: &Scenario) -> Result<RotationCurveFigure, FigureDataError> {
    let analytic = s.with_override("bar.model", toml::Value::String("analytic".into()))?;
    let ferrers = s.with_override("bar.model", toml::Value::String("ferrers".into()))?;
    let host_a = analytic.host_galaxy().map_err(ReportError::from)?;
    let host_f = ferrers.host_galaxy().map_err(ReportError::from)?;
    let radii: Vec<f64> = (1..=240).map(|i| 0.05 * i as f64).collect();
    let signed = |p: &dyn Potential, r: f64| -> f64 {
        let a = p.acceleration(&Vector3::new(r, 0.0, 0.0), 0.0);
        let v2 = -r * a.x;
        v2.signum() * v2.abs().sqrt()
    };
    let curve = |label: &str, p: &dyn Potential| Curve {
        label: label.into(),
        x: radii.clone(),
        y: radii.iter().map(|&r| signed(p, r)).collect(),
    };
    Ok(RotationCurveFigure {
        curves: vec![
            curve("cored logarithmic halo", &host_a.halo),
            curve(
                &format!("analytic bar (A = {})", s.bar.strength),
                &host_a.bar,
            ),
            curve("Ferrers bar (authors')", &host_f.bar),
            curve("halo + analytic bar", &host_a),
            curve("halo + Ferrers bar", &host_f),
        ],
        corotation_radius_kpc: s.halo().v0 / s.bar.pattern_speed,
    })
}

/// The data of the paper's analytic figures (`fig:separatrix` to `fig:subhalo_type_compare`)
/// and of `fig_d_ii_share_by_impact_parameter`, for one base scenario.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalyticFigures {
    pub separatrix: SeparatrixFigure,
    pub population: PopulationFigure,
    pub rotation_curves: RotationCurveFigure,
    /// [`AnalyticVariantSets::models`]: CDM and the WDM models.
    pub models: Vec<Variant>,
    pub timescales: Vec<Variant>,
    /// The bars whose half-widths `fig:timescale` draws.
    pub bars: Vec<Variant>,
    pub constraints: Vec<Variant>,
    pub profiles: Vec<Variant>,
    /// The bar age `fig:timescale` and `fig:constraints` mark (the first model's; 8 Gyr without
    /// one).
    pub bar_age_gyr: f64,
    /// The base scenario's own analytic report (its D_II shares by impact-parameter band).
    pub base: AnalyticReport,
}

/// Every analytic figure's data for the base scenario (normally the embedded fiducial one),
/// from the variants of [`AnalyticVariantSets`].
pub fn analytic_figures(base: &Scenario) -> Result<AnalyticFigures, FigureDataError> {
    let sets = AnalyticVariantSets::new();
    let models = variants(base, &as_slices(&sets.models))?;
    let bar_age_gyr = models.first().map_or(8.0, |v| v.report.bar_age_gyr);
    Ok(AnalyticFigures {
        separatrix: separatrix(base)?,
        population: population(base, &as_slices(&sets.population))?,
        rotation_curves: rotation_curves(base)?,
        timescales: variants(base, &as_slices(&sets.timescales))?,
        bars: variants(base, &as_slices(&sets.bars))?,
        constraints: variants(base, &as_slices(&sets.constraints))?,
        profiles: variants(base, &as_slices(&sets.profiles))?,
        models,
        bar_age_gyr,
        base: analytic(base)?,
    })
}
