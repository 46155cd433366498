//! The rare-event run behind `fig_mc_rare_events`: the base scenario given the class and sampler
//! of the shipped `scenarios/rare_events.toml`, run and conditioned as `erasure run` does.

use super::FigureDataError;
use crate::report::ReportError;
use crate::scenario::{Scenario, ScenarioError};

/// The rare-event scenario shipped with the program (`scenarios/rare_events.toml`): the class
/// (M >= 1e9 M_sun within 5 kpc) and the hybrid's `weak_kick_limit` that holds it.
pub const RARE_EVENTS_TOML: &str = include_str!("../../../scenarios/rare_events.toml");

/// The rare-event run behind `fig_mc_rare_events`: the overrides that made it from the base
/// scenario (besides `ensemble.stars`), and the [`RareEventsReport`](crate::report::rare::RareEventsReport) `erasure run` prints
/// for it (the same function), with the wall time of the ordinary and the conditioned runs.
#[derive(Clone, Debug)]
pub struct RareEventRun {
    pub overrides: Vec<(String, String)>,
    pub report: crate::report::rare::RareEventsReport,
    pub wall_seconds: f64,
}

/// The overrides that give `base` the `[rare_events]` section and the `[ensemble]
/// weak_kick_limit` of [`RARE_EVENTS_TOML`]; none when `base` has its own section (its class and
/// sampler are then used as they are).
pub fn rare_event_overrides(
    base: &Scenario,
) -> Result<Vec<(String, toml::Value)>, FigureDataError> {
    if base.rare_events.is_some() {
        return Ok(Vec::new());
    }
    let bad = |message: String| {
        FigureDataError::Scenario(ScenarioError::Parse {
            file: "scenarios/rare_events.toml (embedded)".into(),
            message,
        })
    };
    let table: toml::Table = RARE_EVENTS_TOML
        .parse()
        .map_err(|e: toml::de::Error| bad(e.to_string()))?;
    let section = |name: &str| {
        table
            .get(name)
            .and_then(toml::Value::as_table)
            .ok_or_else(|| bad(format!("no [{name}] section")))
    };
    let mut out = Vec::new();
    // the file's limit where it is lower than the base's hybrid one (nothing with the exact
    // sampler, which draws every encounter one by one)
    if let (Some(limit), crate::montecarlo::hybrid::SamplerChoice::Hybrid { weak_kick_limit }) = (
        section("ensemble")?
            .get("weak_kick_limit")
            .and_then(toml::Value::as_float),
        base.ensemble.sampler,
    ) && limit < weak_kick_limit
    {
        out.push((
            "ensemble.weak_kick_limit".to_string(),
            toml::Value::Float(limit),
        ));
    }
    for (key, value) in section("rare_events")? {
        out.push((format!("rare_events.{key}"), value.clone()));
    }
    Ok(out)
}

/// The rare-event run of `base` (with [`rare_event_overrides`]) at `stars` stars per conditioned
/// ensemble and in the unconditioned run: `report::run::run_scenario`, then
/// `report::rare::rare_events`, as `erasure run` does.
pub fn rare_event_run(
    base: &Scenario,
    stars: u64,
    threads: Option<usize>,
) -> Result<RareEventRun, FigureDataError> {
    let overrides = rare_event_overrides(base)?;
    let mut all = overrides.clone();
    all.push((
        "ensemble.stars".to_string(),
        toml::Value::Integer(stars as i64),
    ));
    let s = base.with_overrides(&all)?;
    let Some(config) = &s.rare_events else {
        return Err(FigureDataError::Report(ReportError::Invalid(
            "the rare-event run has no [rare_events] section".into(),
        )));
    };
    let started = std::time::Instant::now();
    let setup = crate::report::run::setup(&s)?;
    let out = crate::report::run::run_scenario(&setup, threads, false, &|| {})?;
    let report = crate::report::rare::rare_events(&setup, config, &out.summary, threads, &|| {})?;
    Ok(RareEventRun {
        overrides: overrides
            .iter()
            .map(|(k, v)| (k.clone(), v.to_string()))
            .collect(),
        report,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}
