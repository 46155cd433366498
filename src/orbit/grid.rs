//! The paper's grid of flybys over (M, b, |w|) (`sec:comparison_results`, Table 2; docs/design.md
//! 2.6) and the (M, r_s) map of Delta I / (2 Delta I_half) (`fig:DeltaI_grid`), in parallel.
//!
//! Every grid point averages Delta L_z over the slow angles of one shared unperturbed orbit, as
//! the paper does; R^2 (scikit-learn's r2_score) treats the simulated Delta L_z as the truth and
//! the impulse approximation as the prediction. Grid orbits are integrated from t = 0 to the
//! last slow angle's t_enc + largest delay (nothing later is measured), not to the run's end.
//! Points are computed independently and collected by index, so results do not depend on the
//! thread count.

use super::failure::EncounterFailure;
use super::flyby::{Encounter, FlybySetup, Geometry, UnperturbedOrbit, r2_score};
use crate::subhalo::SubhaloProfile;
use rayon::prelude::*;

/// Grid axes: masses M_sun (log-spaced), impact parameters kpc and speeds |w| km/s (linear, both
/// ends included, from 0).
#[derive(Clone, Debug, PartialEq)]
pub struct GridAxes {
    pub masses: Vec<f64>,
    pub impact_parameters: Vec<f64>,
    pub speeds: Vec<f64>,
}

/// n points log-spaced over [lo, hi] (lo alone if n = 1).
pub fn log_spaced(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

/// n points over [lo, hi], ends included (lo alone if n = 1).
pub fn linear_spaced(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![lo];
    }
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// One grid point, averaged over slow angles.
#[derive(Clone, Debug, PartialEq)]
pub struct GridPoint {
    pub mass: f64,
    pub scale_radius: f64,
    pub impact_parameter: f64,
    /// |w|, km/s.
    pub speed: f64,
    /// Mean |u| over slow angles, km/s.
    pub relative_speed: f64,
    /// Mean simulated Delta L_z per delay, kpc km/s.
    pub delta_lz_sim: Vec<f64>,
    /// Mean impulse-approximation Delta L_z, kpc km/s.
    pub delta_lz_impulse: f64,
    pub evaluations: usize,
}

/// The grid's results: points in (mass, b, |w|) row-major order and R^2 per mass and delay.
#[derive(Clone, Debug, PartialEq)]
pub struct GridResult {
    pub axes: GridAxes,
    pub geometry: Geometry,
    pub points: Vec<GridPoint>,
    /// r2[mass][delay].
    pub r2_per_mass: Vec<Vec<f64>>,
    /// R^2 over all masses together, per delay.
    pub r2_all: Vec<f64>,
}

/// Mean over the slow angles of `orbit` of one encounter's outcome; a failed orbit is
/// reported with its encounter and slow angle.
pub fn averaged_encounter(
    setup: &FlybySetup,
    orbit: &UnperturbedOrbit,
    encounter: &Encounter,
) -> Result<GridPoint, EncounterFailure> {
    let n = orbit.encounter_times.len();
    let max_delay = orbit.delays.iter().cloned().fold(0.0, f64::max);
    let mut sim = vec![0.0; orbit.delays.len()];
    let (mut imp, mut speed, mut evals) = (0.0, 0.0, 0);
    for k in 0..n {
        let t_end = (orbit.encounter_times[k] + max_delay).min(setup.duration);
        let out = setup
            .perturbed(encounter, orbit, k, t_end)
            .map_err(|e| setup.encounter_failure(encounter, orbit, k, e))?;
        for (s, d) in sim.iter_mut().zip(&out.delta_lz_sim) {
            *s += d / n as f64;
        }
        imp += out.delta_lz_impulse / n as f64;
        speed += out.relative_speed / n as f64;
        evals += out.evaluations;
    }
    Ok(GridPoint {
        mass: encounter.mass,
        scale_radius: encounter.scale_radius,
        impact_parameter: encounter.impact_parameter,
        speed: encounter.speed,
        relative_speed: speed,
        delta_lz_sim: sim,
        delta_lz_impulse: imp,
        evaluations: evals,
    })
}

/// Run the grid: every (M, b, |w|) with r_s = `profile`.scale_radius(M); `tick` is called once
/// per finished point (from worker threads; for a progress bar).
pub fn run_grid(
    setup: &FlybySetup,
    orbit: &UnperturbedOrbit,
    profile: &SubhaloProfile,
    axes: &GridAxes,
    geometry: Geometry,
    tick: &(dyn Fn() + Sync),
) -> Result<GridResult, EncounterFailure> {
    let (nb, nw) = (axes.impact_parameters.len(), axes.speeds.len());
    let n = axes.masses.len() * nb * nw;
    let points: Vec<GridPoint> = (0..n)
        .into_par_iter()
        .map(|idx| {
            let (i, j, k) = (idx / (nb * nw), (idx / nw) % nb, idx % nw);
            let mass = axes.masses[i];
            let encounter = Encounter {
                kind: profile.kind,
                mass,
                scale_radius: profile.scale_radius(mass),
                impact_parameter: axes.impact_parameters[j],
                speed: axes.speeds[k],
                geometry,
            };
            let p = averaged_encounter(setup, orbit, &encounter);
            tick();
            p
        })
        .collect::<Result<_, _>>()?;
    let nd = orbit.delays.len();
    let per = nb * nw;
    let r2_for = |range: std::ops::Range<usize>, d: usize| {
        let truth: Vec<f64> = points[range.clone()]
            .iter()
            .map(|p| p.delta_lz_sim[d])
            .collect();
        let pred: Vec<f64> = points[range].iter().map(|p| p.delta_lz_impulse).collect();
        r2_score(&truth, &pred)
    };
    let r2_per_mass = (0..axes.masses.len())
        .map(|i| (0..nd).map(|d| r2_for(i * per..(i + 1) * per, d)).collect())
        .collect();
    let r2_all = (0..nd).map(|d| r2_for(0..n, d)).collect();
    Ok(GridResult {
        axes: axes.clone(),
        geometry,
        points,
        r2_per_mass,
        r2_all,
    })
}

/// The (M, r_s) map's encounters: every mass with every r_s, at b = `b_over_rs` r_s and one
/// speed |w| (km/s) and geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct MapAxes {
    pub kind: crate::subhalo::ProfileKind,
    pub masses: Vec<f64>,
    pub scale_radii: Vec<f64>,
    pub b_over_rs: f64,
    pub speed: f64,
    pub geometry: Geometry,
}

/// The (M, r_s) map: Delta L_z^sim at the delays of `orbit` (build it with the reference delay
/// alone), averaged over slow angles. Returns points in (mass, r_s) row-major order.
pub fn run_map(
    setup: &FlybySetup,
    orbit: &UnperturbedOrbit,
    axes: &MapAxes,
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<GridPoint>, EncounterFailure> {
    let nr = axes.scale_radii.len();
    (0..axes.masses.len() * nr)
        .into_par_iter()
        .map(|idx| {
            let (i, j) = (idx / nr, idx % nr);
            let encounter = Encounter {
                kind: axes.kind,
                mass: axes.masses[i],
                scale_radius: axes.scale_radii[j],
                impact_parameter: axes.b_over_rs * axes.scale_radii[j],
                speed: axes.speed,
                geometry: axes.geometry,
            };
            let p = averaged_encounter(setup, orbit, &encounter);
            tick();
            p
        })
        .collect()
}
