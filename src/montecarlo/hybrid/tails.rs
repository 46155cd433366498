//! Speed tails integral_{u_min}^inf w(u) du from tables, and the direction average of the
//! fourth moment (module docs of `hybrid`).

use crate::subhalo::velocity::fisher_cosine_density;

/// integral_{u_min}^inf w(u) du for a fixed integrand, from a table of the tails at grid points
/// plus one 20-point Gauss-Legendre panel from u_min to the next grid point (in ln u below the
/// first grid point). The integrands here are smooth on the grid's scale (1.1 in ratio below
/// 50 km/s, then 5 km/s), so every panel is converged to rounding.
#[derive(Clone, Debug)]
pub(super) struct TailTable {
    pub(super) grid: Vec<f64>,
    /// tail[k] = integral_{grid[k]}^{top} w
    pub(super) tail: Vec<f64>,
}

pub(super) fn speed_grid(top: f64) -> Vec<f64> {
    let mut g = vec![1e-3];
    while *g.last().expect("non-empty") < 50.0 {
        let next = g.last().expect("non-empty") * 1.1;
        g.push(next);
    }
    while *g.last().expect("non-empty") < top {
        let next = g.last().expect("non-empty") + 5.0;
        g.push(next.min(top));
    }
    g
}

impl TailTable {
    pub(super) fn new(grid: &[f64], w: &(dyn Fn(f64) -> f64 + Sync)) -> Self {
        let pieces: Vec<f64> = grid
            .windows(2)
            .map(|p| crate::math::quad::gauss_legendre(w, p[0], p[1], 1))
            .collect();
        let mut tail = vec![0.0; grid.len()];
        for k in (0..grid.len() - 1).rev() {
            tail[k] = tail[k + 1] + pieces[k];
        }
        Self {
            grid: grid.to_vec(),
            tail,
        }
    }

    pub(super) fn above(&self, u_min: f64, w: &dyn Fn(f64) -> f64) -> f64 {
        let top = *self.grid.last().expect("non-empty");
        if u_min >= top {
            return 0.0;
        }
        if u_min < self.grid[0] {
            let (ta, tb) = (u_min.max(1e-300).ln(), self.grid[0].ln());
            let head = crate::math::quad::gauss_legendre(
                |t| {
                    let u = t.exp();
                    w(u) * u
                },
                ta,
                tb,
                1,
            );
            return head + self.tail[0];
        }
        let k = self.grid.partition_point(|&g| g <= u_min) - 1;
        crate::math::quad::gauss_legendre(w, u_min, self.grid[k + 1], 1) + self.tail[k + 1]
    }
}

/// (3/8) <(1 - mu^2)^2> of the Fisher law of concentration xi: the plane-and-direction average
/// of (b_hat . e_phi)^4 (<cos^4> = 3/8 over the plane). Moments by the recursion
/// m_n = [1 or coth xi] - (n/xi) m_(n-1) for xi >= 3 (no cancellation there), by 20-point
/// Gauss-Legendre below (the density is entire; exact to rounding for xi < 3).
pub(super) fn fourth_direction_factor(xi: f64) -> f64 {
    let m = if xi >= 3.0 {
        let coth = 1.0 / xi.tanh();
        let m1 = coth - 1.0 / xi;
        let m2 = 1.0 - 2.0 * m1 / xi;
        let m3 = coth - 3.0 * m2 / xi;
        let m4 = 1.0 - 4.0 * m3 / xi;
        1.0 - 2.0 * m2 + m4
    } else {
        crate::math::quad::gauss_legendre(
            |mu| (1.0 - mu * mu).powi(2) * fisher_cosine_density(mu, xi),
            -1.0,
            1.0,
            1,
        )
    };
    0.375 * m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourth_direction_factor_is_continuous_at_its_switch_and_has_its_isotropic_limit() {
        // isotropic: <(1 - mu^2)^2> = 1 - 2/3 + 1/5 = 8/15
        assert!((fourth_direction_factor(0.0) - 0.375 * 8.0 / 15.0).abs() < 1e-14);
        let below = fourth_direction_factor(3.0 - 1e-9);
        let above = fourth_direction_factor(3.0);
        assert!((below / above - 1.0).abs() < 1e-9, "{below} vs {above}");
    }
}
