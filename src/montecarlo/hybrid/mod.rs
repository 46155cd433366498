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
//!   c_perp = b_vec + d, |d| <= r (the centre's impact vector,
//!   `subhalo::impulse::centre_impact_vector`). Two bounds hold:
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
//!   b* > 0 only for M >~ 1e8 M_sun at typical u (`tests/physics/montecarlo_hybrid/` checks the bound by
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
//! `montecarlo::encounter` (steps 3-4, by [`ExactSampler::kick_on_disc`] on the disc of radius b*(M, u)).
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
//! points on panels of half a decade. Accuracy, measured in `tests/physics/montecarlo_hybrid/`: for the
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
//!   mass panels at its mass nodes; below its smallest b, R is held at the smallest b's values
//!   and the closed-form B is used. A decade's total D is `calibrated_diffusion_coefficient` of the
//!   decade.
//! - R depends on (M, |b|, u) only, which the symmetry of the mean paragraph keeps: the weak kicks
//!   still have zero mean; and |sqrt(R) Delta I| <= L on the weak set, so the kurtosis bound and
//!   the overshoot scale above hold as they are.
//!
//! Accuracy, measured in `tests/physics/montecarlo_hybrid/`: D_weak of the two top decades against a
//! Monte Carlo of the calibrated weak encounters (2e6 draws per decade, errors 0.8-2.3%) within
//! 1.5 sigma at L = 0.05 and 0.25 Delta I_half; the decades' totals reproduce the calibrated
//! D_II of the whole population to 1.2e-6. Building the calibrated split of the fiducial
//! population takes 1.4-1.8 s (the impulse's 0.1 s).

// The boundary b*(M, u) and u*(M, rho).
mod boundary;
// Exact or hybrid, the type a run holds.
mod run_sampler;
// The sampler itself and its diagnostics.
mod sampler;
// The speed tails of the weak quadrature and the fourth-moment direction factor.
mod tails;
// The tidal kick shape's ring and disc moments.
mod tidal_geometry;
// The weak set's D, fourth moment and strong rate per mass decade.
mod weak;

pub use boundary::WeakBoundary;
pub use run_sampler::{RunSampler, SamplerChoice};
pub use sampler::{BoundarySample, HybridDiagnostics, HybridSampler, WeakDecade};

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
