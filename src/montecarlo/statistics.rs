//! Estimators over an ensemble, built from mergeable power sums (`accumulate.rs`), with standard
//! errors and 68% intervals that hold at any number of stars N.
//!
//! - D_measured(t) = <X^2> / (2 t), X the per-star sum of all kicks up to t. Its standard error is
//!   the standard deviation of X^2 over stars / (2 t sqrt(N)) ([`mean_square`]); per-kick
//!   variances are not used: one kick's fourth moment diverges (docs/design.md 2.5), so their spread
//!   understates the error.
//! - Its 68% interval ([`mean_square_ci68`]) is the chi-squared interval of a variance with
//!   Satterthwaite's effective degrees of freedom. At small N (or with heavy-tailed X) the
//!   sampling law of <X^2> is skewed: usually low, now and then far high; the symmetric
//!   value +- stderr puts the truth above the upper end far more often than below the lower one.
//! - Fractions k/N carry the binomial standard error sqrt(p (1 - p) / N) (a large-N error: it is
//!   0 at 0/N and N/N) and the Clopper-Pearson 68% interval ([`clopper_pearson_ci68`]), which is
//!   never empty.
//! - The excess kurtosis of the kick sums is Fisher's G2 from k-statistics, with the spread it has
//!   for a Gaussian sample ([`excess_kurtosis`]): a diagnostic of non-Gaussianity.
//!
//! "68%" is the Gaussian one-sigma mass, erf(1/sqrt 2) = 0.682689..., with 0.158655... in each tail.
//!
//! A statistic that is undefined for the sample at hand (a standard error of one star, a kurtosis
//! of three, a share of no escapes) is a [`Stat`] holding [`NotAvailable`] with the reason, never
//! a NaN: each statistic states the smallest sample it needs, and outputs print the reason
//! ("n/a (1 star)") where a number would be.

use super::encounter::Encounter;
use super::ensemble::StarRecord;
use super::exact_sum::ExactSum;
use serde::{Deserialize, Serialize};
use statrs::distribution::{Beta, ChiSquared, ContinuousCDF};

/// The probability in each tail of a central 68% (one-sigma) interval: (1 - erf(1/sqrt 2)) / 2.
pub const ONE_SIGMA_TAIL: f64 = 0.158_655_253_931_457_05;

/// What a sample counts, for the reason of [`NotAvailable::TooFew`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Counted {
    Stars,
    Escapes,
}

/// Why a statistic is not available for the sample at hand: it is undefined there (not
/// unknown, not an error), so outputs show this reason where the number would be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NotAvailable {
    /// The sample has `count` stars (or escapes) where the statistic needs at least `needed`.
    TooFew {
        count: u64,
        needed: u64,
        of: Counted,
    },
    /// Every value of the sample is 0: no kick reached it (a D interval, the delta-method error
    /// of Delta I_rms).
    NoKicks,
    /// Every value of the sample is the same: nothing to divide by (a kurtosis; a z-score whose
    /// sigma is 0).
    NoSpread,
}

impl NotAvailable {
    pub fn too_few(count: u64, needed: u64, of: Counted) -> Self {
        Self::TooFew { count, needed, of }
    }
}

/// The reason as a table cell shows it: "1 star", "0 escapes", "< 4 stars", "no kicks".
impl std::fmt::Display for NotAvailable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let noun = |n: u64, of: Counted| match (of, n == 1) {
            (Counted::Stars, true) => "star",
            (Counted::Stars, false) => "stars",
            (Counted::Escapes, true) => "escape",
            (Counted::Escapes, false) => "escapes",
        };
        match *self {
            // below a need of 2 the count itself says it all ("1 star", "0 escapes")
            Self::TooFew { count, needed, of } if needed <= 2 => {
                write!(f, "{count} {}", noun(count, of))
            }
            Self::TooFew { needed, of, .. } => write!(f, "< {needed} {}", noun(needed, of)),
            Self::NoKicks => f.write_str("no kicks"),
            Self::NoSpread => f.write_str("no spread"),
        }
    }
}

/// A statistic, or why the sample at hand does not define it.
pub type Stat<T = f64> = Result<T, NotAvailable>;

