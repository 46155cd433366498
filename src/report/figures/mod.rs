//! The data of every figure of `erasure figures`, as typed results of pure functions of a
//! [`Scenario`]: the plotting code (`output::figures`) only draws them. [`all::figure_data`]
//! computes the whole set (which runs, which variants, how large), by family:
//!
//! - [`analytic`]: the paper's analytic figures. Curves that are the analytic model's cumulative
//!   D_II, Delta, t_diff and Delta I_rms read [`AnalyticReport`]s of scenario variants (the
//!   scenario with overrides, e.g. `subhaloes.wdm_mass_kev = 3`), the same structs
//!   `erasure analytic --json` prints; the rest (pendulum contours, the mass function and radial
//!   distribution, rotation curves) are sampled from the library's physics;
//! - [`monte_carlo`]: the Monte Carlo runs of the `fig_mc_*` figures;
//! - [`flyby`]: the flyby grid's comparison maps and the shipped kick-response table;
//! - [`orbits`]: the sampled orbits of `fig:resonance`, `fig:orbits` and `fig:orbits_more`;
//! - [`rare`]: the rare-event run of `fig_mc_rare_events`.
//!
//! [`AnalyticReport`]: crate::report::analytic::AnalyticReport

pub mod all;
pub mod analytic;
pub mod flyby;
pub mod monte_carlo;
pub mod orbits;
pub mod rare;

use super::ReportError;
use super::analytic::{AnalyticReport, analytic};
use super::variants::VariantSets;
use crate::scenario::{Scenario, ScenarioError};
use serde::Serialize;

/// One labelled curve (x, y), in the units its figure states.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Curve {
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.x.iter().copied().zip(self.y.iter().copied()).collect()
    }
}

/// Why figure data could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum FigureDataError {
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// A scenario variant and its analytic report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Variant {
    pub label: String,
    /// The overrides applied to the base scenario (`section.key`, TOML value as text).
    pub overrides: Vec<(String, String)>,
    pub report: AnalyticReport,
}

/// `base` with `overrides` applied in order.
pub(crate) fn with_overrides(
    base: &Scenario,
    overrides: &[(&str, toml::Value)],
) -> Result<Scenario, ScenarioError> {
    let mut s = base.clone();
    for (key, value) in overrides {
        s = s.with_override(key, value.clone())?;
    }
    Ok(s)
}

/// The analytic reports of `base` with each set of overrides (label, [(key, TOML value)]).
pub fn variants(
    base: &Scenario,
    sets: &[(&str, &[(&str, toml::Value)])],
) -> Result<Vec<Variant>, FigureDataError> {
    sets.iter()
        .map(|(label, overrides)| {
            let mut s = base.clone();
            for (key, value) in overrides.iter() {
                s = s.with_override(key, value.clone())?;
            }
            Ok(Variant {
                label: label.to_string(),
                overrides: overrides
                    .iter()
                    .map(|(k, v)| (k.to_string(), v.to_string()))
                    .collect(),
                report: analytic(&s)?,
            })
        })
        .collect()
}

/// The borrowed form [`variants`] and [`analytic::population`] take.
pub fn as_slices(sets: &VariantSets) -> Vec<(&str, &[(&str, toml::Value)])> {
    sets.iter().map(|(l, o)| (*l, o.as_slice())).collect()
}

/// Index of the value of `xs` nearest `x`.
pub(crate) fn nearest(xs: &[f64], x: f64) -> usize {
    (0..xs.len())
        .min_by(|&a, &b| (xs[a] - x).abs().total_cmp(&(xs[b] - x).abs()))
        .unwrap_or(0)
}
