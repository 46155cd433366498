//! The hybrid sampler (docs/design.md 2.5 "Large ensembles"): the encounter process
//! split into strong encounters, sampled one by one exactly as [`ExactSampler`] does, and weak
//! ones, whose summed kick over each interval is one Gaussian draw per mass decade.
//!
//! # The split
//! An encounter (M, u, b) is *weak* when b = |b_vec| > b*(M, u), the smallest radius beyond which
//! no geometry (direction of u, azimuth of b_vec) can give |Delta I| > L, with
//! L = `weak_kick_limit` x Delta I_half. With h(b) = `SubhaloProfile::impulse_shape` (Plummer
//! h = b/(b^2 + r_s^2)) and K = (r/n_phi) 2G:
//!
//! - fixed centre: Delta I = (K M/u) h(b) b_hat . e_phi, so |Delta I| <= (K M/u) h(b). h rises to
//!   its maximum h_max at b_pk and falls beyond (Plummer: b_pk = r_s, h_max = 1/(2 r_s); Hernquist:
//!   b_pk = x_p r_s, h_max = H_max / r_s, x_p and H_max of H(x) = hernquist_shape(x, 1) found
//!   once numerically, H_max raised by 1e-9 relative so it is never underestimated). So with
//!   c = L u/(K M): b* = 0 if h_max <= c (every b weak), else the larger root of h(b) = c
//!   (Plummer, closed form b = (1 + sqrt(1 - 4 r_s^2 c^2))/(2c); Hernquist, bisection on the
//!   decreasing tail, keeping the upper end of the bracket), capped at b_max.
//! - tidal: Delta I = (K M/u) [g(b_vec) - g(c_perp)] . e_phi with g(v) = h(|v|) v_hat and
//!   c_perp = b_vec + d, |d| <= r (the centre's impact vector, `encounter.rs`). Two bounds hold:
//!   (i) |g(b_vec) - g(c_perp)| <= h(b) + h_env(b - r), h_env(x) = sup_{y >= x} h(y), because
//!   |c_perp| >= b - r; (ii) for b > r the segment from b_vec to c_perp stays in |v| >= b - r,
//!   so |g(b_vec) - g(c_perp)| <= r sup_{|v| >= b - r} ||Dg(v)||. Dg = h'(rho) v_hat v_hat^T +
//!   (h/rho)(1 - v_hat v_hat^T); Plummer: h/rho = 1/(rho^2 + r_s^2) and
//!   |h'| = |r_s^2 - rho^2|/(rho^2 + r_s^2)^2 <= 1/(rho^2 + r_s^2), so ||Dg|| <= 1/(rho^2 + r_s^2).
//!   Any profile with |Phi'| <= GM/r^2 and |Phi''| <= 2GM/r^3 (Hernquist) has a tidal tensor of
//!   norm <= 2GM/r^3, and Dg is its integral along the line over 2GM, so ||Dg|| <= 2/rho^2.
//!   With T(b) = min((i), (ii)), a decreasing function for b >= B0 = max(b_pk, 2r):
//!   b* = 0 if 2 h_max <= c (then (i) bounds every b), else the root of T(b) = c if T(B0) > c,
//!   else B0 (capped at b_max). The floor 2r keeps the weak annulus away from the centre's impulse
//!   point (|d| <= r), so that its quadrature below is smooth; it costs almost nothing, because
//!   b* > 0 only for M >~ 1e8 M_sun at typical u (`tests/physics/montecarlo_hybrid.rs` checks the bound by
//!   brute force over random geometries).
//!
//! Monotonicity (needed by the strong sampler's table): h(b; r_s) = H(b/r_s)/r_s with
//! r_s ~ M^(1/2). At fixed b, M h(b; r_s(M)) grows with M for both profiles (Plummer:
//! M b/(b^2 + kappa M); Hernquist: checked on a grid in the tests), and so do M h_max ~ M^(1/2),
//! M h_env, M r/(rho^2 + r_s^2) and M r 2/rho^2, while B0 grows with M. c grows with u and falls
//! with M. So b*(M, u) is non-decreasing in M and non-increasing in u (tested on a grid).
//!
//! The weak set in the other order: an encounter at |b| = rho is weak iff u > u*(M, rho), with
//! u*(M, rho) = u0(M) = K M h_max / L (tidal 2 K M h_max / L) for rho < B0 (B0 = b_pk for the
//! fixed centre) and u*(M, rho) = K M T(rho) / L for rho >= B0 (T = h for the fixed centre).
//! The quadratures below integrate in this order.
//!
//! # The strong set, sampled directly (thinning of a dominating process, exact)
//! Intensity dGamma = P(r) s n(M) dM u f(u) du d^2b over |b| < b*(M, u) (n = dN/dM S, s the
//! density scale). A table of cells (M in [M_i, M_i+1]: 16 per decade in ln M; u in
//! [u_j, u_j+1]: 0, then geometric from 1 km/s by 1.25 to 100 km/s, then 10 km/s steps up to
//! v_* + 12 sigma) dominates it by the intensity
//! P s n(M) E_j pi b*(M_i+1, u_j)^2 on each cell, where E_j >= u f(u) on the cell:
//! u f(u) = (2 u^2/(sigma v_* sqrt(2 pi))) exp(-(u^2 + v_*^2)/2 sigma^2) sinh(u v_*/sigma^2), whose
//! rising factors are bounded at u_j+1 and falling factor at u_j (times 1 + 1e-10 for rounding);
//! b*(M_i+1, u_j) >= b*(M, u) on the cell by monotonicity. Proposals arrive at the total
//! dominating rate Gamma_prop = `rate()`; each proposal draws the cell (probability proportional
//! to its dominating mass), M from n(M) restricted to the cell ([`MassSampler`], exact), u uniform
//! on the cell, and is accepted with probability u f(u) b*(M, u)^2 / (E_j b*(M_i+1, u_j)^2).
//! Thinning a Poisson process keeps a Poisson process of the thinned intensity, which is exactly
//! the strong one. Approximation: strong encounters with u > v_* + 12 sigma (a fraction below
//! 1e-31 of all encounters) are dropped.
//!
//! Draw order of one proposal (after the waiting time `Exp1`, as in `star.rs`): U (cell, by
//! binary search of the cumulative weights), the mass draws of `MassSampler` for the cell, U (u
//! on the cell), U (accept); if accepted, the direction and impact-point draws of
//! `encounter.rs` (steps 3-4, by [`ExactSampler::kick_on_disc`] on the disc of radius b*(M, u)).
//!
//! # The weak part
//! Over an interval dt, per mass decade d, one `StandardNormal` (rand_distr ziggurat) z_d gives the
//! sum sqrt(2 D_weak,d dt) z_d, decades in increasing mass. D_weak,d = (1/2) integral of Delta I^2
//! over the weak set of decade d:
//! - fixed centre: D = (pi/2) K^2 P s integral dM n M^2 integral_0^b_max 2 rho h^2 V(u*(M, rho)) drho,
//!   V(u_min) = integral_{u_min}^inf lambda(xi) f(u)/u du (lambda of eq. `eq:b_correction`);
//! - tidal: D = (K^2/2) integral dM n M^2 integral dmu integral_0^pi dalpha/pi
//!   [W(mu; u0) (G_full - G_ann) + integral_B0^b_max rho drho Phi(rho) W(mu; u*(M, rho))], with
//!   W(mu; u_min) = integral_{u_min}^inf f(u)/u p_Fisher(mu | xi(u)) du, G_full the disc integral
//!   of (F . e_phi)^2 (the split polar quadrature of `tidal.rs`), G_ann its part over
//!   B0 < |b| < b_max and Phi(rho) its angular integral at radius rho (trapezoid in angle, the
//!   integrand being periodic and smooth for rho >= 2r).
//!
//! The u-integrals V, W are tabulated once as tails from a grid (`TailTable`), the rho-integrals
//! use 8-point Gauss-Legendre panels of 1/2 e-fold in ln rho from B0 to b_max, the mass integral 8
//! points on panels of half a decade. Accuracy, measured in `tests/physics/montecarlo_hybrid.rs`: for the
//! fixed centre, D_weak plus D_strong by an independent quadrature in (M, u) reproduces the
//! closed-form D of every decade to 3e-10; for tidal kicks the total reproduces
//! `tidal::diffusion_coefficient` (STANDARD) to 5e-7, and D_weak of the two top decades agrees
//! with a Monte Carlo of the weak encounters within its 0.5-7% errors. The tidal quadrature's own
//! resolution error (STANDARD against FINE) is ~1e-3.
//!
//! Mean: the weak set is invariant under (u_hat, b_vec) -> (R u_hat, -R b_vec), R the rotation by
//! pi about e_phi, which preserves the Fisher law, the disc and |b|; it maps d to -R d and hence
//! Delta I to -Delta I for both kick models. So every odd moment of the weak kicks vanishes and
//! the Gaussian has zero mean (checked by brute force in the tests).
//!
//! Excess kurtosis: kappa_step = integral Delta I^4 dGamma_weak / (dt (2 D_weak)^2), per decade
//! and for the whole weak sum (fourth cumulants add over the independent decades), with the
//! fourth moment by the same quadratures (fixed centre with (3/8) <(1 - mu^2)^2>_Fisher and f/u^3;
//! tidal with (F . e)^4 and f/u^3); kappa_lib = kappa_step dt / tau_lib is that of the sum over
//! one libration period, and 2 pi kappa_lib that over tau_lib / (2 pi), the time the libration
//! takes to turn a change of x into a change of phase. How small must it be? The Gaussian keeps
//! the first two cumulants of the weak sum and drops the fourth (the third vanishes, above). In the
//! Kramers-Moyal expansion of the weak part's generator, D_weak d^2/dx^2 + (M_4/24) d^4/dx^4 + ...
//! with M_4 = integral Delta I^4 dGamma_weak = kappa_lib tau_lib (2 D_weak)^2, the dropped term
//! acting on the slowest escape mode cos(pi x / 2 Delta I_half) changes the escape rate by the
//! relative amount
//! epsilon_KM = M_4 pi^2 / (96 Delta I_half^2 D_weak) = kappa_lib pi^2 tau_lib D_weak / (24 Delta I_half^2),
//! at most (pi^2/48) (L/Delta I_half)^2 since |Delta I| <= L on the weak set. We require
//! epsilon_KM <= [`KM_CORRECTION_BOUND`] = 1e-3 (a 0.1% change of the escape rate, far below the
//! statistical errors of any affordable ensemble), i.e.
//! kappa_lib <= 0.024 Delta I_half^2 / (pi^2 tau_lib D_weak), and the run warns above it
//! (`HybridDiagnostics::kurtosis_ok`). The per-step kurtosis itself is large (~10-50 at
//! steps_per_libration = 256) and must be: one step's weak sum has sigma ~ 1 kpc km/s and
//! rare weak kicks up to L, but only the accumulated sums reach the separatrix.
//!
//! What the Gaussian cannot reproduce is the overshoot of a jump process at the barrier: the
//! exact weak kicks cross it by a jump, the Brownian path continuously, which is equivalent to a
//! barrier shifted by a fraction of the weak kicks' fourth-moment scale
//! l_4 = sqrt(M_4 / (2 D_weak)) <= L (reported as `weak_jump_scale_over_half_width`; 0.9% of
//! Delta I_half for the fiducial CDM run at the default limit 0.02). That is the hybrid's main
//! approximation, and the reason for a small default limit.
//!
//! First passage of the weak part (see `star.rs`): the endpoint is tested, and a continuous
//! crossing inside the interval by the Brownian-bridge probability (Broadie, Glasserman & Kou 1997).
//!
//! # Calibrated response
//! With `[subhaloes] response = "calibrated"` every kick is sqrt(R(M, b, u)) Delta I, R the
//! measured response table in the inertial frame (`diffusion::calibrated`), as the exact sampler
//! draws it ([`ExactSampler::with_response`]); [`HybridSampler::with_response`] builds the split
//! for it, fixed-centre kicks only (the scenario refuses tidal kicks with it, and
//! `[rare_events]`, whose check `rare::strong_set_radius` knows only the impulse's split).
//!
//! - The split. R exceeds 1 (up to 68 in the shipped table, at M = 1e10 M_sun, b = 1 kpc), so
//!   the impulse's b* would let weak kicks above L through. The envelope E(M, b) >= R(M', b', u)
//!   for every M' <= M, b' >= b and u ([`ResponseEnvelope`]: piecewise constant between the
//!   table's nodes, non-decreasing in M, non-increasing in b) gives
//!   |sqrt(R) Delta I| <= (K M/u) h(b) sqrt(E(M, b)), non-increasing in b beyond B0 = b_pk. So
//!   b*(M, u) is the smallest b >= B0 where that bound is <= L (searched upwards segment by
//!   segment between the table's b nodes, E constant on each: the closed form or bisection of the
//!   impulse against c / sqrt(E)), u0(M) = K M h_max sqrt(E(M, 0)) / L, and
//!   u*(M, rho) = K M h(rho) sqrt(E(M, rho)) / L for rho >= B0. E grows with M and falls with b,
//!   so b* keeps the monotonicity the strong table needs. E bounds R over all speeds and lighter
//!   masses, so the strong set is larger than the least possible one; where E < 1 (large b) it
//!   is smaller than the impulse's.
//! - The strong set: accepted proposals are kicked by the calibrated exact sampler's
//!   [`ExactSampler::kick_on_disc`], sqrt(R) included, so they are the exact sampler's strong
//!   encounters.
//! - The weak moments. R = sum_k phi_k(u) R_k(M, b), phi_k the hats of the table's linear
//!   interpolation in u and R_k its interpolation in (ln M, ln b) at speed node k
//!   ([`ResponseTable::speed_node_responses`], [`ResponseTable::speed_hat`]). So the u-tail of D
//!   becomes sum_k R_k V_k(u_min), V_k the tail of lambda f/u phi_k, and that of the fourth
//!   moment (R^2) sum_kl R_k R_l V4_kl(u_min), V4_kl the tail of (3/8)<(1 - mu^2)^2> f/u^3
//!   phi_k phi_l (phi_k phi_l = 0 for |k - l| > 1). The speed grid holds the table's speed nodes
//!   (the hats' kinks), the rho panels are split at its b nodes (kinks of R, jumps of E) and the
//!   mass panels at its mass nodes; below its smallest b, R = 1 and the impulse's tails and
//!   closed-form B are used. A decade's total D is `calibrated_diffusion_coefficient` of the
//!   decade.
//! - R depends on (M, |b|, u) only, which the symmetry of the mean paragraph keeps: the weak kicks
//!   still have zero mean; and |sqrt(R) Delta I| <= L on the weak set, so the kurtosis bound and
//!   the overshoot scale above hold as they are.
//!
//! Accuracy, measured in `tests/physics/montecarlo_hybrid.rs`: D_weak of the two top decades against a
//! Monte Carlo of the calibrated weak encounters (2e6 draws per decade, errors 0.8-2.3%) within
//! 1.5 sigma at L = 0.05 and 0.25 Delta I_half; the decades' totals reproduce the calibrated
//! D_II of the whole population to 1.2e-6. Building the calibrated split of the fiducial
//! population takes 1.4-1.8 s (the impulse's 0.1 s).

