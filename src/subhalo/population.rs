//! The subhalo population: mass function with WDM suppression (eq. `eq:shmf`), Einasto radial
//! distribution P(r), and the encounter rate (docs/design.md 2.4, 2.5).

use super::{RelativeVelocityLaw, SubhaloProfile};
use crate::math::quad::{gauss_legendre_log, tanh_sinh};
use crate::math::special::{gamma, regularized_lower_gamma};
use std::f64::consts::PI;

/// dN/dM = a0 (M/m0)^(-alpha_DM) S(M) on [mass_min, mass_max], S(M) = (1 + M_hm/M)^(-beta).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassFunction {
    /// a0, per M_sun.
    pub amplitude: f64,
    /// m0, M_sun (2.52e7, docs/design.md 2.4).
    pub pivot: f64,
    /// alpha_DM.
    pub slope: f64,
    /// M_hm, M_sun; None for CDM.
    pub half_mode_mass: Option<f64>,
    /// beta.
    pub suppression_exponent: f64,
    pub mass_min: f64,
    pub mass_max: f64,
}

/// Little h in M_hm = 1e10 h^-1 (m_WDM/keV)^(-10/3) M_sun (paper).
pub const HUBBLE_LITTLE_H: f64 = 0.7;

/// Widest panel, in ln M, of the mass quadratures. The integrands are power laws times
/// (1 + M_hm/M)^-beta and slowly varying B(M): analytic in ln M within a strip of half-width
/// pi (the nearest singularity of S is at ln M = ln M_hm + i pi), so 20 points on a panel of
/// width 1 converge far below 1e-12 (checked against halved panels in the tests).
pub const MASS_PANEL_LOG_WIDTH: f64 = 1.0;

impl MassFunction {
    /// The paper's CDM mass function (Springel et al. 2008, Aquarius): a0 = 3.26e-5 /M_sun,
    /// m0 = 2.52e7 M_sun (docs/design.md 2.4; the paper prints 2.25e7), alpha_DM = 1.9, over
    /// 1e5..1e10 M_sun, with beta = 1.3 ready for a WDM half-mode mass.
    pub fn aquarius_cdm() -> Self {
        Self {
            amplitude: 3.26e-5,
            pivot: 2.52e7,
            slope: 1.9,
            half_mode_mass: None,
            suppression_exponent: 1.3,
            mass_min: 1e5,
            mass_max: 1e10,
        }
    }

    /// M_hm = 1e10 / h (m_WDM / keV)^(-10/3) M_sun (Schneider et al. 2012; Viel et al. 2013).
    pub fn half_mode_mass(wdm_mass_kev: f64) -> f64 {
        1e10 / HUBBLE_LITTLE_H * wdm_mass_kev.powf(-10.0 / 3.0)
    }

    /// S(M) = (1 + M_hm/M)^(-beta) (Lovell et al. 2014); 1 for CDM.
    pub fn suppression(&self, mass: f64) -> f64 {
        match self.half_mode_mass {
            None => 1.0,
            Some(m_hm) => (-self.suppression_exponent * (m_hm / mass).ln_1p()).exp(),
        }
    }

    /// dN/dM S(M), per M_sun (zero outside [mass_min, mass_max]).
    pub fn density(&self, mass: f64) -> f64 {
        if !(self.mass_min..=self.mass_max).contains(&mass) {
            return 0.0;
        }
        self.amplitude * (mass / self.pivot).powf(-self.slope) * self.suppression(mass)
    }

    /// [m_lo, m_hi] clipped to the mass range, or None if empty.
    fn clip(&self, m_lo: f64, m_hi: f64) -> Option<(f64, f64)> {
        let (lo, hi) = (m_lo.max(self.mass_min), m_hi.min(self.mass_max));
        (lo < hi).then_some((lo, hi))
    }

    /// integral_{m_lo}^{m_hi} dN/dM S dM (clipped to the mass range): a number of subhaloes.
    /// CDM in closed form, a0 m0/(1 - alpha) [(M/m0)^(1 - alpha)]; with S by quadrature in ln M.
    pub fn number(&self, m_lo: f64, m_hi: f64) -> f64 {
        let Some((lo, hi)) = self.clip(m_lo, m_hi) else {
            return 0.0;
        };
        if self.half_mode_mass.is_none() {
            let p = 1.0 - self.slope;
            let a0m0 = self.amplitude * self.pivot;
            if p.abs() < 1e-12 {
                return a0m0 * (hi / lo).ln();
            }
            // (x_hi^p - x_lo^p)/p = x_lo^p expm1(p ln(hi/lo))/p, no cancellation for narrow bands
            let x_lo = lo / self.pivot;
            return a0m0 * x_lo.powf(p) * (p * (hi / lo).ln()).exp_m1() / p;
        }
        self.integrate(m_lo, m_hi, |_| 1.0)
    }

