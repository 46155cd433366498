//! Per-star views of Monte Carlo ensembles for figures: the distribution of one
//! star's summed kicks Delta I at a time against the Gaussian of the same variance (the heavy
//! tail of docs/design.md 2.5), and the stars' (theta, x) at a few output times over the separatrix.
//! Both run the scenario's sampler through `report::run` / `montecarlo::ensemble` exactly as
//! `erasure run` does (one stream per star from (seed, star index)); external units (actions
//! kpc km/s, times Gyr).

use super::ReportError;
use super::figures::Curve;
use super::run::{run_scenario, setup};
use crate::montecarlo::ensemble;
use crate::scenario::Scenario;
use crate::units;
use serde::Serialize;
use std::f64::consts::PI;

/// The histogram of the per-star kick sums X = Delta I at `time_gyr` (free diffusion: the
/// pendulum plays no part in the sum of kicks), in units of their sample standard deviation
/// sigma = sqrt(<X^2>), as a probability density in X/sigma, beside the unit Gaussian density
/// (the Gaussian of the same variance) and the Gaussian of the analytic variance 2 D_II t.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KickDistribution {
    pub time_gyr: f64,
    pub stars: u64,
    /// sqrt(<X^2>) over the stars, kpc km/s.
    pub sigma_kpc_km_s: f64,
    /// sqrt(2 D_II t) with the analytic D_II of the run, kpc km/s.
    pub sigma_analytic_kpc_km_s: f64,
    /// <X^4>/<X^2>^2 - 3 over the stars (0 for a Gaussian).
    pub excess_kurtosis: f64,
    /// Bin edges in X/sigma (symmetric, equal widths, covering every star).
    pub edges: Vec<f64>,
    /// Stars per bin.
    pub counts: Vec<u64>,
    /// counts / (stars * bin width): density per unit X/sigma.
    pub density: Vec<f64>,
    /// Fraction of stars with |X| > k sigma for k = 3, 5, 10, and the Gaussian's.
    pub tail_fractions: Vec<TailFraction>,
    /// The unit Gaussian density over the bins' range (400 points).
    pub gaussian: Curve,
    /// The Gaussian of variance 2 D_II t in units of the sample sigma.
    pub gaussian_analytic: Curve,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TailFraction {
    pub sigmas: f64,
    pub measured: f64,
    pub gaussian: f64,
}

/// P(|Z| > k) for a unit Gaussian: erfc(k / sqrt 2).
fn gaussian_tail(k: f64) -> f64 {
    crate::math::special::erfc(k / std::f64::consts::SQRT_2)
}

/// The kick sums of `stars` stars of `base` after `time_gyr` in free-diffusion mode (the
/// scenario's sampler and kicks), in `bins` equal bins over [-L, L], L = max |X|/sigma.
pub fn kick_distribution(
    base: &Scenario,
    stars: u64,
    time_gyr: f64,
    bins: usize,
    threads: Option<usize>,
) -> Result<KickDistribution, ReportError> {
    let s = base
        .with_override("ensemble.stars", toml::Value::Integer(stars as i64))
        .and_then(|s| s.with_override("ensemble.duration_gyr", toml::Value::Float(time_gyr)))
        .and_then(|s| {
            s.with_override(
                "ensemble.output_interval_myr",
                toml::Value::Float(time_gyr * 1e3),
            )
        })
        .and_then(|s| s.with_override("ensemble.mode", toml::Value::String("free".into())))
        .map_err(|e| ReportError::Invalid(e.to_string()))?;
    let setup = setup(&s)?;
    let out = run_scenario(&setup, threads, true, &|| {})?;
    let rows = out.stars.unwrap_or_default();
    let x: Vec<f64> = rows.iter().map(|r| r.kick_sum).collect();
    let n = x.len() as f64;
    let m2 = x.iter().map(|v| v * v).sum::<f64>() / n;
    let m4 = x.iter().map(|v| v.powi(4)).sum::<f64>() / n;
    let sigma = m2.sqrt();
    let reach = x.iter().map(|v| (v / sigma).abs()).fold(0.0, f64::max) * (1.0 + 1e-9);
    let bins = bins.max(2);
    let width = 2.0 * reach / bins as f64;
    let edges: Vec<f64> = (0..=bins).map(|i| -reach + width * i as f64).collect();
    let mut counts = vec![0u64; bins];
    for v in &x {
        let k = (((v / sigma) + reach) / width).floor() as usize;
        counts[k.min(bins - 1)] += 1;
    }
    let density = counts.iter().map(|&c| c as f64 / (n * width)).collect();
    let tail_fractions = [3.0, 5.0, 10.0]
        .iter()
        .map(|&k| TailFraction {
            sigmas: k,
            measured: x.iter().filter(|v| v.abs() > k * sigma).count() as f64 / n,
            gaussian: gaussian_tail(k),
        })
        .collect();
    let t = units::from_gyr(time_gyr);
    let sigma_analytic = (2.0 * out.summary.d_analytic * t).sqrt();
    let xs: Vec<f64> = (0..=400)
        .map(|i| -reach + 2.0 * reach * i as f64 / 400.0)
        .collect();
    let normal = |x: f64, s: f64| (-0.5 * (x / s).powi(2)).exp() / (s * (2.0 * PI).sqrt());
    let q = sigma_analytic / sigma;
    Ok(KickDistribution {
        gaussian: Curve {
            label: "unit Gaussian".into(),
            x: xs.clone(),
            y: xs.iter().map(|&x| normal(x, 1.0)).collect(),
        },
        gaussian_analytic: Curve {
            label: "Gaussian of variance 2 D_II t".into(),
            y: xs.iter().map(|&x| normal(x, q)).collect(),
            x: xs,
        },
        time_gyr,
        stars: rows.len() as u64,
        sigma_kpc_km_s: sigma,
        sigma_analytic_kpc_km_s: sigma_analytic,
        excess_kurtosis: m4 / (m2 * m2) - 3.0,
        edges,
        counts,
        density,
        tail_fractions,
    })
}

