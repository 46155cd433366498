//! The Monte Carlo's setup from a scenario and the ensemble run; its result is
//! `montecarlo::summary::RunSummary` (the run's report), built by `summarise`.

use super::ReportError;
use crate::montecarlo::encounter::KickModel;
use crate::montecarlo::ensemble::{self, EnsembleSpec, StarRecord};
use crate::montecarlo::star::{Initial, Mode};
use crate::montecarlo::summary::{RunSetup, RunSummary, summarise};
use crate::scenario::{EnsembleMode, InitialCondition, KickFrame, Scenario};

/// The run's setup from a validated scenario (internal units).
pub fn setup(scenario: &Scenario) -> Result<RunSetup, ReportError> {
    let resonance = scenario.resonance()?;
    let e = &scenario.ensemble;
    Ok(RunSetup {
        resonance,
        population: scenario.population(),
        kick: match scenario.subhaloes.kick {
            KickFrame::FixedCentre => KickModel::FixedCentre,
            KickFrame::Tidal => KickModel::Tidal,
        },
        mode: match e.mode {
            EnsembleMode::Pendulum => Mode::Pendulum,
            EnsembleMode::Free => Mode::Free,
        },
        spec: EnsembleSpec {
            seed: scenario.seed,
            stars: e.stars,
            initial: match e.initial {
                InitialCondition::Centre => Initial::Centre,
                InitialCondition::Island => Initial::Island,
                InitialCondition::Orbit => Initial::Orbit {
                    amplitude: e.libration_amplitude,
                },
            },
            duration: e.duration,
            output_interval: e.output_interval,
        },
        steps_per_libration: e.steps_per_libration,
    })
}

/// Run a whole scenario; `progress` is called once per finished star.
pub fn run_scenario(
    setup: &RunSetup,
    threads: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<StarRecord>, RunSummary), ReportError> {
    let sampler = setup.sampler();
    let dynamics = setup.dynamics();
    let records = ensemble::run(&setup.spec, &dynamics, &sampler, threads, progress)?;
    let summary = summarise(setup, &records);
    Ok((records, summary))
}
