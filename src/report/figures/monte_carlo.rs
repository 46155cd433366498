//! The Monte Carlo runs behind the `fig_mc_*` figures and the Monte Carlo rows of
//! `validation/REPORT.md`.

use super::FigureDataError;
use crate::montecarlo::summary::RunSummary;
use crate::scenario::Scenario;

/// One Monte Carlo run of a scenario variant for the `fig_mc_*` figures: its label, the overrides
/// that made it (`section.key`, TOML value as text) and its [`RunSummary`] (the same reduction
/// `erasure run` writes), with the wall time it took.
#[derive(Clone, Debug)]
pub struct McRun {
    pub label: String,
    pub overrides: Vec<(String, String)>,
    pub summary: RunSummary,
    pub wall_seconds: f64,
}

/// The Monte Carlo runs of `base` with `stars` stars and each set of overrides, by
/// `report::run::run_scenario` (the scenario's sampler: hybrid by default). `progress(label, i,
/// n)` is called before run i of n; `threads` as for `erasure run`.
pub fn mc_runs(
    base: &Scenario,
    stars: u64,
    sets: &[(&str, &[(&str, toml::Value)])],
    threads: Option<usize>,
    progress: &dyn Fn(&str, usize, usize),
) -> Result<Vec<McRun>, FigureDataError> {
    let base = base.with_override("ensemble.stars", toml::Value::Integer(stars as i64))?;
    let mut runs = Vec::with_capacity(sets.len());
    for (i, (label, overrides)) in sets.iter().enumerate() {
        progress(label, i, sets.len());
        let mut s = base.clone();
        for (key, value) in overrides.iter() {
            s = s.with_override(key, value.clone())?;
        }
        let started = std::time::Instant::now();
        let setup = crate::report::run::setup(&s)?;
        let out = crate::report::run::run_scenario(&setup, threads, false, &|| {})?;
        runs.push(McRun {
            label: label.to_string(),
            overrides: overrides
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            summary: out.summary,
            wall_seconds: started.elapsed().as_secs_f64(),
        });
    }
    Ok(runs)
}
