//! Validating scenario files (reading them is `reading`).
//!
//! Two steps: serde turns the TOML text into a [`RawScenario`] (every key
//! optional, unknown keys refused), then [`RawScenario::resolve`] checks every value and builds
//! the typed [`Scenario`] in internal units. Every error names the file, the key, the value and
//! what is allowed. The keys and their defaults (the paper's fiducial model) are listed in
//! docs/scenario_keys.md.
//!
//! The scenario's external units (kpc, km/s, km/s/kpc, M_sun) coincide with the internal ones, so
//! the `[galaxy]`, `[bar]`, `[resonance]` and `[subhaloes]` sections need no conversion; the time
//! keys of `[ensemble]` and `[flyby]` are converted by their owners' `resolve`.

use super::bounds;
use super::ensemble::RawEnsemble;
use super::error::{KeyError, ScenarioError, echoed, finite, non_negative, positive};
use super::flyby::RawFlyby;
use super::kick_response::RawKickResponse;
use super::orbits::RawOrbits;
use super::rare_events::RawRareEvents;
use super::{
    BarConfig, BarModel, GalaxyConfig, ResonanceConfig, ResponseModel, Scenario, SubhaloConfig,
};
use crate::galaxy::{AnalyticBar, BarNormalisation, CoredLogHalo};
use crate::resonance::{Resonance, ResonanceError, ResonanceOrder, flat_curve_radius};
use crate::subhalo::{KickFrame, ProfileKind, RadialNormalisation};
use serde::{Deserialize, Serialize};

/// Subhalo masses allowed, M_sun (see `resolve_subhaloes`).
pub const MASS_RANGE: (f64, f64) = (1e-6, 1e13);

/// Subhalo scale radii allowed, kpc (see `resolve_subhaloes`).
pub const SCALE_RADIUS_RANGE: (f64, f64) = (1e-12, 1e6);

/// The embedded fiducial scenario (the paper's CDM model), run when no file is given.
pub const FIDUCIAL_TOML: &str = include_str!("../../scenarios/fiducial.toml");

/// The `source` of the embedded fiducial scenario.
pub const FIDUCIAL_SOURCE: &str = "<embedded fiducial>";

/// The seed when the file gives none: a fixed, documented constant (never clock or entropy), so
/// two runs of the same file give the same bits.
pub const DEFAULT_SEED: u64 = 20_260_101;

/// Plummer r_s at 1e8 M_sun, kpc (paper eq. `eq:scale_radius`; Erkal et al. 2016).
pub const PLUMMER_SCALE_RADIUS_AT_1E8: f64 = 1.62;

/// Hernquist r_s at 1e8 M_sun, kpc (paper Appendix A; Erkal et al. 2016).
pub const HERNQUIST_SCALE_RADIUS_AT_1E8: f64 = 1.05;

/// The authors' simulation bar mass, 10^9.15 M_sun (docs/design.md 2.6), written out so that the
/// default and `scenarios/fiducial.toml` hold the same bits.
pub const FERRERS_MASS: f64 = 1.412_537_544_622_755_5e9;

/// The whole file as written, every section optional (external units, unit-suffixed keys).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    pub seed: Option<u64>,
    pub galaxy: Option<RawGalaxy>,
    pub bar: Option<RawBar>,
    pub resonance: Option<RawResonance>,
    pub subhaloes: Option<RawSubhaloes>,
    pub ensemble: Option<RawEnsemble>,
    pub flyby: Option<RawFlyby>,
    pub kick_response: Option<RawKickResponse>,
    pub orbits: Option<RawOrbits>,
    /// Absent unless given (no defaults fill it): an ordinary run's record has no such section.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rare_events: Option<RawRareEvents>,
}

/// `[galaxy]`: the cored logarithmic halo (paper eq. `logarithmic`).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGalaxy {
    /// v0, km/s (230).
    pub circular_velocity_km_s: Option<f64>,
    /// r_core, kpc (0.1).
    pub core_radius_kpc: Option<f64>,
}

