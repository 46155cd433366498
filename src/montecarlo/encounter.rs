//! The encounter process: exact samplers for one subhalo encounter and the slow-action kick it
//! gives (paper `sec:many_subhaloes`, eq. `eq:dGamma`; docs/design.md 2.4-2.5).
//!
//! A star at the resonance radius r sees a compound Poisson process of encounters of total rate
//! Gamma = N_loc <u> pi b_max^2 (`SubhaloPopulation::encounter_rate`). One encounter draws, in
//! this order, from the star's stream:
//!
//! 1. the mass M from dN/dM S(M) on [mass_min, mass_max] ([`MassSampler`]);
//! 2. the speed u from the flux-weighted law u f(u) / <u> ([`FluxSpeedSampler`]);
//! 3. the cosine mu of the angle between u_hat and -e_phi from the von Mises-Fisher law with
//!    concentration xi(u) = u v_* / sigma^2 (as 1 - y, [`fisher_gap`](crate::subhalo::velocity::fisher_gap)), then (tidal kicks only)
//!    the azimuth of u_hat about e_phi, uniform ([`unit_disc_point`](crate::math::geometry::unit_disc_point), normalised);
//! 4. the impact vector b uniform on the disc of radius b_max perpendicular to u
//!    ([`unit_disc_point`](crate::math::geometry::unit_disc_point) in an orthonormal basis of the plane perpendicular to u_hat; for
//!    fixed-centre kicks only its component along the projection of e_phi is used, so the
//!    azimuth of step 3 is not drawn: one disc point per encounter, not two).
//!
//! Steps 3-4 and the kick are also [`ExactSampler::kick_on_disc`], which the hybrid sampler
//! (`hybrid.rs`) calls with its own disc radius b*(M, u): the same laws and the same kick
//! formulae, but its draws keep the inversions below (the hybrid's runs keep their bits, and
//! its cost is in its steps, not its few strong encounters).
//!
//! Draw by draw (so another program can reproduce a star): every U is `rng.random::<f64>()` of
//! rand 0.10, i.e. (next_u64 >> 11) * 2^-53 in [0, 1), and every E (and the waiting times) is
//! rand_distr 0.6's `Exp1` (ziggurat). The exact sampler ([`ExactSampler`]'s `sample`; these folds
//! replaced the inversions, same laws):
//! - mass ([`MassSampler::sample_by_exponential`]): [U (choose the envelope piece; WDM with
//!   M_hm inside the range only)], E (folded into the piece; U instead for a piece nearly flat
//!   in ln M), [U (accept; WDM only)], repeated until accepted;
//! - speed: U (mixture index k), then three values E and, for k >= 2, k - 1 more (Gamma(k + 2)
//!   as the sum of the first k + 2; the third is drawn and discarded when k = 0), repeated while
//!   u < the speed cut if one is set;
//! - direction: E (Fisher, y = (E/xi) mod 2; U and the inversion for xi < 1e-3), then (tidal
//!   only) pairs (U, U) until a point of the unit disc (azimuth);
//! - impact point: pairs (U, U) until a point of the unit disc.
//!
//! The hybrid's strong encounters ([`MassSampler::sample`], [`ExactSampler::kick_on_disc`]):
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

use crate::math::geometry::{perpendicular_basis, unit_disc_point};
use crate::resonance::Resonance;
use crate::subhalo::KickFrame;
use crate::subhalo::impulse::{centre_impact_vector, plummer_star_shape, plummer_tidal_shape};
use crate::subhalo::response::ResponseTable;
use crate::subhalo::velocity::{
    direction_with_cosine, fisher_cosine, fisher_gap_given_inverse, relative_velocity_direction,
};
use crate::subhalo::{MassFunction, SubhaloPopulation, SubhaloProfile};
use crate::units::G;
use nalgebra::Vector3;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp1};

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

