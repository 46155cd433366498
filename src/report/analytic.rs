//! [`analytic`]: every analytic number of the paper's model for one scenario, as one
//! serialisable [`AnalyticReport`] in external units (the `erasure analytic --json` object; the
//! text table of `output::table::analytic_text` renders the same struct).
//!
//! Everything here is the paper's analytic diffusion model (`sec:many_subhaloes`): impulse
//! approximation, straight-line encounters, the Galactic centre held fixed (`kick =
//! "fixed_centre"`), and D_II from `diffusion::diffusion_coefficient` with the full B(M). The
//! resonance (r_res, epsilon, alpha) comes from the bar of `[bar] model`
//! ([`Scenario::resonance`], which says where in [`Scenario::resonance_provenance`]).
//!
//! docs/design.md 2.6: the three bars (analytic with `corotation` normalisation, analytic
//! `as_printed`, the Ferrers bar of the `ferrers_*` keys) and the Ferrers bar fitted to the
//! analytic one are not the same bar, and the paper's conclusions hinge on which is used, so
//! [`bar_comparison`] puts epsilon, Delta I_half, tau_lib and t_diff of each side by side
//! (JSON key `bars`). Every bar's resonance is placed by one definition, [`Scenario::resonance`]
//! of the scenario with that bar (`erasure ferrers-fit` uses the same, `report::bar::bar_resonance`).
//!
//! The key finding is data: [`erasure_mass`], the upper subhalo mass at which t_diff(<M) falls to
//! the bar age (JSON `erasure_mass_msun`), one bracketed root used by the text table and the
//! validation report alike.

use super::bar::{ResonanceBlock, bar_resonance, normalisation_name};
use super::paper::{BAR_AGE_GYR, TABLE1_RESONANCES};
use super::{ReportError, finite};
use crate::diffusion::calibrated::calibrated_diffusion_coefficient;
use crate::diffusion::impact_bands::{self, BandShare};
use crate::diffusion::tidal::{TidalQuadrature, diffusion_coefficient as by_quadrature};
use crate::diffusion::{
    diffusion_coefficient, diffusion_strength, diffusion_time, rms_action_change,
};
use crate::galaxy::BarNormalisation;
use crate::math::roots::bisect;
use crate::resonance::{Resonance, ResonanceError, ResonanceOrder};
use crate::scenario::ResponseModel;
use crate::scenario::response_table::TableSource;
use crate::scenario::{BarModel, RawScenario, Scenario};
use crate::subhalo::KickFrame;
use crate::subhalo::{MassFunction, ProfileKind, RadialNormalisation, SubhaloPopulation};
use crate::units;
use serde::Serialize;

/// The lowest upper mass of the cumulative table, M_sun (the paper's figures start there).
pub const CUMULATIVE_MASS_START: f64 = 1e6;

/// The subhalo mass up to which the comparison's first t_diff column counts, M_sun (the
/// paper's statements are about subhaloes above and below 1e8 M_sun, `sec:discussion`).
pub const COMPARISON_MASS: f64 = 1e8;

/// Everything `erasure analytic` reports, external units (the key set is part of the
/// program's interface: JSON keys are the field names).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalyticReport {
    /// The resolved scenario, every key with its value (external units).
    pub scenario: RawScenario,
    /// Where the scenario came from: a path, or `"<embedded fiducial>"`.
    pub scenario_source: String,
    /// The model's choices in words (bar, subhaloes, velocities, resonance, approximations).
    pub description: Vec<String>,
    pub resonance: ResonanceBlock,
    pub half_width_ratios: Vec<HalfWidthRatio>,
    pub population: PopulationBlock,
    /// One point per half decade in the upper mass, from 1e6 M_sun (or the first half decade
    /// above mass_min) to mass_max (appended if it is not on a half decade).
    pub cumulative: Vec<CumulativePoint>,
    /// t_age of `sec:discussion`, Gyr: what t_diff is compared with.
    pub bar_age_gyr: f64,
    /// The upper mass M at which t_diff(<M) equals `bar_age_gyr` ([`erasure_mass`]); None (JSON
    /// null) when t_diff stays above the bar age up to mass_max.
    pub erasure_mass_msun: Option<f64>,
    /// The three bars (and the fitted Ferrers bar) side by side, docs/design.md 2.6.
    pub bars: Vec<BarRow>,
    /// D_II with the tidal kick (docs/design.md 2.4), over the whole mass range.
    pub tidal: TidalBlock,
    /// Where D_II(<mass_max) comes from: its share by impact-parameter band [0, r_res],
    /// [r_res, 10], [10, 50], [50, b_max] kpc, fixed-centre (closed form) and tidal (quadrature),
    /// each normalised by its own model's total (`diffusion::impact_bands`, docs/design.md 2.7).
    pub d_ii_share_by_impact_parameter: Vec<BandShare>,
    /// With `[subhaloes] response = "calibrated"`, the table the cumulative D_II is calibrated
    /// by: shipped or a file, its path, and the git commit and seed it was measured with; None
    /// (JSON null) with the impulse.
    pub response_table: Option<TableSource>,
}