/// `[bar]`: the analytic bar (paper eqs. `eq:bar_potential`, `bar_radial`; docs/design.md 2.1) and
/// the Ferrers bar of the test-particle runs (docs/design.md 2.6).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawBar {
    /// Omega_p, km/s/kpc (35).
    pub pattern_speed_km_s_kpc: Option<f64>,
    /// A (0.02).
    pub strength: Option<f64>,
    /// r_b, kpc (1.6).
    pub scale_length_kpc: Option<f64>,
    /// "corotation" (default) or "as_printed".
    pub normalisation: Option<String>,
    /// "analytic" (default) or "ferrers".
    pub model: Option<String>,
    /// M_sun (10^9.15).
    pub ferrers_mass_msun: Option<f64>,
    /// a, kpc (3.5).
    pub ferrers_semi_major_axis_kpc: Option<f64>,
    /// b/a (0.4).
    pub ferrers_axis_ratio_y: Option<f64>,
    /// c/a (1/3.5).
    pub ferrers_axis_ratio_z: Option<f64>,
    /// z_b, kpc (absent: untapered).
    pub vertical_taper_kpc: Option<f64>,
}

/// `[resonance]`: n_phi Omega + n_r kappa = n_phi Omega_p (paper eq. `res_condition_omega`).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawResonance {
    /// n_r (0: co-rotation).
    pub n_r: Option<i64>,
    /// n_phi (2).
    pub n_phi: Option<i64>,
}

/// `[subhaloes]`: profiles, mass function, radial distribution, velocities (paper
/// `sec:single_subhalo`, `sec:many_subhaloes`; docs/design.md 2.3-2.4).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubhaloes {
    /// "plummer" (default) or "hernquist".
    pub profile: Option<String>,
    /// r_8, kpc (1.62 Plummer, 1.05 Hernquist).
    pub scale_radius_at_1e8_kpc: Option<f64>,
    /// f_s (1.0).
    pub scale_radius_factor: Option<f64>,
    pub mass_min_msun: Option<f64>,
    pub mass_max_msun: Option<f64>,
    /// a0, per M_sun (3.26e-5).
    pub mass_function_amplitude_per_msun: Option<f64>,
    /// m0, M_sun (2.52e7; the paper prints 2.25e7, a transposition: docs/design.md 2.4).
    pub mass_function_pivot_msun: Option<f64>,
    /// alpha_DM (1.9).
    pub mass_function_slope: Option<f64>,
    /// m_WDM, keV (absent: CDM).
    pub wdm_mass_kev: Option<f64>,
    /// beta in S(M) = (1 + M_hm/M)^(-beta) (1.3).
    pub wdm_suppression_exponent: Option<f64>,
    /// Multiplies the local number density (1.0; the paper's 1/3, 1/6).
    pub density_scale: Option<f64>,
    /// sigma, km/s (200).
    pub velocity_dispersion_km_s: Option<f64>,
    /// v_*, km/s (default v_c(r_res)).
    pub star_speed_km_s: Option<f64>,
    /// b_max, kpc (210).
    pub max_impact_parameter_kpc: Option<f64>,
    /// r200, kpc (210).
    pub host_r200_kpc: Option<f64>,
    /// Einasto alpha of P(r) (0.678).
    pub einasto_alpha: Option<f64>,
    /// r_-2 / r200 (0.81).
    pub einasto_r_minus2_over_r200: Option<f64>,
    /// "within_r200" (default) or "all_space".
    pub radial_normalisation: Option<String>,
    /// "fixed_centre" (default) or "tidal".
    pub kick: Option<String>,
    /// "impulse" (default, the paper) or "calibrated" (the impulse scaled by the response
    /// measured from orbits, `erasure kick-response`; docs/design.md 2.7).
    pub response: Option<String>,
    /// The table file of the calibrated response (absent: the shipped table of the host;
    /// `scenario::response_table`). Absolute once loaded.
    pub response_table: Option<String>,
}

impl RawGalaxy {
    pub fn with_defaults(&self) -> RawGalaxy {
        RawGalaxy {
            circular_velocity_km_s: Some(self.circular_velocity_km_s.unwrap_or(230.0)),
            core_radius_kpc: Some(self.core_radius_kpc.unwrap_or(0.1)),
        }
    }
}

