//! How heavy the upper tail of a sample of positive terms is, so that a mean's standard error
//! can be judged: the Hill estimator of the tail index and the share of the sum carried by the
//! largest terms.
//!
//! If P(X > x) ~ x^-alpha, the Hill estimator over the k largest of n terms,
//! alpha = k / sum_{i <= k} ln(x_(i) / x_(k+1)) (x_(1) >= x_(2) >= ...), has standard error
//! alpha / sqrt(k) (Hill 1975, Ann. Statist. 3, 1163). alpha < 2 means the terms' variance
//! diverges over the range sampled: the sample variance, and so a standard error built from it,
//! then understates the spread of the mean, and the mean of a finite sample is more often below
//! the expectation than above it (the rare large terms that make up the difference are
//! missing from most samples).

/// Hill's estimate of the tail index from the `k` largest of `values` (the terms > 0; fewer
/// than k + 1 of them, or k = 0, give `None`): (alpha, standard error alpha/sqrt(k)).
pub fn hill_tail_index(values: &[f64], k: usize) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| *x > 0.0).collect();
    if k == 0 || v.len() <= k {
        return None;
    }
    v.sort_by(|a, b| b.total_cmp(a));
    let threshold = v[k];
    let mean_log = v[..k].iter().map(|x| (x / threshold).ln()).sum::<f64>() / k as f64;
    let alpha = 1.0 / mean_log;
    Some((alpha, alpha / (k as f64).sqrt()))
}

/// The share of sum(values) (terms >= 0) carried by the largest ceil(fraction n) of them.
pub fn largest_share(values: &[f64], fraction: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(|a, b| b.total_cmp(a));
    let total: f64 = v.iter().sum();
    let k = ((fraction * v.len() as f64).ceil() as usize).min(v.len());
    if total > 0.0 {
        v[..k].iter().sum::<f64>() / total
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    // Pareto terms x = U^(-1/alpha) have tail index alpha exactly; the estimate must fall within
    // 4 of its own standard errors (alpha/sqrt(k)) of it.
    #[test]
    fn hill_recovers_the_index_of_pareto_terms() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for alpha in [1.0, 1.5, 3.0] {
            let x: Vec<f64> = (0..100_000)
                .map(|_| (1.0 - rng.random::<f64>()).powf(-1.0 / alpha))
                .collect();
            let (a, e) = hill_tail_index(&x, 1000).unwrap();
            assert!((a - alpha).abs() < 4.0 * e, "alpha {alpha}: {a} +- {e}");
        }
    }

    #[test]
    fn the_largest_share_counts_the_largest_terms() {
        let x = [1.0, 7.0, 1.0, 1.0];
        assert_eq!(largest_share(&x, 0.25), 0.7);
        assert_eq!(largest_share(&x, 1.0), 1.0);
        assert_eq!(hill_tail_index(&x, 4), None);
        assert_eq!(hill_tail_index(&x, 0), None);
    }
}
