//! The sampler a run uses, exact or hybrid, behind one type.

use super::sampler::{HybridDiagnostics, HybridSampler};
use crate::montecarlo::encounter::{Encounter, EncounterSampler, ExactSampler};
use rand::Rng;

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
