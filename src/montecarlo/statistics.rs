//! Estimators with standard errors over an ensemble, reduced in star order.
//!
//! D_measured(t) = <X^2> / (2 t) with X the per-star sum of all kicks up to t; its standard error
//! is the standard deviation of X^2 over stars / (2 t sqrt(N)). Per-kick variances are not used:
//! the fourth moment of one kick diverges (DESIGN.md 2.5), so their spread understates the error.
//! Fractions p carry the binomial error sqrt(p (1 - p) / N).

use super::encounter::Encounter;
use super::ensemble::StarRecord;

/// A value and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub value: f64,
    pub stderr: f64,
}

/// The sample mean and its standard error (sample standard deviation / sqrt(N)).
pub fn mean_with_error(values: impl IntoIterator<Item = f64>) -> Estimate {
    let v: Vec<f64> = values.into_iter().collect();
    let n = v.len() as f64;
    if v.is_empty() {
        return Estimate {
            value: f64::NAN,
            stderr: f64::NAN,
        };
    }
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    Estimate {
        value: mean,
        stderr: (var / n).sqrt(),
    }
}

/// The fraction of `true` and its binomial standard error.
pub fn fraction(flags: impl IntoIterator<Item = bool>) -> Estimate {
    let (mut k, mut n) = (0u64, 0u64);
    for f in flags {
        n += 1;
        k += f as u64;
    }
    let p = k as f64 / n as f64;
    Estimate {
        value: p,
        stderr: (p * (1.0 - p) / n as f64).sqrt(),
    }
}

/// Excess kurtosis <(X - <X>)^4> / <(X - <X>)^2>^2 - 3 of a sample (0 for a Gaussian; its
/// standard error is about sqrt(24 / N) for a Gaussian sample).
pub fn excess_kurtosis(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let m2 = values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let m4 = values.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
    m4 / (m2 * m2) - 3.0
}

/// The ensemble measurements at one output time (internal units: action kpc km/s, D in
/// kpc^2 (km/s)^2 per internal time unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSample {
    pub time: f64,
    /// sqrt(<X^2>), X = per-star kick sum.
    pub delta_i_rms: Estimate,
    /// <X^2> / (2t).
    pub diffusion: Estimate,
    pub escaped: Estimate,
    pub untrapped: Estimate,
}

/// The measurements at every output time.
pub fn time_series(records: &[StarRecord], times: &[f64]) -> Vec<TimeSample> {
    times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let sq = mean_with_error(records.iter().map(|r| r.snapshots[k].kick_sum.powi(2)));
            let rms = sq.value.sqrt();
            TimeSample {
                time: t,
                delta_i_rms: Estimate {
                    value: rms,
                    // delta method: d sqrt(m) = dm / (2 sqrt m)
                    stderr: sq.stderr / (2.0 * rms),
                },
                diffusion: Estimate {
                    value: sq.value / (2.0 * t),
                    stderr: sq.stderr / (2.0 * t),
                },
                escaped: fraction(records.iter().map(|r| r.snapshots[k].escaped)),
                untrapped: fraction(records.iter().map(|r| r.snapshots[k].untrapped)),
            }
        })
        .collect()
}

/// Of the escaped stars, the share whose escaping kick alone had |Delta I| >= the threshold
/// (NaN if none escaped), with its binomial error.
pub fn single_kick_escape_share(records: &[StarRecord]) -> Estimate {
    let escaped: Vec<bool> = records
        .iter()
        .filter(|r| r.last.escaped)
        .map(|r| r.last.escaped_by_single_kick)
        .collect();
    if escaped.is_empty() {
        return Estimate {
            value: f64::NAN,
            stderr: f64::NAN,
        };
    }
    fraction(escaped)
}

/// The largest single kick (by |Delta I|) in the ensemble, and the star that received it
/// (the lowest index wins a tie, so the answer does not depend on the reduction order).
pub fn largest_kick(records: &[StarRecord]) -> Option<(u64, Encounter)> {
    let mut best: Option<(u64, Encounter)> = None;
    for r in records {
        let e = r.last.largest_kick;
        if best.is_none_or(|(_, b)| e.delta_i.abs() > b.delta_i.abs()) {
            best = Some((r.last.index, e));
        }
    }
    best
}

/// Excess kurtosis of the per-star kick sums in each mass bin at output time `k`: where it is far
/// from 0 (compared with sqrt(24/N)), the Gaussian (diffusion) picture fails for that bin.
pub fn bin_kurtosis(records: &[StarRecord], k: usize) -> Vec<f64> {
    let bins = records.first().map_or(0, |r| r.bin_sums[k].len());
    (0..bins)
        .map(|b| {
            let v: Vec<f64> = records.iter().map(|r| r.bin_sums[k][b]).collect();
            excess_kurtosis(&v)
        })
        .collect()
}

/// <X_b^2> / (2t) per mass bin at output time `k`, with its standard error: each bin's share of
/// D_measured (the bins are independent Poisson processes, so the shares add).
pub fn bin_diffusion(records: &[StarRecord], k: usize, t: f64) -> Vec<Estimate> {
    let bins = records.first().map_or(0, |r| r.bin_sums[k].len());
    (0..bins)
        .map(|b| {
            let e = mean_with_error(records.iter().map(|r| r.bin_sums[k][b].powi(2)));
            Estimate {
                value: e.value / (2.0 * t),
                stderr: e.stderr / (2.0 * t),
            }
        })
        .collect()
}

/// Total encounters in the ensemble.
pub fn total_encounters(records: &[StarRecord]) -> u64 {
    records.iter().map(|r| r.last.encounters).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kurtosis_of_two_point_law_is_minus_two() {
        let v: Vec<f64> = (0..1000)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!((excess_kurtosis(&v) + 2.0).abs() < 1e-12);
    }

    #[test]
    fn binomial_error_is_exact_formula() {
        let f = fraction([true, false, false, false]);
        assert_eq!(f.value, 0.25);
        assert!((f.stderr - (0.25f64 * 0.75 / 4.0).sqrt()).abs() < 1e-15);
    }
}
