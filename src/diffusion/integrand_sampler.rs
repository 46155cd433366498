//! Encounters drawn from the D_II integrand itself: the proposal of the direct, importance-sampled
//! estimate of the calibrated D_II (`report::direct_calibration`).
//!
//! The fixed-centre impulse D_II (eq. `eq:diffusion`, module docs of `diffusion`) is
//!
//! ```text
//! D_imp = C integral dM n(M) M^2 integral du lambda(xi(u)) f(u)/u integral_0^b_max 2 b h(b; M)^2 db,
//! ```
//!
//! and its integrand factorises: q(M, b, u) = q_M(M) q_b(b | M) q_u(u) with
//! q_M ~ n(M) M^2 B(M) (B the profile's impact integral to b_max), q_b(b | M) ~ 2 b h(b; M)^2 on
//! [0, b_max] and q_u ~ lambda(xi(u)) f(u)/u. Drawing (M, b, u) from q, then u_hat from the
//! Fisher law, the impact azimuth and the libration phase uniformly, makes the exact impulse's
//! mean square over the last three m(M, b, u) = ((r/n_phi) 2 G M h(b)/u)^2 lambda(xi(u))
//! ([`IntegrandSampler::mean_square_impulse`]); so for any kick X of the encounter,
//! (1/2) integral dGamma <X^2> = D_imp E_q[X^2/m]: the weight X^2/m of one drawn encounter is
//! what it adds to D in units of D_imp.
//!
//! The samplers are exact inversions: each CDF is tabulated at panel edges (the mass law's in
//! ln M, the speed law's in u, by the 20-point Gauss-Legendre rule on each panel) and the draw's
//! panel found by search; inside it the CDF is the panel's start plus the same rule on the
//! partial panel, bisected to [`INVERSION_TOLERANCE`]. The b CDF is the closed-form impact
//! integral B(M; b)/B(M; b_max), bisected in b. A draw takes three uniforms: M, b, u in that
//! order.

use crate::math::quad::gauss_legendre;
use crate::resonance::Resonance;
use crate::subhalo::SubhaloPopulation;
use crate::subhalo::velocity::lambda;
use crate::units::G;
use rand::{Rng, RngExt};

/// Relative width of the bisection bracket at which an inversion stops (numerical: ~50 ulp,
/// far below any statistical resolution of the direct estimate).
pub const INVERSION_TOLERANCE: f64 = 1e-14;

/// Panels of the mass CDF table per e-fold of M: the 20-point rule on 0.25 e-folds of a power
/// law times a logarithm is exact to rounding.
pub const MASS_PANELS_PER_EFOLD: f64 = 4.0;

/// Panels of the speed CDF table per velocity dispersion sigma (the panel rule of
/// `RelativeVelocityLaw::velocity_integral` has two).
pub const SPEED_PANELS_PER_SIGMA: f64 = 4.0;

/// The proposal q of the D_II integrand over masses [mass_lo, mass_hi] (module docs).
#[derive(Clone, Debug)]
pub struct IntegrandSampler {
    pub population: SubhaloPopulation,
    pub resonance: Resonance,
    pub mass_lo: f64,
    pub mass_hi: f64,
    mass_edges: Vec<f64>,
    mass_cumulative: Vec<f64>,
    speed_edges: Vec<f64>,
    speed_cumulative: Vec<f64>,
}

/// The running sums of `panel(edges[k], edges[k + 1])`, starting at 0.
fn cumulative(edges: &[f64], panel: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    let mut c = vec![0.0];
    for w in edges.windows(2) {
        c.push(c.last().expect("non-empty") + panel(w[0], w[1]));
    }
    c
}