/// Mass sampler for dN/dM S(M) = a0 (M/m0)^(-alpha) S(M) on [m_lo, m_hi].
///
/// CDM (S = 1): inverse CDF of the power law,
/// M = [m_lo^(1-alpha) + U (m_hi^(1-alpha) - m_lo^(1-alpha))]^(1/(1-alpha)) (alpha != 1).
///
/// WDM, S(M) = (1 + M_hm/M)^(-beta): rejection with the envelope
/// g(M) = M^(-alpha) min(1, (M/M_hm)^beta) >= M^(-alpha) S(M), because
/// S <= 1 and S = (M/(M + M_hm))^beta <= (M/M_hm)^beta. The envelope is a broken power law,
/// sampled exactly by choosing a piece in proportion to its integral and inverting that piece.
/// Acceptance S(M) / min(1, (M/M_hm)^beta) >= 2^(-beta) (its minimum, at M = M_hm), so at most
/// 2^beta = 2.5 proposals per mass for beta = 1.3. (Rejecting from the CDM law itself, also
/// exact, would accept S(m_lo) ~ 1e-5 of proposals for a 3 keV WDM.)
#[derive(Clone, Debug, PartialEq)]
pub struct MassSampler {
    pieces: Vec<PowerLawPiece>,
    /// Cumulative integral fractions of the pieces (last = 1).
    cumulative: Vec<f64>,
    half_mode_mass: Option<f64>,
    beta: f64,
}

/// c M^(-p) on [lo, hi], with the constants of its inverse CDF.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PowerLawPiece {
    lo: f64,
    hi: f64,
    /// 1 - p
    q: f64,
    inv_q: f64,
    lo_q: f64,
    hi_q: f64,
    /// ln(hi/lo), the width of the piece in Z = ln M
    width: f64,
    /// 1/width
    inv_width: f64,
    /// 1/|q|
    inv_rate: f64,
}

/// Below this |q| ln(hi/lo) a power-law piece is drawn by inversion, not by folding.
const MASS_FOLD_MIN: f64 = 1e-3;

impl PowerLawPiece {
    fn new(lo: f64, hi: f64, p: f64) -> Self {
        let q = 1.0 - p;
        let width = (hi / lo).ln();
        Self {
            lo,
            hi,
            q,
            inv_q: 1.0 / q,
            lo_q: lo.powf(q),
            hi_q: hi.powf(q),
            width,
            inv_width: 1.0 / width,
            inv_rate: 1.0 / q.abs(),
        }
    }

    /// A draw of the piece's law from one `Exp1` value `e`, by folding (see
    /// [`MassSampler::sample_by_exponential`]): Z = ln M has density proportional to e^(q Z) on
    /// [ln lo, ln hi], an exponential of rate |q| truncated to a width W = ln(hi/lo), so
    /// (e/|q|) mod W is the distance of Z from the end where the density peaks (lo for q < 0,
    /// hi for q > 0). Needs |q| W >= [`MASS_FOLD_MIN`].
    #[inline]
    fn fold(&self, e: f64) -> f64 {
        let t = e * self.inv_rate;
        let mut z = t - ((t * self.inv_width) as i64) as f64 * self.width;
        // t/W rounded up across an integer leaves z just below 0: wrap it (once per ~1e16)
        if z < 0.0 {
            z += self.width;
        }
        let m = if self.q < 0.0 {
            self.lo * z.exp()
        } else {
            self.hi * (-z).exp()
        };
        m.clamp(self.lo, self.hi)
    }

    /// Whether [`Self::fold`] may be used (the exponential is not too flat over the piece).
    fn foldable(&self) -> bool {
        self.q.abs() * self.width >= MASS_FOLD_MIN
    }

    /// integral_lo^hi M^(-p) dM.
    fn integral(&self) -> f64 {
        if self.q.abs() < 1e-12 {
            (self.hi / self.lo).ln()
        } else {
            (self.hi_q - self.lo_q) / self.q
        }
    }

