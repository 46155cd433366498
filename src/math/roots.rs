//! Bracketed root finding.
//!
//! Why not argmin's `BrentRoot`? It stops at a requested tolerance (eff_tol = 2 eps |b| +
//! tol/2), where the callers here (the erasure mass, resonance radii) want the root to f64's
//! resolution with no tolerance to choose, which bisection gives in at most ~60 halvings of a
//! bracket of doubles; and argmin 0.11.0 brings rand 0.9.5 beside the program's rand 0.10
//! (checked with `cargo tree`, 2026-12-15). A handful of roots per command makes speed moot.

/// A root of `f` in [a, b], where f(a) and f(b) differ in sign, by bisection to the
/// resolution of f64 (at most 200 halvings). Returns `None` if the bracket does not change sign.
/// Bisection is chosen for robustness: the callers need a handful of roots, not speed.
pub fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> Option<f64> {
    let mut fa = f(a);
    let fb = f(b);
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if !(fa.signum() != fb.signum()) || !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a.min(b) || m >= a.max(b) {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return Some(m);
        }
        if fm.signum() == fa.signum() {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_finds_sqrt_two() {
        let r = bisect(|x| x * x - 2.0, 0.0, 3.0).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-15);
        assert!(bisect(|x| x * x + 1.0, -1.0, 1.0).is_none());
    }
}
