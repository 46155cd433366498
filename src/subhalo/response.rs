//! The response table R(M, b, u) that `erasure kick-response` measures from orbits, per kick
//! frame, and its interpolation (docs/design.md 2.7): the data a calibrated kick is scaled by.
//! The samplers read it kick by kick (`montecarlo::encounter`, `montecarlo::hybrid`); the
//! quadrature of D_II over it is `diffusion::calibrated`.
//!
//! R(M, b, u) is interpolated linearly in R between the table's nodes, with weights linear in
//! ln M, ln b and u, held at the edge values outside its mass range, above its largest speed,
//! beyond its largest b and below its smallest b (0.25 kpc by default). Why linear in R: every
//! value of R is then a combination of node values with weights >= 0 summing to 1, so the
//! fold into D_II is linear in the table's values, a table of unbiased cell means folds to an
//! unbiased D_II however noisy its cells are, and the fold's error follows from the cells'
//! errors alone. An interpolation in ln R is a geometric mean of the nodes, below their mean
//! wherever the cells are noisy or R peaks between nodes: on the shipped fiducial 7 x 24 x 8
//! table, read at 200000 encounters drawn from the D_II integrand (`kick-response --direct`)
//! against those encounters' own sum s^2, ln R (cubic in ln b) reads 1.6% low in the
//! fixed-centre frame and 12% low in the Galactic-centre one, where the heavy-tailed cells are
//! noisiest; linear R reads 0.7% high and 5.0% low (the Galactic-centre cells' own noise). What
//! a linear interpolation costs is curvature between the nodes, where R falls by decades (the
//! adiabatic cut-off in b): hence the finer grid, whose nodes are a factor 1.34 apart in b and
//! 2.15 in M (on every other b node, the same linear reading is 4.9% high in the fixed-centre
//! frame; on every other M node, 4.4% high in the Galactic-centre frame). Not 1 below the smallest b: an encounter there
//! lasts sqrt(b^2 + r_s^2)/u ~ r_s/u, not b/u, and R inside the cores of the fast, massive
//! subhaloes reaches tens to hundreds (the impulse of a subhalo whose core the star crosses
//! vanishes as b, its real kick does not); the grid starts low enough that the held part
//! carries little of D (`report::table_fold` reports how much). Below the lowest
//! speed node u_0, R(u) = R(u_0) (u/u_0)^p with the table's `low_speed_exponent` p (measured by
//! `orbit::kick_table`; 0, a held value, in a table that has none). Both keep R a linear
//! combination of the speed nodes' values, sum_k R_k(M, b) phi_k(u), which the samplers and
//! the quadrature use.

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
    /// R'_GC: the Galactic-centre frame's measured mean-square kick per measured fixed-centre
    /// impulse (`orbit::kick_table`), what the Galactic-centre fold integrates; empty in a table
    /// that has none (the fold then uses `response_galactic_centre` by bands).
    #[serde(default)]
    pub response_galactic_centre_per_fixed_impulse: Vec<f64>,
    #[serde(default)]
    pub response_galactic_centre_per_fixed_impulse_error: Vec<f64>,
    /// p of R(u) = R(u_0) (u/u_0)^p below the lowest speed node u_0.
    #[serde(default)]
    pub low_speed_exponent: f64,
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

/// [`bracket`] in ln x on positive increasing `nodes` (exactly the node at a node).
fn log_bracket(nodes: &[f64], x: f64) -> (usize, usize, f64) {
    bracket_by(nodes, x, |a, b, x| (x / a).ln() / (b / a).ln())
}

/// Linear interpolation weights on increasing `nodes` at `x`, held at the ends: (i, j, w) with
/// value = (1 - w) v_i + w v_j.
fn bracket(nodes: &[f64], x: f64) -> (usize, usize, f64) {
    bracket_by(nodes, x, |a, b, x| (x - a) / (b - a))
}

