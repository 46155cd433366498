//! The response table R(M, b, u) that `erasure kick-response` measures from orbits, per kick
//! frame, and its interpolation (docs/design.md 2.7): the data a calibrated kick is scaled by.
//! The samplers read it kick by kick (`montecarlo::encounter`, `montecarlo::hybrid`); the
//! quadrature of D_II over it is `diffusion::calibrated`.
//!
//! R(M, b, u) is interpolated linearly in (ln M, ln b, u) between the table's nodes, held at the
//! edge values outside its mass and speed ranges and beyond its largest b, and set to 1 below
//! its smallest b (1 kpc by default), where encounters last less than ~b/u < 10 Myr, far shorter
//! than the orbital period, and the impulse holds.

use super::KickFrame;
use serde::{Deserialize, Serialize};

/// A response table R(M, b, u) for both frames: nodes and values in row-major (M, b, u) order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResponseTable {
    pub masses_msun: Vec<f64>,
    pub impact_parameters_kpc: Vec<f64>,
    pub speeds_km_s: Vec<f64>,
    /// R in the inertial frame (Galactic centre fixed), against the star's impulse.
    pub response_inertial: Vec<f64>,
    /// Its standard error.
    pub response_inertial_error: Vec<f64>,
    /// R in the Galactic-centre frame, against the tidal impulse.
    pub response_galactic_centre: Vec<f64>,
    pub response_galactic_centre_error: Vec<f64>,
}

/// Why a table could not be used.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("not the JSON of `erasure kick-response --json` (with its `table` object): {0}")]
    Parse(#[from] serde_json::Error),
    #[error("calibration table: {0}")]
    Shape(String),
}

/// The weight of node k in the linear interpolation on `nodes` at `x` (held at the ends).
pub fn hat(nodes: &[f64], k: usize, x: f64) -> f64 {
    let (i, j, w) = bracket(nodes, x);
    if i == k && j == k {
        1.0
    } else if i == k {
        1.0 - w
    } else if j == k {
        w
    } else {
        0.0
    }
}

/// Linear interpolation weights on increasing `nodes` at `x`, held at the ends: (i, j, w) with
/// value = (1 - w) v_i + w v_j.
fn bracket(nodes: &[f64], x: f64) -> (usize, usize, f64) {
    let n = nodes.len();
    if n == 1 || x <= nodes[0] {
        return (0, 0, 0.0);
    }
    if x >= nodes[n - 1] {
        return (n - 1, n - 1, 0.0);
    }
    let j = nodes.partition_point(|&v| v <= x).min(n - 1);
    let i = j - 1;
    (i, j, (x - nodes[i]) / (nodes[j] - nodes[i]))
}

impl ResponseTable {
    /// The table of a `erasure kick-response --json` report (its `table` object), checked. Which
    /// table a scenario uses, and whether it was measured for the scenario's host, is
    /// `scenario::response_table`'s business.
    pub fn from_report_json(text: &str) -> Result<ResponseTable, TableError> {
        #[derive(Deserialize)]
        struct Report {
            table: ResponseTable,
        }
        let table = serde_json::from_str::<Report>(text)?.table;
        table.check()?;
        Ok(table)
    }

    /// A table of R = 1 everywhere on the given nodes (errors 0): the impulse.
    pub fn unit(masses: Vec<f64>, impact_parameters: Vec<f64>, speeds: Vec<f64>) -> Self {
        let n = masses.len() * impact_parameters.len() * speeds.len();
        Self {
            masses_msun: masses,
            impact_parameters_kpc: impact_parameters,
            speeds_km_s: speeds,
            response_inertial: vec![1.0; n],
            response_inertial_error: vec![0.0; n],
            response_galactic_centre: vec![1.0; n],
            response_galactic_centre_error: vec![0.0; n],
        }
    }

