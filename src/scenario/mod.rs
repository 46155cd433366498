//! Scenario files: TOML with unit-suffixed keys, `deny_unknown_fields`, every key defaulting to
//! the paper's fiducial model. `load`/`parse` turn a file into a validated [`Scenario`] in
//! internal units; only this module and the writers convert units.
//!
//! Layering: the scenario builds the physics objects (`halo()`, `bar()`, ...); physics modules
//! never import this one.

pub mod ensemble;
pub mod error;
mod file;
pub mod flyby;

pub use ensemble::{EnsembleConfig, EnsembleMode, InitialCondition};
pub use error::{KeyError, ScenarioError};
pub use file::{FIDUCIAL_TOML, RawScenario};
pub use flyby::FlybyConfig;

use crate::galaxy::{BarNormalisation, CoredLogHalo};
use crate::subhalo::{ProfileKind, RadialNormalisation};

/// `[subhaloes] kick`: in which frame the impulse is taken (DESIGN.md 2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KickFrame {
    /// The paper: the Galactic centre held fixed.
    FixedCentre,
    /// The star's impulse minus the impulse on the Galactic centre from the same straight line.
    Tidal,
}

/// `[bar] model`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BarModel {
    Analytic,
    Ferrers,
}

/// Validated `[galaxy]`, internal units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GalaxyConfig {
    pub circular_velocity: f64,
    pub core_radius: f64,
}

/// Validated `[bar]`, internal units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarConfig {
    pub pattern_speed: f64,
    pub strength: f64,
    pub scale_length: f64,
    pub normalisation: BarNormalisation,
    pub model: BarModel,
    /// Ferrers bar (DESIGN.md 2.6): mass M_sun, semi-major axis kpc, axis ratios b/a and c/a.
    pub ferrers_mass: f64,
    pub ferrers_semi_major_axis: f64,
    pub ferrers_axis_ratio_y: f64,
    pub ferrers_axis_ratio_z: f64,
    /// Vertical taper z_b of the analytic bar in 3-D orbits, kpc (None: untapered).
    pub vertical_taper: Option<f64>,
}

/// Validated `[resonance]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResonanceConfig {
    pub n_r: i32,
    pub n_phi: i32,
}

/// Validated `[subhaloes]`, internal units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubhaloConfig {
    pub profile: ProfileKind,
    pub scale_radius_at_1e8: f64,
    pub scale_radius_factor: f64,
    pub mass_min: f64,
    pub mass_max: f64,
    pub mass_function_amplitude: f64,
    pub mass_function_pivot: f64,
    pub mass_function_slope: f64,
    pub wdm_mass_kev: Option<f64>,
    pub wdm_suppression_exponent: f64,
    pub density_scale: f64,
    pub velocity_dispersion: f64,
    /// Resolved: v_c(r_res) when not given.
    pub star_speed: f64,
    pub max_impact_parameter: f64,
    pub host_r200: f64,
    pub einasto_alpha: f64,
    pub einasto_r_minus2_over_r200: f64,
    pub radial_normalisation: RadialNormalisation,
    pub kick: KickFrame,
}

/// A validated scenario in internal units, with the resolved file it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub seed: u64,
    pub galaxy: GalaxyConfig,
    pub bar: BarConfig,
    pub resonance: ResonanceConfig,
    pub subhaloes: SubhaloConfig,
    pub ensemble: EnsembleConfig,
    pub flyby: FlybyConfig,
    /// Every key with its resolved value, external units (what outputs record).
    pub resolved: RawScenario,
    /// Where it came from: a path, or "<embedded fiducial>".
    pub source: String,
}

impl Scenario {
    pub fn halo(&self) -> CoredLogHalo {
        CoredLogHalo::new(self.galaxy.circular_velocity, self.galaxy.core_radius)
    }
}
