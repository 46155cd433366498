//! The scenario variants the figures and `validation/REPORT.md` are computed for, as data: each
//! a list of overrides of the base scenario (`section.key`, TOML value) that the figure code
//! applies with `Scenario::with_override`, and that `tests/physics/dependent_defaults.rs` applies to the
//! shipped scenario's text, so that every variant is the scenario a user gets by the same edit of
//! the file (a default that follows an edited key, r_s following the profile, follows it in the
//! figures too).

use super::paper;
use toml::Value;

fn text(v: &str) -> Value {
    Value::String(v.into())
}

/// The exact Hernquist impulse with its own r_s(M) relation (the default that follows
/// `subhaloes.profile`: 1.05 kpc at 1e8 M_sun; paper Appendix A).
pub fn hernquist_overrides() -> Vec<(&'static str, Value)> {
    vec![("subhaloes.profile", text("hernquist"))]
}

/// The paper's Appendix A variant: the Plummer kick with the Hernquist r_s = 1.05 kpc at 1e8 M_sun.
pub fn appendix_a_overrides() -> Vec<(&'static str, Value)> {
    vec![(
        "subhaloes.scale_radius_at_1e8_kpc",
        Value::Float(crate::scenario::HERNQUIST_SCALE_RADIUS_AT_1E8),
    )]
}

/// The bar normalised by the paper's printed formula (docs/design.md 2.1).
pub fn printed_bar_overrides() -> Vec<(&'static str, Value)> {
    vec![("bar.normalisation", text("as_printed"))]
}

/// `overrides` with the printed bar normalisation if `printed`.
pub fn with_printed_bar(
    mut overrides: Vec<(&'static str, Value)>,
    printed: bool,
) -> Vec<(&'static str, Value)> {
    if printed {
        overrides.extend(printed_bar_overrides());
    }
    overrides
}

/// A pattern speed of Table 1, km/s/kpc.
pub fn pattern_speed_overrides(omega: f64) -> Vec<(&'static str, Value)> {
    vec![("bar.pattern_speed_km_s_kpc", Value::Float(omega))]
}

/// Warm dark matter of `kev` keV.
pub fn wdm_overrides(kev: f64) -> Vec<(&'static str, Value)> {
    vec![("subhaloes.wdm_mass_kev", Value::Float(kev))]
}

/// The subhalo density scaled by `scale`.
pub fn density_overrides(scale: f64) -> Vec<(&'static str, Value)> {
    vec![("subhaloes.density_scale", Value::Float(scale))]
}

/// Kicks scaled by the shipped kick-response table.
pub fn calibrated_overrides() -> Vec<(&'static str, Value)> {
    vec![("subhaloes.response", text("calibrated"))]
}

/// The WDM masses the validation compares with CDM, keV.
pub const VALIDATION_WDM_KEV: [f64; 2] = [5.0, 3.0];

/// The density scalings of `fig:constraints` (scale, the mass up to which t_diff stays above
/// the bar age, M_sun, label).
pub const DENSITY_SCALINGS: [(f64, f64, &str); 2] =
    [(1.0 / 3.0, 1e8, "1/3"), (1.0 / 6.0, 1e9, "1/6")];

/// Every variant `report::validation::validation_rows` computes (the base scenario itself aside).
pub fn validation_variant_sets() -> Vec<Vec<(&'static str, Value)>> {
    let mut out: Vec<Vec<(&'static str, Value)>> = paper::TABLE1_HALF_WIDTH_RATIOS
        .iter()
        .map(|(omega, _)| pattern_speed_overrides(*omega))
        .collect();
    out.push(printed_bar_overrides());
    for (scale, _, _) in DENSITY_SCALINGS {
        for printed in [false, true] {
            out.push(with_printed_bar(density_overrides(scale), printed));
        }
    }
    out.extend(VALIDATION_WDM_KEV.map(wdm_overrides));
    out.push(hernquist_overrides());
    out.push(appendix_a_overrides());
    for printed in [false, true] {
        out.push(with_printed_bar(calibrated_overrides(), printed));
    }
    out
}

/// One figure's scenario variants: (label, overrides of the base scenario).
pub type VariantSets = Vec<(&'static str, Vec<(&'static str, Value)>)>;

/// The scenario variants behind the analytic figures, as data: `report::figures::analytic` builds each
/// with `Scenario::with_override`, and the tests check that each equals the scenario a user gets
/// by the same edit of the scenario file (so a default that follows an edited key, e.g. r_s
/// following the profile, follows it in the figures too).
#[derive(Clone, Debug)]
pub struct AnalyticVariantSets {
    pub models: VariantSets,
    pub timescales: VariantSets,
    pub bars: VariantSets,
    pub constraints: VariantSets,
    pub profiles: VariantSets,
    pub population: VariantSets,
}

impl AnalyticVariantSets {
    pub fn new() -> Self {
        let wdm5 = || wdm_overrides(5.0);
        let wdm3 = || wdm_overrides(3.0);
        let printed = printed_bar_overrides;
        let with_printed = |v| with_printed_bar(v, true);
        let density = density_overrides;
        Self {
            models: vec![
                ("CDM", vec![]),
                ("WDM 5 keV", wdm5()),
                ("WDM 3 keV", wdm3()),
            ],
            timescales: vec![
                ("CDM (bar normalised at co-rotation: ours)", vec![]),
                ("WDM 5 keV", wdm5()),
                ("WDM 3 keV", wdm3()),
                ("CDM, bar as printed (paper)", printed()),
                ("WDM 5 keV, bar as printed", [printed(), wdm5()].concat()),
                ("WDM 3 keV, bar as printed", [printed(), wdm3()].concat()),
            ],
            bars: vec![
                ("Omega_p = 35, A = 0.02, r_b = 1.6 (ours)", vec![]),
                ("Omega_p = 40 km/s/kpc", pattern_speed_overrides(40.0)),
                ("A = 0.01", vec![("bar.strength", Value::Float(0.01))]),
                ("bar as printed", printed()),
            ],
            constraints: vec![
                ("CDM (ours)", vec![]),
                ("CDM x 1/3 (ours)", density(1.0 / 3.0)),
                ("CDM x 1/6 (ours)", density(1.0 / 6.0)),
                ("CDM, bar as printed (paper)", printed()),
                (
                    "CDM x 1/3, bar as printed",
                    with_printed(density(1.0 / 3.0)),
                ),
                (
                    "CDM x 1/6, bar as printed",
                    with_printed(density(1.0 / 6.0)),
                ),
            ],
            profiles: vec![
                ("Plummer, r_s = 1.62 kpc (M/1e8)^1/2", vec![]),
                (
                    "exact Hernquist impulse, r_s = 1.05 kpc (M/1e8)^1/2",
                    hernquist_overrides(),
                ),
                (
                    "paper's Appendix A: Plummer kick, r_s = 1.05 kpc (M/1e8)^1/2",
                    appendix_a_overrides(),
                ),
            ],
            population: vec![
                ("CDM, m0 = 2.52e7 M_sun (ours, Aquarius)", vec![]),
                ("WDM 5 keV", wdm5()),
                ("WDM 3 keV", wdm3()),
                (
                    "CDM, m0 = 2.25e7 M_sun (as printed)",
                    vec![("subhaloes.mass_function_pivot_msun", Value::Float(2.25e7))],
                ),
            ],
        }
    }

    /// Every set of every figure.
    pub fn all(&self) -> impl Iterator<Item = &(&'static str, Vec<(&'static str, Value)>)> {
        [
            &self.models,
            &self.timescales,
            &self.bars,
            &self.constraints,
            &self.profiles,
            &self.population,
        ]
        .into_iter()
        .flatten()
    }
}

