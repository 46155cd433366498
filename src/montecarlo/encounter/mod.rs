//! The encounter process: exact samplers for one subhalo encounter and the slow-action kick it
//! gives (paper `sec:many_subhaloes`, eq. `eq:dGamma`; docs/design.md 2.4-2.5).
//!
//! A star at the resonance radius r sees a compound Poisson process of encounters of total rate
//! Gamma = N_loc <u> pi b_max^2 (`SubhaloPopulation::encounter_rate`). One encounter draws, in
//! this order, from the star's stream (the mass and speed samplers are in `subhalo::samplers`,
//! the direction draws in `subhalo::velocity`, the disc point in `math::geometry`):
//!
//! 1. the mass M from dN/dM S(M) on [mass_min, mass_max] (`MassSampler`);
//! 2. the speed u from the flux-weighted law u f(u) / <u> (`FluxSpeedSampler`);
//! 3. the cosine mu of the angle between u_hat and -e_phi from the von Mises-Fisher law with
//!    concentration xi(u) = u v_* / sigma^2 (as 1 - y, `fisher_gap`), then (tidal kicks only)
//!    the azimuth of u_hat about e_phi, uniform (`unit_disc_point`, normalised);
//! 4. the impact vector b uniform on the disc of radius b_max perpendicular to u
//!    (`unit_disc_point` in an orthonormal basis of the plane perpendicular to u_hat; for
//!    fixed-centre kicks only its component along the projection of e_phi is used, so the
//!    azimuth of step 3 is not drawn: one disc point per encounter, not two).
//!
//! Steps 3-4 and the kick are also [`ExactSampler::kick_on_disc`], which the hybrid sampler
//! (`montecarlo::hybrid`) calls with its own disc radius b*(M, u): the same laws and the same kick
//! formulae, but its draws keep the inversions below (the hybrid's runs keep their bits, and
//! its cost is in its steps, not its few strong encounters).
//!
//! Draw by draw (so another program can reproduce a star): every U is `rng.random::<f64>()` of
//! rand 0.10, i.e. (next_u64 >> 11) * 2^-53 in [0, 1), and every E (and the waiting times) is
//! rand_distr 0.6's `Exp1` (ziggurat). The exact sampler ([`ExactSampler`]'s `sample`; these folds
//! replaced the inversions, same laws):
//! - mass (`MassSampler::sample_by_exponential`): [U (choose the envelope piece; WDM with
//!   M_hm inside the range only)], E (folded into the piece; U instead for a piece nearly flat
//!   in ln M), [U (accept; WDM only)], repeated until accepted;
//! - speed: U (mixture index k), then three values E and, for k >= 2, k - 1 more (Gamma(k + 2)
//!   as the sum of the first k + 2; the third is drawn and discarded when k = 0), repeated while
//!   u < the speed cut if one is set;
//! - direction: E (Fisher, y = (E/xi) mod 2; U and the inversion for xi < 1e-3), then (tidal
//!   only) pairs (U, U) until a point of the unit disc (azimuth);
//! - impact point: pairs (U, U) until a point of the unit disc.
//!
//! The hybrid's strong encounters (`MassSampler::sample`, [`ExactSampler::kick_on_disc`]):
//! mass as above but U (invert the piece) instead of E; direction U (Fisher cosine by
//! inversion, W = 1 - U), then (tidal only) the azimuth pairs; impact point as above.
//!
//! Then Delta v from the profile's impulse and Delta I = (r/n_phi) Delta v . e_phi
//! (`KickFrame::FixedCentre`), or with the impulse on the Galactic centre from the same straight
//! line subtracted (`KickFrame::GalacticCentre`, docs/design.md 2.4).
//!
//! Local frame: e_R = (1, 0, 0), e_phi = (0, 1, 0), e_z = (0, 0, 1); the star moves with
//! v_* e_phi, so u = w - v_* e_phi has mean direction -e_phi; the Galactic centre is at -r e_R.
//!
//! Every sampler is exact (inverse CDF, folding of an exponential, or rejection with a bound
//! proven in its doc comment; the rounding of each fold is bounded in its doc comment); each
//! one's distribution is tested by chi-square / KS in `tests/physics/montecarlo_samplers.rs`.

mod exact;
mod gaussian;

pub use exact::ExactSampler;
pub use gaussian::GaussianKicks;

use rand::Rng;

/// One sampled encounter: mass M_sun, impact parameter |b| kpc, relative speed u km/s, and the
/// slow-action kick Delta I, kpc km/s.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Encounter {
    pub mass: f64,
    pub impact_parameter: f64,
    pub speed: f64,
    pub delta_i: f64,
}

/// The boundary between the encounter process and whatever samples it: the exact sampler
/// below, and any faster (e.g. hybrid) sampler that must reproduce its statistics.
pub trait EncounterSampler {
    /// Gamma, encounters per internal time unit.
    fn rate(&self) -> f64;
    /// Draw one encounter from `rng`.
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter;
    /// The mass-bin edges (M_sun, increasing) the ensemble accumulates kick sums in.
    fn mass_bin_edges(&self) -> &[f64];
    /// One event of the point process of rate [`Self::rate`], as the star's stepping consumes
    /// it: `Some(encounter)`, or `None` for a proposal a thinned sampler rejected (it kicks
    /// nothing and is not counted). Default: every event is an encounter, drawn by `sample`.
    #[inline]
    fn next_event<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Encounter> {
        Some(self.sample(rng))
    }
    /// Variance per internal time unit, (kpc km/s)^2, of the part of the process replaced by
    /// Gaussian sums (the hybrid's weak encounters, 2 D_weak); 0 when there is none, in which
    /// case `add_weak_sums` is never called.
    fn weak_variance_rate(&self) -> f64 {
        0.0
    }
    /// Draw the weak sums over an interval of length `dt` (internal time), one per mass bin,
    /// add each to `bin_sums`, and return their total (kpc km/s). Default: none.
    fn add_weak_sums<R: Rng + ?Sized>(&self, _rng: &mut R, _dt: f64, _bin_sums: &mut [f64]) -> f64 {
        0.0
    }
}

/// Edges of whole mass decades covering [lo, hi] (the ends clipped to lo and hi).
pub fn decade_edges(lo: f64, hi: f64) -> Vec<f64> {
    let mut edges = vec![lo];
    let mut d = 10f64.powi(lo.log10().floor() as i32 + 1);
    while d < hi * (1.0 - 1e-12) {
        if d > lo * (1.0 + 1e-12) {
            edges.push(d);
        }
        d *= 10.0;
    }
    edges.push(hi);
    edges
}

/// The index of the mass bin of `m` given `edges` (bins [e_i, e_{i+1})); linear scan over
/// ~5 bins is cheaper than a logarithm in the hot loop.
#[inline]
pub fn mass_bin(edges: &[f64], m: f64) -> usize {
    let n = edges.len() - 1;
    let mut i = 0;
    while i + 1 < n && m >= edges[i + 1] {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decade_edges_cover_the_range() {
        assert_eq!(decade_edges(1e5, 1e10).len(), 6);
        assert_eq!(decade_edges(3e5, 2e7), vec![3e5, 1e6, 1e7, 2e7]);
        let e = decade_edges(1e5, 1e8);
        assert_eq!(mass_bin(&e, 1e5), 0);
        assert_eq!(mass_bin(&e, 5e6), 1);
        assert_eq!(mass_bin(&e, 1e8), 2);
    }
}