/// The stars' (theta, x) at one output time; x = I - I_res in units of Delta I_half.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseSnapshot {
    pub time_gyr: f64,
    pub theta_rad: Vec<f64>,
    pub x_over_half_width: Vec<f64>,
    /// Escaped (crossed the separatrix at least once) by this time.
    pub escaped: Vec<bool>,
    pub escaped_fraction: f64,
}

/// The ensemble of a scenario in (theta, x) at the output times nearest `times_gyr`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseSpace {
    pub stars: u64,
    pub half_width_kpc_km_s: f64,
    pub libration_period_gyr: f64,
    /// The stars' initial (theta, x/Delta I_half), as the first snapshot at t = 0.
    pub snapshots: Vec<PhaseSnapshot>,
}

/// Run `stars` stars of `base` (its mode, sampler and kicks) for max(`times_gyr`) with outputs
/// every `interval_gyr`, and keep (theta, x) at the output times nearest each of `times_gyr`
/// (0: the initial state).
pub fn phase_space(
    base: &Scenario,
    stars: u64,
    times_gyr: &[f64],
    interval_gyr: f64,
    threads: Option<usize>,
) -> Result<PhaseSpace, ReportError> {
    let end = times_gyr.iter().copied().fold(interval_gyr, f64::max);
    let s = base
        .with_override("ensemble.stars", toml::Value::Integer(stars as i64))
        .and_then(|s| s.with_override("ensemble.duration_gyr", toml::Value::Float(end)))
        .and_then(|s| {
            s.with_override(
                "ensemble.output_interval_myr",
                toml::Value::Float(interval_gyr * 1e3),
            )
        })
        .map_err(|e| ReportError::Invalid(e.to_string()))?;
    let setup = setup(&s)?;
    let sampler = setup.sampler();
    let dynamics = setup.dynamics();
    let records = ensemble::run_range(
        &setup.spec,
        &dynamics,
        &sampler,
        0..setup.spec.stars,
        threads,
        &|| {},
    )?;
    let hw = setup.resonance.half_width();
    let out_times: Vec<f64> = setup
        .spec
        .output_times()
        .iter()
        .map(|&t| units::to_gyr(t))
        .collect();
    let mut snapshots = Vec::new();
    for &want in times_gyr {
        let snap = if want <= 0.0 {
            PhaseSnapshot {
                time_gyr: 0.0,
                theta_rad: records.iter().map(|r| r.initial.0).collect(),
                x_over_half_width: records.iter().map(|r| r.initial.1 / hw).collect(),
                escaped: vec![false; records.len()],
                escaped_fraction: 0.0,
            }
        } else {
            let k = (0..out_times.len())
                .min_by(|&a, &b| {
                    (out_times[a] - want)
                        .abs()
                        .total_cmp(&(out_times[b] - want).abs())
                })
                .unwrap_or(0);
            let escaped: Vec<bool> = records.iter().map(|r| r.snapshots[k].escaped).collect();
            PhaseSnapshot {
                time_gyr: out_times[k],
                theta_rad: records.iter().map(|r| r.snapshots[k].theta).collect(),
                x_over_half_width: records.iter().map(|r| r.snapshots[k].x / hw).collect(),
                escaped_fraction: escaped.iter().filter(|&&e| e).count() as f64
                    / records.len().max(1) as f64,
                escaped,
            }
        };
        snapshots.push(snap);
    }
    Ok(PhaseSpace {
        stars: records.len() as u64,
        half_width_kpc_km_s: hw,
        libration_period_gyr: units::to_gyr(setup.resonance.libration_period()),
        snapshots,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The histogram's density integrates to 1 and counts every star; the excess kurtosis of the
    /// fiducial CDM kick sums is above 1, which a Gaussian sample of 400 (standard error of the
    /// excess kurtosis sqrt(24/400) = 0.24) would reach with probability below 1e-4: the kicks
    /// are heavy-tailed (docs/design.md 2.5). The phase-space snapshots carry every star with theta
    /// in (-pi, pi] at the output time asked for.
    #[test]
    fn kick_sums_are_heavy_tailed_and_snapshots_hold_every_star() {
        let base = crate::scenario::load(None).unwrap();
        let d = kick_distribution(&base, 400, 0.2, 40, Some(1)).unwrap();
        assert_eq!(d.stars, 400);
        assert_eq!(d.counts.iter().sum::<u64>(), 400);
        let width = d.edges[1] - d.edges[0];
        let total: f64 = d.density.iter().map(|p| p * width).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(d.excess_kurtosis > 1.0, "{}", d.excess_kurtosis);
        let p = phase_space(&base, 50, &[0.0, 0.5, 1.0], 0.25, Some(1)).unwrap();
        assert_eq!(p.snapshots.len(), 3);
        assert!((p.snapshots[2].time_gyr - 1.0).abs() < 1e-9);
        for s in &p.snapshots {
            assert_eq!(s.theta_rad.len(), 50);
            assert!(
                s.theta_rad
                    .iter()
                    .all(|t| *t > -std::f64::consts::PI - 1e-12
                        && *t <= std::f64::consts::PI + 1e-12)
            );
        }
    }
}