impl RawBar {
    pub fn with_defaults(&self) -> RawBar {
        RawBar {
            pattern_speed_km_s_kpc: Some(self.pattern_speed_km_s_kpc.unwrap_or(35.0)),
            strength: Some(self.strength.unwrap_or(0.02)),
            scale_length_kpc: Some(self.scale_length_kpc.unwrap_or(1.6)),
            normalisation: Some(
                self.normalisation
                    .clone()
                    .unwrap_or_else(|| "corotation".into()),
            ),
            model: Some(self.model.clone().unwrap_or_else(|| "analytic".into())),
            ferrers_mass_msun: Some(self.ferrers_mass_msun.unwrap_or(FERRERS_MASS)),
            ferrers_semi_major_axis_kpc: Some(self.ferrers_semi_major_axis_kpc.unwrap_or(3.5)),
            ferrers_axis_ratio_y: Some(self.ferrers_axis_ratio_y.unwrap_or(0.4)),
            ferrers_axis_ratio_z: Some(self.ferrers_axis_ratio_z.unwrap_or(1.0 / 3.5)),
            vertical_taper_kpc: self.vertical_taper_kpc,
        }
    }
}

impl RawResonance {
    pub fn with_defaults(&self) -> RawResonance {
        RawResonance {
            n_r: Some(self.n_r.unwrap_or(0)),
            n_phi: Some(self.n_phi.unwrap_or(2)),
        }
    }
}

impl RawSubhaloes {
    /// Fill the defaults. `star_speed` is the default for `star_speed_km_s` (v_c(r_res), which
    /// depends on the other sections; None leaves the key unset).
    pub fn with_defaults(&self, star_speed: Option<f64>) -> RawSubhaloes {
        let profile = self.profile.clone().unwrap_or_else(|| "plummer".into());
        let r8 = if profile == "hernquist" {
            HERNQUIST_SCALE_RADIUS_AT_1E8
        } else {
            PLUMMER_SCALE_RADIUS_AT_1E8
        };
        RawSubhaloes {
            profile: Some(profile),
            scale_radius_at_1e8_kpc: Some(self.scale_radius_at_1e8_kpc.unwrap_or(r8)),
            scale_radius_factor: Some(self.scale_radius_factor.unwrap_or(1.0)),
            mass_min_msun: Some(self.mass_min_msun.unwrap_or(1e5)),
            mass_max_msun: Some(self.mass_max_msun.unwrap_or(1e10)),
            mass_function_amplitude_per_msun: Some(
                self.mass_function_amplitude_per_msun.unwrap_or(3.26e-5),
            ),
            mass_function_pivot_msun: Some(self.mass_function_pivot_msun.unwrap_or(2.52e7)),
            mass_function_slope: Some(self.mass_function_slope.unwrap_or(1.9)),
            wdm_mass_kev: self.wdm_mass_kev,
            wdm_suppression_exponent: Some(self.wdm_suppression_exponent.unwrap_or(1.3)),
            density_scale: Some(self.density_scale.unwrap_or(1.0)),
            velocity_dispersion_km_s: Some(self.velocity_dispersion_km_s.unwrap_or(200.0)),
            star_speed_km_s: self.star_speed_km_s.or(star_speed),
            max_impact_parameter_kpc: Some(self.max_impact_parameter_kpc.unwrap_or(210.0)),
            host_r200_kpc: Some(self.host_r200_kpc.unwrap_or(210.0)),
            einasto_alpha: Some(self.einasto_alpha.unwrap_or(0.678)),
            einasto_r_minus2_over_r200: Some(self.einasto_r_minus2_over_r200.unwrap_or(0.81)),
            radial_normalisation: Some(
                self.radial_normalisation
                    .clone()
                    .unwrap_or_else(|| "within_r200".into()),
            ),
            kick: Some(self.kick.clone().unwrap_or_else(|| "fixed_centre".into())),
            response: Some(self.response.clone().unwrap_or_else(|| "impulse".into())),
            response_table: self.response_table.clone(),
        }
    }
}

