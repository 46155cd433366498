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
pub use file::{
    DEFAULT_SEED, FIDUCIAL_SOURCE, FIDUCIAL_TOML, HERNQUIST_SCALE_RADIUS_AT_1E8,
    PLUMMER_SCALE_RADIUS_AT_1E8, RawBar, RawGalaxy, RawResonance, RawScenario, RawSubhaloes, load,
    parse,
};
pub use flyby::FlybyConfig;

use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use crate::resonance::{Resonance, ResonanceError, ResonanceOrder};
use crate::subhalo::{
    MassFunction, ProfileKind, RadialDistribution, RadialNormalisation, RelativeVelocityLaw,
    SubhaloPopulation, SubhaloProfile,
};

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
    /// The cored logarithmic halo of `[galaxy]`.
    pub fn halo(&self) -> CoredLogHalo {
        CoredLogHalo::new(self.galaxy.circular_velocity, self.galaxy.core_radius)
    }

    /// The analytic bar of `[bar]` (whatever `[bar] model` says: the analytic model's epsilon
    /// comes from this bar; the Ferrers bar is built by the orbit code from `BarConfig`).
    pub fn bar(&self) -> AnalyticBar {
        AnalyticBar::new(
            self.bar.strength,
            self.bar.scale_length,
            self.bar.pattern_speed,
            self.bar.normalisation,
            &self.halo(),
        )
    }

    /// The resonance order of `[resonance]`.
    pub fn order(&self) -> ResonanceOrder {
        ResonanceOrder {
            n_r: self.resonance.n_r,
            n_phi: self.resonance.n_phi,
        }
    }

    /// The resonance of `[resonance]` in the analytic bar. Loading already checked that it
    /// exists, so after `load`/`parse` this does not fail.
    pub fn resonance(&self) -> Result<Resonance, ResonanceError> {
        Resonance::new(self.order(), &self.halo(), &self.bar())
    }

    /// The subhalo population of `[subhaloes]`, with v_* resolved (v_c(r_res) by default).
    pub fn population(&self) -> SubhaloPopulation {
        let s = &self.subhaloes;
        SubhaloPopulation {
            mass_function: MassFunction {
                amplitude: s.mass_function_amplitude,
                pivot: s.mass_function_pivot,
                slope: s.mass_function_slope,
                half_mode_mass: s.wdm_mass_kev.map(MassFunction::half_mode_mass),
                suppression_exponent: s.wdm_suppression_exponent,
                mass_min: s.mass_min,
                mass_max: s.mass_max,
            },
            radial: RadialDistribution::new(
                s.einasto_alpha,
                s.einasto_r_minus2_over_r200 * s.host_r200,
                s.host_r200,
                s.radial_normalisation,
            ),
            density_scale: s.density_scale,
            profile: SubhaloProfile {
                kind: s.profile,
                scale_radius_at_1e8: s.scale_radius_at_1e8,
                scale_radius_factor: s.scale_radius_factor,
            },
            velocities: RelativeVelocityLaw {
                sigma: s.velocity_dispersion,
                star_speed: s.star_speed,
            },
            max_impact_parameter: s.max_impact_parameter,
        }
    }

    /// Every key with its resolved value as TOML (external units): what outputs record as
    /// `scenario`. Parsing it gives back this scenario.
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.resolved).expect("a resolved scenario always serialises to TOML")
    }

    /// Every key with its resolved value as JSON (external units; keys without a value, such as
    /// `wdm_mass_kev` for CDM, are `null`).
    pub fn resolved_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.resolved).expect("a resolved scenario always serialises to JSON")
    }

    /// A copy with the seed replaced (in `resolved` too, so outputs record the seed used).
    pub fn with_seed(&self, seed: u64) -> Scenario {
        let mut scenario = self.clone();
        scenario.seed = seed;
        scenario.resolved.seed = Some(seed);
        scenario
    }
}