use super::encounter::{
    Encounter, EncounterSampler, ExactSampler, KickModel, MassSampler, decade_edges,
    perpendicular_basis,
};
use crate::diffusion;
use crate::diffusion::calibrated::{
    ResponseEnvelope, ResponseTable, calibrated_diffusion_coefficient,
};
use crate::orbit::flyby::Frame;
use crate::resonance::Resonance;
use crate::subhalo::velocity::{fisher_cosine_density, lambda};
use crate::subhalo::{ProfileKind, SubhaloPopulation, SubhaloProfile};
use crate::units;
use nalgebra::Vector3;
use rand::{Rng, RngExt};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// The bound the run requires of epsilon_KM, the relative change of the escape rate by the
/// fourth cumulant the Gaussian drops (module docs).
pub const KM_CORRECTION_BOUND: f64 = 1e-3;

/// The default `[ensemble] weak_kick_limit`, a fraction of Delta I_half: see the
/// "Hybrid sampler" paragraph of docs/scenario_keys.md for the kurtosis it gives.
pub const DEFAULT_WEAK_KICK_LIMIT: f64 = 0.02;

/// Gauss-Legendre nodes and weights for integral_a^b on `panels` equal panels of `n` nodes.
fn gl_nodes(n: usize, panels: usize, a: f64, b: f64) -> Vec<(f64, f64)> {
    crate::math::gauss::panel_nodes(n, panels, a, b)
}

