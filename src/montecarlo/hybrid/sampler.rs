//! The hybrid sampler: strong encounters drawn exactly, weak ones as Gaussian sums (module docs
//! of `hybrid`), and the diagnostics of its split.

use super::KM_CORRECTION_BOUND;
use super::boundary::WeakBoundary;
use super::weak::{DecadeMoments, WeakQuadrature};
use crate::montecarlo::encounter::{Encounter, EncounterSampler, ExactSampler, decade_edges};
use crate::resonance::Resonance;
use crate::subhalo::KickFrame;
use crate::subhalo::SubhaloPopulation;
use crate::subhalo::response::ResponseTable;
use crate::subhalo::samplers::MassSampler;
use crate::units;
use rand::{Rng, RngExt};
use serde::Serialize;
use std::f64::consts::PI;

/// The weak part of one mass decade.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WeakDecade {
    pub mass_lo_msun: f64,
    pub mass_hi_msun: f64,
    /// D_weak of the decade.
    pub d_weak_kpc2_km2_s2_per_gyr: f64,
    /// The analytic D of the whole decade (fixed centre: closed form; tidal: the quadrature
    /// the weak part is computed with), for the strong share.
    pub d_total_kpc2_km2_s2_per_gyr: f64,
    /// The strong encounter rate of the decade.
    pub strong_rate_per_myr: f64,
    /// Excess kurtosis of one step's weak sum.
    pub kurtosis_step: f64,
    /// kappa_step x dt / tau_lib.
    pub kurtosis_libration: f64,
}

/// b*(M, u) at one point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoundarySample {
    pub mass_msun: f64,
    pub speed_km_s: f64,
    pub b_star_kpc: f64,
}

/// What a run reports about its hybrid split (external units, unit-suffixed names).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HybridDiagnostics {
    pub weak_kick_limit: f64,
    /// L = weak_kick_limit x Delta I_half.
    pub kick_limit_kpc_km_s: f64,
    /// The weak sums' step dt (tau_lib / steps_per_libration).
    pub step_myr: f64,
    /// The strong encounter rate (quadrature of the strong intensity).
    pub strong_rate_per_myr: f64,
    /// The rate of strong-set proposals (`rate()`); strong / proposal = acceptance.
    pub proposal_rate_per_myr: f64,
    /// The total (exact) encounter rate, for comparison.
    pub total_rate_per_myr: f64,
    pub d_weak_kpc2_km2_s2_per_gyr: f64,
    pub d_total_kpc2_km2_s2_per_gyr: f64,
    /// 1 - D_weak / D_total: the share of the analytic D the strong set carries.
    pub strong_share_of_d: f64,
    pub decades: Vec<WeakDecade>,
    pub boundary: Vec<BoundarySample>,
    /// kappa_lib of the whole weak sum (all decades): integral Delta I^4 dGamma_weak /
    /// (tau_lib (2 D_weak)^2).
    pub kurtosis_libration_total: f64,
    /// 2 pi kappa_lib of the whole weak sum (its excess kurtosis over tau_lib / (2 pi)).
    pub kurtosis_turn: f64,
    /// epsilon_KM = kappa_lib pi^2 tau_lib D_weak / (24 Delta I_half^2), the bound required of
    /// it, and whether it holds.
    pub escape_rate_correction: f64,
    pub escape_rate_correction_bound: f64,
    pub kurtosis_ok: bool,
    /// l_4 / Delta I_half, l_4 = sqrt(M_4 / (2 D_weak)) (the overshoot scale, module docs).
    pub weak_jump_scale_over_half_width: f64,
    /// Discrete monitoring of the weak walk alone would shift the barrier by about
    /// 0.5826 sqrt(2 D_weak dt) (Broadie, Glasserman & Kou 1997); the run corrects for it with
    /// the Brownian-bridge crossing probability. This is the shift it corrects, over Delta I_half.
    pub monitoring_shift_over_half_width: f64,
}

/// One cell of the strong table.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    mass_cell: u32,
    u_lo: f64,
    u_hi: f64,
    /// E_j b*(M_hi, u_lo)^2, km/s kpc^2 (the dominating intensity's (M, u) density bound).
    bound: f64,
}