/// "n/a (REASON)": how a text table shows a statistic that is not available.
pub fn not_available_text(reason: NotAvailable) -> String {
    format!("n/a ({reason})")
}

/// A statistic shown by `show`, or "n/a (REASON)" where the sample does not define it (the cell
/// of every text table and report).
pub fn stat_cell<T>(s: Stat<T>, show: impl FnOnce(T) -> String) -> String {
    s.map_or_else(not_available_text, show)
}

/// A value and its standard error (not available below 2 stars, or where the error divides by
/// a spread of 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub stderr: Stat,
}

/// A closed interval [lo, hi].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The interval scaled by `factor` > 0 (a change of units).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            lo: self.lo * factor,
            hi: self.hi * factor,
        }
    }
}

/// The count and the exact power sums S_p = sum x^p, p = 1..4, of a sample: mergeable (exact
/// sums) and serialisable, so partial samples from threads or processes combine to the bits of
/// one pass.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PowerSums {
    pub count: u64,
    sums: [ExactSum; 4],
}

impl PowerSums {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add one value. x^2, x^3, x^4 are rounded once each (the products are not exact; the
    /// sums are), which is the same rounding whatever the reduction order.
    #[inline]
    pub fn add(&mut self, x: f64) {
        let x2 = x * x;
        self.count += 1;
        self.sums[0].add(x);
        self.sums[1].add(x2);
        self.sums[2].add(x2 * x);
        self.sums[3].add(x2 * x2);
    }

    pub fn merge(&mut self, other: &Self) {
        self.count += other.count;
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            a.merge(b);
        }
    }

    /// S_p (p = 1..4), correctly rounded.
    pub fn sum(&self, p: usize) -> f64 {
        self.sums[p - 1].to_f64()
    }
}

/// The mean of x^2 and its standard error sqrt(s^2 / N), s^2 the unbiased sample variance of
/// x^2: (S4 - S2^2 / N) / (N - 1). Needs 1 star; its error needs 2.
pub fn mean_square(p: &PowerSums) -> Stat<Estimate> {
    if p.count == 0 {
        return Err(NotAvailable::too_few(0, 1, Counted::Stars));
    }
    let n = p.count as f64;
    let (s2, s4) = (p.sum(2), p.sum(4));
    let mean = s2 / n;
    let stderr = if p.count > 1 {
        let var = ((s4 - s2 * mean) / (n - 1.0)).max(0.0);
        Ok((var / n).sqrt())
    } else {
        Err(NotAvailable::too_few(p.count, 2, Counted::Stars))
    };
    Ok(Estimate {
        value: mean,
        stderr,
    })
}

/// The effective degrees of freedom of <x^2> (Satterthwaite 1946):
/// nu = 2 <x^2>^2 / Var(<x^2>) = 2 (value / stderr)^2 from [`mean_square`], capped at N.
///
/// Why: for Gaussian x of mean 0, N <x^2> / sigma^2 is chi-squared with N degrees of freedom. For
/// other laws Var(x^2) = sigma^4 (2 + kappa), kappa the excess kurtosis about 0, and matching the
/// first two moments of <x^2> to a scaled chi-squared gives nu = 2 N / (2 + kappa): the formula
/// above with kappa estimated from the sample. The cap at N is kappa >= 0, which holds for the kick
/// sums of a compound Poisson process (their fourth cumulant is Gamma t E[Delta I^4] > 0) and keeps
/// a sample whose spread of x^2 is low by chance from claiming more precision than a Gaussian one.
/// Fewer than 2 stars, or no spread: nu = N.
pub fn effective_degrees_of_freedom(p: &PowerSums) -> f64 {
    let n = p.count as f64;
    let nu = mean_square(p)
        .ok()
        .and_then(|e| Some(2.0 * (e.value / e.stderr.ok()?).powi(2)));
    match nu {
        Some(nu) if nu.is_finite() && nu > 0.0 => nu.min(n),
        _ => n,
    }
}