/// Nodes in ln rho over [lo, hi] (panels of at most `efolds` e-folds), returned as (rho, weight
/// for d rho), i.e. the ln-rho weight times rho.
fn log_nodes(n: usize, efolds: f64, lo: f64, hi: f64) -> Vec<(f64, f64)> {
    if hi <= lo {
        return Vec::new();
    }
    let (ta, tb) = (lo.ln(), hi.ln());
    let panels = ((tb - ta) / efolds).ceil().max(1.0) as usize;
    gl_nodes(n, panels, ta, tb)
        .into_iter()
        .map(|(t, w)| {
            let rho = t.exp();
            (rho, w * rho)
        })
        .collect()
}

/// [`log_nodes`] on [lo, hi] split at every point of `breaks` inside it (the response table's
/// b nodes, where R has a kink and E a jump), so that no panel straddles one.
fn split_log_nodes(n: usize, efolds: f64, lo: f64, hi: f64, breaks: &[f64]) -> Vec<(f64, f64)> {
    let mut edges = vec![lo];
    edges.extend(breaks.iter().copied().filter(|&b| b > lo && b < hi));
    edges.push(hi);
    edges
        .windows(2)
        .flat_map(|w| log_nodes(n, efolds, w[0], w[1]))
        .collect()
}

/// The weak/strong boundary b*(M, u) and its inverse u*(M, rho) (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WeakBoundary {
    pub kick: KickModel,
    pub profile: SubhaloProfile,
    /// K = (r/n_phi) 2G, kpc (km/s)^2 / M_sun.
    pub kick_scale: f64,
    /// L, kpc km/s.
    pub limit: f64,
    /// r_res, kpc.
    pub radius: f64,
    /// b_max, kpc.
    pub max_impact_parameter: f64,
    /// x_p: h peaks at b_pk = x_p r_s.
    peak_x: f64,
    /// H_max: h_max = H_max / r_s (raised by 1e-9 relative).
    peak_shape: f64,
    /// With a calibrated response: the envelope E(M, b) >= R, the kicks' bound multiplied by
    /// sqrt(E) (module docs, "Calibrated response").
    response: Option<std::sync::Arc<ResponseEnvelope>>,
}

impl WeakBoundary {
    pub fn new(
        kick: KickModel,
        profile: SubhaloProfile,
        kick_scale: f64,
        limit: f64,
        radius: f64,
        max_impact_parameter: f64,
    ) -> Self {
        let (peak_x, peak_shape) = match profile.kind {
            ProfileKind::Plummer => (1.0, 0.5),
            ProfileKind::Hernquist => {
                // golden section on H(x) = hernquist_shape(x, 1), unimodal (checked on a grid
                // in the tests), then a margin so that h_max is never underestimated
                let h = |x: f64| crate::subhalo::profile::hernquist_shape(x, 1.0);
                let (mut a, mut b) = (0.05_f64, 20.0_f64);
                let g = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..200 {
                    let c = b - g * (b - a);
                    let d = a + g * (b - a);
                    if h(c) > h(d) {
                        b = d;
                    } else {
                        a = c;
                    }
                }
                let x = 0.5 * (a + b);
                (x, h(x) * (1.0 + 1e-9))
            }
        };
        Self {
            kick,
            profile,
            kick_scale,
            limit,
            radius,
            max_impact_parameter,
            peak_x,
            peak_shape,
            response: None,
        }
    }

