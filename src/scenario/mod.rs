//! Scenario files: TOML with unit-suffixed keys, `deny_unknown_fields`, every key defaulting to
//! the paper's fiducial model. `load`/`parse` turn a file into a validated [`Scenario`] in
//! internal units; only this module and the writers convert units.
//!
//! Layering: the scenario builds the physics objects (`halo()`, `bar()`, ...); physics modules
//! never import this one.

pub mod bounds;
pub mod ensemble;
pub mod error;
mod file;
pub mod flyby;
pub mod kick_response;
pub mod limits;
pub mod orbits;
mod overrides;
pub mod rare_events;
mod reading;
pub mod response_table;

pub use ensemble::EnsembleConfig;
pub use error::{KeyError, ScenarioError};
pub use file::{
    DEFAULT_SEED, FIDUCIAL_SOURCE, FIDUCIAL_TOML, HERNQUIST_SCALE_RADIUS_AT_1E8, MASS_RANGE,
    PLUMMER_SCALE_RADIUS_AT_1E8, RawBar, RawGalaxy, RawResonance, RawScenario, RawSubhaloes, parse,
};
pub use flyby::FlybyConfig;
pub use kick_response::KickResponseConfig;
pub use orbits::OrbitsConfig;
pub use overrides::{Override, parse_assignment};
pub use rare_events::RareEventsConfig;
pub use reading::{LoadedFile, MAX_SCENARIO_BYTES, load, load_measuring, loaded_files};

use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use crate::orbit::bar_fourier::bar_resonance;
use crate::orbit::{AnalyticBar3d, Bar3d, FerrersBar, FerrersError, HostGalaxy};
use crate::resonance::{Resonance, ResonanceError, ResonanceOrder};
use crate::subhalo::{
    KickFrame, MassFunction, ProfileKind, RadialDistribution, RadialNormalisation,
    RelativeVelocityLaw, SubhaloPopulation, SubhaloProfile,
};

/// `[subhaloes] response`: the impulse as it is, or scaled by the response measured from orbits
/// (`erasure kick-response`; the table is [`Scenario::response_table`]; docs/design.md 2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResponseModel {
    /// The paper: the straight-line impulse.
    Impulse,
    /// The impulse's contribution to D_II scaled by the measured response R(M, b, u).
    Calibrated,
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
    /// Ferrers bar (docs/design.md 2.6): mass M_sun, semi-major axis kpc, axis ratios b/a and c/a.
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
    pub response: ResponseModel,
}

/// A validated scenario in internal units, with the resolved file it came from.
///
/// Equality compares what the scenario is (every typed field, the resolved record, the source)
/// and not how its keys were written (`given`): an empty file and `scenarios/fiducial.toml`,
/// which writes every default out, are the same scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub seed: u64,
    pub galaxy: GalaxyConfig,
    pub bar: BarConfig,
    pub resonance: ResonanceConfig,
    pub subhaloes: SubhaloConfig,
    pub ensemble: EnsembleConfig,
    pub flyby: FlybyConfig,
    pub kick_response: KickResponseConfig,
    /// `[orbits]`, the orbit ensemble of `erasure orbits`.
    pub orbits: OrbitsConfig,
    /// `[rare_events]`, None when the file has no such section.
    pub rare_events: Option<RareEventsConfig>,
    /// With `[subhaloes] response = "calibrated"`, the response table measured for this
    /// scenario's host and where it came from (`response_table`); None with the impulse.
    pub response_table: Option<std::sync::Arc<response_table::LoadedTable>>,
    /// Every key with its resolved value, external units (what outputs record): the canonical
    /// record, every default filled; the typed fields above are derived from it by `resolve`.
    pub resolved: RawScenario,
    /// The keys as given (the file, then any [`Scenario::with_override`]), before defaults:
    /// what an override edits, so that defaults which follow other keys (v_* = v_c(r_res))
    /// follow the edited ones.
    pub given: RawScenario,
    /// Where it came from: a path, or "<embedded fiducial>".
    pub source: String,
}

impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        // Destructured so that a new field cannot be forgotten here.
        let Scenario {
            seed,
            galaxy,
            bar,
            resonance,
            subhaloes,
            ensemble,
            flyby,
            kick_response,
            orbits,
            rare_events,
            response_table,
            resolved,
            given: _,
            source,
        } = self;
        *seed == other.seed
            && *galaxy == other.galaxy
            && *bar == other.bar
            && *resonance == other.resonance
            && *subhaloes == other.subhaloes
            && *ensemble == other.ensemble
            && *flyby == other.flyby
            && *kick_response == other.kick_response
            && *orbits == other.orbits
            && *rare_events == other.rare_events
            && *response_table == other.response_table
            && *resolved == other.resolved
            && *source == other.source
    }
}

