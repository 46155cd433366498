//! Every figure's data for `erasure figures` and `validation/REPORT.md`: which runs and which
//! variants at which sizes ([`FigureSizes`]), computed in stages announced to a progress
//! callback ([`stage_labels`]).

use super::FigureDataError;
use super::analytic::{AnalyticFigures, SeparatrixFigure, analytic_figures};
use super::flyby::{ComparisonFigure, KickResponseFigure, comparison_maps, kick_response_shipped};
use super::monte_carlo::{McRun, mc_runs};
use super::orbits::{OrbitFigures, orbit_figures};
use super::rare::{RareEventRun, rare_event_run};
use crate::report::ensemble_views::{KickDistribution, PhaseSpace, kick_distribution, phase_space};
use crate::report::flyby::{FlybyGridReport, FlybyMapReport};
use crate::report::variants::mc_run_sets;
use crate::scenario::{EnsembleConfig, Scenario};
use toml::Value;

/// The Monte Carlo run size of `erasure figures`: `quick` (2e3 stars per run, about two minutes
/// for all figures on 2 cores) or full (1e5 stars per run).
pub fn mc_stars(quick: bool) -> u64 {
    if quick { 2_000 } else { 100_000 }
}

/// How large the runs behind the figures are. `None` for a flyby grid or map: the scenario's own
/// `[flyby]` sizes (the paper's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureSizes {
    /// Reduced runs: said on every figure whose data are reduced.
    pub quick: bool,
    /// Stars per Monte Carlo run of [`mc_run_sets`].
    pub mc_stars: u64,
    /// Stars of the 1 Gyr kick-sum distribution.
    pub distribution_stars: u64,
    /// Stars per ensemble of the (theta, x) snapshots.
    pub phase_space_stars: u64,
    /// Stars per conditioned ensemble (one per k) and in the unconditioned run of the rare-event
    /// figure.
    pub rare_event_stars: u64,
    /// (impact parameters, speeds, slow angles) of the `fig:comparison_slow` grid.
    pub flyby_grid: Option<(usize, usize, usize)>,
    /// (masses, scale radii, slow angles) of the `fig:DeltaI_grid` map.
    pub flyby_map: Option<(usize, usize, usize)>,
}

impl FigureSizes {
    /// `erasure figures --quick` (about two minutes on 2 cores): 2000 stars per run, 2e4 stars
    /// for the kick distribution, 2000 per phase-space ensemble and per rare-event ensemble, the
    /// flyby grid at 20 x 20 x 2 (the paper's 40 x 40, 4 slow angles: 8 times the orbits), the
    /// map as the scenario's.
    pub fn quick() -> Self {
        Self {
            quick: true,
            mc_stars: mc_stars(true),
            distribution_stars: 20_000,
            phase_space_stars: 2_000,
            rare_event_stars: 2_000,
            flyby_grid: Some((20, 20, 2)),
            flyby_map: None,
        }
    }

    /// Full size: 1e5 stars per run, 1e6 for the kick distribution, 5000 per phase-space
    /// ensemble (more would only hide each other), 2e4 per rare-event ensemble (nine of them, k =
    /// 0..8, each about as costly as a run of the lowered weak_kick_limit), the scenario's flyby
    /// grid and map.
    pub fn full() -> Self {
        Self {
            quick: false,
            mc_stars: mc_stars(false),
            distribution_stars: 1_000_000,
            phase_space_stars: 5_000,
            rare_event_stars: 20_000,
            flyby_grid: None,
            flyby_map: None,
        }
    }

    pub fn of(quick: bool) -> Self {
        if quick { Self::quick() } else { Self::full() }
    }
}

/// The data of every figure, and the results behind the validation report.
#[derive(Clone, Debug)]
pub struct FigureData {
    /// The sizes the data were computed at (the figures say which are reduced).
    pub sizes: FigureSizes,
    pub analytic: AnalyticFigures,
    pub kick_response: KickResponseFigure,
    /// The runs of [`mc_run_sets`], in its order.
    pub runs: Vec<McRun>,
    /// The base scenario's `[ensemble]` (sampler, initial condition, duration) the runs share.
    pub ensemble: EnsembleConfig,
    pub flyby_grid: FlybyGridReport,
    /// `fig:comparison_slow`: the grid at the paper's reference delay, 0.025 Gyr.
    pub comparison: ComparisonFigure,
    /// `fig:DeltaI_grid`: the analytic bar, then the Ferrers bar.
    pub flyby_maps: Vec<FlybyMapReport>,
    pub orbits: OrbitFigures,
    /// One star's Delta I after 1 Gyr of free diffusion, 60 bins.
    pub kick_distribution: KickDistribution,
    /// (theta, x) snapshots at 0, 1, 4 and 8 Gyr: (label, ensemble) for each bar.
    pub phase_space: Vec<(String, PhaseSpace)>,
    pub rare_events: RareEventRun,
}