/// The 68% interval of E[x^2] from the sample: nu <x^2> / E[x^2] taken as chi-squared with nu
/// degrees of freedom ([`effective_degrees_of_freedom`]), so
/// E[x^2] in [nu <x^2> / q(1 - tail), nu <x^2> / q(tail)], q the chi-squared quantile, tail =
/// [`ONE_SIGMA_TAIL`]. Asymmetric: with nu = 24 it is [0.778, 1.398] <x^2>, and a heavy tail
/// (small nu) stretches it upwards. Needs 1 star (nu >= 1 > 0 then) and a kick (<x^2> > 0).
///
/// Coverage, measured by simulation in `tests/physics/montecarlo_statistics.rs` (seed 7; 20000 trials at
/// N = 24, 2000 at N = 1000):
/// - Gaussian x, N = 24 and 1000: each tail 0.147-0.152 (coverage 0.70; slightly conservative,
///   because the estimated nu, capped at N, can only widen the exact nu = N interval);
/// - heavy tails at N = 1000, Student t5 (kappa = 6) and a 5% component of 20 times the variance
///   (kappa = 13.5): coverage 0.68 and 0.67, tails within 0.03 of nominal;
/// - the same laws at N = 24 under-cover, 0.59 and 0.35, the truth lying above the interval 0.26
///   and 0.48 of the time (the symmetric value +- stderr: 0.35 and 0.54). A sample of 24 has
///   usually not met the rare strong kicks (0.95^24 = 0.29) and underestimates its own kurtosis;
///   no interval built from the sample alone can know of them. The chi-squared interval fixes the
///   skew (it misses on both sides in nearly the right proportion for near-Gaussian sums) but not
///   an unseen tail: at small N, read a D_measured far below D_II in the top mass decade as the
///   expected outcome, not as a contradiction.
pub fn mean_square_ci68(p: &PowerSums) -> Stat<Interval> {
    let e = mean_square(p)?;
    // not `<= 0.0` alone: a NaN sum (which no finite kick gives) must not pass either
    if e.value.is_nan() || e.value <= 0.0 {
        return Err(NotAvailable::NoKicks);
    }
    let nu = effective_degrees_of_freedom(p);
    // nu >= 1 here (N >= 1, and nu falls back to N), which ChiSquared accepts
    let chi = ChiSquared::new(nu).map_err(|_| NotAvailable::too_few(p.count, 1, Counted::Stars))?;
    Ok(Interval {
        lo: nu * e.value / chi.inverse_cdf(1.0 - ONE_SIGMA_TAIL),
        hi: nu * e.value / chi.inverse_cdf(ONE_SIGMA_TAIL),
    })
}

/// Fisher's G2 = k4 / k2^2 from the k-statistics (unbiased estimators of the second and fourth
/// cumulants; Fisher 1930, Joanes & Gill 1998 eq. 3), and the standard error G2 has for a
/// Gaussian sample, sqrt(24 N (N - 1)^2 / ((N - 3)(N - 2)(N + 3)(N + 5))) (~ sqrt(24/N)).
/// G2 is unbiased for Gaussian samples (tested: mean 0.0035, sd 0.919 against the quoted 0.918 at
/// N = 24). For heavy-tailed ones it is biased low (it cannot exceed a bound of order N) and
/// spreads far more than the quoted error (`tests/physics/montecarlo_statistics.rs`, seed 13): Student t5
/// (kappa = 6) gives mean 1.3, sd 2.3 at N = 24 and mean 4.4, sd 9.7 at N = 1000; a 5% component
/// of 20 times the variance (kappa = 13.5) gives mean 2.8, sd 4.3 at N = 24 and 12.7, 4.2 at
/// N = 1000. So read it as a diagnostic, not a measurement of kappa: 0 for a Gaussian; several
/// quoted errors above 0, the diffusion picture is in doubt for that mass bin; near 0 at small N
/// does not exclude a rare heavy tail. Needs 4 stars (k4 divides by (N - 1)(N - 2)(N - 3)) and a
/// spread (k2 > 0).
///
/// k2 = (N S2 - S1^2) / (N (N - 1)),
/// k4 = [(N^3 + N^2) S4 - 4 (N^2 + N) S3 S1 - 3 (N^2 - N) S2^2 + 12 N S2 S1^2 - 6 S1^4]
///      / (N (N - 1)(N - 2)(N - 3)),
/// evaluated on the power sums about the sample mean (rounded once from the exact sums), which
/// avoids the cancellation of raw sums when the mean is far from 0.
pub fn excess_kurtosis(p: &PowerSums) -> Stat<Estimate> {
    if p.count < 4 {
        return Err(NotAvailable::too_few(p.count, 4, Counted::Stars));
    }
    let n = p.count as f64;
    let (s1, s2, s3, s4) = (p.sum(1), p.sum(2), p.sum(3), p.sum(4));
    let m = s1 / n;
    // central sums C_p = sum (x - m)^p from the raw ones
    let c2 = s2 - n * m * m;
    let c4 = s4 - 4.0 * m * s3 + 6.0 * m * m * s2 - 3.0 * n * m.powi(4);
    if c2.is_nan() || c2 <= 0.0 {
        return Err(NotAvailable::NoSpread);
    }
    // with S1 = 0 (central sums) the k-statistics reduce to
    let k2 = c2 / (n - 1.0);
    let k4 = ((n * n * n + n * n) * c4 - 3.0 * (n * n - n) * c2 * c2)
        / (n * (n - 1.0) * (n - 2.0) * (n - 3.0));
    let se =
        (24.0 * n * (n - 1.0).powi(2) / ((n - 3.0) * (n - 2.0) * (n + 3.0) * (n + 5.0))).sqrt();
    Ok(Estimate {
        value: k4 / (k2 * k2),
        stderr: Ok(se),
    })
}