    /// Inverse CDF at u in [0, 1).
    fn invert(&self, u: f64) -> f64 {
        if self.q.abs() < 1e-12 {
            return self.lo * (self.hi / self.lo).powf(u);
        }
        // x^(1/q) as exp(ln(x)/q): cheaper than powf in the hot loop, same accuracy here
        let m = ((self.lo_q + u * (self.hi_q - self.lo_q)).ln() * self.inv_q).exp();
        m.clamp(self.lo, self.hi)
    }
}

impl MassSampler {
    pub fn new(mf: &MassFunction) -> Self {
        let (lo, hi, alpha) = (mf.mass_min, mf.mass_max, mf.slope);
        let beta = mf.suppression_exponent;
        let pieces = match mf.half_mode_mass {
            Some(m_hm) if m_hm > lo => {
                let mid = m_hm.min(hi);
                let mut v = vec![PowerLawPiece::new(lo, mid, alpha - beta)];
                if hi > mid {
                    v.push(PowerLawPiece::new(mid, hi, alpha));
                }
                v
            }
            _ => vec![PowerLawPiece::new(lo, hi, alpha)],
        };
        // Below M_hm the envelope is M^(-alpha) (M/M_hm)^beta = M_hm^(-beta) M^(beta - alpha).
        let weights: Vec<f64> = pieces
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let scale = match (mf.half_mode_mass, i, pieces.len()) {
                    (Some(m_hm), 0, _) if m_hm > lo => m_hm.powf(-beta),
                    _ => 1.0,
                };
                scale * p.integral()
            })
            .collect();
        let total: f64 = weights.iter().sum();
        let mut acc = 0.0;
        let cumulative = weights
            .iter()
            .map(|w| {
                acc += w / total;
                acc
            })
            .collect::<Vec<_>>();
        Self {
            pieces,
            cumulative,
            half_mode_mass: mf.half_mode_mass,
            beta,
        }
    }

    /// Draw M (M_sun).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        loop {
            let piece = if self.pieces.len() == 1 {
                &self.pieces[0]
            } else {
                let u: f64 = rng.random();
                let i = self.cumulative.iter().position(|&c| u < c).unwrap_or(0);
                &self.pieces[i.min(self.pieces.len() - 1)]
            };
            let m = piece.invert(rng.random());
            let Some(m_hm) = self.half_mode_mass else {
                return m;
            };
            // accept with S(M) / envelope(M), envelope = min(1, (M/M_hm)^beta)
            let s = (1.0 + m_hm / m).powf(-self.beta);
            let envelope = if m < m_hm {
                (m / m_hm).powf(self.beta)
            } else {
                1.0
            };
            if rng.random::<f64>() * envelope < s {
                return m;
            }
        }
    }

    /// Draw M (M_sun) from the same law as [`Self::sample`] with one logarithm fewer: the piece
    /// is inverted by folding an exponential (`Exp1`, ziggurat) instead of a uniform, and the
    /// WDM acceptance S(M)/envelope(M) is one power, (max(M, M_hm)/(M + M_hm))^beta (the two
    /// cases of the envelope in one expression). The exact sampler's `sample` uses it; the hybrid
    /// keeps [`Self::sample`] so that its runs keep their bits.
    ///
    /// Folding: Z = ln(M/lo) has density proportional to e^(q Z) on [0, W], W = ln(hi/lo), the
    /// law of (E/|q|) mod W measured from lo (q < 0) or from hi (q > 0), E ~ Exp(1)
    /// (memorylessness, as in [`fisher_gap`](crate::subhalo::velocity::fisher_gap)); M = lo e^Z or hi e^(-Z), one exponential.
    /// Rounding, with t = fl(E/|q|): K = trunc(t/W) can be off by one only where t/W is within
    /// 2^-52 of an integer (then z < 0 is wrapped; z just below W is left, a set of probability
    /// ~1e-16 moved by <= W); otherwise z = t - fl(K W) is exact by Sterbenz (K W in [t/2, t]
    /// for K >= 1), so |z - (t mod W)| <= ulp(t)/2 + K |fl(W) - W| <= 2^-52 t. With t <= 45/|q|
    /// (E <= 45 for every double the ziggurat returns but with probability < 3e-20) this is
    /// 2^-52 x 45/|q|, 1.1e-14 for CDM (|q| = 0.9) and 2.5e-14 below M_hm (|q| = 0.4): the
    /// relative error of M, below that of the exponential's own rounding budget (1e-13).
    /// Checked on a grid by `mass_fold_agrees_with_the_exact_remainder`. Pieces with
    /// |q| W < 1e-3 (nearly flat in ln M) are inverted as in [`Self::sample`].
    #[inline]
    pub fn sample_by_exponential<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        loop {
            let piece = if self.pieces.len() == 1 {
                &self.pieces[0]
            } else {
                let u: f64 = rng.random();
                let i = self.cumulative.iter().position(|&c| u < c).unwrap_or(0);
                &self.pieces[i.min(self.pieces.len() - 1)]
            };
            let m = if piece.foldable() {
                piece.fold(Exp1.sample(rng))
            } else {
                piece.invert(rng.random())
            };
            let Some(m_hm) = self.half_mode_mass else {
                return m;
            };
            // S/envelope = (M/(M + M_hm))^beta / min(1, (M/M_hm)^beta)
            let accept = (m.max(m_hm) / (m + m_hm)).powf(self.beta);
            if rng.random::<f64>() < accept {
                return m;
            }
        }
    }
}

