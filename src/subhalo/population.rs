//! The subhalo population: mass function with WDM suppression (eq. `eq:shmf`), Einasto radial
//! distribution P(r), and the encounter rate (DESIGN.md 2.4, 2.5).

use super::{RelativeVelocityLaw, SubhaloProfile};

/// dN/dM = a0 (M/m0)^(-alpha_DM) S(M) on [mass_min, mass_max], S(M) = (1 + M_hm/M)^(-beta).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassFunction {
    /// a0, per M_sun.
    pub amplitude: f64,
    /// m0, M_sun (2.52e7, DESIGN.md 2.4).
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

impl MassFunction {
    /// M_hm = 1e10 / h (m_WDM / keV)^(-10/3) M_sun.
    pub fn half_mode_mass(wdm_mass_kev: f64) -> f64 {
        todo!("H1 {wdm_mass_kev}")
    }

    /// S(M); 1 for CDM.
    pub fn suppression(&self, mass: f64) -> f64 {
        todo!("H1 {mass}")
    }

    /// dN/dM S(M), per M_sun (zero outside [mass_min, mass_max]).
    pub fn density(&self, mass: f64) -> f64 {
        todo!("H1 {mass}")
    }

    /// integral_{m_lo}^{m_hi} dN/dM S dM (clipped to the mass range): a number of subhaloes.
    pub fn number(&self, m_lo: f64, m_hi: f64) -> f64 {
        todo!("H1 {m_lo}{m_hi}")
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
    pub fn new(alpha: f64, r_minus2: f64, r200: f64, normalisation: RadialNormalisation) -> Self {
        todo!("H1 {alpha}{r_minus2}{r200}{normalisation:?}")
    }

    /// P(r), kpc^-3.
    pub fn density(&self, r: f64) -> f64 {
        todo!("H1 {r} {}", self.norm)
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
    /// n(M) = P(r) dN/dM S(M) x density_scale, per kpc^3 per M_sun.
    pub fn local_mass_density(&self, r: f64, mass: f64) -> f64 {
        todo!("H1 {r}{mass}")
    }

    /// N_loc(r) over the mass range, per kpc^3.
    pub fn local_number_density(&self, r: f64) -> f64 {
        todo!("H1 {r}")
    }

    /// Gamma = N_loc <u> pi b_max^2, encounters per internal time unit, per star at r.
    pub fn encounter_rate(&self, r: f64) -> f64 {
        todo!("H1 {r}")
    }
}
