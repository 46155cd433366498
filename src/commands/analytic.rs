//! `erasure analytic [SCENARIO] [--json]`: every analytic number of the paper's model for one
//! scenario. Owned by the scenario/analytic work (H2).
//!
//! [`summary`] computes the numbers (internal units, a typed struct reused by the validation
//! example and the tests); [`summary_json`] and [`summary_text`] are the writers (they alone
//! convert to external units); [`execute`] loads, computes and prints.
//!
//! Everything here is the paper's analytic diffusion model (`sec:many_subhaloes`): impulse
//! approximation, straight-line encounters, the Galactic centre held fixed (`kick =
//! "fixed_centre"`), and D_II from `diffusion::diffusion_coefficient` with the full B(M). The
//! resonance (r_res, epsilon, alpha) comes from the bar of `[bar] model`
//! ([`Scenario::resonance`], which says where in [`Scenario::resonance_provenance`]).
//!
//! DESIGN.md 2.6: the three bars (analytic with `corotation` normalisation, analytic
//! `as_printed`, the Ferrers bar of the `ferrers_*` keys) and the Ferrers bar fitted to the
//! analytic one are not the same bar, and the paper's conclusions hinge on which is used, so
//! [`bar_comparison`] puts epsilon, Delta I_half, tau_lib and t_diff of each side by side
//! (JSON key `bars`).

use crate::diffusion::{
    diffusion_coefficient, diffusion_strength, diffusion_time, rms_action_change,
};
use crate::galaxy::BarNormalisation;
use crate::orbit::AnalyticBar3d;
use crate::orbit::ferrers_fit::{FerrersFitSpec, fit_ferrers};
use crate::output::table::{Table, number};
use crate::resonance::{Resonance, ResonanceError, ResonanceOrder};
use crate::scenario::{BarModel, KickFrame, Scenario};
use crate::subhalo::{MassFunction, ProfileKind, RadialNormalisation};
use crate::units;
use serde_json::{Value, json};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// The age of the bar the paper compares t_diff with, Gyr (paper `sec:discussion`, after
/// Sanders et al. 2024); also the time of the paper's Delta I_rms(t) panel.
pub const BAR_AGE_GYR: f64 = 8.0;

/// The lowest upper mass of the cumulative table, M_sun (the paper's figures start there).
pub const CUMULATIVE_MASS_START: f64 = 1e6;

/// The resonances of the paper's Table `tab:resonances` (n_phi = 2): CR, OLR, 1:1, 3:2.
pub const TABLE1_RESONANCES: [(&str, ResonanceOrder); 4] = [
    ("CR", ResonanceOrder { n_r: 0, n_phi: 2 }),
    ("OLR", ResonanceOrder { n_r: 1, n_phi: 2 }),
    ("1:1", ResonanceOrder { n_r: 2, n_phi: 2 }),
    ("3:2", ResonanceOrder { n_r: 3, n_phi: 2 }),
];

/// One row of Table `tab:resonances`: Delta I_half of a resonance over that of co-rotation, for
/// the scenario's halo and bar (the ratio does not depend on the bar normalisation).
#[derive(Clone, Debug, PartialEq)]
pub struct HalfWidthRatio {
    pub name: &'static str,
    pub order: ResonanceOrder,
    /// Flat-curve resonance radius, kpc.
    pub radius: f64,
    /// Delta I_half / Delta I_half(CR).
    pub ratio: f64,
}

/// What a star at r_res sees of the subhalo population (internal units).
#[derive(Clone, Debug, PartialEq)]
pub struct PopulationSummary {
    /// N_loc(r_res), per kpc^3 (over the mass range, with S(M) and density_scale).
    pub local_density: f64,
    /// P(r_res), per kpc^3.
    pub radial_density: f64,
    /// V = integral lambda f/u du, s/km.
    pub velocity_integral: f64,
    /// <u>, km/s.
    pub mean_relative_speed: f64,
    /// Gamma = N_loc <u> pi b_max^2 per star, per internal time unit.
    pub encounter_rate: f64,
    /// B(1e8 M_sun), the full impact-parameter integral (dimensionless).
    pub impact_integral_at_1e8: f64,
}