/// The hybrid sampler. `rate()` is the strong-proposal rate; `next_event` returns the accepted
/// strong encounters; `add_weak_sums` draws the weak Gaussian sums.
#[derive(Clone, Debug)]
pub struct HybridSampler {
    exact: ExactSampler,
    boundary: WeakBoundary,
    velocities: crate::subhalo::RelativeVelocityLaw,
    mass_cells: Vec<MassSampler>,
    cells: Vec<Cell>,
    /// cumulative[k] = sum of cell weights up to and including k, normalised (last = 1).
    cumulative: Vec<f64>,
    proposal_rate: f64,
    edges: Vec<f64>,
    /// sqrt(2 D_weak,d) per decade, per sqrt(internal time).
    weak_scale: Vec<f64>,
    weak_variance_rate: f64,
    diagnostics: HybridDiagnostics,
}

/// Mass cells per decade of the strong table.
const MASS_CELLS_PER_DECADE: usize = 16;

impl HybridSampler {
    /// The hybrid split of the process of `population` at `resonance.radius`, with
    /// L = `weak_kick_limit` x Delta I_half and weak sums over steps of `step` (internal time;
    /// used only for the kurtosis diagnostics).
    pub fn new(
        resonance: &Resonance,
        population: &SubhaloPopulation,
        kick: KickFrame,
        weak_kick_limit: f64,
        step: f64,
    ) -> Self {
        Self::with_response(resonance, population, kick, weak_kick_limit, step, None)
    }