/// The folding of [`MassSampler::sample_by_exponential`] for one piece, for tests: the draw of
/// the law proportional to M^(-p) on [lo, hi] from the exponential value `e` (M_sun).
pub fn fold_power_law(lo: f64, hi: f64, p: f64, e: f64) -> f64 {
    PowerLawPiece::new(lo, hi, p).fold(e)
}

/// Sampler of the flux-weighted relative speed, density g(u) = u f(u) / <u>
/// proportional to u^2 [exp(-(u - v)^2/2 s^2) - exp(-(u + v)^2/2 s^2)] on u > 0
/// (v = v_*, s = sigma; eq. `eq:f(u)` times u), exactly and without rejection.
///
/// Derivation: g(u) = 2 u^2 e^{-(u^2 + v^2)/2s^2} sinh(u v / s^2); expanding the sinh,
/// g(u) is proportional to sum_k [(v/s^2)^{2k+1} / (2k+1)!] u^{2k+3} e^{-u^2/2s^2}, a mixture
/// of terms each of which is the law of u = s sqrt(2 T) with T ~ Gamma(k + 2, 1) (substitute
/// t = u^2/2s^2: u^{2k+3} du = s^{2k+4} 2^{k+1} t^{k+1} dt). The mixture weight of term k is
/// proportional to w_k = (2 a^2)^k (k+1)! / (2k+1)!, a = v/s, with
/// w_{k+1}/w_k = a^2 (k+2) / ((2k+3)(k+1)) (w_0 = 1): k is drawn by sequential inversion
/// (the weights fall faster than geometrically: for the fiducial a = 1.15, P(k = 0, 1, 2, 3) =
/// 0.43, 0.38, 0.15, 0.04, mean k = 0.82; the first 8 partial sums are tabulated and compared
/// without branches), and T as the sum of k + 2 standard exponentials drawn by rand_distr's
/// `Exp1` (the ziggurat of Marsaglia & Tsang 2000, exact: one 64-bit draw, a table look-up and a
/// multiply in 98.9% of cases, a logarithm only in its base strip, 1/256 x 1.1% of draws). For
/// the fiducial a = 1.15, one uniform and 3.2 exponentials per speed (2.8 used; the code says
/// why one is discarded when k = 0) and no logarithm (until then T was
/// -ln(U_1 ... U_{k+2}), one logarithm per speed, the same law). The normalisation sum_k w_k is
/// summed once, to round-off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluxSpeedSampler {
    /// v_*, km/s
    pub star_speed: f64,
    /// sigma, km/s
    pub sigma: f64,
    /// a^2 = (v_*/sigma)^2
    a2: f64,
    /// sum_k w_k
    total_weight: f64,
    /// The partial sums w_0 + ... + w_j, j < [`SPEED_TABLE`]: k is the number of them <= U x
    /// total, counted without a branch while k < SPEED_TABLE (P(k >= 8) ~ 1e-6 for the fiducial
    /// a = 1.15); beyond, the sequential inversion continues from the table's end.
    partial_sums: [f64; SPEED_TABLE],
}

