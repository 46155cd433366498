//! The Monte Carlo's setup from a scenario and the ensemble run; its result is
//! `montecarlo::summary::RunSummary` (the run's report), built by `summarise`.

use super::ReportError;
use crate::montecarlo::accumulate::EnsembleAccumulator;
use crate::montecarlo::ensemble::{EnsembleSpec, StarRow};
use crate::montecarlo::summary::{self, Predictions, RunSetup, RunSummary, summarise};
use crate::scenario::{ResponseModel, Scenario};
use crate::subhalo::response::ResponseTable;

/// The response table of a scenario with `[subhaloes] response = "calibrated"` (the one loading
/// chose for its host, `scenario::response_table`); None with the impulse.
pub fn calibrated_table(scenario: &Scenario) -> Result<Option<ResponseTable>, ReportError> {
    match (scenario.subhaloes.response, &scenario.response_table) {
        (ResponseModel::Impulse, _) => Ok(None),
        (ResponseModel::Calibrated, Some(loaded)) => Ok(Some(loaded.table.clone())),
        // Only a scenario edited in code after loading gets here.
        (ResponseModel::Calibrated, None) => Err(ReportError::Invalid(
            "subhaloes.response = \"calibrated\" but the scenario holds no response table: load \
             it (scenario::parse, Scenario::with_override) after setting the key"
                .into(),
        )),
    }
}

/// The run's setup from a validated scenario (internal units).
pub fn setup(scenario: &Scenario) -> Result<RunSetup, ReportError> {
    let resonance = scenario.resonance()?;
    let e = &scenario.ensemble;
    Ok(RunSetup {
        resonance,
        population: scenario.population(),
        kick: scenario.subhaloes.kick,
        mode: e.mode,
        spec: EnsembleSpec {
            seed: scenario.seed,
            stars: e.stars,
            initial: e.initial,
            duration: e.duration,
            output_interval: e.output_interval,
        },
        steps_per_libration: e.steps_per_libration,
        response: calibrated_table(scenario)?,
        sampler: e.sampler,
    })
}

/// A whole run: the accumulator of all its stars, their final states if asked for, the summary.
pub struct RunOutput {
    pub accumulator: EnsembleAccumulator,
    pub stars: Option<Vec<StarRow>>,
    pub summary: RunSummary,
}

/// Run a whole scenario (predictions first, then the stars, then the reduction), keeping the
/// per-star rows if `per_star`; `progress` is called once per finished star.
pub fn run_scenario(
    setup: &RunSetup,
    threads: Option<usize>,
    per_star: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<RunOutput, ReportError> {
    let predictions = Predictions::new(setup);
    let sampler = setup.sampler();
    let range = 0..setup.spec.stars;
    let (accumulator, rows) = summary::run_sampled(
        setup,
        &predictions,
        &sampler,
        range,
        threads,
        per_star,
        progress,
    )?;
    let stars = per_star.then_some(rows);
    let mut summary = summarise(setup, &predictions, &accumulator);
    summary.hybrid = sampler.diagnostics().cloned();
    Ok(RunOutput {
        accumulator,
        stars,
        summary,
    })
}

/// The accumulator of the stars `range` of a run (a part of a job array: `erasure run
/// --star-range A..B --partial FILE`), with the predictions its free series needs computed
/// here. Accumulators of the parts of 0..N merged in star order give the bits of
/// [`run_scenario`]'s (`montecarlo::accumulate`).
pub fn run_range(
    setup: &RunSetup,
    range: std::ops::Range<u64>,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<EnsembleAccumulator, ReportError> {
    let predictions = Predictions::new(setup);
    Ok(summary::run(setup, &predictions, range, threads, progress)?)
}

/// The summary of a run from its merged accumulator (`erasure merge`): the predictions and the
/// sampler's diagnostics computed once, as [`run_scenario`] does, so that the accumulator of
/// all the stars gives the summary of one run bit for bit.
pub fn summarise_accumulator(setup: &RunSetup, accumulator: &EnsembleAccumulator) -> RunSummary {
    let predictions = Predictions::new(setup);
    let mut summary = summarise(setup, &predictions, accumulator);
    summary.hybrid = setup.sampler().diagnostics().cloned();
    summary
}
