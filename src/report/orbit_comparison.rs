//! The three-way comparison: one scenario's subhalo population through the orbit ensemble
//! (`erasure orbits`, `report::orbit_ensemble`) and through the pendulum Monte Carlo (`erasure
//! run`, `report::run`) with the impulse kicks and with the calibrated ones, read at the same
//! output times (validation/README_orbits.md).
//!
//! The same population: the orbit ensemble applies `[orbits] mass_min_msun` and
//! `impact_parameter_max_kpc` to the scenario's population; the pendulum runs use
//! `[subhaloes] mass_min_msun` and `max_impact_parameter_kpc`, so a comparison scenario sets both
//! pairs alike, and [`compare`] refuses one that does not. The same seed: star i of every
//! ensemble starts from the same pendulum point (theta, x) drawn from the same stream, and its
//! first closest approach is the same; the encounters after it are each ensemble's own draws
//! (the orbit ensemble draws every encounter exactly, the pendulum's hybrid sampler sums the
//! weak ones as Gaussian steps).
//!
//! Each pairing at each output time is summarised by the difference of the two D in units of
//! its standard error, z = (D_a - D_b)/sqrt(se_a^2 + se_b^2) (the delta-method errors of
//! `montecarlo::statistics`), and likewise for the escaped fractions with binomial errors
//! sqrt(p (1 - p)/N) (0 when p is 0 or 1: then z is infinite unless both agree).

use super::ReportError;
use super::orbit_ensemble::{OrbitEnsembleReport, orbit_ensemble};
use super::run::{run_scenario, setup};
use crate::scenario::Scenario;
use crate::units;
use serde::Serialize;

/// One ensemble at one output time (external units: D in (kpc km/s)^2 / Gyr).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Column {
    pub escaped: f64,
    pub escaped_ci68: [f64; 2],
    pub d: f64,
    /// NaN before the first kick or below 2 stars.
    pub d_stderr: f64,
}

/// The three ensembles at one output time, and the z of each pairing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ComparisonRow {
    pub time_gyr: f64,
    pub orbits: Column,
    pub impulse: Column,
    pub calibrated: Column,
    /// (D_orbits - D_impulse) / combined stderr, and (D_orbits - D_calibrated) / its.
    pub z_d_impulse: f64,
    pub z_d_calibrated: f64,
    /// The same for the escaped fractions.
    pub z_escaped_impulse: f64,
    pub z_escaped_calibrated: f64,
}

/// The comparison's result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub orbit_stars: u64,
    pub pendulum_stars: u64,
    /// "inertial" (fixed centre) or "galactic_centre".
    pub frame: &'static str,
    pub density_scale: f64,
    pub mass_min_msun: f64,
    pub impact_parameter_max_kpc: f64,
    pub duration_gyr: f64,
    pub seed: u64,
    /// The analytic impulse D_II of the cut population, (kpc km/s)^2 / Gyr.
    pub d_analytic: f64,
    pub rows: Vec<ComparisonRow>,
    /// The orbit ensemble's own report (aim mismatch, encounters, evaluations).
    pub orbit_report: OrbitEnsembleReport,
}

fn z(a: f64, sa: f64, b: f64, sb: f64) -> f64 {
    let s = (sa * sa + sb * sb).sqrt();
    if s > 0.0 {
        (a - b) / s
    } else if a == b {
        0.0
    } else {
        f64::INFINITY.copysign(a - b)
    }
}

fn binomial_stderr(p: f64, n: u64) -> f64 {
    (p * (1.0 - p) / n as f64).sqrt()
}

/// Run the three ensembles of `scenario`: the orbit ensemble of `[orbits] stars`, and the
/// pendulum with the impulse and with the calibrated kicks, `[ensemble] stars` each (the
/// scenario's `[subhaloes] response` is set aside), each on `threads`.
pub fn compare(
    scenario: &Scenario,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Comparison, ReportError> {
    let (o, s) = (&scenario.orbits, &scenario.subhaloes);
    if o.mass_min != s.mass_min || o.impact_parameter_max != s.max_impact_parameter {
        return Err(ReportError::Invalid(format!(
            "the comparison needs one population: orbits.mass_min_msun = {:e} and \
             orbits.impact_parameter_max_kpc = {} must equal subhaloes.mass_min_msun = {:e} and \
             subhaloes.max_impact_parameter_kpc = {}",
            o.mass_min, o.impact_parameter_max, s.mass_min, s.max_impact_parameter
        )));
    }
    let (_, orbit_report) = orbit_ensemble(scenario, threads, progress)?;
    let pendulum = |response: &str| -> Result<_, ReportError> {
        let sc = scenario
            .with_override("subhaloes.response", toml::Value::String(response.into()))
            .map_err(|e| ReportError::Invalid(e.to_string()))?;
        Ok(run_scenario(&setup(&sc)?, threads, false, progress)?.summary)
    };
    let impulse = pendulum("impulse")?;
    let calibrated = pendulum("calibrated")?;
    let d_gyr = units::per_time_unit_to_per_gyr(1.0);
    let n_orbits = orbit_report.stars;
    let n_pendulum = impulse.stars;
    let pendulum_column = |p: &crate::montecarlo::statistics::TimeSample| Column {
        escaped: p.escaped.value,
        escaped_ci68: [p.escaped_ci68.lo, p.escaped_ci68.hi],
        d: p.diffusion.value * d_gyr,
        d_stderr: p.diffusion.stderr.ok().map_or(f64::NAN, |e| e * d_gyr),
    };
    let mut rows = Vec::new();
    for r in &orbit_report.rows {
        let at = |series: &[crate::montecarlo::statistics::TimeSample]| {
            series
                .iter()
                .find(|p| (units::to_gyr(p.time) - r.time_gyr).abs() < 1e-9)
                .map(pendulum_column)
        };
        let (Some(imp), Some(cal)) = (at(&impulse.series), at(&calibrated.series)) else {
            continue;
        };
        let orb = Column {
            escaped: r.escaped,
            escaped_ci68: r.escaped_ci68,
            d: r.d,
            d_stderr: r.d_stderr.unwrap_or(f64::NAN),
        };
        let ze = |a: &Column, na: u64, b: &Column, nb: u64| {
            z(
                a.escaped,
                binomial_stderr(a.escaped, na),
                b.escaped,
                binomial_stderr(b.escaped, nb),
            )
        };
        rows.push(ComparisonRow {
            time_gyr: r.time_gyr,
            orbits: orb,
            impulse: imp,
            calibrated: cal,
            z_d_impulse: z(orb.d, orb.d_stderr, imp.d, imp.d_stderr),
            z_d_calibrated: z(orb.d, orb.d_stderr, cal.d, cal.d_stderr),
            z_escaped_impulse: ze(&orb, n_orbits, &imp, n_pendulum),
            z_escaped_calibrated: ze(&orb, n_orbits, &cal, n_pendulum),
        });
    }
    Ok(Comparison {
        orbit_stars: n_orbits,
        pendulum_stars: n_pendulum,
        frame: orbit_report.frame,
        density_scale: s.density_scale,
        mass_min_msun: orbit_report.mass_min_msun,
        impact_parameter_max_kpc: orbit_report.impact_parameter_max_kpc,
        duration_gyr: units::to_gyr(scenario.ensemble.duration),
        seed: scenario.seed,
        d_analytic: orbit_report.d_analytic,
        rows,
        orbit_report,
    })
}