/// Entries of [`FluxSpeedSampler`]'s mixture table.
const SPEED_TABLE: usize = 8;

impl FluxSpeedSampler {
    pub fn new(star_speed: f64, sigma: f64) -> Self {
        let a2 = (star_speed / sigma).powi(2);
        let (mut w, mut total, mut k) = (1.0_f64, 0.0_f64, 0u64);
        loop {
            total += w;
            let next = w * a2 * (k as f64 + 2.0) / ((2.0 * k as f64 + 3.0) * (k as f64 + 1.0));
            // stop once the remaining terms cannot change the sum (they fall faster than
            // geometrically once the ratio is below 1/2)
            if next < 1e-18 * total && next < w {
                break;
            }
            w = next;
            k += 1;
        }
        let mut partial_sums = [0.0; SPEED_TABLE];
        let (mut w, mut acc) = (1.0_f64, 0.0_f64);
        for (k, p) in partial_sums.iter_mut().enumerate() {
            acc += w;
            *p = acc;
            w *= a2 * (k as f64 + 2.0) / ((2.0 * k as f64 + 3.0) * (k as f64 + 1.0));
        }
        Self {
            star_speed,
            sigma,
            a2,
            total_weight: total,
            partial_sums,
        }
    }

    /// The weight w_k of mixture term k (w_0 = 1).
    fn weight(&self, k: usize) -> f64 {
        (0..k).fold(1.0, |w, j| {
            w * self.a2 * (j as f64 + 2.0) / ((2.0 * j as f64 + 3.0) * (j as f64 + 1.0))
        })
    }

    /// Draw u (km/s).
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        // k by inversion of the weights w_k / total: the smallest k with x < w_0 + ... + w_k
        let x = rng.random::<f64>() * self.total_weight;
        let mut k = self
            .partial_sums
            .iter()
            .map(|&c| (x >= c) as usize)
            .sum::<usize>();
        if k == SPEED_TABLE {
            // beyond the table (rare): sequential inversion from its end
            let mut rest = x - self.partial_sums[SPEED_TABLE - 1];
            let mut w = self.weight(SPEED_TABLE);
            while rest >= w {
                rest -= w;
                let next =
                    w * self.a2 * (k as f64 + 2.0) / ((2.0 * k as f64 + 3.0) * (k as f64 + 1.0));
                if next <= 0.0 {
                    break; // round-off left x just above the last representable weight
                }
                w = next;
                k += 1;
            }
        }
        // T ~ Gamma(k + 2, 1) as a sum of k + 2 standard exponentials (ziggurat: no logarithm
        // but in its rare base-strip case). Three are always drawn and the third is added only
        // for k >= 1 (a select, not a branch: k = 0 or 1 in 81% of fiducial draws, and a
        // mispredicted loop exit costs more than a discarded draw); k - 1 more for k >= 2.
        let e1: f64 = Exp1.sample(rng);
        let e2: f64 = Exp1.sample(rng);
        let e3: f64 = Exp1.sample(rng);
        let mut t = e1 + e2 + if k >= 1 { e3 } else { 0.0 };
        for _ in 1..k {
            let e: f64 = Exp1.sample(rng);
            t += e;
        }
        self.sigma * (2.0 * t).sqrt()
    }
}