/// One row of Table `tab:resonances`: Delta I_half of a resonance over that of co-rotation, for
/// the scenario's halo and analytic bar (the ratio does not depend on the bar normalisation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HalfWidthRatio {
    /// "CR", "OLR", "1:1", "3:2".
    pub resonance: &'static str,
    pub n_r: i32,
    pub n_phi: i32,
    /// Flat-curve resonance radius, kpc.
    pub radius_kpc: f64,
    /// Delta I_half / Delta I_half(CR).
    pub ratio: f64,
}

/// What a star at r_res sees of the subhalo population.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PopulationBlock {
    /// N_loc(r_res) over the mass range, with S(M) and density_scale, kpc^-3.
    pub local_density_per_kpc3: f64,
    /// P(r_res), kpc^-3.
    pub radial_density_per_kpc3: f64,
    /// V = integral lambda f/u du, s/km.
    pub velocity_integral_s_per_km: f64,
    /// `<u>`, km/s.
    pub mean_relative_speed_km_s: f64,
    /// Gamma = N_loc `<u>` pi b_max^2 per star, per Myr.
    pub encounter_rate_per_myr: f64,
    /// B(1e8 M_sun), the full impact-parameter integral (dimensionless).
    pub impact_integral_at_1e8: f64,
    /// The mass range counted, M_sun.
    pub mass_min_msun: f64,
    pub mass_max_msun: f64,
}

/// D_II and what follows from it, counting subhaloes from mass_min up to `mass_max_msun`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CumulativePoint {
    pub mass_max_msun: f64,
    /// D_II(<M), kpc^2 (km/s)^2 per Gyr.
    pub d_ii_kpc2_km2_s2_per_gyr: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D_II), Gyr (None where D_II vanishes).
    pub t_diff_gyr: Option<f64>,
    /// Delta = (4/pi) tau_lib / t_diff (eq. `Delta`).
    pub delta: Option<f64>,
    /// Delta I_rms(8 Gyr) = sqrt(2 D_II 8 Gyr), kpc km/s.
    pub delta_i_rms_8gyr_kpc_km_s: f64,
}

/// The tidal D_II (`kick = "tidal"`: the star's impulse minus the Galactic centre's from the
/// same straight line), a numerical integral over the encounter distribution
/// (`diffusion::tidal`, standard quadrature), beside the fixed-centre D_II, over
/// [mass_min, mass_max]. Its accuracy is shown by the same quadrature run on the fixed-centre
/// kick, whose closed form is known: `quadrature_relative_check` is their relative difference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TidalBlock {
    pub mass_max_msun: f64,
    /// kpc^2 (km/s)^2 per Gyr.
    pub d_ii_kpc2_km2_s2_per_gyr: f64,
    /// |quadrature(fixed centre) / closed form - 1|.
    pub quadrature_relative_check: f64,
    /// The fixed-centre D_II over the same range (closed form, eq. `eq:diffusion`), same unit.
    pub d_ii_fixed_centre_kpc2_km2_s2_per_gyr: f64,
    /// t_diff with the tidal D_II, Gyr.
    pub t_diff_gyr: Option<f64>,
}