    /// integral_{m_lo}^{m_hi} dN/dM S(M) g(M) dM over the mass range (clipped), by 20-point
    /// Gauss-Legendre panels in ln M of width at most `MASS_PANEL_LOG_WIDTH`: the mass-integral
    /// helper of the diffusion model (g = M^2 B(M)) and of the Monte Carlo's per-band checks.
    pub fn integrate(&self, m_lo: f64, m_hi: f64, g: impl Fn(f64) -> f64) -> f64 {
        let Some((lo, hi)) = self.clip(m_lo, m_hi) else {
            return 0.0;
        };
        // density() is zero outside the closed range; the GL nodes are interior anyway.
        gauss_legendre_log(|m| self.density(m) * g(m), lo, hi, MASS_PANEL_LOG_WIDTH)
    }

    /// The CDF of subhalo masses over [mass_min, mass_max]: number(mass_min, m)/number(all),
    /// the exact reference for a Monte Carlo mass sampler's chi-square or KS test.
    pub fn mass_cdf(&self, mass: f64) -> f64 {
        if mass <= self.mass_min {
            return 0.0;
        }
        if mass >= self.mass_max {
            return 1.0;
        }
        self.number(self.mass_min, mass) / self.number(self.mass_min, self.mass_max)
    }
}

/// Over what volume P(r) is normalised to 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RadialNormalisation {
    WithinR200,
    AllSpace,
}

/// P(r) proportional to exp(-(2/alpha)((r/r_-2)^alpha - 1)), integral of P 4 pi r^2 dr = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialDistribution {
    pub alpha: f64,
    /// r_-2, kpc.
    pub r_minus2: f64,
    /// r200, kpc.
    pub r200: f64,
    pub normalisation: RadialNormalisation,
    /// 1 / integral of the unnormalised P 4 pi r^2 dr, computed in `new`.
    norm: f64,
}

impl RadialDistribution {
    /// The Einasto radial distribution of subhaloes (Springel et al. 2008; paper
    /// `sec:many_subhaloes`), normalised so that integral P 4 pi r^2 dr = 1 over r < r200
    /// (`WithinR200`, the default: the subhalo counts of the mass function are those within r200)
    /// or over all space (`AllSpace`). alpha dimensionless, radii kpc.
    ///
    /// The normalising integral: with y = (2/alpha)(r/r_-2)^alpha,
    /// integral_0^R exp(-(2/alpha)((r/r_-2)^alpha - 1)) 4 pi r^2 dr
    ///   = 4 pi r_-2^3 e^(2/alpha) (alpha/2)^(3/alpha) / alpha * gamma(3/alpha, y(R)),
    /// gamma the lower incomplete gamma function (Gamma(3/alpha) for all space). `new` evaluates
    /// it this way; `normalising_integral_by_quadrature` does it by tanh-sinh in r for the tests.
    pub fn new(alpha: f64, r_minus2: f64, r200: f64, normalisation: RadialNormalisation) -> Self {
        let mut d = Self {
            alpha,
            r_minus2,
            r200,
            normalisation,
            norm: 1.0,
        };
        d.norm = 1.0 / d.normalising_integral();
        d
    }

    /// The paper's distribution: alpha = 0.678, r_-2 = 0.81 r200, r200 = 210 kpc.
    pub fn aquarius(normalisation: RadialNormalisation) -> Self {
        Self::new(0.678, 0.81 * 210.0, 210.0, normalisation)
    }

    /// exp(-(2/alpha)((r/r_-2)^alpha - 1)), the unnormalised profile.
    fn shape(&self, r: f64) -> f64 {
        (-(2.0 / self.alpha) * ((r / self.r_minus2).powf(self.alpha) - 1.0)).exp()
    }