/// D_II and what follows from it, counting subhaloes from mass_min up to `mass_max`.
#[derive(Clone, Debug, PartialEq)]
pub struct CumulativePoint {
    /// Upper mass of the integral I(<M), M_sun.
    pub mass_max: f64,
    /// D_II(<M), kpc^2 (km/s)^2 per internal time unit.
    pub diffusion: f64,
    /// t_diff = (2 Delta I_half)^2 / (2 D_II), internal time.
    pub diffusion_time: f64,
    /// Delta = (4/pi) tau_lib / t_diff.
    pub strength: f64,
    /// Delta I_rms(8 Gyr) = sqrt(2 D_II 8 Gyr), kpc km/s.
    pub rms_action_change_at_bar_age: f64,
}

/// Every number of `erasure analytic`, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyticSummary {
    pub resonance: Resonance,
    /// Delta I_half, kpc km/s.
    pub half_width: f64,
    /// tau_lib, internal time.
    pub libration_period: f64,
    pub half_width_ratios: Vec<HalfWidthRatio>,
    pub population: PopulationSummary,
    /// One point per half decade in the upper mass, from 1e6 M_sun (or the first half decade
    /// above mass_min) to mass_max (appended if it is not on a half decade).
    pub cumulative: Vec<CumulativePoint>,
    /// The three bars (and the fitted Ferrers bar) side by side, DESIGN.md 2.6.
    pub bars: Vec<BarComparisonRow>,
    /// D_II with the tidal kick (issue 3, DESIGN.md 2.4), over the whole mass range.
    pub tidal: TidalSummary,
}

/// The tidal D_II (`kick = "tidal"`: the star's impulse minus the Galactic centre's from the
/// same straight line), a numerical integral over the encounter distribution
/// (`montecarlo::tidal`, standard quadrature), beside the fixed-centre D_II, over
/// [mass_min, mass_max]. Its accuracy is shown by the same quadrature run on the fixed-centre
/// kick, whose closed form is known: `quadrature_check` is their relative difference.
/// (`erasure run` also compares the standard with a fine quadrature, 30 times dearer.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TidalSummary {
    /// kpc^2 (km/s)^2 per internal time unit.
    pub diffusion: f64,
    /// The fixed-centre D_II over the same range (closed form, eq. `eq:diffusion`), same unit.
    pub fixed_centre: f64,
    /// |quadrature(fixed centre) / closed form - 1|.
    pub quadrature_check: f64,
    /// t_diff with the tidal D_II, internal time.
    pub diffusion_time: f64,
}

/// The tidal and fixed-centre D_II of the scenario over its whole mass range.
pub fn tidal_summary(
    resonance: &Resonance,
    population: &crate::subhalo::SubhaloPopulation,
) -> TidalSummary {
    use crate::montecarlo::tidal::{TidalQuadrature, diffusion_coefficient as by_quadrature};
    let q = &TidalQuadrature::STANDARD;
    let diffusion = by_quadrature(resonance, population, true, q);
    let fixed_centre =
        diffusion_coefficient(resonance, population, population.mass_function.mass_max);
    let fixed_by_quadrature = by_quadrature(resonance, population, false, q);
    TidalSummary {
        diffusion,
        fixed_centre,
        quadrature_check: (fixed_by_quadrature / fixed_centre - 1.0).abs(),
        diffusion_time: diffusion_time(resonance.half_width(), diffusion),
    }
}

/// Which bar a row of [`bar_comparison`] is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BarKind {
    /// The analytic bar, `normalisation = "corotation"` (DESIGN.md 2.1, the consistent one).
    AnalyticCorotation,
    /// The analytic bar, `normalisation = "as_printed"` (the paper's eq. bar_radial literally).
    AnalyticAsPrinted,
    /// The Ferrers bar of the scenario's `ferrers_*` keys (the authors' simulation bar by default).
    Ferrers,
    /// The Ferrers bar fitted to the scenario's analytic bar along the major axis, exactly as
    /// `erasure ferrers-fit` does with its default options.
    FerrersFitted,
}

impl BarKind {
    /// The JSON name of the row.
    pub fn key(self) -> &'static str {
        match self {
            BarKind::AnalyticCorotation => "analytic_corotation",
            BarKind::AnalyticAsPrinted => "analytic_as_printed",
            BarKind::Ferrers => "ferrers",
            BarKind::FerrersFitted => "ferrers_fitted",
        }
    }
}