    /// Nodes increasing and positive, every array of the grid's size, R finite and >= 0.
    pub fn check(&self) -> Result<(), TableError> {
        let n = self.masses_msun.len() * self.impact_parameters_kpc.len() * self.speeds_km_s.len();
        if n == 0 {
            return Err(TableError::Shape("an axis has no nodes".into()));
        }
        for (name, axis) in [
            ("masses_msun", &self.masses_msun),
            ("impact_parameters_kpc", &self.impact_parameters_kpc),
            ("speeds_km_s", &self.speeds_km_s),
        ] {
            if axis.iter().any(|v| !(v.is_finite() && *v > 0.0))
                || axis.windows(2).any(|w| w[1] <= w[0])
            {
                return Err(TableError::Shape(format!(
                    "{name} must be positive and increasing"
                )));
            }
        }
        for (name, values) in [
            ("response_inertial", &self.response_inertial),
            ("response_inertial_error", &self.response_inertial_error),
            ("response_galactic_centre", &self.response_galactic_centre),
            (
                "response_galactic_centre_error",
                &self.response_galactic_centre_error,
            ),
        ] {
            if values.len() != n || values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(TableError::Shape(format!(
                    "{name} must hold {n} finite values >= 0"
                )));
            }
        }
        Ok(())
    }

    fn values(&self, frame: KickFrame) -> &[f64] {
        match frame {
            KickFrame::FixedCentre => &self.response_inertial,
            KickFrame::GalacticCentre => &self.response_galactic_centre,
        }
    }

    fn at(&self, frame: KickFrame, i: usize, j: usize, k: usize) -> f64 {
        let (nb, nu) = (self.impact_parameters_kpc.len(), self.speeds_km_s.len());
        self.values(frame)[(i * nb + j) * nu + k]
    }

    /// R at speed node k, interpolated in (ln M, ln b) (held at the edges; b inside the table).
    pub fn at_speed_node(&self, frame: KickFrame, mass: f64, b: f64, k: usize) -> f64 {
        let lm: Vec<f64> = self.masses_msun.iter().map(|m| m.ln()).collect();
        let lb: Vec<f64> = self.impact_parameters_kpc.iter().map(|b| b.ln()).collect();
        let (i0, i1, wm) = bracket(&lm, mass.ln());
        let (j0, j1, wb) = bracket(&lb, b.ln());
        let r = |i, j| self.at(frame, i, j, k);
        (1.0 - wm) * ((1.0 - wb) * r(i0, j0) + wb * r(i0, j1))
            + wm * ((1.0 - wb) * r(i1, j0) + wb * r(i1, j1))
    }

    /// R(M, b, u) as used in D_II: trilinear in (ln M, ln b, u), held at the edges of the mass
    /// and speed ranges and beyond the largest b, 1 below the smallest b (module docs).
    pub fn response(&self, frame: KickFrame, mass: f64, b: f64, u: f64) -> f64 {
        if b < self.impact_parameters_kpc[0] {
            return 1.0;
        }
        let (k0, k1, wu) = bracket(&self.speeds_km_s, u);
        (1.0 - wu) * self.at_speed_node(frame, mass, b, k0)
            + wu * self.at_speed_node(frame, mass, b, k1)
    }
}

impl ResponseTable {
    /// R_k(M, b), k = 0..n_u: the response at each speed node, interpolated in (ln M, ln b) as
    /// [`Self::response`] does (held at the edges; 1 below the smallest b), so that
    /// R(M, b, u) = sum_k phi_k(u) R_k(M, b) with the hats of [`Self::speed_hat`].
    pub fn speed_node_responses(&self, frame: KickFrame, mass: f64, b: f64) -> Vec<f64> {
        if b < self.impact_parameters_kpc[0] {
            return vec![1.0; self.speeds_km_s.len()];
        }
        (0..self.speeds_km_s.len())
            .map(|k| self.at_speed_node(frame, mass, b, k))
            .collect()
    }

    /// phi_k(u): the weight of speed node k in [`Self::response`]'s linear interpolation in u
    /// (the first and last held at 1 beyond their node); sum_k phi_k = 1.
    pub fn speed_hat(&self, k: usize, u: f64) -> f64 {
        hat(&self.speeds_km_s, k, u)
    }