/// The exact encounter sampler: every draw from its true law (no histograms, no tables).
#[derive(Clone, Debug)]
pub struct ExactSampler {
    pub kick: KickFrame,
    mass: MassSampler,
    speed: FluxSpeedSampler,
    profile: SubhaloProfile,
    /// r_s^2 / M = (f_s r_8)^2 / 1e8 M_sun, kpc^2/M_sun, for the Plummer profile (its closed-form
    /// shape in `sample`); None for Hernquist.
    plummer_core_per_mass: Option<f64>,
    /// v_* / sigma^2, so that xi = u * this.
    concentration_per_speed: f64,
    /// sigma^2 / v_* (inf for v_* = 0), so that 1/xi = this / u.
    speed_per_concentration: f64,
    /// b_max, kpc
    max_impact_parameter: f64,
    /// r_res, kpc (also the distance to the Galactic centre)
    radius: f64,
    /// (r / n_phi) 2 G: Delta I = this * M / u * (shape . e_phi)
    kick_scale: f64,
    rate: f64,
    mass_edges: Vec<f64>,
    /// Only encounters with u >= this (km/s); 0 for the full process.
    speed_cut: f64,
    /// `[subhaloes] response = "calibrated"`: every kick scaled by sqrt(R(M, b, u)) of the
    /// measured response table in the kick model's frame (`diffusion::calibrated`), so that the
    /// process's D is the calibrated D_II; None: the impulse as it is.
    response: Option<std::sync::Arc<ResponseTable>>,
}

impl ExactSampler {
    /// The encounter process of `population` seen by a star at `resonance.radius`.
    pub fn new(resonance: &Resonance, population: &SubhaloPopulation, kick: KickFrame) -> Self {
        let v = &population.velocities;
        let mf = &population.mass_function;
        Self {
            kick,
            mass: MassSampler::new(mf),
            speed: FluxSpeedSampler::new(v.star_speed, v.sigma),
            profile: population.profile,
            plummer_core_per_mass: population.profile.plummer_core_per_mass(),
            concentration_per_speed: v.star_speed / (v.sigma * v.sigma),
            speed_per_concentration: v.sigma * v.sigma / v.star_speed,
            max_impact_parameter: population.max_impact_parameter,
            radius: resonance.radius,
            kick_scale: resonance.radius / resonance.order.n_phi as f64 * 2.0 * G,
            rate: population.encounter_rate(resonance.radius),
            mass_edges: decade_edges(mf.mass_min, mf.mass_max),
            speed_cut: 0.0,
            response: None,
        }
    }

    /// The same process with every kick scaled by sqrt(R(M, b, u)) from `table`, in the
    /// sampler's own kick frame. No extra draws: the draw order is unchanged.
    pub fn with_response(mut self, table: ResponseTable) -> Self {
        self.response = Some(std::sync::Arc::new(table));
        self
    }

    /// (r / n_phi) 2 G, kpc (km/s)^2 / M_sun: |Delta I| = this x M / u x |h(b) b_hat . e_phi|.
    pub fn kick_scale(&self) -> f64 {
        self.kick_scale
    }

    /// The same process restricted to encounters with u >= `u_min` (km/s): the rate is
    /// multiplied by P(u >= u_min) of the flux-weighted law and u is drawn from that law
    /// truncated (rejection from the full law: exact). Used to compare with an analytic D under
    /// the same cut, which removes the heavy 1/u tail of the kick distribution (docs/design.md 2.5).
    pub fn with_speed_cut(mut self, population: &SubhaloPopulation, u_min: f64) -> Self {
        let kept = 1.0 - population.velocities.flux_weighted_speed_cdf(u_min);
        self.rate *= kept;
        self.speed_cut = u_min;
        self
    }
}

impl EncounterSampler for ExactSampler {
    fn rate(&self) -> f64 {
        self.rate
    }

    fn mass_bin_edges(&self) -> &[f64] {
        &self.mass_edges
    }