    /// The same split for kicks scaled by sqrt(R) with R <= `envelope` (module docs,
    /// "Calibrated response"): |sqrt(R) Delta I| <= L on the weak set.
    pub fn with_response_envelope(mut self, envelope: ResponseEnvelope) -> Self {
        self.response = Some(std::sync::Arc::new(envelope));
        self
    }

    /// The response envelope, if the kicks are calibrated.
    pub fn response_envelope(&self) -> Option<&ResponseEnvelope> {
        self.response.as_deref()
    }

    fn shape(&self, b: f64, r_s: f64) -> f64 {
        self.profile.impulse_shape(b, r_s)
    }

    /// h_env(x) = sup_{y >= x} h(y), 1/kpc.
    fn shape_envelope(&self, x: f64, r_s: f64) -> f64 {
        if x <= self.peak_x * r_s {
            self.peak_shape / r_s
        } else {
            self.shape(x, r_s)
        }
    }

    /// A decreasing bound on ||Dg|| at |v| = rho, 1/kpc^2.
    fn lipschitz(&self, rho: f64, r_s: f64) -> f64 {
        match self.profile.kind {
            ProfileKind::Plummer => 1.0 / (rho * rho + r_s * r_s),
            ProfileKind::Hernquist => 2.0 / (rho * rho),
        }
    }

    /// T(b): |Delta I| <= (K M/u) T(b) for every geometry at |b| = b >= B0, 1/kpc.
    pub fn shape_bound(&self, b: f64, r_s: f64) -> f64 {
        match self.kick {
            KickModel::FixedCentre => self.shape(b, r_s),
            KickModel::Tidal => {
                let r = self.radius;
                let sum = self.shape(b, r_s) + self.shape_envelope(b - r, r_s);
                sum.min(r * self.lipschitz(b - r, r_s))
            }
        }
    }

    /// B0(M), kpc: below it the weak set is u >= u0 only.
    pub fn inner_radius(&self, mass: f64) -> f64 {
        let r_s = self.profile.scale_radius(mass);
        let b_pk = self.peak_x * r_s;
        match self.kick {
            KickModel::FixedCentre => b_pk,
            KickModel::Tidal => b_pk.max(2.0 * self.radius),
        }
    }

    /// u0(M), km/s: every encounter with u >= u0 is weak.
    pub fn all_weak_speed(&self, mass: f64) -> f64 {
        let h_max = self.peak_shape / self.profile.scale_radius(mass);
        let factor = match self.kick {
            KickModel::FixedCentre => 1.0,
            KickModel::Tidal => 2.0,
        };
        match &self.response {
            None => self.kick_scale * mass * factor * h_max / self.limit,
            Some(env) => {
                self.kick_scale * mass * factor * h_max * env.bound(mass, 0.0).sqrt() / self.limit
            }
        }
    }

    /// b*(M, u), kpc (module docs): encounters with |b| > b* have |Delta I| <= L.
    pub fn radius(&self, mass: f64, u: f64) -> f64 {
        if u >= self.all_weak_speed(mass) {
            return 0.0;
        }
        let b_max = self.max_impact_parameter;
        let r_s = self.profile.scale_radius(mass);
        let b0 = self.inner_radius(mass);
        if b0 >= b_max {
            return b_max;
        }
        let c = self.limit * u / (self.kick_scale * mass);
        if let Some(env) = &self.response {
            return self.calibrated_radius(env, mass, r_s, b0, c);
        }
        if self.shape_bound(b0, r_s) <= c {
            return b0;
        }
        if self.shape_bound(b_max, r_s) > c {
            return b_max;
        }
        self.root_between(b0, b_max, r_s, c)
    }

    /// b*(M, u) with the response envelope E (module docs, "Calibrated response"): the
    /// smallest b >= B0 beyond which (K M/u) T(b) sqrt(E(M, b)) <= L. E is constant between
    /// its b nodes and T decreasing, so the segments between nodes are searched upwards and
    /// the root found in the first segment that holds one (closed form or bisection on T as
    /// without a response, against c / sqrt(E)). For u < u0 and B0 < b_max, with r_s(M), B0
    /// and c = L u/(K M) from [`Self::radius`].
    fn calibrated_radius(
        &self,
        env: &ResponseEnvelope,
        mass: f64,
        r_s: f64,
        b0: f64,
        c: f64,
    ) -> f64 {
        let b_max = self.max_impact_parameter;
        let i = env.mass_index(mass);
        let nodes = env.impact_parameters();
        let mut s = b0;
        loop {
            let e = nodes
                .iter()
                .copied()
                .find(|&b| b > s)
                .unwrap_or(b_max)
                .min(b_max);
            let c_seg = c / env.bound_at(i, s).sqrt();
            if self.shape_bound(s, r_s) <= c_seg {
                return s;
            }
            if self.shape_bound(e, r_s) > c_seg {
                if e >= b_max {
                    return b_max;
                }
                s = e;
                continue;
            }
            return self.root_between(s, e, r_s, c_seg);
        }
    }

    /// The b in (lo, hi] where T falls to c (T(lo) > c >= T(hi), T decreasing), rounded up:
    /// Plummer fixed centre in closed form, else bisection keeping the upper end.
    fn root_between(&self, lo: f64, hi: f64, r_s: f64, c: f64) -> f64 {
        if self.kick == KickModel::FixedCentre && self.profile.kind == ProfileKind::Plummer {
            // b^2 c - b + r_s^2 c = 0, larger root; 1e-12 up against rounding
            let disc = (1.0 - 4.0 * r_s * r_s * c * c).max(0.0);
            return ((1.0 + disc.sqrt()) / (2.0 * c) * (1.0 + 1e-12)).clamp(lo, hi);
        }
        let (mut lo, mut hi) = (lo, hi);
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if self.shape_bound(mid, r_s) > c {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-13 * hi {
                break;
            }
        }
        hi
    }

    /// u*(M, rho), km/s: an encounter at |b| = rho is weak iff u > u*.
    pub fn weak_speed(&self, mass: f64, rho: f64) -> f64 {
        let u0 = self.all_weak_speed(mass);
        if rho < self.inner_radius(mass) {
            return u0;
        }
        let r_s = self.profile.scale_radius(mass);
        let envelope = self
            .response
            .as_ref()
            .map_or(1.0, |env| env.bound(mass, rho).sqrt());
        (self.kick_scale * mass * self.shape_bound(rho, r_s) * envelope / self.limit).min(u0)
    }
}

