//! The encounter process: exact samplers for one subhalo encounter and the slow-action kick it
//! gives (paper `sec:many_subhaloes`, eq. `eq:dGamma`; DESIGN.md 2.4-2.5).
//!
//! A star at the resonance radius r sees a compound Poisson process of encounters of total rate
//! Gamma = N_loc <u> pi b_max^2 (`SubhaloPopulation::encounter_rate`). One encounter draws, in
//! this order, from the star's stream:
//!
//! 1. the mass M from dN/dM S(M) on [mass_min, mass_max] ([`MassSampler`]);
//! 2. the speed u from the flux-weighted law u f(u) / <u> ([`FluxSpeedSampler`]);
//! 3. the cosine mu of the angle between u_hat and -e_phi from the von Mises-Fisher law with
//!    concentration xi(u) = u v_* / sigma^2 ([`fisher_cosine`]), then (tidal kicks only) the
//!    azimuth of u_hat about e_phi, uniform ([`unit_disc_point`], normalised);
//! 4. the impact vector b uniform on the disc of radius b_max perpendicular to u
//!    ([`unit_disc_point`] in an orthonormal basis of the plane perpendicular to u_hat; for
//!    fixed-centre kicks only its component along the projection of e_phi is used, so the
//!    azimuth of step 3 is not drawn).
//!
//! Steps 3-4 and the kick are [`ExactSampler::kick_on_disc`], which the hybrid sampler
//! (`hybrid.rs`) calls with its own disc radius b*(M, u).
//!
//! Draw by draw (so another program can reproduce a star): every U is `rng.random::<f64>()` of
//! rand 0.10, i.e. (next_u64 >> 11) * 2^-53 in [0, 1), and waiting times are rand_distr 0.6's
//! `Exp1` (ziggurat). Mass: [U (choose the envelope piece; WDM with M_hm inside the range only)],
//! U (invert the piece), [U (accept; WDM only)], repeated until accepted. Speed: U (mixture
//! index k), then k + 2 values U (Gamma(k + 2) as -ln prod(1 - U)), repeated while u < the speed
//! cut if one is set. Direction: U (Fisher cosine, W = 1 - U), then pairs (U, U) until a point of
//! the unit disc (azimuth; tidal only). Impact point: pairs (U, U) until a point of the unit disc.
//!
//! Then Delta v from the profile's impulse and Delta I = (r/n_phi) Delta v . e_phi
//! (`KickModel::FixedCentre`), or with the impulse on the Galactic centre from the same straight
//! line subtracted (`KickModel::Tidal`, DESIGN.md 2.4).
//!
//! Local frame: e_R = (1, 0, 0), e_phi = (0, 1, 0), e_z = (0, 0, 1); the star moves with
//! v_* e_phi, so u = w - v_* e_phi has mean direction -e_phi; the Galactic centre is at -r e_R.
//!
//! Every sampler is exact (inverse CDF, or rejection with a bound proven in its doc comment);
//! each one's distribution is tested by chi-square / KS in `tests/montecarlo_samplers.rs`.

use crate::diffusion::calibrated::ResponseTable;
use crate::orbit::flyby::Frame;
use crate::resonance::Resonance;
use crate::subhalo::{MassFunction, SubhaloPopulation, SubhaloProfile};
use crate::units::G;
use nalgebra::Vector3;
use rand::{Rng, RngExt};

/// In which frame the star is kicked (DESIGN.md 2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KickModel {
    /// The paper: the Galactic centre held fixed; Delta v is the star's impulse.
    FixedCentre,
    /// The star's impulse minus the Galactic centre's impulse from the same straight line.
    Tidal,
}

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
}

impl PowerLawPiece {
    fn new(lo: f64, hi: f64, p: f64) -> Self {
        let q = 1.0 - p;
        Self {
            lo,
            hi,
            q,
            inv_q: 1.0 / q,
            lo_q: lo.powf(q),
            hi_q: hi.powf(q),
        }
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
/// (the weights fall faster than geometrically; mean k ~ a^2/2 + 1), and T as the sum of k + 2
/// standard exponentials, -ln(U_1 ... U_{k+2}) (a product of at most 32 uniforms cannot
/// underflow; beyond that, a sum of logarithms). For the fiducial a = 1.15, about 5 uniforms and
/// one logarithm per speed. The normalisation sum_k w_k is summed once, to round-off.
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
}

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
        Self {
            star_speed,
            sigma,
            a2,
            total_weight: total,
        }
    }

    /// Draw u (km/s).
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        // k by sequential inversion of the weights w_k / total
        let mut u = rng.random::<f64>() * self.total_weight;
        let (mut w, mut k) = (1.0_f64, 0u64);
        while u >= w {
            u -= w;
            let next = w * self.a2 * (k as f64 + 2.0) / ((2.0 * k as f64 + 3.0) * (k as f64 + 1.0));
            if next <= 0.0 {
                break; // round-off left u just above the last representable weight
            }
            w = next;
            k += 1;
        }
        // T ~ Gamma(k + 2, 1) as a sum of k + 2 exponentials
        let shape = k + 2;
        let t = if shape <= 32 {
            let mut product = 1.0_f64;
            for _ in 0..shape {
                product *= 1.0 - rng.random::<f64>();
            }
            -product.ln()
        } else {
            (0..shape).map(|_| -(1.0 - rng.random::<f64>()).ln()).sum()
        };
        self.sigma * (2.0 * t).sqrt()
    }
}