impl RawScenario {
    /// Every key filled with its default (the paper's fiducial model): what `resolve` validates
    /// and what outputs record as the scenario. `star_speed_km_s` defaults to v_c(r_res) with
    /// r_res the flat-curve resonance radius (eq. `eq:res_radius`); it stays unset only when the
    /// other sections place no resonance (then `resolve` reports that).
    pub fn with_defaults(&self) -> RawScenario {
        let galaxy = self.galaxy.clone().unwrap_or_default().with_defaults();
        let bar = self.bar.clone().unwrap_or_default().with_defaults();
        let resonance = self.resonance.clone().unwrap_or_default().with_defaults();
        let star_speed = default_star_speed(&galaxy, &bar, &resonance);
        let subhaloes = self
            .subhaloes
            .clone()
            .unwrap_or_default()
            .with_defaults(star_speed);
        let rare_events = self
            .rare_events
            .as_ref()
            .map(|r| r.with_defaults(subhaloes.mass_max_msun));
        RawScenario {
            seed: Some(self.seed.unwrap_or(DEFAULT_SEED)),
            galaxy: Some(galaxy),
            bar: Some(bar),
            resonance: Some(resonance),
            subhaloes: Some(subhaloes),
            ensemble: Some(self.ensemble.clone().unwrap_or_default().with_defaults()),
            flyby: Some(self.flyby.clone().unwrap_or_default().with_defaults()),
            kick_response: Some(
                self.kick_response
                    .clone()
                    .unwrap_or_default()
                    .with_defaults(),
            ),
            orbits: Some(self.orbits.clone().unwrap_or_default().with_defaults()),
            rare_events,
        }
    }

    /// Validate every key and build the scenario (internal units). `source` names the file in
    /// the scenario (errors are wrapped with it by [`parse`]).
    pub fn resolve(&self, source: &str) -> Result<Scenario, KeyError> {
        let d = self.with_defaults();
        // with_defaults filled every section; `unwrap_or_default` only avoids a panic path.
        let g = d.galaxy.clone().unwrap_or_default();
        let b = d.bar.clone().unwrap_or_default();
        let r = d.resonance.clone().unwrap_or_default();
        let s = d.subhaloes.clone().unwrap_or_default();

        let galaxy = GalaxyConfig {
            circular_velocity: bounds::speed(
                "galaxy.circular_velocity_km_s",
                num(g.circular_velocity_km_s),
                true,
            )?,
            // r_core = 0 is the singular isothermal sphere, where the flat-curve formulas are exact.
            core_radius: non_negative("galaxy.core_radius_kpc", num(g.core_radius_kpc))?,
        };
        let bar = resolve_bar(&b)?;
        let resonance = resolve_resonance(&r, &galaxy, &bar)?;
        let subhaloes = resolve_subhaloes(&s)?;
        let ensemble = d
            .ensemble
            .clone()
            .unwrap_or_default()
            .with_defaults()
            .resolve()?;
        let flyby = d
            .flyby
            .clone()
            .unwrap_or_default()
            .with_defaults()
            .resolve()?;
        let kick_response = d
            .kick_response
            .clone()
            .unwrap_or_default()
            .with_defaults()
            .resolve()?;
        let orbits = d.orbits.clone().unwrap_or_default().resolve()?;
        let rare_events = d
            .rare_events
            .as_ref()
            .map(|r| r.resolve(&subhaloes))
            .transpose()?;
        let mut scenario = Scenario {
            seed: d.seed.unwrap_or(DEFAULT_SEED),
            galaxy,
            bar,
            resonance,
            subhaloes,
            ensemble,
            flyby,
            kick_response,
            orbits,
            rare_events,
            response_table: None,
            resolved: d,
            given: self.clone(),
            source: source.to_string(),
        };
        // With a Ferrers bar the resonance is placed in the full potential: check
        // that it exists there too, so `resonance()` cannot fail after loading.
        if scenario.bar.model == BarModel::Ferrers
            && let Err(e) = scenario.resonance()
        {
            return Err(KeyError::new(
                "bar.model",
                "\"ferrers\"",
                format!(
                    "\"analytic\", or \"ferrers\" with bar.ferrers_* keys whose bar places the \
                     resonance (n_r = {}, n_phi = {}); this one does not: {e}",
                    scenario.resonance.n_r, scenario.resonance.n_phi
                ),
            ));
        }
        // The calibrated response's table, measured for this host (before the work bound,
        // which builds the hybrid's split from it).
        scenario.response_table = super::response_table::choose(&scenario)?;
        // The hybrid sampler's calibrated split (`montecarlo::hybrid`, "Calibrated response")
        // is built for fixed-centre kicks only; and a [rare_events] class is checked against
        // the uncalibrated split (`rare_events::check_sampler`), so that pair is refused too.
        if scenario.subhaloes.response == super::ResponseModel::Calibrated
            && matches!(
                scenario.ensemble.sampler,
                crate::montecarlo::hybrid::SamplerChoice::Hybrid { .. }
            )
        {
            if scenario.subhaloes.kick == KickFrame::GalacticCentre {
                return Err(KeyError::new(
                    "ensemble.sampler",
                    "\"hybrid\"",
                    "\"exact\" with subhaloes.response = \"calibrated\" and subhaloes.kick = \
                     \"tidal\" (the hybrid's calibrated weak sums are computed for \
                     subhaloes.kick = \"fixed_centre\" only)",
                ));
            }
            if scenario.rare_events.is_some() {
                return Err(KeyError::new(
                    "ensemble.sampler",
                    "\"hybrid\"",
                    "\"exact\" with subhaloes.response = \"calibrated\" and [rare_events] (the \
                     check that the rare class lies in the hybrid's strong set knows only the \
                     impulse's split)",
                ));
            }
        }
        // Quantities derived from several keys, and the work and memory asked for.
        super::limits::check_derived(&scenario)?;
        super::limits::check_size(&scenario)?;
        // A [rare_events] class must lie in the hybrid's strong set.
        super::rare_events::check_sampler(&scenario)?;
        Ok(scenario)
    }
}