/// integral_{u_min}^inf w(u) du for a fixed integrand, from a table of the tails at grid points
/// plus one 20-point Gauss-Legendre panel from u_min to the next grid point (in ln u below the
/// first grid point). The integrands here are smooth on the grid's scale (1.1 in ratio below
/// 50 km/s, then 5 km/s), so every panel is converged to rounding.
#[derive(Clone, Debug)]
struct TailTable {
    grid: Vec<f64>,
    /// tail[k] = integral_{grid[k]}^{top} w
    tail: Vec<f64>,
}

fn speed_grid(top: f64) -> Vec<f64> {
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
    fn new(grid: &[f64], w: &(dyn Fn(f64) -> f64 + Sync)) -> Self {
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

    fn above(&self, u_min: f64, w: &dyn Fn(f64) -> f64) -> f64 {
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
fn fourth_direction_factor(xi: f64) -> f64 {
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
        kick: KickModel,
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
        kick: KickModel,
        weak_kick_limit: f64,
        step: f64,
        response: Option<&ResponseTable>,
    ) -> Self {
        assert!(
            response.is_none() || kick == KickModel::FixedCentre,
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
            boundary = boundary.with_response_envelope(table.envelope(Frame::Inertial));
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

/// Which sampler a run uses (`[ensemble] sampler`, `weak_kick_limit`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SamplerChoice {
    Exact,
    /// The hybrid split with L = `weak_kick_limit` x Delta I_half.
    Hybrid {
        weak_kick_limit: f64,
    },
}

/// The sampler of a run: the exact one or the hybrid, behind one [`EncounterSampler`] (a match
/// per call; the branch is the same for a whole run, so it is predicted).
#[derive(Clone, Debug)]
// One sampler per run, shared by reference by every star: the exact variant's inline size
// (216 bytes) costs nothing, and unboxed it keeps the hot `sample` call free of an indirection.
#[allow(clippy::large_enum_variant)]
pub enum RunSampler {
    Exact(ExactSampler),
    Hybrid(Box<HybridSampler>),
}

impl RunSampler {
    /// The hybrid's diagnostics, None for the exact sampler.
    pub fn diagnostics(&self) -> Option<&HybridDiagnostics> {
        match self {
            Self::Exact(_) => None,
            Self::Hybrid(h) => Some(h.diagnostics()),
        }
    }
}

impl EncounterSampler for RunSampler {
    #[inline]
    fn rate(&self) -> f64 {
        match self {
            Self::Exact(s) => s.rate(),
            Self::Hybrid(s) => s.rate(),
        }
    }

    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        match self {
            Self::Exact(s) => s.sample(rng),
            Self::Hybrid(s) => s.sample(rng),
        }
    }

    #[inline]
    fn mass_bin_edges(&self) -> &[f64] {
        match self {
            Self::Exact(s) => s.mass_bin_edges(),
            Self::Hybrid(s) => s.mass_bin_edges(),
        }
    }

    #[inline]
    fn next_event<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Encounter> {
        match self {
            Self::Exact(s) => s.next_event(rng),
            Self::Hybrid(s) => s.next_event(rng),
        }
    }

    #[inline]
    fn weak_variance_rate(&self) -> f64 {
        match self {
            Self::Exact(s) => s.weak_variance_rate(),
            Self::Hybrid(s) => s.weak_variance_rate(),
        }
    }

    #[inline]
    fn add_weak_sums<R: Rng + ?Sized>(&self, rng: &mut R, dt: f64, bin_sums: &mut [f64]) -> f64 {
        match self {
            Self::Exact(s) => s.add_weak_sums(rng, dt, bin_sums),
            Self::Hybrid(s) => s.add_weak_sums(rng, dt, bin_sums),
        }
    }
}

/// The moments of one decade's weak (and whole) process, internal units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct DecadeMoments {
    d_weak: f64,
    d_total: f64,
    /// integral Delta I^4 dGamma_weak, (kpc km/s)^4 per internal time unit.
    fourth: f64,
    strong_rate: f64,
}

/// The quadratures of the weak set (module docs).
struct WeakQuadrature<'a> {
    resonance: &'a Resonance,
    population: &'a SubhaloPopulation,
    boundary: &'a WeakBoundary,
    /// fixed centre: V (lambda f/u) and V4 ((3/8)<(1-mu^2)^2> f/u^3)
    v2: TailTable,
    v4: TailTable,
    /// tidal: per mu node, W (f/u p) and W4 (f/u^3 p)
    mu_nodes: Vec<(f64, f64)>,
    w2: Vec<TailTable>,
    w4: Vec<TailTable>,
    /// fixed centre with a response table (module docs, "Calibrated response")
    calibrated: Option<CalibratedTails<'a>>,
}

/// The u-tails of the calibrated fixed-centre quadrature: R(M, b, u) = sum_k phi_k(u) R_k(M, b),
/// so the u-integral of lambda f/u R above u_min is sum_k R_k V_k(u_min) and that of
/// (3/8)<(1-mu^2)^2> f/u^3 R^2 is sum_kl R_k R_l V4_kl(u_min) (phi_k phi_l = 0 for |k - l| > 1).
struct CalibratedTails<'a> {
    table: &'a ResponseTable,
    /// V_k: lambda f/u phi_k
    v2: Vec<TailTable>,
    /// V4_kk and V4_k,k+1: (3/8)<(1-mu^2)^2> f/u^3 phi_k phi_l
    v4_diagonal: Vec<TailTable>,
    v4_adjacent: Vec<TailTable>,
}