/// k/N and its binomial standard error sqrt(p (1 - p) / N); needs N >= 1 (`of` says what N
/// counts, for the reason).
pub fn fraction(k: u64, n: u64, of: Counted) -> Stat<Estimate> {
    if n == 0 {
        return Err(NotAvailable::too_few(0, 1, of));
    }
    let p = k as f64 / n as f64;
    Ok(Estimate {
        value: p,
        stderr: Ok((p * (1.0 - p) / n as f64).sqrt()),
    })
}

/// The Clopper-Pearson (1934) central 68% interval of a binomial proportion from k of N:
/// lo = B^-1(tail; k, N - k + 1) (0 if k = 0), hi = B^-1(1 - tail; k + 1, N - k) (1 if k = N),
/// B^-1 the Beta quantile, tail = [`ONE_SIGMA_TAIL`]. Needs N >= 1 (`of` says what N counts)
/// and k <= N.
///
/// Why Clopper-Pearson and not Wilson: each end is an exact one-sided 84% confidence bound, so
/// the coverage is at least 68% for every true p and every N (tested exactly in
/// `tests/physics/montecarlo_statistics.rs`), including where this program needs it most, at 0/N or
/// N/N (e.g. "no star of 24 escaped": hi = 1 - 0.1587^(1/24) = 0.0738). Wilson's score interval
/// has coverage closer to 68% on average, but dips well below it for p just above its upper end
/// at k = 0 (its upper end there, z^2 / (N + z^2) = 0.040 at N = 24, excludes values of p under
/// which 0/24 happens 38% of the time). The price is conservatism: the average coverage is above
/// 68%: computed exactly (in `tests/physics/montecarlo_statistics.rs`) over 400 values of p, the minimum
/// and mean coverage are 0.6925 and 0.835 at N = 24, 0.6845 and 0.724 at N = 1000.
pub fn clopper_pearson_ci68(k: u64, n: u64, of: Counted) -> Stat<Interval> {
    if n == 0 || k > n {
        return Err(NotAvailable::too_few(n, 1, of));
    }
    beta_interval(k, n).ok_or(NotAvailable::too_few(n, 1, of))
}

fn beta_interval(k: u64, n: u64) -> Option<Interval> {
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        Beta::new(kf, nf - kf + 1.0)
            .ok()?
            .inverse_cdf(ONE_SIGMA_TAIL)
    };
    let hi = if k == n {
        1.0
    } else {
        Beta::new(kf + 1.0, nf - kf)
            .ok()?
            .inverse_cdf(1.0 - ONE_SIGMA_TAIL)
    };
    Some(Interval { lo, hi })
}

