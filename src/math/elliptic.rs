//! Complete elliptic integrals of the first and second kind by the arithmetic-geometric mean.
//!
//! K(k) = int_0^{pi/2} dphi / sqrt(1 - k^2 sin^2 phi),
//! E(k) = int_0^{pi/2} sqrt(1 - k^2 sin^2 phi) dphi, modulus k in [0, 1).
//!
//! AGM: a0 = 1, b0 = sqrt(1 - k^2), c0 = k; a_{n+1} = (a_n + b_n)/2, b_{n+1} = sqrt(a_n b_n),
//! c_{n+1} = (a_n - b_n)/2. Then K = pi / (2 a_inf) and E = K (1 - sum_n 2^(n-1) c_n^2)
//! (Abramowitz & Stegun 1964, 17.6.3-17.6.4). Convergence is quadratic: about 6 iterations for
//! double precision away from k = 1; near k = 1, K grows like ln(4/k'), and the AGM still
//! converges (b0 = k' is small but positive).

use std::f64::consts::PI;

/// K(k) and E(k) together (one AGM). `k` is the modulus (not the parameter m = k^2), 0 <= k < 1.
pub fn complete_elliptic_k_e(k: f64) -> (f64, f64) {
    debug_assert!((0.0..1.0).contains(&k), "modulus {k} outside [0, 1)");
    let mut a = 1.0_f64;
    // k' = sqrt(1 - k^2) computed as sqrt((1-k)(1+k)) to keep digits as k -> 1.
    let mut b = ((1.0 - k) * (1.0 + k)).sqrt();
    let mut c = k;
    let mut sum = 0.5 * c * c; // 2^(0-1) c0^2
    let mut power = 0.5;
    for _ in 0..64 {
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
        let a_next = 0.5 * (a + b);
        let b_next = (a * b).sqrt();
        // c_{n+1} = (a_n - b_n)/2 = c_n^2 / (4 a_{n+1}): the quotient form avoids the cancellation
        // of a_n - b_n once the means agree to many digits.
        c = c * c / (4.0 * a_next);
        a = a_next;
        b = b_next;
        power *= 2.0;
        sum += power * c * c;
    }
    let big_k = PI / (2.0 * a);
    (big_k, big_k * (1.0 - sum))
}

/// K(k), the complete elliptic integral of the first kind (modulus k).
pub fn complete_elliptic_k(k: f64) -> f64 {
    complete_elliptic_k_e(k).0
}

/// E(k), the complete elliptic integral of the second kind (modulus k).
pub fn complete_elliptic_e(k: f64) -> f64 {
    complete_elliptic_k_e(k).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Midpoint-rule quadrature of the defining integrals (smooth periodic integrands: the
    /// midpoint rule converges geometrically, so 2000 points give ~1e-15 for k <= 0.99).
    fn by_quadrature(k: f64) -> (f64, f64) {
        let n = 2000;
        let h = 0.5 * PI / n as f64;
        let (mut kk, mut ee) = (0.0, 0.0);
        for i in 0..n {
            let s = ((i as f64 + 0.5) * h).sin();
            let d = (1.0 - k * k * s * s).sqrt();
            kk += h / d;
            ee += h * d;
        }
        (kk, ee)
    }

    #[test]
    fn agm_matches_defining_integrals() {
        for &k in &[0.0, 0.1, 0.5, 0.8, 0.95, 0.99] {
            let (kk, ee) = complete_elliptic_k_e(k);
            let (kq, eq) = by_quadrature(k);
            assert!((kk - kq).abs() < 1e-12 * kq, "K({k}) {kk} vs {kq}");
            assert!((ee - eq).abs() < 1e-12 * eq, "E({k}) {ee} vs {eq}");
        }
    }

    #[test]
    fn legendre_relation_holds() {
        // E K' + E' K - K K' = pi/2 (Legendre 1811), with k' = sqrt(1 - k^2).
        for &k in &[0.2_f64, 0.6, 0.9, 0.999] {
            let kp = ((1.0 - k) * (1.0 + k)).sqrt();
            let (kk, ee) = complete_elliptic_k_e(k);
            let (kkp, eep) = complete_elliptic_k_e(kp);
            let lhs = ee * kkp + eep * kk - kk * kkp;
            assert!((lhs - PI / 2.0).abs() < 1e-13, "k = {k}: {lhs}");
        }
    }

    #[test]
    fn k_grows_like_log_near_unit_modulus() {
        // K(k) -> ln(4/k') as k -> 1 (A&S 17.3.26); the next term is O(k'^2 ln k').
        let kp: f64 = 1e-3;
        let k = (1.0 - kp * kp).sqrt();
        let expected = (4.0 / kp).ln();
        assert!((complete_elliptic_k(k) - expected).abs() < 1e-5);
    }
}