    /// [`Self::new`] with every kick scaled by sqrt(R(M, b, u)) of `response` (`[subhaloes]
    /// response = "calibrated"`; module docs, "Calibrated response"): the strong encounters are
    /// the calibrated [`ExactSampler`]'s kicks, the split bounds the scaled kicks, the weak
    /// moments hold R. None: [`Self::new`].
    ///
    /// Fixed-centre kicks only: panics for tidal kicks with a table (the scenario refuses them).
    pub fn with_response(
        resonance: &Resonance,
        population: &SubhaloPopulation,
        kick: KickFrame,
        weak_kick_limit: f64,
        step: f64,
        response: Option<&ResponseTable>,
    ) -> Self {
        assert!(
            response.is_none() || kick == KickFrame::FixedCentre,
            "the hybrid sampler's calibrated response is for fixed-centre kicks only"
        );
        let mut exact = ExactSampler::new(resonance, population, kick);
        let limit = weak_kick_limit * resonance.half_width();
        let mut boundary = WeakBoundary::new(
            kick,
            population.profile,
            exact.kick_scale(),
            limit,
            resonance.radius,
            population.max_impact_parameter,
        );
        if let Some(table) = response {
            exact = exact.with_response(table.clone());
            boundary = boundary.with_response_envelope(table.envelope(KickFrame::FixedCentre));
        }
        let v = population.velocities;
        let mf = &population.mass_function;
        let edges = decade_edges(mf.mass_min, mf.mass_max);
        let r = resonance.radius;
        let local = population.radial.density(r) * population.density_scale;

        // the strong table
        let mut mass_edges = Vec::new();
        for w in edges.windows(2) {
            let (lo, hi) = (w[0].ln(), w[1].ln());
            let n = ((hi - lo) / 10f64.ln() * MASS_CELLS_PER_DECADE as f64)
                .ceil()
                .max(1.0) as usize;
            for k in 0..n {
                mass_edges.push((lo + (hi - lo) * k as f64 / n as f64).exp());
            }
        }
        mass_edges.push(mf.mass_max);
        let mut speed_edges: Vec<f64> = vec![0.0, 1.0];
        while *speed_edges.last().expect("non-empty") < 100.0 {
            let next = speed_edges.last().expect("non-empty") * 1.25;
            speed_edges.push(next.min(100.0));
        }
        let u_top = v.speed_cut();
        while *speed_edges.last().expect("non-empty") < u_top {
            let next = speed_edges.last().expect("non-empty") + 10.0;
            speed_edges.push(next.min(u_top));
        }
        let mass_cells: Vec<MassSampler> = mass_edges
            .windows(2)
            .map(|w| {
                let mut m = *mf;
                m.mass_min = w[0];
                m.mass_max = w[1];
                MassSampler::new(&m)
            })
            .collect();
        let numbers: Vec<f64> = mass_edges
            .windows(2)
            .map(|w| mf.number(w[0], w[1]))
            .collect();
        let mut cells = Vec::new();
        let mut weights = Vec::new();
        for (i, w) in mass_edges.windows(2).enumerate() {
            for s in speed_edges.windows(2) {
                let b = boundary.radius(w[1], s[0]);
                if b <= 0.0 {
                    continue;
                }
                let e = flux_density_bound(&v, s[0], s[1]);
                let bound = e * b * b;
                cells.push(Cell {
                    mass_cell: i as u32,
                    u_lo: s[0],
                    u_hi: s[1],
                    bound,
                });
                weights.push(numbers[i] * bound * (s[1] - s[0]));
            }
        }
        let total: f64 = weights.iter().sum();
        let mut acc = 0.0;
        let cumulative: Vec<f64> = weights
            .iter()
            .map(|w| {
                acc += w;
                acc / total
            })
            .collect();
        let proposal_rate = local * PI * total;

        let weak = WeakQuadrature::new(resonance, population, &boundary, response);
        let per_decade: Vec<DecadeMoments> =
            edges.windows(2).map(|w| weak.decade(w[0], w[1])).collect();
        let weak_scale: Vec<f64> = per_decade
            .iter()
            .map(|d| (2.0 * d.d_weak).max(0.0).sqrt())
            .collect();
        let weak_variance_rate: f64 = per_decade.iter().map(|d| 2.0 * d.d_weak).sum();

        let tau = resonance.libration_period();
        let d_weak: f64 = per_decade.iter().map(|d| d.d_weak).sum();
        let d_total: f64 = per_decade.iter().map(|d| d.d_total).sum();
        let per_gyr = units::per_time_unit_to_per_gyr;
        let per_myr = units::per_time_unit_to_per_myr;
        let decades: Vec<WeakDecade> = edges
            .windows(2)
            .zip(&per_decade)
            .map(|(w, d)| {
                let var = 2.0 * d.d_weak;
                let k_step = if var > 0.0 {
                    d.fourth / (step * var * var)
                } else {
                    0.0
                };
                WeakDecade {
                    mass_lo_msun: w[0],
                    mass_hi_msun: w[1],
                    d_weak_kpc2_km2_s2_per_gyr: per_gyr(d.d_weak),
                    d_total_kpc2_km2_s2_per_gyr: per_gyr(d.d_total),
                    strong_rate_per_myr: per_myr(d.strong_rate),
                    kurtosis_step: k_step,
                    kurtosis_libration: k_step * step / tau,
                }
            })
            .collect();
        // fourth cumulants add over the independent decades
        let fourth: f64 = per_decade.iter().map(|d| d.fourth).sum();
        let kurtosis_libration_total = if d_weak > 0.0 {
            fourth / (tau * (2.0 * d_weak).powi(2))
        } else {
            0.0
        };
        let kurtosis_turn = 2.0 * PI * kurtosis_libration_total;
        let a = resonance.half_width();
        let escape_rate_correction = if d_weak > 0.0 {
            fourth * PI * PI / (96.0 * a * a * d_weak)
        } else {
            0.0
        };
        let jump_scale = if d_weak > 0.0 {
            (fourth / (2.0 * d_weak)).sqrt() / a
        } else {
            0.0
        };
        let mut boundary_samples = Vec::new();
        for m in [1e6, 1e8, 1e10] {
            if m < mf.mass_min || m > mf.mass_max {
                continue;
            }
            for u in [50.0, v.star_speed, 500.0] {
                boundary_samples.push(BoundarySample {
                    mass_msun: m,
                    speed_km_s: u,
                    b_star_kpc: boundary.radius(m, u),
                });
            }
        }
        let diagnostics = HybridDiagnostics {
            weak_kick_limit,
            kick_limit_kpc_km_s: limit,
            step_myr: units::to_gyr(step) * 1e3,
            strong_rate_per_myr: per_myr(per_decade.iter().map(|d| d.strong_rate).sum()),
            proposal_rate_per_myr: per_myr(proposal_rate),
            total_rate_per_myr: per_myr(population.encounter_rate(r)),
            d_weak_kpc2_km2_s2_per_gyr: per_gyr(d_weak),
            d_total_kpc2_km2_s2_per_gyr: per_gyr(d_total),
            strong_share_of_d: 1.0 - d_weak / d_total,
            decades,
            boundary: boundary_samples,
            kurtosis_libration_total,
            kurtosis_turn,
            escape_rate_correction,
            escape_rate_correction_bound: KM_CORRECTION_BOUND,
            kurtosis_ok: escape_rate_correction <= KM_CORRECTION_BOUND,
            weak_jump_scale_over_half_width: jump_scale,
            monitoring_shift_over_half_width: 0.5826 * (weak_variance_rate * step).sqrt()
                / resonance.half_width(),
        };
        Self {
            exact,
            boundary,
            velocities: v,
            mass_cells,
            cells,
            cumulative,
            proposal_rate,
            edges,
            weak_scale,
            weak_variance_rate,
            diagnostics,
        }
    }