impl Default for AnalyticVariantSets {
    fn default() -> Self {
        Self::new()
    }
}

/// The Monte Carlo runs every `fig_mc_*` figure reads, in this order: CDM, WDM 5 keV, WDM 3 keV,
/// bar as printed, Ferrers bar (fixed-centre kicks), then CDM with tidal kicks; then two runs
/// for the diffusion approximation's verdict by mass range, the printed bar with the mass
/// function cut at 1e8 and at 1e9 M_sun.
pub fn mc_run_sets() -> VariantSets {
    vec![
        ("CDM", vec![]),
        (
            "WDM 5 keV",
            vec![("subhaloes.wdm_mass_kev", Value::Float(5.0))],
        ),
        (
            "WDM 3 keV",
            vec![("subhaloes.wdm_mass_kev", Value::Float(3.0))],
        ),
        (
            "CDM, bar as printed",
            vec![("bar.normalisation", text("as_printed"))],
        ),
        ("CDM, Ferrers bar", vec![("bar.model", text("ferrers"))]),
        ("CDM, tidal kicks", vec![("subhaloes.kick", text("tidal"))]),
        (
            "CDM, bar as printed, M < 1e8 M_sun",
            vec![
                ("bar.normalisation", text("as_printed")),
                ("subhaloes.mass_max_msun", Value::Float(1e8)),
            ],
        ),
        (
            "CDM, bar as printed, M < 1e9 M_sun",
            vec![
                ("bar.normalisation", text("as_printed")),
                ("subhaloes.mass_max_msun", Value::Float(1e9)),
            ],
        ),
    ]
}