impl<'a> WeakQuadrature<'a> {
    fn new(
        resonance: &'a Resonance,
        population: &'a SubhaloPopulation,
        boundary: &'a WeakBoundary,
        response: Option<&'a ResponseTable>,
    ) -> Self {
        let v = population.velocities;
        let mut grid = speed_grid(v.speed_cut());
        if let Some(table) = response {
            // the hats' kinks on grid points, so that every tail panel is smooth
            let (first, top) = (grid[0], v.speed_cut());
            grid.extend(
                table
                    .speeds_km_s
                    .iter()
                    .copied()
                    .filter(|&u| u > first && u < top),
            );
            grid.sort_by(f64::total_cmp);
            grid.dedup();
        }
        let f_over_u = move |u: f64| if u > 0.0 { v.speed_density(u) / u } else { 0.0 };
        let (v2, v4, mu_nodes, w2, w4) = match boundary.kick {
            KickModel::FixedCentre => (
                TailTable::new(&grid, &|u| lambda(v.concentration(u)) * f_over_u(u)),
                TailTable::new(&grid, &|u| {
                    fourth_direction_factor(v.concentration(u)) * f_over_u(u) / (u * u)
                }),
                Vec::new(),
                Vec::new(),
                Vec::new(),
            ),
            KickModel::Tidal => {
                let mu_nodes = gl_nodes(8, 2, -1.0, 1.0);
                let w2 = mu_nodes
                    .par_iter()
                    .map(|&(mu, _)| {
                        TailTable::new(&grid, &|u| {
                            f_over_u(u) * fisher_cosine_density(mu, v.concentration(u))
                        })
                    })
                    .collect();
                let w4 = mu_nodes
                    .par_iter()
                    .map(|&(mu, _)| {
                        TailTable::new(&grid, &|u| {
                            f_over_u(u) / (u * u) * fisher_cosine_density(mu, v.concentration(u))
                        })
                    })
                    .collect();
                let empty = TailTable {
                    grid: vec![0.0],
                    tail: vec![0.0],
                };
                (empty.clone(), empty, mu_nodes, w2, w4)
            }
        };
        let calibrated = response.map(|table| {
            let n = table.speeds_km_s.len();
            let hat = move |k: usize, u: f64| table.speed_hat(k, u);
            let v2 = (0..n)
                .into_par_iter()
                .map(|k| {
                    TailTable::new(&grid, &|u| {
                        hat(k, u) * lambda(v.concentration(u)) * f_over_u(u)
                    })
                })
                .collect();
            let fourth = move |k: usize, l: usize, u: f64| {
                hat(k, u) * hat(l, u) * fourth_direction_factor(v.concentration(u)) * f_over_u(u)
                    / (u * u)
            };
            let v4_diagonal = (0..n)
                .into_par_iter()
                .map(|k| TailTable::new(&grid, &|u| fourth(k, k, u)))
                .collect();
            let v4_adjacent = (0..n.saturating_sub(1))
                .into_par_iter()
                .map(|k| TailTable::new(&grid, &|u| fourth(k, k + 1, u)))
                .collect();
            CalibratedTails {
                table,
                v2,
                v4_diagonal,
                v4_adjacent,
            }
        });
        Self {
            resonance,
            population,
            boundary,
            v2,
            v4,
            mu_nodes,
            w2,
            w4,
            calibrated,
        }
    }

    /// sum_k R_k V_k(u_min) and sum_kl R_k R_l V4_kl(u_min) for the responses `r` at the speed
    /// nodes (calibrated fixed centre).
    fn calibrated_tails(&self, r: &[f64], u_min: f64) -> (f64, f64) {
        let c = self.calibrated.as_ref().expect("a response table");
        let v = self.population.velocities;
        let f_over_u = |u: f64| if u > 0.0 { v.speed_density(u) / u } else { 0.0 };
        let hat = |k: usize, u: f64| c.table.speed_hat(k, u);
        let fourth = |k: usize, l: usize, u: f64| {
            hat(k, u) * hat(l, u) * fourth_direction_factor(v.concentration(u)) * f_over_u(u)
                / (u * u)
        };
        let mut d = 0.0;
        let mut f4 = 0.0;
        for (k, &rk) in r.iter().enumerate() {
            d += rk
                * c.v2[k].above(u_min, &|u| {
                    hat(k, u) * lambda(v.concentration(u)) * f_over_u(u)
                });
            f4 += rk * rk * c.v4_diagonal[k].above(u_min, &|u| fourth(k, k, u));
            if k + 1 < r.len() {
                f4 += 2.0 * rk * r[k + 1] * c.v4_adjacent[k].above(u_min, &|u| fourth(k, k + 1, u));
            }
        }
        (d, f4)
    }

    fn v2_above(&self, u_min: f64) -> f64 {
        let v = self.population.velocities;
        self.v2.above(u_min, &|u| {
            lambda(v.concentration(u)) * v.speed_density(u) / u
        })
    }

    fn v4_above(&self, u_min: f64) -> f64 {
        let v = self.population.velocities;
        self.v4.above(u_min, &|u| {
            fourth_direction_factor(v.concentration(u)) * v.speed_density(u) / (u * u * u)
        })
    }

    fn w_above(&self, i: usize, u_min: f64, power: i32) -> f64 {
        let v = self.population.velocities;
        let mu = self.mu_nodes[i].0;
        let f = |u: f64| {
            v.speed_density(u) / u.powi(power - 1) * fisher_cosine_density(mu, v.concentration(u))
        };
        match power {
            2 => self.w2[i].above(u_min, &f),
            _ => self.w4[i].above(u_min, &f),
        }
    }

    /// The moments of the decade [lo, hi]: 8-point Gauss-Legendre, 2 panels per decade in ln M,
    /// mass nodes in parallel, summed in node order.
    fn decade(&self, lo: f64, hi: f64) -> DecadeMoments {
        let mf = &self.population.mass_function;
        let nodes = match &self.calibrated {
            None => {
                let panels = ((hi / lo).log10() * 2.0).ceil().max(1.0) as usize;
                gl_nodes(8, panels, lo.ln(), hi.ln())
            }
            Some(c) => {
                // split at the table's mass nodes (kinks of R, jumps of E) inside the decade
                let mut edges = vec![lo];
                edges.extend(
                    c.table
                        .masses_msun
                        .iter()
                        .copied()
                        .filter(|&m| m > lo && m < hi),
                );
                edges.push(hi);
                edges
                    .windows(2)
                    .flat_map(|w| {
                        let panels = ((w[1] / w[0]).log10() * 2.0).ceil().max(1.0) as usize;
                        gl_nodes(8, panels, w[0].ln(), w[1].ln())
                    })
                    .collect()
            }
        };
        let values: Vec<DecadeMoments> = nodes
            .par_iter()
            .map(|&(t, w)| {
                let m = t.exp();
                let scale = w * m * mf.density(m);
                let p = self.per_mass(m);
                DecadeMoments {
                    d_weak: scale * p.d_weak,
                    d_total: scale * p.d_total,
                    fourth: scale * p.fourth,
                    strong_rate: scale * p.strong_rate,
                }
            })
            .collect();
        let mut out = DecadeMoments::default();
        for v in values {
            out.d_weak += v.d_weak;
            out.d_total += v.d_total;
            out.fourth += v.fourth;
            out.strong_rate += v.strong_rate;
        }
        let local =
            self.population.radial.density(self.resonance.radius) * self.population.density_scale;
        let k = self.boundary.kick_scale;
        // D_II's prefactor 2 pi (r G/n_phi)^2 P(r) density_scale; the tidal sums integrate over
        // the encounter plane d^2b, which holds the pi that the fixed-centre B leaves outside.
        let prefactor = diffusion::diffusion_prefactor(self.resonance, self.population);
        let tidal_prefactor = prefactor / PI;
        if let Some(c) = &self.calibrated {
            // the calibrated decade D (`diffusion::calibrated`, its own quadrature)
            let mut decade = *self.population;
            decade.mass_function.mass_min = lo;
            decade.mass_function.mass_max = hi;
            out.d_total =
                calibrated_diffusion_coefficient(self.resonance, &decade, c.table, Frame::Inertial);
        } else if self.boundary.kick == KickModel::FixedCentre {
            // the closed-form decade D (eq. `eq:diffusion` restricted to the decade)
            out.d_total =
                diffusion::diffusion_coefficient_between(self.resonance, self.population, lo, hi);
        } else {
            out.d_total *= tidal_prefactor;
        }
        out.d_weak *= match self.boundary.kick {
            KickModel::FixedCentre => prefactor,
            KickModel::Tidal => tidal_prefactor,
        };
        out.fourth *= k.powi(4) * local;
        out.strong_rate *= local * self.population.velocities.mean_speed();
        out
    }