/// Which bar a row of [`bar_comparison`] is (JSON: the snake_case name).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BarKind {
    /// The analytic bar, `normalisation = "corotation"` (docs/design.md 2.1, the consistent one).
    AnalyticCorotation,
    /// The analytic bar, `normalisation = "as_printed"` (the paper's eq. bar_radial literally).
    AnalyticAsPrinted,
    /// The Ferrers bar of the scenario's `ferrers_*` keys (the authors' simulation bar by default).
    Ferrers,
    /// The Ferrers bar fitted to the scenario's analytic bar along the major axis, exactly as
    /// `erasure ferrers-fit` does with its default options.
    FerrersFitted,
}

/// One row of the bar comparison, external units; the numbers are None (null) when the bar
/// places no such resonance, and `unavailable` says why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BarRow {
    pub bar: BarKind,
    /// Whether this is the bar the scenario's own analytic model uses.
    pub scenario_bar: bool,
    /// Where r_res and epsilon came from ([`Scenario::resonance_provenance`] of that bar).
    pub provenance: String,
    pub ferrers_mass_msun: Option<f64>,
    pub ferrers_semi_major_axis_kpc: Option<f64>,
    pub ferrers_axis_ratio_y: Option<f64>,
    pub ferrers_axis_ratio_z: Option<f64>,
    /// rms(F_Ferrers - F_analytic)/rms(F_analytic) along the major axis, fitted row only.
    pub fit_relative_rms_residual: Option<f64>,
    /// The normalisation of the analytic bar the fitted row was fitted to (the scenario's).
    pub fitted_to_normalisation: Option<&'static str>,
    pub radius_kpc: Option<f64>,
    /// The halo's v_c at r_res (what alpha uses; a Ferrers monopole is not in it), km/s.
    pub circular_velocity_km_s: Option<f64>,
    pub alpha_per_kpc2: Option<f64>,
    pub epsilon_km2_s2: Option<f64>,
    pub half_width_kpc_km_s: Option<f64>,
    pub libration_period_gyr: Option<f64>,
    pub mass_max_msun: f64,
    /// D_II(<mass_max), kpc^2 (km/s)^2 per Gyr.
    pub d_ii_kpc2_km2_s2_per_gyr: Option<f64>,
    /// t_diff counting subhaloes up to min(1e8 M_sun, mass_max), Gyr.
    pub t_diff_below_1e8_msun_gyr: Option<f64>,
    pub t_diff_gyr: Option<f64>,
    pub delta: Option<f64>,
    pub unavailable: Option<String>,
}

/// The upper subhalo mass M at which t_diff(<M) = (2 Delta I_half)^2 / (2 D_II(<M)) equals the
/// bar age t_age (`sec:discussion`, Fig. `fig:timescale`), M_sun; None when t_diff(<mass_max)
/// is still above t_age.
///
/// D_II(<M) grows monotonically with M (its integrand is positive), so t_diff(<M) falls
/// monotonically from infinity at M = mass_min: the root of ln t_diff(<M) - ln t_age is
/// bracketed by [mass_min (1 + 1e-9), mass_max] (just above mass_min D_II is tiny but
/// positive, so t_diff is finite and above any age) and found by bisection in ln M to the
/// resolution of f64.
pub fn erasure_mass(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    bar_age: f64,
) -> Option<f64> {
    erasure_mass_of(resonance, population, bar_age, &|m| {
        diffusion_coefficient(resonance, population, m)
    })
}

/// The bisection for the erasure mass starts this fraction above mass_min: at mass_min itself
/// D_II(<M) = 0 and ln t_diff is infinite, one part in 1e9 above it D_II > 0 and the sign test
/// is finite; the root moves by less than that fraction of mass_min, below any printed digit.
pub const ERASURE_BRACKET_OFFSET: f64 = 1e-9;

/// Relative slack when matching the half-decade grid of [`cumulative_masses`] to mass_min and
/// mass_max: 1e-12 absorbs the rounding of 10^(k/2) (~1e-16) and of masses read from TOML,
/// while two distinct half decades differ by a factor 3.16.
pub const CUMULATIVE_GRID_SLACK: f64 = 1e-12;