/// The value `with_defaults` put there (NaN only if a section was not filled, which fails
/// validation loudly rather than silently).
fn num(value: Option<f64>) -> f64 {
    value.unwrap_or(f64::NAN)
}

fn text(value: &Option<String>) -> &str {
    value.as_deref().unwrap_or_default()
}

/// v_c(r_res) at the flat-curve resonance radius, km/s, when the keys place one.
fn default_star_speed(galaxy: &RawGalaxy, bar: &RawBar, resonance: &RawResonance) -> Option<f64> {
    let (v0, r_core) = (
        num(galaxy.circular_velocity_km_s),
        num(galaxy.core_radius_kpc),
    );
    let pattern_speed = num(bar.pattern_speed_km_s_kpc);
    let (n_r, n_phi) = (resonance.n_r?, resonance.n_phi?);
    let order = ResonanceOrder {
        n_r: i32::try_from(n_r).ok()?,
        n_phi: i32::try_from(n_phi).ok()?,
    };
    if order.n_phi <= 0 || !(v0 > 0.0 && pattern_speed > 0.0 && r_core >= 0.0) {
        return None;
    }
    let radius = flat_curve_radius(order, v0, pattern_speed);
    let v_c = CoredLogHalo::new(v0, r_core).circular_velocity(radius);
    (radius > 0.0 && v_c.is_finite() && v_c > 0.0).then_some(v_c)
}