    /// Steps 1-4 of the module's draw order, with the Fisher cosine as 1 - [`fisher_gap`](crate::subhalo::velocity::fisher_gap) (no
    /// transcendental function) and, for the Plummer profile, the shapes in closed form without
    /// a square root: fixed centre h(b) p_x/rho = b_max p_x / (b_max^2 rho^2 + r_s^2), r_s^2 = c M;
    /// tidal b_y/(b^2 + r_s^2) - c_y/(|c_perp|^2 + r_s^2) over one common denominator.
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        let mass = self.mass.sample_by_exponential(rng);
        let mut u = self.speed.sample(rng);
        while u < self.speed_cut {
            u = self.speed.sample(rng);
        }
        let inverse_u = 1.0 / u;
        let y = fisher_gap_given_inverse(
            rng,
            u * self.concentration_per_speed,
            inverse_u * self.speed_per_concentration,
        );
        let b_max = self.max_impact_parameter;
        let (b, shape_phi) = match self.kick {
            KickFrame::FixedCentre => {
                // as in `kick_on_disc`: b_vec . e_phi = b_max p_x sqrt(1 - mu^2), and
                // 1 - mu^2 = y (2 - y) without cancellation near mu = 1
                let e_perp = (y * (2.0 - y)).sqrt();
                let (px, _, rho2) = unit_disc_point(rng);
                let b = b_max * rho2.sqrt();
                let shape = match self.plummer_core_per_mass {
                    Some(c) => plummer_star_shape(b_max, px, rho2, c * mass),
                    None => {
                        let r_s = self.profile.scale_radius(mass);
                        self.profile.impulse_shape(b, r_s) * px / rho2.sqrt()
                    }
                };
                (b, shape * e_perp)
            }
            KickFrame::GalacticCentre => {
                let mu = 1.0 - y;
                let u_hat = direction_with_cosine(rng, mu);
                match self.plummer_core_per_mass {
                    // Plummer: h(rho)/rho = 1/(rho^2 + r_s^2), so the star's and the centre's
                    // e_phi components need neither |b_c| nor a division by a length
                    Some(c) => {
                        let (e1, e2) = perpendicular_basis(&u_hat);
                        let (px, py, rho2) = unit_disc_point(rng);
                        let b_vec = (e1 * px + e2 * py) * b_max;
                        let mut cv = b_vec;
                        cv.x += self.radius;
                        let c_perp = centre_impact_vector(&cv, &u_hat);
                        (
                            b_max * rho2.sqrt(),
                            plummer_tidal_shape(b_vec.y, &c_perp, b_max, rho2, c * mass),
                        )
                    }
                    None => self.tidal_shape(rng, &u_hat, self.profile.scale_radius(mass), b_max),
                }
            }
        };
        let scale = self.response_scale(mass, b, u);
        Encounter {
            mass,
            impact_parameter: b,
            speed: u,
            delta_i: self.kick_scale * mass * inverse_u * shape_phi * scale,
        }
    }
}