    pub fn diagnostics(&self) -> &HybridDiagnostics {
        &self.diagnostics
    }

    pub fn boundary(&self) -> &WeakBoundary {
        &self.boundary
    }

    /// D_weak per decade, kpc^2 (km/s)^2 per internal time unit.
    pub fn weak_diffusion(&self) -> Vec<f64> {
        self.weak_scale.iter().map(|s| 0.5 * s * s).collect()
    }

    /// One proposal of the dominating process: Some(strong encounter) if accepted.
    #[inline]
    fn propose<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Encounter> {
        let pick: f64 = rng.random();
        let k = self
            .cumulative
            .partition_point(|&c| c <= pick)
            .min(self.cells.len() - 1);
        let cell = &self.cells[k];
        let mass = self.mass_cells[cell.mass_cell as usize].sample(rng);
        let u = cell.u_lo + rng.random::<f64>() * (cell.u_hi - cell.u_lo);
        let b_star = self.boundary.radius(mass, u);
        let density = u * self.velocities.speed_density(u) * b_star * b_star;
        if rng.random::<f64>() * cell.bound >= density {
            return None;
        }
        Some(self.exact.kick_on_disc(rng, mass, u, b_star))
    }
}

/// E >= u f(u) on [a, b] (module docs), km/s per km/s (dimensionless).
fn flux_density_bound(v: &crate::subhalo::RelativeVelocityLaw, a: f64, b: f64) -> f64 {
    let (s, w) = (v.sigma, v.star_speed);
    let s2 = s * s;
    // sinh(b w / s^2) / w, finite as w -> 0
    let x = b * w / s2;
    let sinh_over_w = if x < 1e-8 { b / s2 } else { x.sinh() / w };
    2.0 * b * b / (s * (2.0 * PI).sqrt())
        * (-(a * a + w * w) / (2.0 * s2)).exp()
        * sinh_over_w
        * (1.0 + 1e-10)
}

impl EncounterSampler for HybridSampler {
    fn rate(&self) -> f64 {
        self.proposal_rate
    }

    /// A strong encounter (proposals repeated until one is accepted): the law of the strong
    /// set, for tests; a run consumes proposals through `next_event`.
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        loop {
            if let Some(e) = self.propose(rng) {
                return e;
            }
        }
    }

    fn mass_bin_edges(&self) -> &[f64] {
        &self.edges
    }

    #[inline]
    fn next_event<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Encounter> {
        self.propose(rng)
    }

    fn weak_variance_rate(&self) -> f64 {
        self.weak_variance_rate
    }

    #[inline]
    fn add_weak_sums<R: Rng + ?Sized>(&self, rng: &mut R, dt: f64, bin_sums: &mut [f64]) -> f64 {
        let root = dt.sqrt();
        let mut total = 0.0;
        for (sum, &scale) in bin_sums.iter_mut().zip(&self.weak_scale) {
            let z: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng);
            let d = scale * root * z;
            *sum += d;
            total += d;
        }
        total
    }
}