    /// An upper bound of R(M', b', u) over M' <= M, b' >= b and every u, in `frame`
    /// ([`ResponseEnvelope`]).
    pub fn envelope(&self, frame: KickFrame) -> ResponseEnvelope {
        let (nm, nb, nu) = (
            self.masses_msun.len(),
            self.impact_parameters_kpc.len(),
            self.speeds_km_s.len(),
        );
        let mut env = vec![0.0f64; nm * nb];
        for i in 0..nm {
            for j in (0..nb).rev() {
                let mut m = (0..nu).map(|k| self.at(frame, i, j, k)).fold(0.0, f64::max);
                if j + 1 < nb {
                    m = m.max(env[i * nb + j + 1]);
                }
                if i > 0 {
                    m = m.max(env[(i - 1) * nb + j]);
                }
                env[i * nb + j] = m;
            }
        }
        let below = (0..nm).map(|i| env[i * nb].max(1.0)).collect();
        ResponseEnvelope {
            masses: self.masses_msun.clone(),
            ln_masses: self.masses_msun.iter().map(|m| m.ln()).collect(),
            impact_parameters: self.impact_parameters_kpc.clone(),
            ln_impact_parameters: self.impact_parameters_kpc.iter().map(|b| b.ln()).collect(),
            env,
            below,
        }
    }
}

/// An upper bound E(M, b) >= R(M', b', u) for every M' <= M, b' >= b and u, non-decreasing in M
/// and non-increasing in b (the hybrid sampler's weak/strong split, `montecarlo::hybrid`).
///
/// Why it bounds: [`ResponseTable::response`] at (M', b', u) is a convex combination (weights
/// non-negative, summing to 1) of node values R_ijk whose mass index i is at most
/// I(M') = min(#{mass nodes < M'}, n_M - 1), whose b index j is at least J(b') = the lower
/// bracket index of ln b' (0 at or below the first node), and any speed index; or it is 1
/// (b' < b_min). I is non-decreasing in M', J in b'. So R <= E(M, b) = max(max over i <= I(M),
/// j >= J(b), all k of R_ijk, and 1 if b < b_min), times 1 + 1e-12 for the interpolation's
/// rounding.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseEnvelope {
    masses: Vec<f64>,
    ln_masses: Vec<f64>,
    impact_parameters: Vec<f64>,
    ln_impact_parameters: Vec<f64>,
    /// env[i n_b + j]: max of R over mass nodes <= i, b nodes >= j, all speed nodes.
    env: Vec<f64>,
    /// per mass index: max(1, env[i n_b]) (b below the smallest node, where R = 1).
    below: Vec<f64>,
}

impl ResponseEnvelope {
    /// I(M): the largest mass-node index an interpolation at M' <= M can weigh.
    #[inline]
    pub fn mass_index(&self, mass: f64) -> usize {
        let (i, j, w) = bracket(&self.ln_masses, mass.ln());
        if w > 0.0 { j } else { i }
    }

    /// E at mass index `i` (from [`Self::mass_index`]) and impact parameter b (kpc).
    #[inline]
    pub fn bound_at(&self, i: usize, b: f64) -> f64 {
        let v = if b < self.impact_parameters[0] {
            self.below[i]
        } else {
            let (j, _, _) = bracket(&self.ln_impact_parameters, b.ln());
            self.env[i * self.impact_parameters.len() + j]
        };
        v * (1.0 + 1e-12)
    }

    /// E(M, b).
    pub fn bound(&self, mass: f64, b: f64) -> f64 {
        self.bound_at(self.mass_index(mass), b)
    }

    /// The table's impact-parameter nodes (kpc), where E may jump.
    pub fn impact_parameters(&self) -> &[f64] {
        &self.impact_parameters
    }