impl ExactSampler {
    /// Steps 3-4 of the draw order and the kick, for given M (M_sun) and u (km/s): the direction
    /// of u, the impact point uniform on the disc of radius `b_max` (kpc) perpendicular to u,
    /// and Delta I. The exact sampler calls it with the population's b_max; the hybrid sampler
    /// (`hybrid.rs`) with b*(M, u), so that both compute a kick by the same code.
    #[inline]
    pub fn kick_on_disc<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        mass: f64,
        u: f64,
        b_max: f64,
    ) -> Encounter {
        let xi = u * self.concentration_per_speed;
        let r_s = self.profile.scale_radius(mass);
        // Delta v = (2 G M / u) h(b) b_hat; only the e_phi (y) component matters.
        let (b, shape_phi) = match self.kick {
            KickFrame::FixedCentre => {
                // Only mu matters: in the encounter plane, take the first axis along the
                // projection of e_phi (length sqrt(1 - mu^2)); the impact point is isotropic in
                // the plane, so b_vec . e_phi = b_max p_x sqrt(1 - mu^2) exactly, and the
                // azimuth of u_hat about e_phi need not be drawn.
                let mu = fisher_cosine(rng, xi);
                let (px, _, rho2) = unit_disc_point(rng);
                let rho = rho2.sqrt();
                let b = b_max * rho;
                let e_perp = (1.0 - mu * mu).max(0.0).sqrt();
                (b, self.profile.impulse_shape(b, r_s) * px / rho * e_perp)
            }
            KickFrame::GalacticCentre => {
                let u_hat = relative_velocity_direction(rng, xi);
                self.tidal_shape(rng, &u_hat, r_s, b_max)
            }
        };
        self.encounter(mass, b, u, shape_phi)
    }

    /// Step 4 for the tidal kick given the direction `u_hat`: the impact point (one uniform disc
    /// point) on the disc of radius `b_max` perpendicular to u, and (|b|, the e_phi component of
    /// h(b) b_hat minus that of the Galactic centre's impulse from the same straight line).
    #[inline]
    fn tidal_shape<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        u_hat: &Vector3<f64>,
        r_s: f64,
        b_max: f64,
    ) -> (f64, f64) {
        let (e1, e2) = perpendicular_basis(u_hat);
        let (px, py, rho2) = unit_disc_point(rng);
        let b_vec = (e1 * px + e2 * py) * b_max;
        let b = b_max * rho2.sqrt();
        // The centre sits at -r e_R: the subhalo passes it at b_vec + r e_R + u t, whose
        // perpendicular part is the centre's impact vector.
        let mut c = b_vec;
        c.x += self.radius;
        let c_perp = centre_impact_vector(&c, u_hat);
        (
            b,
            self.profile.kind.tidal_shape_phi(r_s, &b_vec, b, &c_perp),
        )
    }

    /// sqrt(R(M, b, u)) of the response table, 1 without one.
    #[inline]
    fn response_scale(&self, mass: f64, b: f64, u: f64) -> f64 {
        self.response
            .as_ref()
            .map_or(1.0, |r| r.response(self.kick, mass, b, u).max(0.0).sqrt())
    }

    /// The encounter with Delta I = K M/u x `shape_phi` (x sqrt(R) with a response table).
    #[inline]
    fn encounter(&self, mass: f64, b: f64, u: f64, shape_phi: f64) -> Encounter {
        let scale = self.response_scale(mass, b, u);
        Encounter {
            mass,
            impact_parameter: b,
            speed: u,
            delta_i: self.kick_scale * mass / u * shape_phi * scale,
        }
    }
}

/// Gaussian kicks: Delta I ~ N(0, sigma^2) at `rate` encounters per internal time unit, the
/// pure-diffusion limit (D = rate sigma^2 / 2, no heavy tail). Not a physical population: it
/// checks the pendulum stepping and the predictions (free series, J Fokker-Planck) where they
/// must hold exactly, through the same [`EncounterSampler`] boundary as the exact sampler. Its
/// encounters carry a nominal mass, impact parameter and speed of 1 (one mass bin, [0.5, 2]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianKicks {
    pub rate: f64,
    /// sigma, kpc km/s.
    pub sigma: f64,
    edges: [f64; 2],
}

impl GaussianKicks {
    pub fn new(rate: f64, sigma: f64) -> Self {
        Self {
            rate,
            sigma,
            edges: [0.5, 2.0],
        }
    }

    /// The kicks with diffusion coefficient `d` and single-kick standard deviation `sigma`.
    pub fn with_diffusion(d: f64, sigma: f64) -> Self {
        Self::new(2.0 * d / (sigma * sigma), sigma)
    }

    /// D = rate sigma^2 / 2, kpc^2 (km/s)^2 per internal time unit.
    pub fn diffusion(&self) -> f64 {
        0.5 * self.rate * self.sigma * self.sigma
    }
}

impl EncounterSampler for GaussianKicks {
    fn rate(&self) -> f64 {
        self.rate
    }

    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        let z: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, rng);
        Encounter {
            mass: 1.0,
            impact_parameter: 1.0,
            speed: 1.0,
            delta_i: self.sigma * z,
        }
    }

    fn mass_bin_edges(&self) -> &[f64] {
        &self.edges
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
