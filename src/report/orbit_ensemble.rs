//! The orbit ensemble's report (`erasure orbits`): the scenario turned into an
//! [`OrbitEnsembleSpec`] (`montecarlo::orbits`), the stars run, and the result in external
//! units: escaped and untrapped fractions with Clopper-Pearson 68% intervals and D from the
//! subhaloes' torque with its chi-squared 68% interval at every output time (the estimators of
//! `erasure run`, `montecarlo::statistics`), beside the analytic D_II of the cut population.
//!
//! Reproducibility: every number is a function of the scenario (the stars are collected in star
//! order); the thread count changes none.

use super::ReportError;
use super::flyby::{corotation, profile_name};
use crate::montecarlo::orbits::{
    self, OrbitEnsembleSpec, OrbitStar, OrbitSummary, missed_impulse_bounds,
};
use crate::montecarlo::statistics::{Interval, Stat};
use crate::montecarlo::summary::analytic_diffusion;
use crate::scenario::Scenario;
use crate::subhalo::KickFrame;
use crate::units;
use serde::Serialize;

/// What the orbit ensemble's outputs say about its approximations.
pub const APPROXIMATIONS: &str = "straight-line subhaloes at constant w, each acting over t_enc +- 2K tau \
(full strength within K tau, C-infinity taper beyond), aimed at the star's position predicted by co-rotation \
with the bar from the window's opening; only subhaloes above the mass cut and encounters inside the \
impact-parameter cut; rigid host (fixed centre, or freely falling as a whole in the Galactic-centre frame).";

/// The orbit ensemble of scenario `s` (co-rotation of `[bar] model`, module docs).
pub fn spec(s: &Scenario) -> Result<OrbitEnsembleSpec, ReportError> {
    let host = s.host_galaxy()?;
    let resonance = corotation(s).resonance()?;
    let o = &s.orbits;
    let mut population = s.population();
    let mf = &mut population.mass_function;
    if o.mass_min >= mf.mass_max {
        return Err(ReportError::Invalid(format!(
            "orbits.mass_min_msun = {:e} leaves no subhalo below subhaloes.mass_max_msun = {:e}: \
             lower orbits.mass_min_msun or raise subhaloes.mass_max_msun",
            o.mass_min, mf.mass_max
        )));
    }
    mf.mass_min = mf.mass_min.max(o.mass_min);
    population.max_impact_parameter = population.max_impact_parameter.min(o.impact_parameter_max);
    Ok(OrbitEnsembleSpec {
        host,
        resonance,
        population,
        frame: s.subhaloes.kick,
        initial: s.ensemble.initial,
        seed: s.seed,
        stars: o.stars,
        duration: s.ensemble.duration,
        output_interval: s.ensemble.output_interval,
        crossing_times: o.crossing_times,
        tolerance: o.tolerance,
        sample_interval: o.sample_interval,
        lead_in: o.lead_in,
    })
}

/// Bytes held while the ensemble runs: per worker thread one star's encounters (mean + 10
/// standard deviations of the Poisson count, ~200 bytes each with its step window and
/// placement) and its samples (7 values of 8 bytes each), and per star its result row.
pub fn memory_estimate(spec: &OrbitEnsembleSpec, threads: usize) -> u64 {
    let mean = spec.expected_encounters();
    let encounters = mean + 10.0 * mean.sqrt() + 10.0;
    let samples = spec.sample_times().len() as f64 + encounters;
    let per_thread = encounters * 200.0 + samples * 56.0;
    let per_star = std::mem::size_of::<OrbitStar>() as f64
        + spec.output_times().len() as f64 * (2.0 * 8.0 + 2.0);
    (threads as f64 * per_thread + spec.stars as f64 * per_star) as u64
}

/// One output time, external units (D in (kpc km/s)^2 / Gyr).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrbitRow {
    pub time_gyr: f64,
    pub escaped: f64,
    pub escaped_ci68: [f64; 2],
    pub untrapped: f64,
    pub untrapped_ci68: [f64; 2],
    /// <X^2>/(2t), X the subhaloes' torque integral / n_phi.
    pub d: f64,
    pub d_stderr: Option<f64>,
    /// None before the first kick (no chi-squared interval of nothing).
    pub d_ci68: Option<[f64; 2]>,
    /// <Delta I^2>/(2t) from L_z itself, the star's own libration included.
    pub d_from_lz: f64,
}

/// The orbit ensemble's result, external units (times Gyr, actions kpc km/s, D in
/// (kpc km/s)^2 / Gyr, rates per Gyr).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrbitEnsembleReport {
    pub seed: u64,
    pub stars: u64,
    /// "inertial" (fixed centre) or "galactic_centre".
    pub frame: &'static str,
    pub profile: &'static str,
    pub initial: String,
    pub mass_min_msun: f64,
    pub mass_max_msun: f64,
    pub impact_parameter_max_kpc: f64,
    pub crossing_times: f64,
    /// The share of each straight-line kick the switched window misses: [lower, upper] bound.
    pub missed_impulse_bounds: [f64; 2],
    /// How long before t = 0 a window may open (`[orbits] lead_in_gyr`), Gyr.
    pub lead_in_gyr: f64,
    pub tolerance: f64,
    pub sample_interval_myr: f64,
    pub encounter_rate_per_gyr: f64,
    pub expected_encounters_per_star: f64,
    pub encounters_per_star: f64,
    /// |x(t_enc) - x_pred| / b: root mean square and largest over every placed encounter; the
    /// same in kpc.
    pub aim_mismatch_rms: f64,
    pub aim_mismatch_max: f64,
    pub aim_mismatch_rms_kpc: f64,
    pub aim_mismatch_max_kpc: f64,
    pub most_subhaloes_at_once: u64,
    pub evaluations_per_star: f64,
    /// The analytic impulse D_II of the cut population in this frame's kick model.
    pub d_analytic: f64,
    pub half_width_kpc_km_s: f64,
    pub libration_period_gyr: f64,
    pub rows: Vec<OrbitRow>,
    pub approximations: &'static str,
}