/// The ensemble measurements at one output time (internal units: action kpc km/s, D in
/// kpc^2 (km/s)^2 per internal time unit), of at least one star ([`TimeSample::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeSample {
    pub time: f64,
    /// sqrt(<X^2>), X = per-star kick sum; its delta-method error needs 2 stars and a kick.
    pub delta_i_rms: Estimate,
    /// <X^2> / (2t).
    pub diffusion: Estimate,
    /// The 68% chi-squared interval of D ([`mean_square_ci68`] / (2t)); needs a kick.
    pub diffusion_ci68: Stat<Interval>,
    pub escaped: Estimate,
    /// Clopper-Pearson 68% interval of the escaped fraction.
    pub escaped_ci68: Interval,
    pub untrapped: Estimate,
    pub untrapped_ci68: Interval,
}

impl TimeSample {
    /// The sample at time `t` from the power sums of X over `stars` stars and the counts; not
    /// available without stars (nothing at that time is defined then).
    pub fn new(t: f64, kick_sums: &PowerSums, escaped: u64, untrapped: u64) -> Stat<Self> {
        let n = kick_sums.count;
        let sq = mean_square(kick_sums)?;
        let rms = sq.value.sqrt();
        // the delta method divides by sqrt(<X^2>), which is 0 before the first kick
        let rms_stderr = sq.stderr.and_then(|e| {
            if rms > 0.0 {
                // d sqrt(m) = dm / (2 sqrt m)
                Ok(e / (2.0 * rms))
            } else {
                Err(NotAvailable::NoKicks)
            }
        });
        Ok(Self {
            time: t,
            delta_i_rms: Estimate {
                value: rms,
                stderr: rms_stderr,
            },
            diffusion: Estimate {
                value: sq.value / (2.0 * t),
                stderr: sq.stderr.map(|e| e / (2.0 * t)),
            },
            diffusion_ci68: mean_square_ci68(kick_sums).map(|i| i.scaled(1.0 / (2.0 * t))),
            escaped: fraction(escaped, n, Counted::Stars)?,
            escaped_ci68: clopper_pearson_ci68(escaped, n, Counted::Stars)?,
            untrapped: fraction(untrapped, n, Counted::Stars)?,
            untrapped_ci68: clopper_pearson_ci68(untrapped, n, Counted::Stars)?,
        })
    }
}

/// The measurements at every output time from per-star records (the collect-then-reduce path,
/// kept for tests and small runs; it goes through the same accumulator as the streaming run).
pub fn time_series(records: &[StarRecord], times: &[f64]) -> Vec<TimeSample> {
    let bins = records.first().map_or(1, |r| r.bin_sums[0].len());
    let edges = vec![0.0; bins + 1];
    super::accumulate::EnsembleAccumulator::from_records(records, times, &edges, None).time_series()
}