/// [`erasure_mass`] for any cumulative D_II(<M), `d_below(M)` (e.g. the calibrated one).
pub fn erasure_mass_of(
    resonance: &Resonance,
    population: &SubhaloPopulation,
    bar_age: f64,
    d_below: &dyn Fn(f64) -> f64,
) -> Option<f64> {
    let (lo, hi) = (
        population.mass_function.mass_min * (1.0 + ERASURE_BRACKET_OFFSET),
        population.mass_function.mass_max,
    );
    let half_width = resonance.half_width();
    let g = |ln_m: f64| {
        let d = d_below(ln_m.exp());
        diffusion_time(half_width, d).ln() - bar_age.ln()
    };
    if hi <= lo || g(hi.ln()) > 0.0 {
        return None;
    }
    bisect(g, lo.ln(), hi.ln()).map(f64::exp)
}

/// Upper masses of the cumulative table: 10^(k/2) M_sun from 1e6 up to `mass_max`, only those
/// above `mass_min` (below it D_II is zero), then `mass_max` itself if it is not on the grid.
pub fn cumulative_masses(mass_min: f64, mass_max: f64) -> Vec<f64> {
    let half_decade = |k: i32| {
        // Exact powers of ten for whole decades, so 1e10 is 1e10.
        let decade = 10f64.powi(k.div_euclid(2));
        if k.rem_euclid(2) == 0 {
            decade
        } else {
            decade * 10f64.sqrt()
        }
    };
    let start = (2.0 * CUMULATIVE_MASS_START.log10()).round() as i32;
    let tolerance = CUMULATIVE_GRID_SLACK;
    let mut masses: Vec<f64> = (start..)
        .map(half_decade)
        .take_while(|&m| m <= mass_max * (1.0 + tolerance))
        .filter(|&m| m > mass_min * (1.0 + tolerance))
        .collect();
    if masses
        .last()
        .is_none_or(|&m| m < mass_max * (1.0 - tolerance))
    {
        masses.push(mass_max);
    }
    masses
}

/// The half-width ratios of Table `tab:resonances` for `scenario`'s halo and analytic bar.
pub fn half_width_ratios(scenario: &Scenario) -> Result<Vec<HalfWidthRatio>, ResonanceError> {
    let (halo, bar) = (scenario.halo(), scenario.bar());
    let corotation = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar)?.half_width();
    TABLE1_RESONANCES
        .iter()
        .map(|&(name, order)| {
            let res = Resonance::new(order, &halo, &bar)?;
            Ok(HalfWidthRatio {
                resonance: name,
                n_r: order.n_r,
                n_phi: order.n_phi,
                radius_kpc: res.radius,
                ratio: res.half_width() / corotation,
            })
        })
        .collect()
}

/// The tidal and fixed-centre D_II of the scenario over its whole mass range.
pub fn tidal_block(resonance: &Resonance, population: &SubhaloPopulation) -> TidalBlock {
    let q = &TidalQuadrature::STANDARD;
    let tidal = by_quadrature(resonance, population, true, q);
    let mass_max = population.mass_function.mass_max;
    let fixed_centre = diffusion_coefficient(resonance, population, mass_max);
    let fixed_by_quadrature = by_quadrature(resonance, population, false, q);
    TidalBlock {
        mass_max_msun: mass_max,
        d_ii_kpc2_km2_s2_per_gyr: units::per_time_unit_to_per_gyr(tidal),
        quadrature_relative_check: (fixed_by_quadrature / fixed_centre - 1.0).abs(),
        d_ii_fixed_centre_kpc2_km2_s2_per_gyr: units::per_time_unit_to_per_gyr(fixed_centre),
        t_diff_gyr: finite(units::to_gyr(diffusion_time(resonance.half_width(), tidal))),
    }
}