fn interval(i: Interval) -> [f64; 2] {
    [i.lo, i.hi]
}

fn ci(s: Stat<Interval>, scale: f64) -> Option<[f64; 2]> {
    s.ok().map(|i| [i.lo * scale, i.hi * scale])
}

/// The `[ensemble] initial` value as the report prints it.
fn initial_name(s: &Scenario) -> String {
    use crate::montecarlo::star::Initial;
    match s.ensemble.initial {
        Initial::Centre => "centre".into(),
        Initial::Island => "island".into(),
        Initial::Orbit { amplitude } => format!("orbit (libration amplitude {amplitude} J_sep)"),
    }
}

/// Reduce `stars` of `spec` to the report.
pub fn report(s: &Scenario, spec: &OrbitEnsembleSpec, stars: &[OrbitStar]) -> OrbitEnsembleReport {
    let summary: OrbitSummary = orbits::summarise(stars, &spec.output_times());
    let d_gyr = units::per_time_unit_to_per_gyr(1.0);
    let mf = &spec.population.mass_function;
    let n = summary.stars.max(1) as f64;
    let rows = summary
        .series
        .iter()
        .zip(&summary.action_diffusion)
        .map(|(p, &(d_lz, _))| OrbitRow {
            time_gyr: units::to_gyr(p.time),
            escaped: p.escaped.value,
            escaped_ci68: interval(p.escaped_ci68),
            untrapped: p.untrapped.value,
            untrapped_ci68: interval(p.untrapped_ci68),
            d: p.diffusion.value * d_gyr,
            d_stderr: p.diffusion.stderr.ok().map(|e| e * d_gyr),
            d_ci68: ci(p.diffusion_ci68, d_gyr),
            d_from_lz: d_lz * d_gyr,
        })
        .collect();
    let (lo, hi) = missed_impulse_bounds(spec.crossing_times);
    OrbitEnsembleReport {
        seed: spec.seed,
        stars: summary.stars,
        frame: match spec.frame {
            KickFrame::FixedCentre => "inertial",
            KickFrame::GalacticCentre => "galactic_centre",
        },
        profile: profile_name(spec.population.profile.kind),
        initial: initial_name(s),
        mass_min_msun: mf.mass_min,
        mass_max_msun: mf.mass_max,
        impact_parameter_max_kpc: spec.population.max_impact_parameter,
        crossing_times: spec.crossing_times,
        missed_impulse_bounds: [lo, hi],
        lead_in_gyr: units::to_gyr(spec.lead_in),
        tolerance: spec.tolerance,
        sample_interval_myr: units::to_gyr(spec.sample_interval) * 1e3,
        encounter_rate_per_gyr: spec.encounter_rate() * d_gyr,
        expected_encounters_per_star: spec.expected_encounters(),
        encounters_per_star: summary.encounters as f64 / n,
        aim_mismatch_rms: summary.mismatch_rms,
        aim_mismatch_max: summary.mismatch_max,
        aim_mismatch_rms_kpc: summary.mismatch_rms_kpc,
        aim_mismatch_max_kpc: summary.mismatch_max_kpc,
        most_subhaloes_at_once: summary.most_active,
        evaluations_per_star: summary.evaluations as f64 / n,
        d_analytic: analytic_diffusion(
            &spec.resonance,
            &spec.population,
            spec.frame,
            mf.mass_min,
            mf.mass_max,
        ) * d_gyr,
        half_width_kpc_km_s: spec.resonance.half_width(),
        libration_period_gyr: units::to_gyr(spec.resonance.libration_period()),
        rows,
        approximations: APPROXIMATIONS,
    }
}

/// A failed star's orbit as a report error, with the key that would help.
pub fn star_error(s: &Scenario, failure: orbits::StarFailure) -> ReportError {
    ReportError::Invalid(format!(
        "the orbit of {} could not be integrated; try a looser orbits.tolerance (now {:e})",
        failure, s.orbits.tolerance
    ))
}

/// Run the orbit ensemble of `s` on `threads` (None: rayon's default), `progress` once per
/// star: the stars (in star order) and the report.
pub fn orbit_ensemble(
    s: &Scenario,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<OrbitStar>, OrbitEnsembleReport), ReportError> {
    let spec = spec(s)?;
    let stars = orbits::run(&spec, threads, progress)?.map_err(|f| star_error(s, f))?;
    let report = report(s, &spec, &stars);
    Ok((stars, report))
}