    /// integral of shape 4 pi r^2 dr over the normalisation volume, kpc^3, via the gamma function.
    fn normalising_integral(&self) -> f64 {
        let a = self.alpha;
        let k = 3.0 / a;
        let prefactor = 4.0 * PI * self.r_minus2.powi(3) * (2.0 / a).exp() * (a / 2.0).powf(k) / a;
        let fraction = match self.normalisation {
            RadialNormalisation::AllSpace => 1.0,
            RadialNormalisation::WithinR200 => {
                regularized_lower_gamma(k, (2.0 / a) * (self.r200 / self.r_minus2).powf(a))
            }
        };
        prefactor * gamma(k) * fraction
    }

    /// The same integral by quadrature in r (tanh-sinh on [0, r200], plus 20-point Gauss-Legendre
    /// panels in ln r from r200 out to where the profile is below 1e-300 for all space), kpc^3.
    /// An independent check on `new`'s incomplete-gamma evaluation.
    pub fn normalising_integral_by_quadrature(&self) -> f64 {
        let f = |r: f64| 4.0 * PI * r * r * self.shape(r);
        let scale = 4.0 * PI * self.r200.powi(3) * self.shape(0.0);
        let inner = tanh_sinh(f, 0.0, self.r200, 1e-16 * scale).value;
        match self.normalisation {
            RadialNormalisation::WithinR200 => inner,
            RadialNormalisation::AllSpace => {
                // shape < 1e-300 where (2/alpha) (r/r_-2)^alpha > 2/alpha + 691
                let r_far = self.r_minus2 * (1.0 + 691.0 * self.alpha / 2.0).powf(1.0 / self.alpha);
                inner + gauss_legendre_log(f, self.r200, r_far.max(self.r200), 0.25)
            }
        }
    }

    /// P(r), kpc^-3. For `WithinR200`, P is the density of the population counted within r200,
    /// so it is zero beyond r200; for `AllSpace` the profile extends to infinity.
    pub fn density(&self, r: f64) -> f64 {
        if self.normalisation == RadialNormalisation::WithinR200 && r > self.r200 {
            return 0.0;
        }
        self.norm * self.shape(r)
    }

    /// integral_0^r P 4 pi r'^2 dr', the fraction of the population inside r (dimensionless).
    pub fn enclosed_fraction(&self, r: f64) -> f64 {
        let r = match self.normalisation {
            RadialNormalisation::WithinR200 => r.min(self.r200),
            RadialNormalisation::AllSpace => r,
        };
        let y = (2.0 / self.alpha) * (r / self.r_minus2).powf(self.alpha);
        let k = 3.0 / self.alpha;
        let all = Self {
            normalisation: RadialNormalisation::AllSpace,
            ..*self
        };
        let total_all = all.normalising_integral();
        regularized_lower_gamma(k, y) * total_all * self.norm
    }
}

/// Everything about the subhaloes a star at radius r sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubhaloPopulation {
    pub mass_function: MassFunction,
    pub radial: RadialDistribution,
    /// Multiplies the local number density (the paper's 1/3, 1/6 suppressions).
    pub density_scale: f64,
    pub profile: SubhaloProfile,
    pub velocities: RelativeVelocityLaw,
    /// b_max, kpc.
    pub max_impact_parameter: f64,
}

impl SubhaloPopulation {
    /// The paper's fiducial CDM population seen by a star moving at `star_speed` (km/s):
    /// Aquarius mass function (m0 = 2.52e7 M_sun), P(r) normalised within r200, Plummer
    /// subhaloes with r_s(1e8 M_sun) = 1.62 kpc, sigma = 200 km/s, b_max = 210 kpc, with the
    /// subhalo `profile` given (e.g. `SubhaloProfile::plummer(1.0)`).
    pub fn paper_fiducial(profile: SubhaloProfile, star_speed: f64) -> Self {
        Self {
            mass_function: MassFunction::aquarius_cdm(),
            radial: RadialDistribution::aquarius(RadialNormalisation::WithinR200),
            density_scale: 1.0,
            profile,
            velocities: RelativeVelocityLaw {
                sigma: 200.0,
                star_speed,
            },
            max_impact_parameter: 210.0,
        }
    }

    /// n(M) = P(r) dN/dM S(M) x density_scale, per kpc^3 per M_sun (eq. `eq:dn_dM_relation`).
    pub fn local_mass_density(&self, r: f64, mass: f64) -> f64 {
        self.radial.density(r) * self.mass_function.density(mass) * self.density_scale
    }