fn resolve_bar(b: &RawBar) -> Result<BarConfig, KeyError> {
    let normalisation = match text(&b.normalisation) {
        "corotation" => BarNormalisation::Corotation,
        "as_printed" => BarNormalisation::AsPrinted,
        other => {
            return Err(KeyError::new(
                "bar.normalisation",
                format!("{other:?}"),
                "\"corotation\" or \"as_printed\"",
            ));
        }
    };
    let model = match text(&b.model) {
        "analytic" => BarModel::Analytic,
        "ferrers" => BarModel::Ferrers,
        other => {
            return Err(KeyError::new(
                "bar.model",
                format!("{other:?}"),
                "\"analytic\" or \"ferrers\"",
            ));
        }
    };
    let strength = num(b.strength);
    // A is a perturbation: the bar's azimuthal force over the halo's radial force at r_CR.
    if !(bounds::BAR_STRENGTH_MIN..1.0).contains(&strength) {
        return Err(KeyError::new(
            "bar.strength",
            strength,
            format!(
                "a finite number in [{:e}, 1) (A: bar azimuthal force / halo radial force at \
                 co-rotation; physical lower bound: tau_lib grows as A^(-1/2), to 124 Gyr at \
                 1e-6)",
                bounds::BAR_STRENGTH_MIN
            ),
        ));
    }
    let axis_y = num(b.ferrers_axis_ratio_y);
    let axis_z = num(b.ferrers_axis_ratio_z);
    // The triaxial Ferrers formulas (Pfenniger 1984) need a > b > c; c/a >= 0.01 is
    // physical and keeps the shell quadrature accurate (`bounds::FERRERS_AXIS_RATIO_MIN`).
    let q_min = bounds::FERRERS_AXIS_RATIO_MIN;
    if !(axis_y.is_finite() && axis_y > q_min && axis_y < 1.0) {
        return Err(KeyError::new(
            "bar.ferrers_axis_ratio_y",
            axis_y,
            format!("a number in ({q_min}, 1) (b/a, with a > b > c and c/a >= {q_min})"),
        ));
    }
    if !(axis_z.is_finite() && axis_z >= q_min && axis_z < axis_y) {
        return Err(KeyError::new(
            "bar.ferrers_axis_ratio_z",
            axis_z,
            format!(
                "a number in [{q_min}, bar.ferrers_axis_ratio_y = {axis_y}) (c/a, with a > b > c; \
                 physical: bars are 0.1-0.5 times as thick as long)"
            ),
        ));
    }
    let vertical_taper = match b.vertical_taper_kpc {
        None => None,
        Some(z_b) => Some(bounds::within(
            "bar.vertical_taper_kpc",
            z_b,
            bounds::VERTICAL_TAPER_RANGE,
            " kpc",
            "physical: a bar's vertical scale is 0.1-1 kpc",
        )?),
    };
    Ok(BarConfig {
        pattern_speed: positive("bar.pattern_speed_km_s_kpc", num(b.pattern_speed_km_s_kpc))?,
        strength,
        scale_length: positive("bar.scale_length_kpc", num(b.scale_length_kpc))?,
        normalisation,
        model,
        ferrers_mass: bounds::within(
            "bar.ferrers_mass_msun",
            num(b.ferrers_mass_msun),
            bounds::FERRERS_MASS_RANGE,
            " M_sun",
            "physical: bars are ~1e7-1e11 M_sun; from a vanishing bar to above a whole Milky Way",
        )?,
        ferrers_semi_major_axis: bounds::within(
            "bar.ferrers_semi_major_axis_kpc",
            num(b.ferrers_semi_major_axis_kpc),
            bounds::FERRERS_AXIS_RANGE,
            " kpc",
            "physical: nuclear bars are ~0.1 kpc, the longest ~20 kpc",
        )?,
        ferrers_axis_ratio_y: axis_y,
        ferrers_axis_ratio_z: axis_z,
        vertical_taper,
    })
}

fn resolve_resonance(
    r: &RawResonance,
    galaxy: &GalaxyConfig,
    bar: &BarConfig,
) -> Result<ResonanceConfig, KeyError> {
    let n_phi_raw = r.n_phi.unwrap_or(2);
    let n_phi = i32::try_from(n_phi_raw)
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| {
            KeyError::new(
                "resonance.n_phi",
                n_phi_raw,
                format!("an integer in [1, {}]", i32::MAX),
            )
        })?;
    let n_r_raw = r.n_r.unwrap_or(0);
    let n_r = i32::try_from(n_r_raw).map_err(|_| {
        KeyError::new(
            "resonance.n_r",
            n_r_raw,
            format!("an integer in [{}, {}]", i32::MIN, i32::MAX),
        )
    })?;
    let order = ResonanceOrder { n_r, n_phi };
    let halo = CoredLogHalo::new(galaxy.circular_velocity, galaxy.core_radius);
    let analytic = AnalyticBar::new(
        bar.strength,
        bar.scale_length,
        bar.pattern_speed,
        bar.normalisation,
        &halo,
    );
    match Resonance::new(order, &halo, &analytic) {
        Ok(_) => Ok(ResonanceConfig { n_r, n_phi }),
        Err(ResonanceError::NonPositiveAzimuthalOrder(n)) => {
            Err(KeyError::new("resonance.n_phi", n, "an integer >= 1"))
        }
        Err(ResonanceError::DoesNotExist { reason, .. }) => Err(KeyError::new(
            "resonance.n_r",
            n_r,
            format!(
                "an n_r whose resonance (with n_phi = {n_phi}) exists for \
                 bar.pattern_speed_km_s_kpc = {}, galaxy.circular_velocity_km_s = {} and \
                 galaxy.core_radius_kpc = {}; this one does not: {reason}",
                echoed(&bar.pattern_speed.to_string()),
                echoed(&galaxy.circular_velocity.to_string()),
                echoed(&galaxy.core_radius.to_string())
            ),
        )),
    }
}