impl Scenario {
    /// The cored logarithmic halo of `[galaxy]`.
    pub fn halo(&self) -> CoredLogHalo {
        CoredLogHalo::new(self.galaxy.circular_velocity, self.galaxy.core_radius)
    }

    /// The analytic bar of `[bar]`, whatever `[bar] model` says (with `model = "ferrers"` the
    /// analytic model takes its resonance from [`Scenario::ferrers_bar`] instead; see
    /// [`Scenario::resonance`]).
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

    /// The Ferrers (n = 2) bar of the `[bar] ferrers_*` keys, rotating at Omega_p (built
    /// whatever `[bar] model` says, so commands can compare it with the analytic bar).
    pub fn ferrers_bar(&self) -> Result<FerrersBar, FerrersError> {
        let b = &self.bar;
        FerrersBar::new(
            b.ferrers_mass,
            b.ferrers_semi_major_axis,
            b.ferrers_axis_ratio_y,
            b.ferrers_axis_ratio_z,
            b.pattern_speed,
        )
    }

    /// The 3-D host Galaxy of `[bar] model`: the halo plus the analytic bar (with its vertical
    /// taper, if any) or the Ferrers bar.
    pub fn host_galaxy(&self) -> Result<HostGalaxy, FerrersError> {
        let bar = match self.bar.model {
            BarModel::Analytic => {
                Bar3d::Analytic(AnalyticBar3d::new(self.bar(), self.bar.vertical_taper))
            }
            BarModel::Ferrers => Bar3d::Ferrers(self.ferrers_bar()?),
        };
        Ok(HostGalaxy {
            halo: self.halo(),
            bar,
        })
    }

    /// The resonance of `[resonance]` in the bar of `[bar] model` (docs/design.md 2.6).
    ///
    /// - `model = "analytic"`: the paper's model, r_res the flat-curve form (eq. `eq:res_radius`),
    ///   epsilon = |Phi_b(r_res)| (eq. `eq:epsilon`), alpha from eq. `alpha`.
    /// - `model = "ferrers"`: r_res the root of n_phi Omega + n_r kappa = n_phi Omega_p in the
    ///   azimuthally averaged halo + Ferrers potential (so the bar's monopole moves it), epsilon the
    ///   m = 2 Fourier amplitude of the Ferrers potential in the plane at that radius
    ///   (`orbit::bar_fourier::bar_resonance`); alpha the flat-curve form with the halo's v_c at
    ///   r_res, an approximation that ignores the monopole's small change to the curve's slope.
    ///   Both `radius` and `radius_exact` are then that root. This costs a few milliseconds.
    ///
    /// Loading already checked that the resonance exists, so after `load`/`parse` this does not
    /// fail.
    pub fn resonance(&self) -> Result<Resonance, ResonanceError> {
        match self.bar.model {
            BarModel::Analytic => Resonance::new(self.order(), &self.halo(), &self.bar()),
            BarModel::Ferrers => {
                let order = self.order();
                if order.n_phi <= 0 {
                    return Err(ResonanceError::NonPositiveAzimuthalOrder(order.n_phi));
                }
                let no = |reason: String| ResonanceError::DoesNotExist {
                    n_r: order.n_r,
                    n_phi: order.n_phi,
                    pattern_speed: self.bar.pattern_speed,
                    reason,
                };
                let host = self.host_galaxy().map_err(|e| no(e.to_string()))?;
                bar_resonance(&host, order).ok_or_else(|| {
                    no(
                        "in the halo + Ferrers bar, n_phi Omega + n_r kappa never equals \
                        n_phi Omega_p between 0.2 and 5 times the flat-curve radius"
                            .to_string(),
                    )
                })
            }
        }
    }