/// The largest of two (star, kick) candidates by |Delta I|, the lower star index on a tie, so a
/// reduction in any order or grouping picks the same one.
pub fn larger_kick(
    a: Option<(u64, Encounter)>,
    b: Option<(u64, Encounter)>,
) -> Option<(u64, Encounter)> {
    match (a, b) {
        (None, x) | (x, None) => x,
        (Some((ia, ea)), Some((ib, eb))) => {
            let (ma, mb) = (ea.delta_i.abs(), eb.delta_i.abs());
            if mb > ma || (mb == ma && ib < ia) {
                Some((ib, eb))
            } else {
                Some((ia, ea))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sums(v: &[f64]) -> PowerSums {
        let mut p = PowerSums::new();
        v.iter().for_each(|&x| p.add(x));
        p
    }

    #[test]
    fn binomial_error_is_exact_formula() {
        let f = fraction(1, 4, Counted::Stars).unwrap();
        assert_eq!(f.value, 0.25);
        assert!((f.stderr.unwrap() - (0.25f64 * 0.75 / 4.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn one_sigma_tail_is_the_gaussian_one() {
        let p = 0.5 * libm::erfc(std::f64::consts::FRAC_1_SQRT_2);
        assert!((p - ONE_SIGMA_TAIL).abs() < 1e-16, "{p}");
        // chi-squared with 1 dof: P(chi2 <= 1) = erf(1/sqrt 2), so its quantile at 1 - 2 tail is 1
        let chi = ChiSquared::new(1.0).unwrap();
        assert!((chi.inverse_cdf(1.0 - 2.0 * ONE_SIGMA_TAIL) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn clopper_pearson_at_the_edges_has_closed_forms() {
        // k = 0: hi solves (1 - p)^N = tail; k = N: lo solves p^N = tail
        for n in [1u64, 5, 24, 1000] {
            let i = clopper_pearson_ci68(0, n, Counted::Stars).unwrap();
            assert_eq!(i.lo, 0.0);
            let want = 1.0 - ONE_SIGMA_TAIL.powf(1.0 / n as f64);
            assert!(
                (i.hi - want).abs() < 1e-9 * want.max(1e-3),
                "{n}: {} vs {want}",
                i.hi
            );
            let j = clopper_pearson_ci68(n, n, Counted::Stars).unwrap();
            assert_eq!(j.hi, 1.0);
            assert!((j.lo - ONE_SIGMA_TAIL.powf(1.0 / n as f64)).abs() < 1e-9);
        }
        assert!(clopper_pearson_ci68(0, 0, Counted::Stars).is_err());
    }

    #[test]
    fn kurtosis_of_two_point_law_is_its_k_statistic() {
        // +-1 alternating, N even: k2 = N / (N - 1), and G2 -> -2 as N grows
        let v: Vec<f64> = (0..1000)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let g = excess_kurtosis(&sums(&v)).unwrap();
        assert!((g.value + 2.0).abs() < 0.01, "{}", g.value);
        // shifting the sample leaves G2 unchanged (central sums)
        let shifted: Vec<f64> = v.iter().map(|x| x + 1e3).collect();
        let h = excess_kurtosis(&sums(&shifted)).unwrap();
        assert!((h.value - g.value).abs() < 1e-6);
        assert!((g.stderr.unwrap() - (24.0f64 / 1000.0).sqrt()).abs() < 0.01);
    }

    #[test]
    fn g2_matches_a_direct_k_statistic_evaluation() {
        // against the textbook formula on raw sums (Joanes & Gill 1998) for a small sample
        let v = [0.3, -1.2, 2.5, 0.0, 4.1, -0.7, 1.9];
        let n = v.len() as f64;
        let s = |p: i32| v.iter().map(|x: &f64| x.powi(p)).sum::<f64>();
        let (s1, s2, s3, s4) = (s(1), s(2), s(3), s(4));
        let k2 = (n * s2 - s1 * s1) / (n * (n - 1.0));
        let k4 =
            ((n.powi(3) + n * n) * s4 - 4.0 * (n * n + n) * s3 * s1 - 3.0 * (n * n - n) * s2 * s2
                + 12.0 * n * s2 * s1 * s1
                - 6.0 * s1.powi(4))
                / (n * (n - 1.0) * (n - 2.0) * (n - 3.0));
        let g = excess_kurtosis(&sums(&v)).unwrap();
        assert!(
            (g.value - k4 / (k2 * k2)).abs() < 1e-12,
            "{} vs {}",
            g.value,
            k4 / (k2 * k2)
        );
    }

    #[test]
    fn chi_squared_interval_is_asymmetric_and_brackets_the_estimate() {
        let v: Vec<f64> = (0..24)
            .map(|i| ((i * 37 % 24) as f64 - 11.5) / 7.0)
            .collect();
        let p = sums(&v);
        let e = mean_square(&p).unwrap();
        let i = mean_square_ci68(&p).unwrap();
        assert!(i.lo < e.value && e.value < i.hi);
        assert!(i.hi - e.value > e.value - i.lo, "{i:?} around {}", e.value);
        assert!(effective_degrees_of_freedom(&p) <= 24.0);
        // the factors quoted in `mean_square_ci68`'s doc for nu = 24
        let c = ChiSquared::new(24.0).unwrap();
        let lo = 24.0 / c.inverse_cdf(1.0 - ONE_SIGMA_TAIL);
        let hi = 24.0 / c.inverse_cdf(ONE_SIGMA_TAIL);
        assert!(
            (lo - 0.778).abs() < 5e-4 && (hi - 1.398).abs() < 5e-4,
            "{lo} {hi}"
        );
    }
}