/// The bracketing nodes (i, j) of `x` and its weight `weight(v_i, v_j, x)` between them; (k, k, 0)
/// at or beyond an end node k.
fn bracket_by(nodes: &[f64], x: f64, weight: fn(f64, f64, f64) -> f64) -> (usize, usize, f64) {
    let n = nodes.len();
    if n == 1 || x <= nodes[0] {
        return (0, 0, 0.0);
    }
    if x >= nodes[n - 1] {
        return (n - 1, n - 1, 0.0);
    }
    let j = nodes.partition_point(|&v| v <= x).min(n - 1);
    let i = j - 1;
    (i, j, weight(nodes[i], nodes[j], x))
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
            response_galactic_centre_per_fixed_impulse: Vec::new(),
            response_galactic_centre_per_fixed_impulse_error: Vec::new(),
            low_speed_exponent: 0.0,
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
        let pf = &self.response_galactic_centre_per_fixed_impulse;
        let pfe = &self.response_galactic_centre_per_fixed_impulse_error;
        if !pf.is_empty()
            && (pf.len() != n
                || pfe.len() != n
                || pf.iter().chain(pfe).any(|v| !(v.is_finite() && *v >= 0.0)))
        {
            return Err(TableError::Shape(format!(
                "response_galactic_centre_per_fixed_impulse and its error must hold {n} finite \
                 values >= 0 each (or be absent)"
            )));
        }
        if !(self.low_speed_exponent.is_finite() && (0.0..=3.0).contains(&self.low_speed_exponent))
        {
            return Err(TableError::Shape(format!(
                "low_speed_exponent must be in [0, 3], not {}",
                self.low_speed_exponent
            )));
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

    /// `values` (one of the table's columns) at every speed node, interpolated linearly in R
    /// over (ln M, ln b) (module docs; held at the edges), into `out`.
    fn node_values(&self, values: &[f64], mass: f64, b: f64, out: &mut [f64]) {
        let (i0, i1, wm) = log_bracket(&self.masses_msun, mass);
        let (j0, j1, wb) = log_bracket(&self.impact_parameters_kpc, b);
        let (nb, nu) = (self.impact_parameters_kpc.len(), self.speeds_km_s.len());
        let v = |i: usize, j: usize, k: usize| values[(i * nb + j) * nu + k];
        for (k, o) in out.iter_mut().enumerate().take(nu) {
            let along_b = |i: usize| (1.0 - wb) * v(i, j0, k) + wb * v(i, j1, k);
            *o = (1.0 - wm) * along_b(i0) + wm * along_b(i1);
        }
    }

    /// `values` at speed node k (see [`Self::node_values`]).
    fn node_value(&self, values: &[f64], mass: f64, b: f64, k: usize) -> f64 {
        let mut out = vec![0.0; self.speeds_km_s.len()];
        self.node_values(values, mass, b, &mut out);
        out[k]
    }

    /// R of `frame` at every speed node at (M, b) into `out` (as [`Self::at_speed_node`]).
    pub fn at_speed_nodes(&self, frame: KickFrame, mass: f64, b: f64, out: &mut [f64]) {
        self.node_values(self.values(frame), mass, b, out)
    }

    /// R'_GC at every speed node at (M, b) into `out` (the table must carry it).
    pub fn per_fixed_impulse_at_speed_nodes(&self, mass: f64, b: f64, out: &mut [f64]) {
        self.node_values(
            &self.response_galactic_centre_per_fixed_impulse,
            mass,
            b,
            out,
        )
    }

    /// R at speed node k, interpolated linearly in R over (ln M, ln b) (module docs; held at the
    /// edges; b inside the table).
    pub fn at_speed_node(&self, frame: KickFrame, mass: f64, b: f64, k: usize) -> f64 {
        self.node_value(self.values(frame), mass, b, k)
    }

    /// Whether the table carries R'_GC, the Galactic-centre response per fixed-centre impulse.
    pub fn has_per_fixed_impulse(&self) -> bool {
        !self.response_galactic_centre_per_fixed_impulse.is_empty()
    }

    /// R(M, b, u) as used in D_II (module docs): R interpolated linearly over (ln M, ln b) and in
    /// u, (u/u_0)^p below the lowest speed node, held at the other edges (below the smallest b
    /// too).
    pub fn response(&self, frame: KickFrame, mass: f64, b: f64, u: f64) -> f64 {
        let (k0, k1, _) = bracket(&self.speeds_km_s, u);
        let mut nodes = vec![0.0; self.speeds_km_s.len()];
        self.at_speed_nodes(frame, mass, b, &mut nodes);
        let mut r = self.speed_hat(k0, u) * nodes[k0];
        if k1 != k0 {
            r += self.speed_hat(k1, u) * nodes[k1];
        }
        r
    }

    /// p from the table's own values: the smaller over the two frames of
    /// ln(sum R(u_1) / sum R(u_0)) / ln(u_1/u_0), sums over every (M, b) cell (the
    /// Galactic-centre frame's R'_GC when the table has it), clipped to [0, 3]; 0 with one speed.
    pub fn measured_low_speed_exponent(&self) -> f64 {
        let nu = self.speeds_km_s.len();
        if nu < 2 {
            return 0.0;
        }
        let slope = |values: &[f64]| {
            let sum = |k: usize| values.iter().skip(k).step_by(nu).sum::<f64>();
            let (r0, r1) = (sum(0), sum(1));
            let p = (r1 / r0).ln() / (self.speeds_km_s[1] / self.speeds_km_s[0]).ln();
            if p.is_finite() { p } else { 0.0 }
        };
        let gc = if self.has_per_fixed_impulse() {
            &self.response_galactic_centre_per_fixed_impulse
        } else {
            &self.response_galactic_centre
        };
        slope(&self.response_inertial)
            .min(slope(gc))
            .clamp(0.0, 3.0)
    }
}

impl ResponseTable {
    /// R_k(M, b), k = 0..n_u: the response at each speed node, interpolated in (ln M, ln b) as
    /// [`Self::response`] does (held at the edges, below the smallest b too), so that
    /// R(M, b, u) = sum_k phi_k(u) R_k(M, b) with the hats of [`Self::speed_hat`].
    pub fn speed_node_responses(&self, frame: KickFrame, mass: f64, b: f64) -> Vec<f64> {
        let mut nodes = vec![0.0; self.speeds_km_s.len()];
        self.at_speed_nodes(frame, mass, b, &mut nodes);
        nodes
    }

    /// phi_k(u): the weight of speed node k in [`Self::response`]'s interpolation in u: the
    /// linear hats, the last held at 1 above its node, the first (u/u_0)^p below it.
    pub fn speed_hat(&self, k: usize, u: f64) -> f64 {
        let u0 = self.speeds_km_s[0];
        if k == 0 && u < u0 {
            return if self.low_speed_exponent == 0.0 {
                1.0
            } else {
                (u.max(0.0) / u0).powf(self.low_speed_exponent)
            };
        }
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
    /// per mass index: max(1, env[i n_b]) (b below the smallest node, where R is held; the 1
    /// keeps the bound at least the impulse's).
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
    fn interpolation_is_linear_in_r_over_ln_b_and_u_held_at_the_edges_and_a_power_below_the_slowest_node()
     {
        let mut t = ResponseTable::unit(vec![1e8, 1e10], vec![1.0, 100.0], vec![100.0, 300.0]);
        // R = (1 + ln b) u/100 at every mass: linear in ln b and in u
        for i in 0..2 {
            for (j, b) in [1.0f64, 100.0].iter().enumerate() {
                for (k, u) in [100.0, 300.0].iter().enumerate() {
                    t.response_inertial[(i * 2 + j) * 2 + k] = (1.0 + b.ln()) * u / 100.0;
                }
            }
        }
        t.low_speed_exponent = 1.5;
        t.check().unwrap();
        let f = |t: &ResponseTable, b: f64, u: f64| t.response(KickFrame::FixedCentre, 1e9, b, u);
        // exact at b = 10, u = 200 (the bilinear weights are 1/2 in ln b and in u)
        let r = f(&t, 10.0, 200.0);
        assert!((r - 2.0 * (1.0 + 10f64.ln())).abs() < 1e-13, "{r}");
        // held beyond the largest b; (u/u_0)^1.5 below the slowest node
        let top = 1.0 + 100f64.ln();
        assert!((f(&t, 1000.0, 25.0) - top * 0.25f64.powf(1.5)).abs() < 1e-13);
        assert!((f(&t, 1000.0, 900.0) - 3.0 * top).abs() < 1e-13);
        // held below the smallest b (at b = 1: 1 x 200/100), not set to 1
        assert!((f(&t, 0.5, 200.0) - 2.0).abs() < 1e-13);
        t.low_speed_exponent = 3.5;
        assert!(t.check().is_err());
    }

    /// Linear in R, with weights linear in ln M: the mean of the two mass nodes halfway in
    /// ln M, whatever their values (a geometric mean would read sqrt(1 x 100) = 10, not 50.5),
    /// so the interpolated value never leaves the bracketing nodes' range.
    #[test]
    fn interpolation_is_linear_in_r_over_ln_m() {
        let mut t = ResponseTable::unit(vec![1e8, 1e10], vec![1.0], vec![100.0]);
        t.response_inertial = vec![1.0, 100.0];
        let r = t.response(KickFrame::FixedCentre, 1e9, 1.0, 100.0);
        assert!((r - 50.5).abs() < 1e-12, "{r}");
        for m in [1e7, 2e8, 5e9, 1e11] {
            let r = t.response(KickFrame::FixedCentre, m, 1.0, 100.0);
            assert!((1.0..=100.0).contains(&r), "{m:e}: {r}");
        }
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
                    // the hats sum to 1, and to (u/u_0)^p below the slowest node
                    let hats: f64 = (0..rk.len()).map(|k| t.speed_hat(k, u)).sum();
                    let below = (u / t.speeds_km_s[0]).min(1.0).powf(t.low_speed_exponent);
                    assert!((hats - below).abs() < 1e-15, "sum of hats {hats} at u {u}");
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