/// A bar row's numbers for the resonance of `scenario` (whose `[bar]` says which bar).
fn numbered_row(scenario: &Scenario, mut row: BarRow) -> BarRow {
    let resonance = match bar_resonance(scenario) {
        Ok(r) => r,
        Err(reason) => {
            row.unavailable = Some(reason);
            return row;
        }
    };
    let population = scenario.population();
    let half_width = resonance.half_width();
    let mass_max = scenario.subhaloes.mass_max;
    let d = diffusion_coefficient(&resonance, &population, mass_max);
    let below = diffusion_coefficient(&resonance, &population, COMPARISON_MASS.min(mass_max));
    let t_diff = diffusion_time(half_width, d);
    let block = ResonanceBlock::of(&resonance);
    BarRow {
        radius_kpc: Some(block.radius_kpc),
        circular_velocity_km_s: Some(block.circular_velocity_km_s),
        alpha_per_kpc2: Some(block.alpha_per_kpc2),
        epsilon_km2_s2: Some(block.epsilon_km2_s2),
        half_width_kpc_km_s: Some(block.half_width_kpc_km_s),
        libration_period_gyr: Some(block.libration_period_gyr),
        d_ii_kpc2_km2_s2_per_gyr: finite(units::per_time_unit_to_per_gyr(d)),
        t_diff_below_1e8_msun_gyr: finite(units::to_gyr(diffusion_time(half_width, below))),
        t_diff_gyr: finite(units::to_gyr(t_diff)),
        delta: finite(diffusion_strength(resonance.libration_period(), t_diff)),
        ..row
    }
}

fn empty_row(scenario: &Scenario, bar: BarKind, scenario_bar: bool, provenance: String) -> BarRow {
    BarRow {
        bar,
        scenario_bar,
        provenance,
        ferrers_mass_msun: None,
        ferrers_semi_major_axis_kpc: None,
        ferrers_axis_ratio_y: None,
        ferrers_axis_ratio_z: None,
        fit_relative_rms_residual: None,
        fitted_to_normalisation: None,
        radius_kpc: None,
        circular_velocity_km_s: None,
        alpha_per_kpc2: None,
        epsilon_km2_s2: None,
        half_width_kpc_km_s: None,
        libration_period_gyr: None,
        mass_max_msun: scenario.subhaloes.mass_max,
        d_ii_kpc2_km2_s2_per_gyr: None,
        t_diff_below_1e8_msun_gyr: None,
        t_diff_gyr: None,
        delta: None,
        unavailable: None,
    }
}

fn with_ferrers_keys(row: BarRow, s: &Scenario) -> BarRow {
    BarRow {
        ferrers_mass_msun: Some(s.bar.ferrers_mass),
        ferrers_semi_major_axis_kpc: Some(s.bar.ferrers_semi_major_axis),
        ferrers_axis_ratio_y: Some(s.bar.ferrers_axis_ratio_y),
        ferrers_axis_ratio_z: Some(s.bar.ferrers_axis_ratio_z),
        ..row
    }
}

/// The bars of docs/design.md 2.6 side by side for `scenario`'s galaxy, resonance and subhaloes:
/// the analytic bar with each normalisation, the Ferrers bar of the `ferrers_*` keys, and the
/// Ferrers bar fitted to the scenario's analytic bar (as `erasure ferrers-fit` with its
/// defaults). Everything but the bar is the scenario's, including v_* (so D_II differs between
/// bars only through r_res). Takes about 0.3 s, most of it the fit and the Ferrers radii.
pub fn bar_comparison(scenario: &Scenario) -> Vec<BarRow> {
    let own = |model: BarModel, normalisation: Option<BarNormalisation>| {
        scenario.bar.model == model && normalisation.is_none_or(|n| n == scenario.bar.normalisation)
    };
    let mut rows = Vec::new();
    for (kind, normalisation) in [
        (BarKind::AnalyticCorotation, BarNormalisation::Corotation),
        (BarKind::AnalyticAsPrinted, BarNormalisation::AsPrinted),
    ] {
        let s = scenario.with_bar(BarModel::Analytic, normalisation);
        let row = empty_row(
            scenario,
            kind,
            own(BarModel::Analytic, Some(normalisation)),
            s.resonance_provenance(),
        );
        rows.push(numbered_row(&s, row));
    }
    let s = scenario.with_bar(BarModel::Ferrers, scenario.bar.normalisation);
    let row = empty_row(
        scenario,
        BarKind::Ferrers,
        own(BarModel::Ferrers, None),
        s.resonance_provenance(),
    );
    rows.push(numbered_row(&s, with_ferrers_keys(row, &s)));
    let fitted = super::ferrers_fit::fit(scenario, &Default::default());
    rows.push(match fitted {
        Ok((_, fit)) => {
            let [a1, a2, a3] = fit.bar.semi_axes;
            let fitted = s.with_ferrers(fit.bar.mass, a1, a2 / a1, a3 / a1);
            let row = BarRow {
                fit_relative_rms_residual: Some(fit.relative_rms_residual),
                fitted_to_normalisation: Some(normalisation_name(scenario.bar.normalisation)),
                ..empty_row(
                    scenario,
                    BarKind::FerrersFitted,
                    false,
                    fitted.resonance_provenance(),
                )
            };
            numbered_row(&fitted, with_ferrers_keys(row, &fitted))
        }
        Err(reason) => BarRow {
            fitted_to_normalisation: Some(normalisation_name(scenario.bar.normalisation)),
            unavailable: Some(reason.to_string()),
            ..empty_row(
                scenario,
                BarKind::FerrersFitted,
                false,
                "no fit".to_string(),
            )
        },
    });
    rows
}