/// Parameters of a Ferrers row: M (M_sun), a (kpc), b/a, c/a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FerrersParameters {
    pub mass: f64,
    pub semi_major_axis: f64,
    pub axis_ratio_y: f64,
    pub axis_ratio_z: f64,
}

/// The numbers of one bar of the comparison, internal units.
#[derive(Clone, Debug, PartialEq)]
pub struct BarNumbers {
    pub resonance: Resonance,
    /// Delta I_half, kpc km/s.
    pub half_width: f64,
    /// tau_lib, internal time.
    pub libration_period: f64,
    /// D_II(<mass_max), kpc^2 (km/s)^2 per internal time unit.
    pub diffusion: f64,
    /// t_diff counting subhaloes up to min(1e8 M_sun, mass_max), internal time (infinite if
    /// none are counted).
    pub diffusion_time_below_1e8: f64,
    /// t_diff(<mass_max), internal time.
    pub diffusion_time: f64,
    /// Delta(<mass_max) = (4/pi) tau_lib / t_diff.
    pub strength: f64,
}

/// One row of the three-bar comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct BarComparisonRow {
    pub kind: BarKind,
    /// Whether this is the bar the scenario's own analytic model uses (`[bar] model` and
    /// `normalisation`).
    pub is_scenario_bar: bool,
    /// Where r_res and epsilon came from ([`Scenario::resonance_provenance`] of that bar).
    pub provenance: String,
    /// Set for the Ferrers rows.
    pub ferrers: Option<FerrersParameters>,
    /// rms(F_Ferrers - F_analytic)/rms(F_analytic) along the major axis, fitted row only.
    pub fit_relative_rms_residual: Option<f64>,
    /// None when the bar places no such resonance (the reason is given).
    pub numbers: Result<BarNumbers, String>,
}

/// The subhalo mass up to which the comparison's first t_diff column counts, M_sun (the
/// paper's statements are about subhaloes above and below 1e8 M_sun).
pub const COMPARISON_MASS: f64 = 1e8;

/// The Ferrers bar fitted to `scenario`'s analytic bar along its major axis, with the defaults
/// of `erasure ferrers-fit` (R from r_b to 1.5 r_CR, 96 radii, axis ratios held at the
/// scenario's `ferrers_axis_ratio_*`). Takes about 0.1 s.
pub fn fitted_ferrers(scenario: &Scenario) -> Result<(FerrersParameters, f64), String> {
    let analytic = scenario.bar();
    let start = scenario.ferrers_bar().map_err(|e| e.to_string())?;
    let spec = FerrersFitSpec {
        r_min: analytic.scale_length,
        r_max: 1.5 * analytic.corotation_radius,
        radii: 96,
        fit_axis_ratios: false,
    };
    let fit = fit_ferrers(&AnalyticBar3d::new(analytic, None), &start, &spec);
    let [a1, a2, a3] = fit.bar.semi_axes;
    Ok((
        FerrersParameters {
            mass: fit.bar.mass,
            semi_major_axis: a1,
            axis_ratio_y: a2 / a1,
            axis_ratio_z: a3 / a1,
        },
        fit.relative_rms_residual,
    ))
}

/// epsilon, Delta I_half, tau_lib, D_II and t_diff for the resonance of `scenario` (whose
/// `[bar]` says which bar), with its subhaloes.
fn bar_numbers(scenario: &Scenario) -> Result<BarNumbers, String> {
    let resonance = scenario.resonance().map_err(|e| e.to_string())?;
    let population = scenario.population();
    let half_width = resonance.half_width();
    let libration_period = resonance.libration_period();
    let mass_max = scenario.subhaloes.mass_max;
    let diffusion = diffusion_coefficient(&resonance, &population, mass_max);
    let below = diffusion_coefficient(&resonance, &population, COMPARISON_MASS.min(mass_max));
    let t_diff = diffusion_time(half_width, diffusion);
    Ok(BarNumbers {
        resonance,
        half_width,
        libration_period,
        diffusion,
        diffusion_time_below_1e8: diffusion_time(half_width, below),
        diffusion_time: t_diff,
        strength: diffusion_strength(libration_period, t_diff),
    })
}