fn resolve_subhaloes(s: &RawSubhaloes) -> Result<SubhaloConfig, KeyError> {
    let profile = match text(&s.profile) {
        "plummer" => ProfileKind::Plummer,
        "hernquist" => ProfileKind::Hernquist,
        other => {
            return Err(KeyError::new(
                "subhaloes.profile",
                format!("{other:?}"),
                "\"plummer\" or \"hernquist\"",
            ));
        }
    };
    let radial_normalisation = match text(&s.radial_normalisation) {
        "within_r200" => RadialNormalisation::WithinR200,
        "all_space" => RadialNormalisation::AllSpace,
        other => {
            return Err(KeyError::new(
                "subhaloes.radial_normalisation",
                format!("{other:?}"),
                "\"within_r200\" or \"all_space\"",
            ));
        }
    };
    let kick = KickFrame::from_kick_str(text(&s.kick)).ok_or_else(|| {
        KeyError::new(
            "subhaloes.kick",
            format!("{:?}", text(&s.kick)),
            "\"fixed_centre\" or \"tidal\"",
        )
    })?;
    let response = match text(&s.response) {
        "impulse" => ResponseModel::Impulse,
        "calibrated" => ResponseModel::Calibrated,
        other => {
            return Err(KeyError::new(
                "subhaloes.response",
                format!("{other:?}"),
                "\"impulse\" or \"calibrated\"",
            ));
        }
    };
    let mass_min = positive("subhaloes.mass_min_msun", num(s.mass_min_msun))?;
    let mass_max = positive("subhaloes.mass_max_msun", num(s.mass_max_msun))?;
    // From Earth-mass microhaloes (1e-6 M_sun) to above the host halo (~1e12 M_sun): outside
    // this the mass integrals' M^2 and (M/m0)^-alpha_DM leave double precision, and their
    // panel counts (per decade) grow without bound.
    for (key, m) in [
        ("subhaloes.mass_min_msun", mass_min),
        ("subhaloes.mass_max_msun", mass_max),
    ] {
        if !(MASS_RANGE.0..=MASS_RANGE.1).contains(&m) {
            return Err(KeyError::new(
                key,
                m,
                format!(
                    "a mass in [{:e}, {:e}] M_sun (Earth-mass microhaloes to above the host halo)",
                    MASS_RANGE.0, MASS_RANGE.1
                ),
            ));
        }
    }
    if mass_min >= mass_max {
        return Err(KeyError::new(
            "subhaloes.mass_min_msun",
            mass_min,
            format!("a mass below subhaloes.mass_max_msun = {mass_max}"),
        ));
    }
    let wdm_mass_kev = match s.wdm_mass_kev {
        None => None,
        Some(m) => Some(positive("subhaloes.wdm_mass_kev", m)?),
    };
    let star_speed = match s.star_speed_km_s {
        Some(v) => bounds::speed("subhaloes.star_speed_km_s", v, true)?,
        None => {
            return Err(KeyError::new(
                "subhaloes.star_speed_km_s",
                "(unset)",
                "a finite number > 0 (no default: the other sections place no resonance)",
            ));
        }
    };
    let scale_radius_at_1e8 = positive(
        "subhaloes.scale_radius_at_1e8_kpc",
        num(s.scale_radius_at_1e8_kpc),
    )?;
    let scale_radius_factor =
        positive("subhaloes.scale_radius_factor", num(s.scale_radius_factor))?;
    // r_s(M) = r_8 (M/1e8)^(1/2) f_s at both ends of the mass range, within [1e-12, 1e6] kpc
    // (0.2 AU to 1 Mpc): the impact integrals take ln(b_max/r_s) (and r_s^2) in double
    // precision, and the tidal quadrature's panels grow with ln(b_max/r_s).
    for m in [mass_min, mass_max] {
        let r_s = scale_radius_at_1e8 * (m / 1e8).sqrt() * scale_radius_factor;
        if !(SCALE_RADIUS_RANGE.0..=SCALE_RADIUS_RANGE.1).contains(&r_s) {
            return Err(KeyError::new(
                "subhaloes.scale_radius_factor",
                scale_radius_factor,
                format!(
                    "a factor f_s for which r_s(M) = subhaloes.scale_radius_at_1e8_kpc ({scale_radius_at_1e8:e}) x (M/1e8)^(1/2) x f_s lies in [{:e}, {:e}] kpc over the mass range; at M = {m:e} M_sun it is {r_s:e} kpc",
                    SCALE_RADIUS_RANGE.0, SCALE_RADIUS_RANGE.1
                ),
            ));
        }
    }
    Ok(SubhaloConfig {
        profile,
        scale_radius_at_1e8,
        scale_radius_factor,
        mass_min,
        mass_max,
        mass_function_amplitude: positive(
            "subhaloes.mass_function_amplitude_per_msun",
            num(s.mass_function_amplitude_per_msun),
        )?,
        mass_function_pivot: positive(
            "subhaloes.mass_function_pivot_msun",
            num(s.mass_function_pivot_msun),
        )?,
        mass_function_slope: finite("subhaloes.mass_function_slope", num(s.mass_function_slope))?,
        wdm_mass_kev,
        wdm_suppression_exponent: non_negative(
            "subhaloes.wdm_suppression_exponent",
            num(s.wdm_suppression_exponent),
        )?,
        density_scale: positive("subhaloes.density_scale", num(s.density_scale))?,
        velocity_dispersion: bounds::speed(
            "subhaloes.velocity_dispersion_km_s",
            num(s.velocity_dispersion_km_s),
            true,
        )?,
        star_speed,
        max_impact_parameter: positive(
            "subhaloes.max_impact_parameter_kpc",
            num(s.max_impact_parameter_kpc),
        )?,
        host_r200: bounds::within(
            "subhaloes.host_r200_kpc",
            num(s.host_r200_kpc),
            bounds::HOST_R200_RANGE,
            " kpc",
            "physical: from a dwarf galaxy's ~30 kpc to a galaxy cluster's ~2 Mpc",
        )?,
        einasto_alpha: bounds::within(
            "subhaloes.einasto_alpha",
            num(s.einasto_alpha),
            bounds::EINASTO_ALPHA_RANGE,
            "",
            "physical: measured shapes are 0.1-1; numerical: Gamma(3/alpha) overflows below 0.0175",
        )?,
        einasto_r_minus2_over_r200: bounds::within(
            "subhaloes.einasto_r_minus2_over_r200",
            num(s.einasto_r_minus2_over_r200),
            bounds::EINASTO_R_MINUS2_RANGE,
            "",
            "physical: 1/c, measured concentrations are ~1-30",
        )?,
        radial_normalisation,
        kick,
        response,
    })
}