/// mu = cos(angle to the mean direction) from the von Mises-Fisher law on the sphere with
/// concentration `xi` >= 0, density xi exp(xi mu) / (2 sinh xi) on [-1, 1] (Fisher 1953).
/// Exact inversion of its CDF (Wood 1994): mu = 1 + ln(U + (1 - U) e^(-2 xi)) / xi, written as
/// 1 + ln1p(W expm1(-2 xi)) / xi with W = 1 - U in (0, 1], which stays accurate as xi -> 0
/// (where it tends to 1 - 2W, the uniform law) and does not overflow for large xi.
///
/// For xi >= 1e-3 the plain ln(1 - W (1 - e^{-2 xi})) is used (faster than expm1/ln1p; its
/// absolute error in mu is ~1e-16/xi <= 1e-13).
#[inline]
pub fn fisher_cosine<R: Rng + ?Sized>(rng: &mut R, xi: f64) -> f64 {
    let w = 1.0 - rng.random::<f64>();
    if xi < 1e-8 {
        return 1.0 - 2.0 * w;
    }
    let mu = if xi < 1e-3 {
        1.0 + (w * (-2.0 * xi).exp_m1()).ln_1p() / xi
    } else {
        1.0 + (1.0 - w * (1.0 - (-2.0 * xi).exp())).ln() / xi
    };
    mu.clamp(-1.0, 1.0)
}

/// A point uniform on the unit disc by rejection from the square [-1, 1]^2 (acceptance pi/4,
/// exact): gives the radius sqrt(U) law and the uniform angle without trigonometry.
/// Returns (x, y, rho^2).
#[inline]
pub fn unit_disc_point<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64, f64) {
    loop {
        let x = 2.0 * rng.random::<f64>() - 1.0;
        let y = 2.0 * rng.random::<f64>() - 1.0;
        let r2 = x * x + y * y;
        if r2 < 1.0 && r2 > 0.0 {
            return (x, y, r2);
        }
    }
}

/// An orthonormal pair perpendicular to the unit vector n, branch-free and without trigonometry
/// (Duff, Burgess, Christensen, Hery, Kensler, Liani & Villemin 2017, Listing 3).
#[inline]
pub fn perpendicular_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = 1.0_f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vector3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vector3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The exact encounter sampler: every draw from its true law (no histograms, no tables).
#[derive(Clone, Debug)]
pub struct ExactSampler {
    pub kick: KickModel,
    mass: MassSampler,
    speed: FluxSpeedSampler,
    profile: SubhaloProfile,
    /// v_* / sigma^2, so that xi = u * this.
    concentration_per_speed: f64,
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
    response: Option<std::sync::Arc<(ResponseTable, Frame)>>,
}

impl ExactSampler {
    /// The encounter process of `population` seen by a star at `resonance.radius`.
    pub fn new(resonance: &Resonance, population: &SubhaloPopulation, kick: KickModel) -> Self {
        let v = &population.velocities;
        let mf = &population.mass_function;
        Self {
            kick,
            mass: MassSampler::new(mf),
            speed: FluxSpeedSampler::new(v.star_speed, v.sigma),
            profile: population.profile,
            concentration_per_speed: v.star_speed / (v.sigma * v.sigma),
            max_impact_parameter: population.max_impact_parameter,
            radius: resonance.radius,
            kick_scale: resonance.radius / resonance.order.n_phi as f64 * 2.0 * G,
            rate: population.encounter_rate(resonance.radius),
            mass_edges: decade_edges(mf.mass_min, mf.mass_max),
            speed_cut: 0.0,
            response: None,
        }
    }

    /// The same process with every kick scaled by sqrt(R(M, b, u)) from `table` (the frame
    /// follows the kick model: fixed centre -> inertial, tidal -> Galactic centre). No extra
    /// draws: the draw order is unchanged.
    pub fn with_response(mut self, table: ResponseTable) -> Self {
        let frame = match self.kick {
            KickModel::FixedCentre => Frame::Inertial,
            KickModel::Tidal => Frame::GalacticCentre,
        };
        self.response = Some(std::sync::Arc::new((table, frame)));
        self
    }