    /// The strong rate per unit n(M) dM over P s <u>: pi B0^2 CDF(u0) + integral 2 pi rho
    /// CDF(u*(M, rho)) drho on the rho nodes `outer` of [B0, b_max].
    fn strong_per_mass(&self, mass: f64, b0: f64, u0: f64, outer: &[(f64, f64)]) -> f64 {
        let v = self.population.velocities;
        let cdf = |u: f64| v.flux_weighted_speed_cdf(u);
        let mut strong = PI * b0 * b0 * cdf(u0);
        for &(rho, w) in outer {
            strong += w * 2.0 * PI * rho * cdf(self.boundary.weak_speed(mass, rho));
        }
        strong
    }

    /// Per unit n(M) dM: D parts (without prefactors), the fourth moment and the strong rate.
    fn per_mass(&self, mass: f64) -> DecadeMoments {
        let b = self.boundary;
        let b_max = b.max_impact_parameter;
        let r_s = self.population.profile.scale_radius(mass);
        let b0 = b.inner_radius(mass).min(b_max);
        let u0 = b.all_weak_speed(mass);
        if self.calibrated.is_some() {
            return self.per_mass_calibrated(mass, r_s, b0, u0);
        }
        let outer = log_nodes(8, 0.5, b0, b_max);
        let strong = self.strong_per_mass(mass, b0, u0, &outer);
        let profile = &self.population.profile;
        match b.kick {
            KickModel::FixedCentre => {
                let inner2 = profile.impact_integral(mass, b0);
                let inner4 = log_nodes(8, 1.0, 1e-6 * r_s, b0)
                    .iter()
                    .map(|&(rho, w)| w * 2.0 * PI * rho * profile.impulse_shape(rho, r_s).powi(4))
                    .sum::<f64>();
                let mut d = self.v2_above(u0) * inner2;
                let mut f4 = self.v4_above(u0) * inner4;
                for &(rho, w) in &outer {
                    let h = profile.impulse_shape(rho, r_s);
                    let us = b.weak_speed(mass, rho);
                    d += w * 2.0 * rho * h * h * self.v2_above(us);
                    f4 += w * 2.0 * PI * rho * h.powi(4) * self.v4_above(us);
                }
                DecadeMoments {
                    d_weak: mass * mass * d,
                    d_total: 0.0,
                    fourth: mass.powi(4) * f4,
                    strong_rate: strong,
                }
            }
            KickModel::Tidal => {
                let alpha_nodes = gl_nodes(8, 1, 0.0, PI);
                let radius = self.resonance.radius;
                let speeds: Vec<f64> = outer
                    .iter()
                    .map(|&(rho, _)| b.weak_speed(mass, rho))
                    .collect();
                let (mut d, mut dt, mut f4) = (0.0, 0.0, 0.0);
                for (i, &(mu, wmu)) in self.mu_nodes.iter().enumerate() {
                    let s = (1.0 - mu * mu).max(0.0).sqrt();
                    let w2_0 = self.w_above(i, u0, 2);
                    let w4_0 = self.w_above(i, u0, 4);
                    let w2_full = self.w_above(i, 0.0, 2);
                    let w2_out: Vec<f64> = speeds.iter().map(|&u| self.w_above(i, u, 2)).collect();
                    let w4_out: Vec<f64> = speeds.iter().map(|&u| self.w_above(i, u, 4)).collect();
                    for &(alpha, wa) in &alpha_nodes {
                        let u_hat = Vector3::new(s * alpha.cos(), -mu, s * alpha.sin());
                        let geo = TidalGeometry::new(profile, mass, &u_hat, radius);
                        let (g2, g4) = geo.disc_moments(b_max);
                        let (mut a2, mut a4) = (0.0, 0.0);
                        let (mut o2, mut o4) = (0.0, 0.0);
                        for (k, &(rho, w)) in outer.iter().enumerate() {
                            let (p2, p4) = geo.ring_moments(rho);
                            a2 += w * rho * p2;
                            a4 += w * rho * p4;
                            o2 += w * rho * p2 * w2_out[k];
                            o4 += w * rho * p4 * w4_out[k];
                        }
                        let weight = wmu * wa / PI;
                        d += weight * (w2_0 * (g2 - a2) + o2);
                        f4 += weight * (w4_0 * (g4 - a4) + o4);
                        dt += weight * w2_full * g2;
                    }
                }
                DecadeMoments {
                    d_weak: mass * mass * d,
                    d_total: mass * mass * dt,
                    fourth: mass.powi(4) * f4,
                    strong_rate: strong,
                }
            }
        }
    }
}

impl WeakQuadrature<'_> {
    /// [`WeakQuadrature::per_mass`] for fixed-centre kicks scaled by sqrt(R) (module docs,
    /// "Calibrated response"): the same (M, rho) order, R = 1 below the table's smallest b (the
    /// closed-form B there), the rho panels split at the table's b nodes. r_s, B0 (capped at
    /// b_max) and u0 of `mass` as [`WeakQuadrature::per_mass`] has them.
    fn per_mass_calibrated(&self, mass: f64, r_s: f64, b0: f64, u0: f64) -> DecadeMoments {
        let c = self.calibrated.as_ref().expect("a response table");
        let table = c.table;
        let nodes = &table.impact_parameters_kpc;
        let b_min = nodes[0];
        let b = self.boundary;
        let b_max = b.max_impact_parameter;
        let outer = split_log_nodes(8, 0.5, b0, b_max, nodes);
        let strong = self.strong_per_mass(mass, b0, u0, &outer);
        let profile = &self.population.profile;
        let responses = |rho: f64| table.speed_node_responses(Frame::Inertial, mass, rho);
        // inner disc rho < B0, weak for u > u0: R = 1 below b_min, the hats above
        let split = b0.min(b_min);
        let mut d = self.v2_above(u0) * profile.impact_integral(mass, split);
        let inner4 = log_nodes(8, 1.0, 1e-6 * r_s, split)
            .iter()
            .map(|&(rho, w)| w * 2.0 * PI * rho * profile.impulse_shape(rho, r_s).powi(4))
            .sum::<f64>();
        let mut f4 = self.v4_above(u0) * inner4;
        for &(rho, w) in &split_log_nodes(8, 0.5, split, b0, nodes) {
            let h = profile.impulse_shape(rho, r_s);
            let (t2, t4) = self.calibrated_tails(&responses(rho), u0);
            d += w * 2.0 * rho * h * h * t2;
            f4 += w * 2.0 * PI * rho * h.powi(4) * t4;
        }
        // the annulus B0 < rho < b_max, weak for u > u*(M, rho)
        for &(rho, w) in &outer {
            let h = profile.impulse_shape(rho, r_s);
            let us = b.weak_speed(mass, rho);
            let (t2, t4) = if rho < b_min {
                (self.v2_above(us), self.v4_above(us))
            } else {
                self.calibrated_tails(&responses(rho), us)
            };
            d += w * 2.0 * rho * h * h * t2;
            f4 += w * 2.0 * PI * rho * h.powi(4) * t4;
        }
        DecadeMoments {
            d_weak: mass * mass * d,
            d_total: 0.0,
            fourth: mass.powi(4) * f4,
            strong_rate: strong,
        }
    }
}

