//! Gaussian kicks behind the [`EncounterSampler`] boundary: the pure-diffusion control.

use super::{Encounter, EncounterSampler};
use rand::Rng;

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