/// The model's choices in words, for the head of the table and the JSON `description`.
fn describe(scenario: &Scenario) -> Vec<String> {
    use super::format::number;
    let (b, h) = (&scenario.bar, &scenario.subhaloes);
    let normalisation = match b.normalisation {
        BarNormalisation::Corotation => "corotation (|Phi_b(r_CR)| = A v0^2/2)",
        BarNormalisation::AsPrinted => {
            "as_printed (the paper's eq. bar_radial literally, r in kpc)"
        }
    };
    let profile = match h.profile {
        ProfileKind::Plummer => "Plummer",
        ProfileKind::Hernquist => "Hernquist (exact straight-line impulse)",
    };
    let dark_matter = match h.wdm_mass_kev {
        None => "CDM".to_string(),
        Some(m) => format!(
            "WDM {} keV (half-mode mass {} M_sun, beta = {})",
            number(m, 3),
            number(MassFunction::half_mode_mass(m), 3),
            number(h.wdm_suppression_exponent, 3)
        ),
    };
    let radial = match h.radial_normalisation {
        RadialNormalisation::WithinR200 => "within r200",
        RadialNormalisation::AllSpace => "over all space",
    };
    let mut lines = vec![
        format!(
            "bar: A = {}, r_b = {} kpc, Omega_p = {} km/s/kpc, normalisation {normalisation}",
            number(b.strength, 3),
            number(b.scale_length, 3),
            number(b.pattern_speed, 3)
        ),
        format!(
            "subhaloes: {dark_matter}, {profile}, r_s(1e8 M_sun) = {} kpc x f_s = {}, \
             M = {}..{} M_sun, m0 = {} M_sun, density x {}, P(r) normalised {radial}",
            number(h.scale_radius_at_1e8, 3),
            number(h.scale_radius_factor, 3),
            number(h.mass_min, 3),
            number(h.mass_max, 3),
            number(h.mass_function_pivot, 3),
            number(h.density_scale, 3)
        ),
        format!(
            "velocities: sigma = {} km/s, v_* = {} km/s; b_max = {} kpc",
            number(h.velocity_dispersion, 4),
            number(h.star_speed, 5),
            number(h.max_impact_parameter, 4)
        ),
        format!("resonance: {}", scenario.resonance_provenance()),
        "approximations: impulse approximation on straight lines, diffusion (Fokker-Planck) \
         limit, Galactic centre held fixed"
            .to_string(),
    ];
    if scenario.resonance.n_r != 0 {
        lines.push(
            "note: n_r != 0: alpha = -n_phi (n_phi + sqrt2 n_r) v0^2/L_z^2 is the paper's rough \
             estimate, exact only for co-rotation (Chiba & Schoenrich 2022, App. C)"
                .to_string(),
        );
    }
    if h.kick == KickFrame::GalacticCentre {
        lines.push(
            "note: kick = \"tidal\": the paper's closed form (and so every D_II below but the \
             tidal line) is for the fixed centre; the tidal D_II is the numerical integral shown \
             after the cumulative table, and the Monte Carlo applies the tidal kick"
                .to_string(),
        );
    }
    if let (ResponseModel::Calibrated, Some(loaded)) = (h.response, &scenario.response_table) {
        lines.push(format!(
            "note: response = \"calibrated\": the cumulative D_II, t_diff, Delta, Delta I_rms and the \
             erasure mass integrate the impulse's mean-square kick times the response R(M, b, u) \
             measured from test-particle orbits in the inertial frame (`erasure kick-response`: \
             {}, for this scenario's host; R held at its b = {} kpc values below it); the tidal line and the bars \
             stay impulse",
            loaded.source.describe(),
            loaded.table.impact_parameters_kpc[0]
        ));
    }
    if b.model == BarModel::Ferrers {
        lines.push(
            "note: model = \"ferrers\": the analytic bar's A, r_b and normalisation enter only the \
             Table 1 half-width ratios and the comparison of bars; v_* defaults to the halo's v_c at \
             the flat-curve radius, not at the Ferrers r_res"
                .to_string(),
        );
    }
    lines
}

