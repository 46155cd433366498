//! The `[ensemble]` section (the Monte Carlo run, `erasure run`). Owned by the Monte Carlo work.

use super::error::KeyError;
use serde::{Deserialize, Serialize};

/// Raw `[ensemble]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawEnsemble {
    pub stars: Option<u64>,
    pub mode: Option<String>,
    pub initial: Option<String>,
    pub libration_amplitude: Option<f64>,
    pub duration_gyr: Option<f64>,
    pub output_interval_myr: Option<f64>,
    pub steps_per_libration: Option<u64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnsembleMode {
    Pendulum,
    Free,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitialCondition {
    Centre,
    Island,
    Orbit,
}

/// Validated `[ensemble]`, internal units (times in kpc/(km/s)).
#[derive(Clone, Debug, PartialEq)]
pub struct EnsembleConfig {
    pub stars: u64,
    pub mode: EnsembleMode,
    pub initial: InitialCondition,
    pub libration_amplitude: f64,
    pub duration: f64,
    pub output_interval: f64,
    pub steps_per_libration: u64,
}

impl RawEnsemble {
    /// Fill defaults; the result is what `resolve` validates and what outputs record.
    pub fn with_defaults(&self) -> RawEnsemble {
        todo!("H3")
    }

    /// Validate (call on `with_defaults()`'s result).
    pub fn resolve(&self) -> Result<EnsembleConfig, KeyError> {
        todo!("H3")
    }
}