    /// The table's mass nodes (M_sun), where E may jump.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// The largest value of E (its value below the smallest b at the largest mass).
    pub fn max(&self) -> f64 {
        self.below.iter().copied().fold(0.0, f64::max) * (1.0 + 1e-12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped table of the analytic bar's host (`scenario::response_table`), read here
    /// directly: this layer is below the scenario's.
    fn analytic_table() -> ResponseTable {
        ResponseTable::from_report_json(include_str!("../../data/kick_response_analytic.json"))
            .unwrap()
    }

    #[test]
    fn interpolation_is_linear_between_nodes_and_held_outside() {
        let mut t = ResponseTable::unit(vec![1e8, 1e10], vec![1.0, 100.0], vec![100.0, 300.0]);
        // R = ln b / ln 100 + u / 1000 at every mass
        for i in 0..2 {
            for (j, b) in [1.0f64, 100.0].iter().enumerate() {
                for (k, u) in [100.0, 300.0].iter().enumerate() {
                    t.response_inertial[(i * 2 + j) * 2 + k] = b.ln() / 100f64.ln() + u / 1000.0;
                }
            }
        }
        let f = |b: f64, u: f64| t.response(KickFrame::FixedCentre, 1e9, b, u);
        assert!((f(10.0, 200.0) - (0.5 + 0.2)).abs() < 1e-14);
        assert!((f(1000.0, 50.0) - (1.0 + 0.1)).abs() < 1e-14);
        assert_eq!(f(0.5, 200.0), 1.0);
    }

    #[test]
    fn speed_nodes_reassemble_the_response() {
        // R(M, b, u) = sum_k phi_k(u) R_k(M, b), the decomposition the hybrid's weak moments
        // use, on and off the nodes, inside and outside every range
        let t = analytic_table();
        for &m in &[3e7, 1e8, 4e8, 1e9, 7e9, 1e10, 3e10] {
            for &b in &[0.5, 1.0, 1.4, 3.2813211073591826, 50.0, 210.0, 400.0] {
                let rk = t.speed_node_responses(KickFrame::FixedCentre, m, b);
                for &u in &[
                    10.0,
                    206.85909053773892,
                    300.0,
                    440.0,
                    700.0,
                    720.0136051215649,
                    900.0,
                ] {
                    let hats: f64 = (0..rk.len()).map(|k| t.speed_hat(k, u)).sum();
                    assert!((hats - 1.0).abs() < 1e-15, "sum of hats {hats} at u {u}");
                    let sum: f64 = (0..rk.len()).map(|k| t.speed_hat(k, u) * rk[k]).sum();
                    let r = t.response(KickFrame::FixedCentre, m, b, u);
                    assert!(
                        (sum - r).abs() <= 1e-14 * r.max(1.0),
                        "{m:e} {b} {u}: {sum} vs {r}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_envelope_bounds_the_response_and_is_attained() {
        // E(M, b) >= R(M', b', u) for random M' <= M, b' >= b, u (log-uniform M over 1e6-1e11,
        // b over 0.1-400 kpc, u uniform over 0-1000 km/s: every range and beyond); E is
        // non-decreasing in M and non-increasing in b; and E is not loose by more than the
        // table's own spread: at every node (M_i, b_j), E = max(R over nodes i' <= i, j' >= j,
        // every speed node), attained there.
        use rand::RngExt;
        let t = analytic_table();
        let env = t.envelope(KickFrame::FixedCentre);
        let mut rng = crate::rng::star_stream(3, 0);
        let log_uniform = |x: f64, lo: f64, hi: f64| lo * (hi / lo).powf(x);
        for _ in 0..20_000 {
            let m = log_uniform(rng.random(), 1e6, 1e11);
            let b = log_uniform(rng.random(), 0.1, 400.0);
            let m2 = log_uniform(rng.random(), 1e6, m);
            let b2 = log_uniform(rng.random(), b, 400.0);
            let u = 1000.0 * rng.random::<f64>();
            let r = t.response(KickFrame::FixedCentre, m2, b2, u);
            assert!(
                r <= env.bound(m, b),
                "R({m2:e}, {b2}, {u}) = {r} > E({m:e}, {b})"
            );
            assert!(env.bound(m, b) <= env.bound(2.0 * m, b));
            assert!(env.bound(m, b) >= env.bound(m, 1.5 * b));
        }
        let (nm, nb, nu) = (
            t.masses_msun.len(),
            t.impact_parameters_kpc.len(),
            t.speeds_km_s.len(),
        );
        for i in 0..nm {
            for j in 0..nb {
                let want = (0..=i)
                    .flat_map(|ii| (j..nb).flat_map(move |jj| (0..nu).map(move |k| (ii, jj, k))))
                    .map(|(ii, jj, k)| t.at(KickFrame::FixedCentre, ii, jj, k))
                    .fold(0.0, f64::max);
                let e = env.bound(t.masses_msun[i], t.impact_parameters_kpc[j]);
                assert!(
                    (e / want - 1.0).abs() < 1e-11,
                    "node ({i}, {j}): E {e} vs {want}"
                );
            }
        }
        assert!(env.max() >= 1.0);
    }
}