impl FigureData {
    /// The pendulum contours `fig:separatrix` and `fig_mc_phase_space` draw.
    pub fn separatrix(&self) -> &SeparatrixFigure {
        &self.analytic.separatrix
    }
}

/// The stages of [`figure_data`] after the analytic figures, as announced to `progress`.
pub fn stage_labels() -> Vec<String> {
    let mut l: Vec<String> = mc_run_sets()
        .iter()
        .map(|(label, _)| format!("Monte Carlo run: {label}"))
        .collect();
    l.extend(
        [
            "flyby grid (fig_comparison_slow, Table 2)",
            "flyby map (fig_DeltaI_grid)",
            "orbits (fig_resonance, fig_orbits, fig_orbits_more)",
            "kick-sum distribution at 1 Gyr",
            "(theta, x) snapshots",
            "rare events: P(escape | k) (fig_mc_rare_events)",
        ]
        .map(String::from),
    );
    l
}

/// `base` with integer `[flyby]` sizes replaced, where given.
fn with_sizes(
    base: &Scenario,
    keys: [&str; 3],
    sizes: Option<(usize, usize, usize)>,
) -> Result<Scenario, FigureDataError> {
    let mut s = base.clone();
    if let Some((a, b, c)) = sizes {
        for (key, v) in keys.into_iter().zip([a, b, c]) {
            s = s.with_override(key, Value::Integer(v as i64))?;
        }
    }
    Ok(s)
}

/// Every figure's data: the analytic ones, then the Monte Carlo runs, the flyby grid and map,
/// the orbits, the kick-sum distribution, the phase-space snapshots and the rare-event run, at
/// the sizes `sizes`. `progress(label, i, n)` is called before each stage of [`stage_labels`].
pub fn figure_data(
    base: &Scenario,
    sizes: &FigureSizes,
    threads: Option<usize>,
    progress: &dyn Fn(&str, usize, usize),
) -> Result<FigureData, FigureDataError> {
    let labels = stage_labels();
    let n = labels.len();
    let mut stage = 0;
    let mut next = || {
        progress(&labels[stage], stage, n);
        stage += 1;
    };
    let analytic = analytic_figures(base)?;
    let kick_response = kick_response_shipped()?;
    let sets = mc_run_sets();
    let mut runs = Vec::with_capacity(sets.len());
    for (label, overrides) in &sets {
        next();
        runs.extend(mc_runs(
            base,
            sizes.mc_stars,
            &[(label, overrides.as_slice())],
            threads,
            &|_, _, _| {},
        )?);
    }
    let grid_keys = [
        "flyby.grid_impact_parameters",
        "flyby.grid_speeds",
        "flyby.grid_slow_angles",
    ];
    let map_keys = [
        "flyby.map_masses",
        "flyby.map_scale_radii",
        "flyby.grid_slow_angles",
    ];
    next();
    let flyby_grid =
        crate::report::flyby_grid(&with_sizes(base, grid_keys, sizes.flyby_grid)?, &|| {})?;
    next();
    let map_scenario = with_sizes(base, map_keys, sizes.flyby_map)?;
    let flyby_maps = ["analytic", "ferrers"]
        .into_iter()
        .map(|bar| {
            let s = map_scenario.with_override("bar.model", Value::String(bar.into()))?;
            Ok(crate::report::flyby_map(&s, &|| {})?)
        })
        .collect::<Result<_, FigureDataError>>()?;
    next();
    let orbits = orbit_figures(base)?;
    next();
    let kick_distribution = kick_distribution(base, sizes.distribution_stars, 1.0, 60, threads)?;
    next();
    let times = [0.0, 1.0, 4.0, 8.0];
    let ferrers = base.with_override("bar.model", Value::String("ferrers".into()))?;
    let phase_space = [("analytic bar", base), ("Ferrers bar", &ferrers)]
        .into_iter()
        .map(|(label, s)| {
            let p = phase_space(s, sizes.phase_space_stars, &times, 0.5, threads)?;
            Ok((label.to_string(), p))
        })
        .collect::<Result<_, FigureDataError>>()?;
    next();
    let rare_events = rare_event_run(base, sizes.rare_event_stars, threads)?;
    Ok(FigureData {
        sizes: *sizes,
        analytic,
        kick_response,
        runs,
        ensemble: base.ensemble.clone(),
        comparison: comparison_maps(&flyby_grid, 0.025),
        flyby_grid,
        flyby_maps,
        orbits,
        kick_distribution,
        phase_space,
        rare_events,
    })
}