/// Parse and validate scenario `text`; `source` (a path, or "<embedded fiducial>") names it in
/// errors and in the scenario. A relative `subhaloes.response_table` is taken from the working
/// directory (as `--set` gives it; a file's own is taken from its directory by [`load`]).
///
/// [`load`]: super::load
pub fn parse(text: &str, source: &str) -> Result<Scenario, ScenarioError> {
    parse_in(text, source, None, false)
}

/// [`parse`] with relative paths in `text` taken from the directory `base` (None: the working
/// directory); with `measuring`, `[subhaloes] response` and `response_table` set aside
/// ([`load_measuring`]).
///
/// [`load_measuring`]: super::load_measuring
pub(super) fn parse_in(
    text: &str,
    source: &str,
    base: Option<&std::path::Path>,
    measuring: bool,
) -> Result<Scenario, ScenarioError> {
    let mut raw: RawScenario = toml::from_str(text).map_err(|error| ScenarioError::Parse {
        file: source.to_string(),
        message: super::reading::describe_toml_error(&error, text),
    })?;
    if measuring && let Some(s) = raw.subhaloes.as_mut() {
        s.response = None;
        s.response_table = None;
    }
    let invalid = |error| ScenarioError::Invalid {
        file: source.to_string(),
        error,
    };
    super::response_table::anchor(&mut raw, base).map_err(invalid)?;
    raw.resolve(source).map_err(invalid)
}