/// Every analytic number for `scenario`: the resonance of `[resonance]` in the bar of
/// `[bar] model`, the population at r_res, the cumulative D_II over mass, the erasure mass,
/// the bars side by side and the tidal D_II. A pure function of the scenario (about 0.4 s).
pub fn analytic(scenario: &Scenario) -> Result<AnalyticReport, ReportError> {
    let resonance = scenario.resonance()?;
    let population = scenario.population();
    let r = resonance.radius;
    let half_width = resonance.half_width();
    let libration_period = resonance.libration_period();
    let bar_age = units::from_gyr(BAR_AGE_GYR);
    let h = &scenario.subhaloes;
    // D_II(<M): the paper's closed form, or with `[subhaloes] response = "calibrated"` the
    // impulse scaled by the response measured from orbits (inertial frame, the paper's
    // fixed-centre kick; `diffusion::calibrated`).
    let table = super::run::calibrated_table(scenario)?;
    let d_below = |mass_max: f64| match &table {
        None => diffusion_coefficient(&resonance, &population, mass_max),
        Some(t) => {
            let mut p = population;
            p.mass_function.mass_max = mass_max;
            calibrated_diffusion_coefficient(&resonance, &p, t, KickFrame::FixedCentre)
        }
    };
    let cumulative = cumulative_masses(h.mass_min, h.mass_max)
        .into_iter()
        .map(|mass_max| {
            let d = d_below(mass_max);
            let t_diff = diffusion_time(half_width, d);
            CumulativePoint {
                mass_max_msun: mass_max,
                d_ii_kpc2_km2_s2_per_gyr: units::per_time_unit_to_per_gyr(d),
                t_diff_gyr: finite(units::to_gyr(t_diff)),
                delta: finite(diffusion_strength(libration_period, t_diff)),
                delta_i_rms_8gyr_kpc_km_s: rms_action_change(d, bar_age),
            }
        })
        .collect();
    Ok(AnalyticReport {
        scenario: scenario.resolved.clone(),
        scenario_source: scenario.source.clone(),
        description: describe(scenario),
        resonance: ResonanceBlock::of(&resonance),
        half_width_ratios: half_width_ratios(scenario)?,
        population: PopulationBlock {
            local_density_per_kpc3: population.local_number_density(r),
            radial_density_per_kpc3: population.radial.density(r),
            velocity_integral_s_per_km: population.velocities.velocity_integral(),
            mean_relative_speed_km_s: population.velocities.mean_speed(),
            encounter_rate_per_myr: units::per_time_unit_to_per_myr(population.encounter_rate(r)),
            impact_integral_at_1e8: population
                .profile
                .impact_integral(1e8, population.max_impact_parameter),
            mass_min_msun: h.mass_min,
            mass_max_msun: h.mass_max,
        },
        cumulative,
        bar_age_gyr: BAR_AGE_GYR,
        erasure_mass_msun: erasure_mass_of(&resonance, &population, bar_age, &d_below),
        bars: bar_comparison(scenario),
        tidal: tidal_block(&resonance, &population),
        d_ii_share_by_impact_parameter: impact_bands::shares(
            &resonance,
            &population,
            &impact_bands::standard_edges(r, population.max_impact_parameter),
            &TidalQuadrature::STANDARD,
        ),
        response_table: table
            .is_some()
            .then(|| scenario.response_table.as_ref().map(|t| t.source.clone()))
            .flatten(),
    })
}