/// x with cdf(x) = p on [lo, hi] (cdf increasing), by bisection to [`INVERSION_TOLERANCE`].
fn bisect(cdf: impl Fn(f64) -> f64, p: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= INVERSION_TOLERANCE * hi.abs() {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The inverse of a tabulated CDF: the panel holding p total, then `partial(edge, x)` (the
/// integral from the panel's start to x) bisected.
fn invert(edges: &[f64], cum: &[f64], partial: impl Fn(f64, f64) -> f64, p: f64) -> f64 {
    let target = p * cum[cum.len() - 1];
    let k = cum
        .partition_point(|&c| c <= target)
        .clamp(1, cum.len() - 1)
        - 1;
    let (lo, hi) = (edges[k], edges[k + 1]);
    bisect(|x| cum[k] + partial(lo, x), target, lo, hi)
}

impl IntegrandSampler {
    /// The proposal of `population` at `resonance` over masses [mass_lo, mass_hi] (clipped to
    /// the mass function's range).
    pub fn new(
        population: &SubhaloPopulation,
        resonance: &Resonance,
        mass_lo: f64,
        mass_hi: f64,
    ) -> Self {
        let mf = &population.mass_function;
        let (mass_lo, mass_hi) = (mass_lo.max(mf.mass_min), mass_hi.min(mf.mass_max));
        let efolds = (mass_hi / mass_lo).ln();
        let n = ((efolds * MASS_PANELS_PER_EFOLD).ceil() as usize).max(1);
        let mass_edges: Vec<f64> = (0..=n)
            .map(|k| mass_lo * (efolds * k as f64 / n as f64).exp())
            .collect();
        let v = &population.velocities;
        let u_max = v.speed_cut();
        let n_u = ((u_max / v.sigma * SPEED_PANELS_PER_SIGMA).ceil() as usize).max(1);
        let speed_edges: Vec<f64> = (0..=n_u).map(|k| u_max * k as f64 / n_u as f64).collect();
        let mut sampler = Self {
            population: *population,
            resonance: *resonance,
            mass_lo,
            mass_hi,
            mass_edges,
            mass_cumulative: Vec::new(),
            speed_edges,
            speed_cumulative: Vec::new(),
        };
        sampler.mass_cumulative =
            cumulative(&sampler.mass_edges, |a, b| sampler.mass_partial(a, b));
        sampler.speed_cumulative =
            cumulative(&sampler.speed_edges, |a, b| sampler.speed_partial(a, b));
        sampler
    }

    /// integral_a^b n M^2 B(M) dM up to the constant density factor (`diffusion::
    /// mass_integral_between`).
    fn mass_partial(&self, a: f64, b: f64) -> f64 {
        super::mass_integral_between(&self.population, a, b)
    }

    /// q_u's unnormalised density lambda(xi(u)) f(u)/u, s/km (f ~ u^2 at 0: finite).
    pub fn speed_weight(&self, u: f64) -> f64 {
        let v = &self.population.velocities;
        if u <= 0.0 {
            return 0.0;
        }
        lambda(v.concentration(u)) * v.speed_density(u) / u
    }

    fn speed_partial(&self, a: f64, b: f64) -> f64 {
        gauss_legendre(|u| self.speed_weight(u), a, b, 1)
    }

    /// The CDF of q_M at `mass`.
    pub fn mass_cdf(&self, mass: f64) -> f64 {
        self.mass_partial(self.mass_lo, mass.clamp(self.mass_lo, self.mass_hi))
            / self.mass_cumulative[self.mass_cumulative.len() - 1]
    }

    /// The CDF of q_u at `u` (km/s).
    pub fn speed_cdf(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, self.speed_edges[self.speed_edges.len() - 1]);
        let k = self
            .speed_edges
            .partition_point(|&e| e <= u)
            .clamp(1, self.speed_edges.len())
            - 1;
        (self.speed_cumulative[k] + self.speed_partial(self.speed_edges[k], u))
            / self.speed_cumulative[self.speed_cumulative.len() - 1]
    }

    /// The CDF of q_b(. | M) at b (kpc): B(M; b)/B(M; b_max).
    pub fn impact_cdf(&self, mass: f64, b: f64) -> f64 {
        let b_max = self.population.max_impact_parameter;
        let profile = &self.population.profile;
        profile.impact_integral(mass, b.clamp(0.0, b_max)) / profile.impact_integral(mass, b_max)
    }

    /// M from q_M, M_sun.
    pub fn mass<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let p: f64 = rng.random();
        invert(
            &self.mass_edges,
            &self.mass_cumulative,
            |a, x| self.mass_partial(a, x),
            p,
        )
    }

    /// b from q_b(. | M), kpc.
    pub fn impact_parameter<R: Rng + ?Sized>(&self, rng: &mut R, mass: f64) -> f64 {
        let p: f64 = rng.random();
        bisect(
            |b| self.impact_cdf(mass, b),
            p,
            0.0,
            self.population.max_impact_parameter,
        )
    }

    /// |u| from q_u, km/s.
    pub fn speed<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let p: f64 = rng.random();
        invert(
            &self.speed_edges,
            &self.speed_cumulative,
            |a, x| self.speed_partial(a, x),
            p,
        )
    }

    /// (M, b, u) from q: M, then b given M, then u.
    pub fn encounter<R: Rng + ?Sized>(&self, rng: &mut R) -> (f64, f64, f64) {
        let m = self.mass(rng);
        let b = self.impact_parameter(rng, m);
        (m, b, self.speed(rng))
    }

    /// m(M, b, u) = ((r/n_phi) 2 G M h(b; M)/u)^2 lambda(xi(u)), (kpc km/s)^2: the mean square of
    /// the fixed-centre impulse Delta I over the Fisher direction and the impact azimuth.
    pub fn mean_square_impulse(&self, mass: f64, b: f64, u: f64) -> f64 {
        let profile = &self.population.profile;
        let h = profile.impulse_shape(b, profile.scale_radius(mass));
        let scale =
            self.resonance.radius / self.resonance.order.n_phi as f64 * 2.0 * G * mass * h / u;
        scale * scale * lambda(self.population.velocities.concentration(u))
    }

    /// D_imp over [mass_lo, mass_hi] (`diffusion::diffusion_coefficient_between`), kpc^2
    /// (km/s)^2 per internal time unit: the estimate's unit, E_q[X^2/m] = D_X/D_imp.
    pub fn impulse_diffusion(&self) -> f64 {
        super::diffusion_coefficient_between(
            &self.resonance,
            &self.population,
            self.mass_lo,
            self.mass_hi,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
    use crate::resonance::ResonanceOrder;
    use crate::subhalo::SubhaloProfile;

    fn sampler() -> IntegrandSampler {
        let halo = CoredLogHalo::new(230.0, 0.1);
        let bar = AnalyticBar::new(0.02, 1.6, 35.0, BarNormalisation::Corotation, &halo);
        let r = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar).unwrap();
        let p =
            SubhaloPopulation::paper_fiducial(SubhaloProfile::plummer(1.0), r.circular_velocity);
        IntegrandSampler::new(&p, &r, 1e8, 1e10)
    }

    #[test]
    fn tabulated_cdfs_run_from_zero_to_one() {
        let s = sampler();
        assert!(s.mass_cdf(s.mass_lo).abs() < 1e-15);
        assert!((s.mass_cdf(s.mass_hi) - 1.0).abs() < 1e-12);
        assert!(s.speed_cdf(0.0).abs() < 1e-15);
        assert!((s.speed_cdf(1e9) - 1.0).abs() < 1e-12);
        assert!((s.impact_cdf(1e9, 1e9) - 1.0).abs() < 1e-15);
    }

    /// The speed table's total is V = integral lambda f/u du of the diffusion model, computed
    /// there on a different panel rule: the table's panels must not miss any of q_u.
    #[test]
    fn speed_table_total_is_the_velocity_integral() {
        let s = sampler();
        let total = s.speed_cumulative[s.speed_cumulative.len() - 1];
        let v = s.population.velocities.velocity_integral();
        assert!(((total - v) / v).abs() < 1e-12, "{total} against {v}");
    }

    #[test]
    fn inversion_returns_the_quantile_it_was_given() {
        let s = sampler();
        for p in [1e-6, 0.1, 0.5, 0.9, 1.0 - 1e-6] {
            let m = invert(
                &s.mass_edges,
                &s.mass_cumulative,
                |a, x| s.mass_partial(a, x),
                p,
            );
            assert!(
                (s.mass_cdf(m) - p).abs() < 1e-10,
                "p = {p}: {}",
                s.mass_cdf(m)
            );
            let u = invert(
                &s.speed_edges,
                &s.speed_cumulative,
                |a, x| s.speed_partial(a, x),
                p,
            );
            assert!(
                (s.speed_cdf(u) - p).abs() < 1e-10,
                "p = {p}: {}",
                s.speed_cdf(u)
            );
        }
    }
}
