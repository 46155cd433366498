//! The `[flyby]` section (test-particle flybys, `erasure flyby`, `flyby-grid`, `flyby-map`).
//! Owned by the flyby work.

use super::error::KeyError;
use serde::{Deserialize, Serialize};

/// Raw `[flyby]` keys as written in the file (external units).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawFlyby {
    pub subhalo_mass_msun: Option<f64>,
    pub impact_parameter_kpc: Option<f64>,
    pub subhalo_speed_km_s: Option<f64>,
    pub geometry: Option<String>,
    pub encounter_time_gyr: Option<f64>,
    pub speed_offset_km_s: Option<f64>,
    pub slow_angles: Option<u64>,
    pub delays_gyr: Option<Vec<f64>>,
    pub duration_gyr: Option<f64>,
    pub tolerance: Option<f64>,
}

/// Validated `[flyby]`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct FlybyConfig {}

impl RawFlyby {
    /// Placeholder defaults until the flyby work fills this section in.
    pub fn with_defaults(&self) -> RawFlyby {
        self.clone()
    }

    pub fn resolve(&self) -> Result<FlybyConfig, KeyError> {
        Ok(FlybyConfig {})
    }
}
