//! Exact samplers of the population's laws that an encounter draws first: the mass from the
//! mass function dN/dM S(M) and the relative speed from the flux-weighted law u f(u) / <u>
//! (paper eqs. `eq:dGamma`, `eq:f(u)`; the draw order is documented in `montecarlo::encounter`).

use super::MassFunction;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Exp1};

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
    /// (memorylessness, as in `fisher_gap`); M = lo e^Z or hi e^(-Z), one exponential.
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