    /// N_loc(r) over the mass range, per kpc^3.
    pub fn local_number_density(&self, r: f64) -> f64 {
        self.local_number_density_between(
            r,
            self.mass_function.mass_min,
            self.mass_function.mass_max,
        )
    }

    /// The local number density of subhaloes with m_lo <= M <= m_hi, per kpc^3.
    pub fn local_number_density_between(&self, r: f64, m_lo: f64, m_hi: f64) -> f64 {
        self.radial.density(r) * self.mass_function.number(m_lo, m_hi) * self.density_scale
    }

    /// Gamma = N_loc <u> pi b_max^2, encounters per internal time unit, per star at r
    /// (docs/design.md 2.5): the flux of subhaloes through the disc of radius b_max perpendicular to u.
    pub fn encounter_rate(&self, r: f64) -> f64 {
        self.encounter_rate_between(r, self.mass_function.mass_min, self.mass_function.mass_max)
    }

    /// The encounter rate of subhaloes with m_lo <= M <= m_hi, per internal time unit.
    pub fn encounter_rate_between(&self, r: f64, m_lo: f64, m_hi: f64) -> f64 {
        let b = self.max_impact_parameter;
        self.local_number_density_between(r, m_lo, m_hi) * self.velocities.mean_speed() * PI * b * b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wdm(kev: f64) -> MassFunction {
        MassFunction {
            half_mode_mass: Some(MassFunction::half_mode_mass(kev)),
            ..MassFunction::aquarius_cdm()
        }
    }

    #[test]
    fn half_mode_masses_follow_the_formula() {
        let m3 = MassFunction::half_mode_mass(3.0);
        let m5 = MassFunction::half_mode_mass(5.0);
        assert!((m3 / (1e10 / 0.7 / 3f64.powf(10.0 / 3.0)) - 1.0).abs() < 1e-15);
        assert!((m5 / (1e10 / 0.7 / 5f64.powf(10.0 / 3.0)) - 1.0).abs() < 1e-15);
        // 1 keV: 1e10/h exactly
        assert!((MassFunction::half_mode_mass(1.0) - 1e10 / 0.7).abs() < 1e-5);
        // heavier particles, smaller half-mode mass, by (5/3)^(10/3)
        assert!((m3 / m5 - (5.0f64 / 3.0).powf(10.0 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn wdm_suppression_tends_to_one_above_the_half_mode_mass() {
        let f = wdm(3.0);
        let m_hm = f.half_mode_mass.unwrap();
        for &k in &[1e2, 1e4, 1e6] {
            // S = (1 + 1/k)^-1.3 = 1 - 1.3/k + O(k^-2)
            let s = f.suppression(k * m_hm);
            assert!((1.0 - s - 1.3 / k).abs() < 2.0 / (k * k), "k = {k}");
        }
        assert!((f.suppression(m_hm) - 2f64.powf(-1.3)).abs() < 1e-15);
        assert_eq!(MassFunction::aquarius_cdm().suppression(1e6), 1.0);
    }

    #[test]
    fn mass_function_vanishes_outside_its_range() {
        let f = MassFunction::aquarius_cdm();
        assert_eq!(f.density(9.9e4), 0.0);
        assert_eq!(f.density(1.01e10), 0.0);
        assert!(f.density(1e5) > 0.0 && f.density(1e10) > 0.0);
        assert_eq!(f.number(1e3, 1e4), 0.0);
        assert_eq!(f.number(1e3, 1e11), f.number(1e5, 1e10));
    }

    #[test]
    fn number_closed_form_matches_quadrature() {
        let f = MassFunction::aquarius_cdm();
        for &(lo, hi) in &[(1e5, 1e10), (1e5, 1e6), (3e8, 3.1e8), (1e9, 1e10)] {
            let q = f.integrate(lo, hi, |_| 1.0);
            assert!(
                (f.number(lo, hi) / q - 1.0).abs() < 1e-13,
                "[{lo:e}, {hi:e}]"
            );
        }
        // Halving the panels leaves the WDM number unchanged to rounding.
        let w = wdm(3.0);
        let fine = gauss_legendre_log(|m| w.density(m), 1e5, 1e10, MASS_PANEL_LOG_WIDTH / 4.0);
        assert!((w.number(1e5, 1e10) / fine - 1.0).abs() < 1e-13);
        assert!(w.number(1e5, 1e10) < f.number(1e5, 1e10));
    }

    #[test]
    fn mass_cdf_runs_from_zero_to_one_through_the_decade_fractions() {
        for f in [MassFunction::aquarius_cdm(), wdm(5.0)] {
            assert_eq!(f.mass_cdf(1e5), 0.0);
            assert_eq!(f.mass_cdf(1e10), 1.0);
            let mut prev = 0.0;
            for d in 6..10 {
                let m = 10f64.powi(d);
                let c = f.mass_cdf(m);
                assert!(c > prev);
                let expect = f.number(1e5, m) / f.number(1e5, 1e10);
                assert!((c - expect).abs() < 1e-15);
                prev = c;
            }
        }
        // CDM: the CDF is (1 - (M/mass_min)^(1-alpha)) / (1 - (mass_max/mass_min)^(1-alpha))
        let f = MassFunction::aquarius_cdm();
        let c = f.mass_cdf(1e7);
        let e = (1.0 - 100f64.powf(-0.9)) / (1.0 - 1e5f64.powf(-0.9));
        assert!((c - e).abs() < 1e-14);
    }

    #[test]
    fn einasto_normalisation_integrates_to_one_both_ways() {
        for n in [
            RadialNormalisation::WithinR200,
            RadialNormalisation::AllSpace,
        ] {
            let d = RadialDistribution::aquarius(n);
            let q = d.normalising_integral_by_quadrature();
            let g = d.normalising_integral();
            assert!(
                (q / g - 1.0).abs() < 1e-12,
                "{n:?}: quadrature {q:e} vs gamma {g:e}"
            );
            // integral P 4 pi r^2 dr = 1 over the normalisation volume
            let far = match n {
                RadialNormalisation::WithinR200 => 210.0,
                RadialNormalisation::AllSpace => 1e6,
            };
            assert!((d.enclosed_fraction(far) - 1.0).abs() < 1e-13);
        }
    }

    #[test]
    fn all_space_normalisation_lowers_p_by_the_r200_fraction() {
        let w = RadialDistribution::aquarius(RadialNormalisation::WithinR200);
        let a = RadialDistribution::aquarius(RadialNormalisation::AllSpace);
        let r_cr = 230.0 / 35.0;
        let ratio = w.density(r_cr) / a.density(r_cr);
        // The ratio is 1 / (fraction of the all-space population within r200), at any r < r200.
        let fraction = a.enclosed_fraction(210.0);
        assert!((ratio * fraction - 1.0).abs() < 1e-13, "{ratio} {fraction}");
        // docs/design.md 2.4 quotes "a factor 2.8"
        assert!((ratio - 2.8).abs() < 0.1, "ratio = {ratio}");
        assert_eq!(w.density(211.0), 0.0);
        assert!(a.density(211.0) > 0.0);
    }

    #[test]
    fn encounter_rate_is_density_times_mean_speed_times_disc_area() {
        let pop = SubhaloPopulation {
            mass_function: MassFunction::aquarius_cdm(),
            radial: RadialDistribution::aquarius(RadialNormalisation::WithinR200),
            density_scale: 0.5,
            profile: SubhaloProfile::plummer(1.0),
            velocities: RelativeVelocityLaw {
                sigma: 200.0,
                star_speed: 229.97,
            },
            max_impact_parameter: 210.0,
        };
        let r = 6.57;
        let n = pop.local_number_density(r);
        let q = pop.mass_function.integrate(1e5, 1e10, |_| 1.0) * pop.radial.density(r) * 0.5;
        assert!((n / q - 1.0).abs() < 1e-13);
        let gamma = pop.encounter_rate(r);
        let expect = n * pop.velocities.mean_speed() * PI * 210.0 * 210.0;
        assert!((gamma / expect - 1.0).abs() < 1e-15);
        // bands add up
        let bands: f64 = (5..10)
            .map(|d| pop.encounter_rate_between(r, 10f64.powi(d), 10f64.powi(d + 1)))
            .sum();
        assert!((bands / gamma - 1.0).abs() < 1e-13);
        assert!(
            (pop.local_mass_density(r, 1e7)
                - pop.radial.density(r) * pop.mass_function.density(1e7) * 0.5)
                .abs()
                == 0.0
        );
    }
}