/// The bars of DESIGN.md 2.6 side by side for `scenario`'s galaxy, resonance and subhaloes:
/// the analytic bar with each normalisation, the Ferrers bar of the `ferrers_*` keys, and the
/// Ferrers bar fitted to the scenario's analytic bar (as `erasure ferrers-fit`). Everything but
/// the bar is the scenario's, including v_* (so D_II differs between bars only through r_res).
/// Takes about 0.3 s, most of it the fit and the Ferrers resonance radii.
pub fn bar_comparison(scenario: &Scenario) -> Vec<BarComparisonRow> {
    let own = |model: BarModel, normalisation: Option<BarNormalisation>| {
        scenario.bar.model == model && normalisation.is_none_or(|n| n == scenario.bar.normalisation)
    };
    let ferrers_keys = |s: &Scenario| FerrersParameters {
        mass: s.bar.ferrers_mass,
        semi_major_axis: s.bar.ferrers_semi_major_axis,
        axis_ratio_y: s.bar.ferrers_axis_ratio_y,
        axis_ratio_z: s.bar.ferrers_axis_ratio_z,
    };
    let mut rows = Vec::new();
    for (kind, normalisation) in [
        (BarKind::AnalyticCorotation, BarNormalisation::Corotation),
        (BarKind::AnalyticAsPrinted, BarNormalisation::AsPrinted),
    ] {
        let s = scenario.with_bar(BarModel::Analytic, normalisation);
        rows.push(BarComparisonRow {
            kind,
            is_scenario_bar: own(BarModel::Analytic, Some(normalisation)),
            provenance: s.resonance_provenance(),
            ferrers: None,
            fit_relative_rms_residual: None,
            numbers: bar_numbers(&s),
        });
    }
    let s = scenario.with_bar(BarModel::Ferrers, scenario.bar.normalisation);
    rows.push(BarComparisonRow {
        kind: BarKind::Ferrers,
        is_scenario_bar: own(BarModel::Ferrers, None),
        provenance: s.resonance_provenance(),
        ferrers: Some(ferrers_keys(&s)),
        fit_relative_rms_residual: None,
        numbers: bar_numbers(&s),
    });
    let fitted = fitted_ferrers(scenario).map(|(p, residual)| {
        let fitted = s.with_ferrers(p.mass, p.semi_major_axis, p.axis_ratio_y, p.axis_ratio_z);
        (fitted, p, residual)
    });
    rows.push(match fitted {
        Ok((fitted, p, residual)) => BarComparisonRow {
            kind: BarKind::FerrersFitted,
            is_scenario_bar: false,
            provenance: fitted.resonance_provenance(),
            ferrers: Some(p),
            fit_relative_rms_residual: Some(residual),
            numbers: bar_numbers(&fitted),
        },
        Err(reason) => BarComparisonRow {
            kind: BarKind::FerrersFitted,
            is_scenario_bar: false,
            provenance: "no fit".to_string(),
            ferrers: None,
            fit_relative_rms_residual: None,
            numbers: Err(reason),
        },
    });
    rows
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
    let tolerance = 1e-12;
    let mut masses: Vec<f64> = (12..)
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

/// The half-width ratios of Table `tab:resonances` for `scenario`'s halo and bar.
pub fn half_width_ratios(scenario: &Scenario) -> Result<Vec<HalfWidthRatio>, ResonanceError> {
    let (halo, bar) = (scenario.halo(), scenario.bar());
    let corotation = Resonance::new(ResonanceOrder::COROTATION, &halo, &bar)?.half_width();
    TABLE1_RESONANCES
        .iter()
        .map(|&(name, order)| {
            let res = Resonance::new(order, &halo, &bar)?;
            Ok(HalfWidthRatio {
                name,
                order,
                radius: res.radius,
                ratio: res.half_width() / corotation,
            })
        })
        .collect()
}

/// Compute every analytic number for `scenario` (the resonance of `[resonance]`, the population
/// at its flat-curve radius, the cumulative D_II over mass).
pub fn summary(scenario: &Scenario) -> Result<AnalyticSummary, ResonanceError> {
    let resonance = scenario.resonance()?;
    let population = scenario.population();
    let r = resonance.radius;
    let half_width = resonance.half_width();
    let libration_period = resonance.libration_period();
    let bar_age = units::from_gyr(BAR_AGE_GYR);
    let cumulative = cumulative_masses(scenario.subhaloes.mass_min, scenario.subhaloes.mass_max)
        .into_iter()
        .map(|mass_max| {
            let d = diffusion_coefficient(&resonance, &population, mass_max);
            let t_diff = diffusion_time(half_width, d);
            CumulativePoint {
                mass_max,
                diffusion: d,
                diffusion_time: t_diff,
                strength: diffusion_strength(libration_period, t_diff),
                rms_action_change_at_bar_age: rms_action_change(d, bar_age),
            }
        })
        .collect();
    Ok(AnalyticSummary {
        resonance,
        half_width,
        libration_period,
        half_width_ratios: half_width_ratios(scenario)?,
        bars: bar_comparison(scenario),
        tidal: tidal_summary(&resonance, &population),
        population: PopulationSummary {
            local_density: population.local_number_density(r),
            radial_density: population.radial.density(r),
            velocity_integral: population.velocities.velocity_integral(),
            mean_relative_speed: population.velocities.mean_speed(),
            encounter_rate: population.encounter_rate(r),
            impact_integral_at_1e8: population
                .profile
                .impact_integral(1e8, population.max_impact_parameter),
        },
        cumulative,
    })
}

/// A finite number, or JSON null (t_diff is infinite where D_II vanishes).
fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

/// One row of `bars` in the `--json` object (external units). A bar that places no such
/// resonance has null numbers and says why in `unavailable`.
pub fn bar_row_json(scenario: &Scenario, row: &BarComparisonRow) -> Value {
    let numbers = row.numbers.as_ref().ok();
    let field =
        |f: &dyn Fn(&BarNumbers) -> f64| numbers.map_or(Value::Null, |n| finite_or_null(f(n)));
    json!({
        "bar": row.kind.key(),
        "scenario_bar": row.is_scenario_bar,
        "provenance": row.provenance,
        "ferrers_mass_msun": row.ferrers.map(|p| p.mass),
        "ferrers_semi_major_axis_kpc": row.ferrers.map(|p| p.semi_major_axis),
        "ferrers_axis_ratio_y": row.ferrers.map(|p| p.axis_ratio_y),
        "ferrers_axis_ratio_z": row.ferrers.map(|p| p.axis_ratio_z),
        "fit_relative_rms_residual": row.fit_relative_rms_residual,
        // The fit is to the scenario's analytic bar, as `erasure ferrers-fit` does.
        "fitted_to_normalisation": (row.kind == BarKind::FerrersFitted).then_some(
            match scenario.bar.normalisation {
                BarNormalisation::Corotation => "corotation",
                BarNormalisation::AsPrinted => "as_printed",
            },
        ),
        "radius_kpc": field(&|n| n.resonance.radius),
        // The halo's v_c at r_res (what alpha uses; a Ferrers monopole is not in it).
        "circular_velocity_km_s": field(&|n| n.resonance.circular_velocity),
        "alpha_per_kpc2": field(&|n| n.resonance.alpha.abs()),
        "epsilon_km2_s2": field(&|n| n.resonance.epsilon),
        "half_width_kpc_km_s": field(&|n| n.half_width),
        "libration_period_gyr": field(&|n| units::to_gyr(n.libration_period)),
        "mass_max_msun": scenario.subhaloes.mass_max,
        "d_ii_kpc2_km2_s2_per_gyr": field(&|n| units::per_time_unit_to_per_gyr(n.diffusion)),
        "t_diff_below_1e8_msun_gyr": field(&|n| units::to_gyr(n.diffusion_time_below_1e8)),
        "t_diff_gyr": field(&|n| units::to_gyr(n.diffusion_time)),
        "delta": field(&|n| n.strength),
        "unavailable": row.numbers.as_ref().err(),
    })
}

/// The `--json` object (external units; the key set is part of the program's interface).
pub fn summary_json(scenario: &Scenario, s: &AnalyticSummary) -> Value {
    let res = &s.resonance;
    json!({
        "scenario": scenario.resolved_json(),
        "resonance": {
            "n_r": res.order.n_r,
            "n_phi": res.order.n_phi,
            "radius_kpc": res.radius,
            "radius_exact_kpc": res.radius_exact,
            "alpha_per_kpc2": res.alpha.abs(),
            "epsilon_km2_s2": res.epsilon,
            "half_width_kpc_km_s": s.half_width,
            "libration_period_gyr": units::to_gyr(s.libration_period),
        },
        "half_width_ratios": s.half_width_ratios.iter().map(|h| json!({
            "resonance": h.name,
            "n_r": h.order.n_r,
            "n_phi": h.order.n_phi,
            "radius_kpc": h.radius,
            "ratio": h.ratio,
        })).collect::<Vec<_>>(),
        "population": {
            "local_density_per_kpc3": s.population.local_density,
            "radial_density_per_kpc3": s.population.radial_density,
            "velocity_integral_s_per_km": s.population.velocity_integral,
            "mean_relative_speed_km_s": s.population.mean_relative_speed,
            "encounter_rate_per_myr": units::per_time_unit_to_per_myr(s.population.encounter_rate),
            "impact_integral_at_1e8": s.population.impact_integral_at_1e8,
        },
        "cumulative": s.cumulative.iter().map(|c| json!({
            "mass_max_msun": c.mass_max,
            "d_ii_kpc2_km2_s2_per_gyr": units::per_time_unit_to_per_gyr(c.diffusion),
            "t_diff_gyr": finite_or_null(units::to_gyr(c.diffusion_time)),
            "delta": finite_or_null(c.strength),
            "delta_i_rms_8gyr_kpc_km_s": c.rms_action_change_at_bar_age,
        })).collect::<Vec<_>>(),
        "bars": s.bars.iter().map(|row| bar_row_json(scenario, row)).collect::<Vec<_>>(),
        "tidal": {
            "mass_max_msun": scenario.subhaloes.mass_max,
            "d_ii_kpc2_km2_s2_per_gyr": units::per_time_unit_to_per_gyr(s.tidal.diffusion),
            "quadrature_relative_check": s.tidal.quadrature_check,
            "d_ii_fixed_centre_kpc2_km2_s2_per_gyr": units::per_time_unit_to_per_gyr(s.tidal.fixed_centre),
            "t_diff_gyr": finite_or_null(units::to_gyr(s.tidal.diffusion_time)),
        },
    })
}

/// The model's choices in words, for the head of the table.
fn describe(scenario: &Scenario) -> Vec<String> {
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
    if h.kick == KickFrame::Tidal {
        lines.push(
            "note: kick = \"tidal\": the paper's closed form (and so every D_II below but the \
             tidal line) is for the fixed centre; the tidal D_II is the numerical integral shown \
             after the cumulative table, and the Monte Carlo applies the tidal kick"
                .to_string(),
        );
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

/// The readable report (units on every number).
pub fn summary_text(scenario: &Scenario, s: &AnalyticSummary) -> String {
    let res = &s.resonance;
    let ferrers = scenario.bar.model == BarModel::Ferrers;
    let mut out = format!("erasure analytic: {}\n", scenario.source);
    for line in describe(scenario) {
        out.push_str(&format!("  {line}\n"));
    }
    out.push('\n');

    let mut t = Table::new(&["quantity", "value", "unit"]).titled(format!(
        "Resonance n_r = {}, n_phi = {} (paper sec:mathe_background)",
        res.order.n_r, res.order.n_phi
    ));
    let (radius_label, exact_label, epsilon_label) = if ferrers {
        (
            "r_res, root in the halo + Ferrers potential",
            "r_res, exact root (the same)",
            "epsilon = |m = 2 amplitude of Phi_Ferrers(r_res)|",
        )
    } else {
        (
            "r_res, flat curve (eq. res_radius)",
            "r_res, exact root in the cored halo",
            "epsilon = |Phi_b(r_res)| (eq. epsilon)",
        )
    };
    let rows = [
        (radius_label, number(res.radius, 5), "kpc"),
        (exact_label, number(res.radius_exact, 5), "kpc"),
        ("v_c(r_res), halo", number(res.circular_velocity, 5), "km/s"),
        ("|alpha| (eq. alpha)", number(res.alpha.abs(), 4), "kpc^-2"),
        (epsilon_label, number(res.epsilon, 4), "(km/s)^2"),
        (
            "Delta I_half = sqrt(4 epsilon/|alpha|)",
            number(s.half_width, 4),
            "kpc km/s",
        ),
        (
            "tau_lib = 2 pi/sqrt(|alpha| epsilon)",
            number(units::to_gyr(s.libration_period), 4),
            "Gyr",
        ),
    ];
    for (name, value, unit) in rows {
        t.push_row([name.to_string(), value, unit.to_string()]);
    }
    out.push_str(&format!("{t}\n"));

    let mut t = Table::new(&[
        "resonance",
        "n_r",
        "n_phi",
        "r_res [kpc]",
        "Delta I_half / Delta I_CR",
    ])
    .titled(format!(
        "Half-widths relative to co-rotation (Table tab:resonances; analytic bar, any \
         normalisation) at Omega_p = {} km/s/kpc",
        number(scenario.bar.pattern_speed, 3)
    ));
    for h in &s.half_width_ratios {
        t.push_row([
            h.name.to_string(),
            h.order.n_r.to_string(),
            h.order.n_phi.to_string(),
            number(h.radius, 4),
            format!("{:.3}", h.ratio),
        ]);
    }
    out.push_str(&format!("{t}\n"));

    let p = &s.population;
    let mut t = Table::new(&["quantity", "value", "unit"])
        .titled("Subhaloes seen by a star at r_res (sec:many_subhaloes)");
    let rows = [
        (
            "N_loc(r_res), whole mass range",
            number(p.local_density, 4),
            "kpc^-3",
        ),
        ("P(r_res)", number(p.radial_density, 4), "kpc^-3"),
        (
            "V = int lambda f/u du",
            number(p.velocity_integral, 4),
            "s/km",
        ),
        ("<u>", number(p.mean_relative_speed, 4), "km/s"),
        (
            "encounter rate per star (b < b_max)",
            number(units::per_time_unit_to_per_myr(p.encounter_rate), 4),
            "per Myr",
        ),
        (
            "B(1e8 M_sun), full form",
            number(p.impact_integral_at_1e8, 4),
            "(dimensionless)",
        ),
    ];
    for (name, value, unit) in rows {
        t.push_row([name.to_string(), value, unit.to_string()]);
    }
    out.push_str(&format!("{t}\n"));

    let mut t = Table::new(&[
        "M_max [M_sun]",
        "D_II(<M) [kpc^2 (km/s)^2/Gyr]",
        "t_diff [Gyr]",
        "Delta",
        "Delta I_rms(8 Gyr) [kpc km/s]",
        "/ Delta I_half",
    ])
    .titled(format!(
        "Cumulative over subhalo mass from {} M_sun (eqs. diffusion, t_diff, total_I)",
        number(scenario.subhaloes.mass_min, 3)
    ));
    for c in &s.cumulative {
        t.push_row([
            number(c.mass_max, 3),
            number(units::per_time_unit_to_per_gyr(c.diffusion), 4),
            number(units::to_gyr(c.diffusion_time), 4),
            number(c.strength, 3),
            number(c.rms_action_change_at_bar_age, 4),
            number(c.rms_action_change_at_bar_age / s.half_width, 3),
        ]);
    }
    out.push_str(&t.to_string());
    let erased = s
        .cumulative
        .iter()
        .find(|c| units::to_gyr(c.diffusion_time) < BAR_AGE_GYR);
    out.push_str(&match erased {
        Some(c) => format!(
            "  t_diff(<M) falls below the bar age ({BAR_AGE_GYR} Gyr) once subhaloes up to M = {} M_sun are counted.\n",
            number(c.mass_max, 3)
        ),
        None => format!(
            "  t_diff(<M) stays above the bar age ({BAR_AGE_GYR} Gyr) over the whole mass range.\n"
        ),
    });
    let tidal = &s.tidal;
    out.push_str(&format!(
        "  tidal kick (star minus Galactic centre, same straight line; numerical integral): \
         D_II(<{} M_sun) = {} kpc^2 (km/s)^2/Gyr, {:.3} of the fixed-centre {}; t_diff = {} Gyr \
         (the same quadrature on the fixed-centre kick is within {:.1e} of its closed form)\n",
        number(scenario.subhaloes.mass_max, 3),
        number(units::per_time_unit_to_per_gyr(tidal.diffusion), 4),
        tidal.diffusion / tidal.fixed_centre,
        number(units::per_time_unit_to_per_gyr(tidal.fixed_centre), 4),
        number(units::to_gyr(tidal.diffusion_time), 4),
        tidal.quadrature_check,
    ));
    out.push('\n');
    out.push_str(&bar_comparison_text(scenario, &s.bars));
    out
}

/// The row's name; the fitted Ferrers bar names the normalisation of the bar it was fitted to
/// (the scenario's, as in `erasure ferrers-fit`).
fn bar_label(kind: BarKind, scenario: &Scenario) -> &'static str {
    match kind {
        BarKind::AnalyticCorotation => "analytic, corotation",
        BarKind::AnalyticAsPrinted => "analytic, as_printed",
        BarKind::Ferrers => "Ferrers (ferrers_* keys)",
        BarKind::FerrersFitted => match scenario.bar.normalisation {
            BarNormalisation::Corotation => "Ferrers fitted to corotation",
            BarNormalisation::AsPrinted => "Ferrers fitted to as_printed",
        },
    }
}

/// The three-bar table (DESIGN.md 2.6), with a line per bar saying what it is; `*` marks the
/// scenario's own bar.
pub fn bar_comparison_text(scenario: &Scenario, rows: &[BarComparisonRow]) -> String {
    let mass_max = number(scenario.subhaloes.mass_max, 3);
    let below = number(COMPARISON_MASS.min(scenario.subhaloes.mass_max), 3);
    let h_dii = format!("D_II(<{mass_max}) [kpc^2 (km/s)^2/Gyr]");
    let h_below = format!("t_diff(<{below}) [Gyr]");
    let h_tdiff = format!("t_diff(<{mass_max}) [Gyr]");
    let h_delta = format!("Delta(<{mass_max})");
    let mut t = Table::new(&[
        "bar",
        "r_res [kpc]",
        "epsilon [(km/s)^2]",
        "Delta I_half [kpc km/s]",
        "tau_lib [Gyr]",
        &h_dii,
        &h_below,
        &h_tdiff,
        &h_delta,
    ])
    .titled(
        "The bars side by side (DESIGN.md 2.6: they are not the same bar); * = this scenario's bar"
            .to_string(),
    );
    for row in rows {
        let mark = if row.is_scenario_bar { "* " } else { "  " };
        let mut cells = vec![format!("{mark}{}", bar_label(row.kind, scenario))];
        match &row.numbers {
            Ok(n) => cells.extend([
                number(n.resonance.radius, 4),
                number(n.resonance.epsilon, 4),
                number(n.half_width, 4),
                number(units::to_gyr(n.libration_period), 3),
                number(units::per_time_unit_to_per_gyr(n.diffusion), 4),
                number(units::to_gyr(n.diffusion_time_below_1e8), 4),
                number(units::to_gyr(n.diffusion_time), 4),
                number(n.strength, 3),
            ]),
            Err(_) => cells.extend(std::iter::repeat_n("-".to_string(), 8)),
        }
        t.push_row(cells);
    }
    let mut out = t.to_string();
    for row in rows {
        let what = match (&row.numbers, row.ferrers, row.fit_relative_rms_residual) {
            (Err(reason), ..) => format!("unavailable: {reason}"),
            (Ok(_), Some(p), residual) => {
                let fit = residual.map_or(String::new(), |r| {
                    format!(
                        " (fit as `erasure ferrers-fit`: R from r_b to 1.5 r_CR, axis ratios held; \
                         rms force residual {} of the analytic force)",
                        number(r, 3)
                    )
                });
                format!(
                    "M = {} M_sun, a = {} kpc, b/a = {}, c/a = {}{fit}; r_res from the full \
                     potential, epsilon from its m = 2 component",
                    number(p.mass, 4),
                    number(p.semi_major_axis, 4),
                    number(p.axis_ratio_y, 3),
                    number(p.axis_ratio_z, 3)
                )
            }
            (Ok(_), None, _) => format!(
                "A = {}, r_b = {} kpc; r_res flat-curve, epsilon = |Phi_b(r_res)|",
                number(scenario.bar.strength, 3),
                number(scenario.bar.scale_length, 3)
            ),
        };
        out.push_str(&format!("  {}: {what}\n", bar_label(row.kind, scenario)));
    }
    out.push_str(
        "  Everything but the bar (halo, resonance order, subhaloes, v_*) is this scenario's.\n",
    );
    out
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let scenario = crate::scenario::load(args.scenario.as_deref())?;
    let s = summary(&scenario)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary_json(&scenario, &s))?
        );
    } else {
        print!("{}", summary_text(&scenario, &s));
    }
    Ok(())
}