    /// Where [`Scenario::resonance`] took r_res, epsilon and alpha from, in words (with the bar's
    /// parameters), for commands to print beside the numbers.
    pub fn resonance_provenance(&self) -> String {
        let b = &self.bar;
        match b.model {
            BarModel::Analytic => {
                let normalisation = match b.normalisation {
                    BarNormalisation::Corotation => "corotation",
                    BarNormalisation::AsPrinted => "as_printed",
                };
                format!(
                    "bar model \"analytic\" (A = {}, r_b = {} kpc, normalisation \"{normalisation}\"): \
                     r_res from the flat-curve form (v0/Omega_p)(1 + sqrt2 n_r/n_phi) (eq. res_radius), \
                     epsilon = |Phi_b(r_res)| of the analytic bar (eq. epsilon), alpha from eq. alpha",
                    b.strength, b.scale_length
                )
            }
            BarModel::Ferrers => format!(
                "bar model \"ferrers\" (Ferrers n = 2, M = {:.4e} M_sun, a = {} kpc, b/a = {}, \
                 c/a = {:.4}): r_res from the full potential (root of n_phi Omega + n_r kappa = \
                 n_phi Omega_p in the azimuthally averaged halo + Ferrers bar, monopole included), \
                 epsilon = |m = 2 Fourier amplitude of the Ferrers potential in the plane at r_res|, \
                 alpha from the flat-curve form of eq. alpha with the halo's v_c(r_res) (approximate: \
                 ignores the monopole's change to the rotation-curve slope)",
                b.ferrers_mass,
                b.ferrers_semi_major_axis,
                b.ferrers_axis_ratio_y,
                b.ferrers_axis_ratio_z
            ),
        }
    }

    /// A copy whose analytic model uses another bar: `[bar] model` and `normalisation`
    /// replaced (in `resolved` and `given` too), everything else kept (v_* included, even
    /// where it was a default). For the three-bar comparison, which is impulse: the copy is
    /// not loaded again, so its `response_table` stays the one chosen for this bar.
    pub fn with_bar(&self, model: BarModel, normalisation: BarNormalisation) -> Scenario {
        let mut scenario = self.clone();
        scenario.bar.model = model;
        scenario.bar.normalisation = normalisation;
        let given = scenario.given.bar.get_or_insert_with(Default::default);
        given.model = Some(
            match model {
                BarModel::Analytic => "analytic",
                BarModel::Ferrers => "ferrers",
            }
            .to_string(),
        );
        given.normalisation = Some(
            match normalisation {
                BarNormalisation::Corotation => "corotation",
                BarNormalisation::AsPrinted => "as_printed",
            }
            .to_string(),
        );
        if let Some(bar) = scenario.resolved.bar.as_mut() {
            bar.model = Some(
                match model {
                    BarModel::Analytic => "analytic",
                    BarModel::Ferrers => "ferrers",
                }
                .to_string(),
            );
            bar.normalisation = Some(
                match normalisation {
                    BarNormalisation::Corotation => "corotation",
                    BarNormalisation::AsPrinted => "as_printed",
                }
                .to_string(),
            );
        }
        scenario
    }

    /// A copy with the Ferrers bar's parameters replaced (in `resolved` and `given` too): mass M_sun,
    /// semi-major axis kpc, axis ratios b/a and c/a. For comparing a fitted Ferrers bar.
    pub fn with_ferrers(
        &self,
        mass: f64,
        semi_major_axis: f64,
        axis_ratio_y: f64,
        axis_ratio_z: f64,
    ) -> Scenario {
        let mut scenario = self.clone();
        let b = &mut scenario.bar;
        b.ferrers_mass = mass;
        b.ferrers_semi_major_axis = semi_major_axis;
        b.ferrers_axis_ratio_y = axis_ratio_y;
        b.ferrers_axis_ratio_z = axis_ratio_z;
        let given = scenario.given.bar.get_or_insert_with(Default::default);
        given.ferrers_mass_msun = Some(mass);
        given.ferrers_semi_major_axis_kpc = Some(semi_major_axis);
        given.ferrers_axis_ratio_y = Some(axis_ratio_y);
        given.ferrers_axis_ratio_z = Some(axis_ratio_z);
        if let Some(bar) = scenario.resolved.bar.as_mut() {
            bar.ferrers_mass_msun = Some(mass);
            bar.ferrers_semi_major_axis_kpc = Some(semi_major_axis);
            bar.ferrers_axis_ratio_y = Some(axis_ratio_y);
            bar.ferrers_axis_ratio_z = Some(axis_ratio_z);
        }
        scenario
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

    /// A copy with the seed replaced (in `resolved` and `given` too, so outputs record the seed
    /// used and later overrides keep it).
    pub fn with_seed(&self, seed: u64) -> Scenario {
        let mut scenario = self.clone();
        scenario.seed = seed;
        scenario.resolved.seed = Some(seed);
        scenario.given.seed = Some(seed);
        scenario
    }
}