    /// (r / n_phi) 2 G, kpc (km/s)^2 / M_sun: |Delta I| = this x M / u x |h(b) b_hat . e_phi|.
    pub fn kick_scale(&self) -> f64 {
        self.kick_scale
    }

    /// The same process restricted to encounters with u >= `u_min` (km/s): the rate is
    /// multiplied by P(u >= u_min) of the flux-weighted law and u is drawn from that law
    /// truncated (rejection from the full law: exact). Used to compare with an analytic D under
    /// the same cut, which removes the heavy 1/u tail of the kick distribution (DESIGN.md 2.5).
    pub fn with_speed_cut(mut self, population: &SubhaloPopulation, u_min: f64) -> Self {
        let kept = 1.0 - population.velocities.flux_weighted_speed_cdf(u_min);
        self.rate *= kept;
        self.speed_cut = u_min;
        self
    }
}

/// The unit direction of u in the local frame (e_R, e_phi, e_z): cosine mu about -e_phi from the
/// Fisher law of concentration `xi`, azimuth about e_phi uniform (from a uniform disc point,
/// normalised: no trigonometry).
#[inline]
pub fn relative_velocity_direction<R: Rng + ?Sized>(rng: &mut R, xi: f64) -> Vector3<f64> {
    let mu = fisher_cosine(rng, xi);
    let (cx, cy, r2) = unit_disc_point(rng);
    let s = ((1.0 - mu * mu).max(0.0) / r2).sqrt();
    Vector3::new(s * cx, -mu, s * cy)
}

impl EncounterSampler for ExactSampler {
    fn rate(&self) -> f64 {
        self.rate
    }

    fn mass_bin_edges(&self) -> &[f64] {
        &self.mass_edges
    }

    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Encounter {
        let mass = self.mass.sample(rng);
        let mut u = self.speed.sample(rng);
        while u < self.speed_cut {
            u = self.speed.sample(rng);
        }
        self.kick_on_disc(rng, mass, u, self.max_impact_parameter)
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
            KickModel::FixedCentre => {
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
            KickModel::Tidal => {
                let u_hat = relative_velocity_direction(rng, xi);
                let (e1, e2) = perpendicular_basis(&u_hat);
                let (px, py, rho2) = unit_disc_point(rng);
                let b_vec = (e1 * px + e2 * py) * b_max;
                let b = b_max * rho2.sqrt();
                // The centre sits at -r e_R: the subhalo passes it at b_vec + r e_R + u t, whose
                // perpendicular part is the centre's impact vector.
                let mut c = b_vec;
                c.x += self.radius;
                let c_perp = c - u_hat * c.dot(&u_hat);
                let b_c = c_perp.norm();
                let star = self.profile.impulse_shape(b, r_s) * b_vec.y / b;
                (
                    b,
                    star - self.profile.impulse_shape(b_c, r_s) * c_perp.y / b_c,
                )
            }
        };
        let scale = self
            .response
            .as_ref()
            .map_or(1.0, |r| r.0.response(r.1, mass, b, u).max(0.0).sqrt());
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
    use crate::rng::star_stream;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn decade_edges_cover_the_range() {
        assert_eq!(decade_edges(1e5, 1e10).len(), 6);
        assert_eq!(decade_edges(3e5, 2e7), vec![3e5, 1e6, 1e7, 2e7]);
        let e = decade_edges(1e5, 1e8);
        assert_eq!(mass_bin(&e, 1e5), 0);
        assert_eq!(mass_bin(&e, 5e6), 1);
        assert_eq!(mass_bin(&e, 1e8), 2);
    }

    #[test]
    fn perpendicular_basis_is_orthonormal() {
        let mut rng = star_stream(1, 0);
        for _ in 0..1000 {
            let v = Vector3::new(
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            )
            .normalize();
            let (a, b) = perpendicular_basis(&v);
            for (p, q, want) in [
                (a, a, 1.0),
                (b, b, 1.0),
                (a, b, 0.0),
                (a, v, 0.0),
                (b, v, 0.0),
            ] {
                assert!((p.dot(&q) - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn fisher_cosine_is_stable_at_extreme_concentrations() {
        let mut rng = star_stream(2, 0);
        for &xi in &[0.0, 1e-12, 1e-6, 1.0, 50.0, 1e4] {
            for _ in 0..1000 {
                let mu = fisher_cosine(&mut rng, xi);
                assert!(
                    mu.is_finite() && (-1.0..=1.0).contains(&mu),
                    "xi {xi}: {mu}"
                );
            }
        }
    }
}
