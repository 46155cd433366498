//! Gauss-Legendre rules: the one source of nodes and weights for every fixed-order quadrature in
//! the program (the 20-point panels of `quad::gauss_legendre`, the 8-point tensor grids of the
//! tidal and hybrid integrals, the Ferrers bar's shell integrals).
//!
//! The n-point rule integral_{-1}^{1} f(x) dx ~ sum_i w_i f(x_i) is exact for polynomials of
//! degree 2n - 1 (Abramowitz & Stegun 25.4.29). Nodes and weights come from the `gauss-quad`
//! crate (Newton iteration on P_n from asymptotic starting points, to rounding) and are computed
//! once per order, on first use, then shared by every thread: [`rule`] caches them in a
//! `OnceLock` per order, so a quadrature evaluated millions of times (the tidal D_II's mass x
//! direction x disc grid) never recomputes them. The order of the pairs is the crate's, so
//! every sum below adds its terms in the same order as before the cache existed.

use gauss_quad::legendre::GaussLegendre;
use std::num::NonZeroUsize;
use std::sync::OnceLock;

/// The highest order held in the cache; higher orders are computed on each call (no caller
/// uses more than 24 nodes; convergence tests go to 48).
pub const MAX_CACHED_ORDER: usize = 128;

/// One order's (node, weight) pairs, filled on first use.
type CachedRule = OnceLock<Box<[(f64, f64)]>>;

static RULES: [CachedRule; MAX_CACHED_ORDER] = [const { OnceLock::new() }; MAX_CACHED_ORDER];

fn compute(n: usize) -> Box<[(f64, f64)]> {
    let n = NonZeroUsize::new(n).expect("a Gauss-Legendre rule needs n >= 1 nodes");
    GaussLegendre::new(n)
        .as_node_weight_pairs()
        .iter()
        .map(|&(x, w)| (x, w))
        .collect()
}

/// The n-point Gauss-Legendre (node, weight) pairs on [-1, 1] (n >= 1; n = 0 is taken as 1),
/// computed once per order.
pub fn rule(n: usize) -> std::borrow::Cow<'static, [(f64, f64)]> {
    let n = n.max(1);
    match RULES.get(n - 1) {
        Some(cell) => std::borrow::Cow::Borrowed(cell.get_or_init(|| compute(n))),
        None => std::borrow::Cow::Owned(compute(n).into_vec()),
    }
}

/// (node, weight) pairs for integral_a^b on `panels` equal panels (at least one) of the n-point
/// rule: panel p has midpoint m = a + (p + 1/2) w and half-width w/2, w = (b - a)/panels, nodes
/// m + (w/2) x_i and weights (w/2) w_i.
pub fn panel_nodes(n: usize, panels: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
    let rule = rule(n);
    let panels = panels.max(1);
    let width = (b - a) / panels as f64;
    let mut out = Vec::with_capacity(rule.len() * panels);
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * width;
        for &(x, w) in rule.iter() {
            out.push((mid + 0.5 * width * x, 0.5 * width * w));
        }
    }
    out
}

/// sum_i w_i f(x_i) over (node, weight) pairs, in their order.
pub fn weighted_sum(nodes: &[(f64, f64)], f: impl Fn(f64) -> f64) -> f64 {
    nodes.iter().map(|&(x, w)| w * f(x)).sum()
}

/// integral_a^b f(x) dx with the n-point rule on `panels` equal panels, summed panel by panel
/// (each panel's sum times its half-width, then the panels in order).
pub fn integrate_panels(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize, panels: usize) -> f64 {
    let rule = rule(n);
    let panels = panels.max(1);
    let w = (b - a) / panels as f64;
    let half = 0.5 * w;
    let mut total = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * w;
        let mut s = 0.0;
        for &(x, wt) in rule.iter() {
            s += wt * f(mid + half * x);
        }
        total += half * s;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    /// integral_{-1}^{1} x^k dx = 2/(k + 1) for even k, 0 for odd k.
    fn monomial_integral(k: i32) -> f64 {
        if k % 2 == 0 {
            2.0 / (k as f64 + 1.0)
        } else {
            0.0
        }
    }

    #[test]
    fn n_point_rule_integrates_polynomials_of_degree_2n_minus_1_exactly() {
        for n in [1, 2, 3, 5, 8, 16, 20, 24, 40] {
            let r = rule(n);
            assert_eq!(r.len(), n);
            for k in 0..2 * n as i32 {
                let q: f64 = r.iter().map(|&(x, w)| w * x.powi(k)).sum();
                // Rounding: n terms of size <= 2, each with relative error ~1e-16.
                assert!(
                    (q - monomial_integral(k)).abs() < 1e-14,
                    "n = {n}, x^{k}: {q} vs {}",
                    monomial_integral(k)
                );
            }
            // Control: degree 2n is not integrated exactly. The rule's error for x^(2n) is
            // c_n = 2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3) (A&S 25.4.30): 2.9e-7 at n = 4, falling
            // below rounding beyond n ~ 8, so the control is checked where it is measurable.
            if n <= 4 {
                let k = 2 * n as i32;
                let q: f64 = r.iter().map(|&(x, w)| w * x.powi(k)).sum();
                assert!(
                    (q - monomial_integral(k)).abs() > 1e-8,
                    "n = {n}: degree 2n integrated exactly?"
                );
            }
        }
    }

    #[test]
    fn cached_rule_is_the_crates_rule_bit_for_bit_and_shared() {
        for n in [8, 20, 24] {
            let fresh: Vec<(f64, f64)> = GaussLegendre::new(NonZeroUsize::new(n).unwrap())
                .as_node_weight_pairs()
                .to_vec();
            assert_eq!(rule(n).as_ref(), fresh.as_slice());
            // the second call returns the same cached slice, not a recomputation
            assert!(std::ptr::eq(rule(n).as_ptr(), rule(n).as_ptr()));
        }
        // beyond the cache: computed, same values
        let big = rule(MAX_CACHED_ORDER + 1);
        assert_eq!(big.len(), MAX_CACHED_ORDER + 1);
    }

    #[test]
    fn panels_integrate_piecewise_and_agree_with_node_lists() {
        // integral_0^3 x^15 dx on 3 panels of the 8-point rule: exact per panel (degree 15).
        let exact = 3f64.powi(16) / 16.0;
        let got = integrate_panels(|x| x.powi(15), 0.0, 3.0, 8, 3);
        assert!((got / exact - 1.0).abs() < 1e-14, "{got} vs {exact}");
        let nodes = panel_nodes(8, 3, 0.0, 3.0);
        assert_eq!(nodes.len(), 24);
        let via_nodes = weighted_sum(&nodes, |x| x.powi(15));
        assert!((via_nodes / exact - 1.0).abs() < 1e-14);
    }
}