/// The tidal kick shape F(b) . e_phi = [g(b) - g(b + d)] . e_phi in the plane perpendicular to
/// u_hat (coordinates in the basis of `perpendicular_basis`), as in `tidal.rs`.
struct TidalGeometry<'a> {
    profile: &'a SubhaloProfile,
    r_s: f64,
    e: (f64, f64),
    d: (f64, f64),
}

impl<'a> TidalGeometry<'a> {
    fn new(profile: &'a SubhaloProfile, mass: f64, u_hat: &Vector3<f64>, radius: f64) -> Self {
        let (p1, p2) = perpendicular_basis(u_hat);
        Self {
            profile,
            r_s: profile.scale_radius(mass),
            e: (p1.y, p2.y),
            d: (radius * p1.x, radius * p2.x),
        }
    }

    fn g_dot_e(&self, bx: f64, by: f64) -> f64 {
        let b = (bx * bx + by * by).sqrt();
        if b == 0.0 {
            return 0.0;
        }
        self.profile.impulse_shape(b, self.r_s) * (bx * self.e.0 + by * self.e.1) / b
    }

    fn f(&self, bx: f64, by: f64) -> f64 {
        self.g_dot_e(bx, by) - self.g_dot_e(bx + self.d.0, by + self.d.1)
    }

    /// integral_0^{2 pi} (F . e)^2 and ^4 dpsi at |b| = rho >= 2r: 64-point trapezoid (periodic,
    /// analytic integrand, |d|/rho <= 1/2: converged to rounding).
    fn ring_moments(&self, rho: f64) -> (f64, f64) {
        const N: usize = 64;
        let (mut s2, mut s4) = (0.0, 0.0);
        for k in 0..N {
            let psi = 2.0 * PI * k as f64 / N as f64;
            let f = self.f(rho * psi.cos(), rho * psi.sin());
            let f2 = f * f;
            s2 += f2;
            s4 += f2 * f2;
        }
        let w = 2.0 * PI / N as f64;
        (s2 * w, s4 * w)
    }

    /// integral over |b| < b_max of (F . e)^2 and ^4: the split polar quadrature of
    /// `tidal::geometric_factor` at its STANDARD resolution (8 nodes, 3 e-folds per radial panel,
    /// one angular panel per half side), extended to the fourth power.
    fn disc_moments(&self, b_max: f64) -> (f64, f64) {
        let r_s = self.r_s;
        let rho_min = 1e-3 * r_s;
        let radial = |rho_max: f64, ox: f64, oy: f64, c: f64, s: f64| -> (f64, f64) {
            let (mut a2, mut a4) = (0.0, 0.0);
            for (rho, w) in log_nodes(8, 3.0, rho_min, rho_max) {
                let f = self.f(ox + rho * c, oy + rho * s);
                let f2 = f * f;
                a2 += w * rho * f2;
                a4 += w * rho * f2 * f2;
            }
            (a2, a4)
        };
        let dn = (self.d.0 * self.d.0 + self.d.1 * self.d.1).sqrt();
        if dn < 1e-9 * r_s {
            return (0.0, 0.0);
        }
        if dn < r_s {
            let (mut g2, mut g4) = (0.0, 0.0);
            for (psi, w) in gl_nodes(8, 4, 0.0, 2.0 * PI) {
                let (a2, a4) = radial(b_max, 0.0, 0.0, psi.cos(), psi.sin());
                g2 += w * a2;
                g4 += w * a4;
            }
            return (g2, g4);
        }
        let front = gl_nodes(8, 1, -0.5 * PI, 0.5 * PI);
        let back = gl_nodes(8, 1, 0.5 * PI, 1.5 * PI);
        let half = |ox: f64, oy: f64, towards: f64| -> (f64, f64) {
            let (mut g2, mut g4) = (0.0, 0.0);
            for &(psi, w) in front.iter().chain(back.iter()) {
                let (c, s) = ((psi + towards).cos(), (psi + towards).sin());
                let rho_max = if psi.cos() > 0.0 {
                    (0.5 * dn / psi.cos()).min(b_max)
                } else {
                    b_max
                };
                let (a2, a4) = radial(rho_max, ox, oy, c, s);
                g2 += w * a2;
                g4 += w * a4;
            }
            (g2, g4)
        };
        let towards_centre = (-self.d.1).atan2(-self.d.0);
        let (s2, s4) = half(0.0, 0.0, towards_centre);
        let (c2, c4) = half(-self.d.0, -self.d.1, self.d.1.atan2(self.d.0));
        (s2 + c2, s4 + c4)
    }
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

    #[test]
    fn hernquist_shape_is_unimodal_so_its_tail_root_is_the_boundary() {
        let b = WeakBoundary::new(
            KickModel::FixedCentre,
            SubhaloProfile::hernquist(1.0),
            1.0,
            1.0,
            6.57,
            210.0,
        );
        let h = |x: f64| crate::subhalo::profile::hernquist_shape(x, 1.0);
        let mut prev = 0.0;
        let mut x = 1e-4;
        while x < 1e4 {
            let v = h(x);
            if x < b.peak_x * 0.999 {
                assert!(v >= prev, "rising part at {x}");
            } else if x > b.peak_x * 1.001 {
                assert!(v <= prev, "falling tail at {x}");
            }
            assert!(v <= b.peak_shape, "peak bound at {x}");
            prev = v;
            x *= 1.01;
        }
    }
}
