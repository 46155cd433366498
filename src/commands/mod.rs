//! One file per command: load the scenario, call the library, hand results to a writer.

pub mod analytic;
pub mod figures;
pub mod flyby;
pub mod kick_response;
pub mod merge;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod resume;
pub mod run;
pub mod scan;

use crate::scenario::{Override, Scenario, parse_assignment};
use std::path::PathBuf;

/// The scenario of every command: a file (or the embedded fiducial one) and `--set` overrides.
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Override one scenario key, e.g. `--set subhaloes.wdm_mass_kev=3 --set ensemble.stars=100`
    /// (repeatable; the value is TOML, or a bare word taken as a string; recorded in every
    /// output's resolved scenario).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_assignment)]
    pub set: Vec<Override>,
}

impl ScenarioArgs {
    /// The scenario with the `--set` overrides and then `extra` (a command's shorthand flags)
    /// applied, validated as a file is.
    pub fn load(&self, extra: &[Override]) -> anyhow::Result<Scenario> {
        let scenario = crate::scenario::load(self.scenario.as_deref())?;
        let overrides: Vec<Override> = self.set.iter().chain(extra).cloned().collect();
        Ok(scenario.with_overrides(&overrides)?)
    }
}

/// `--force` of every command that writes a file: the one overwrite policy
/// (`output::overwrite`).
#[derive(Debug, clap::Args)]
pub struct ForceArg {
    /// Replace output files that exist. Without it, an existing output file is refused before
    /// any work; even with it, erasure never replaces a checkpoint, a job-array part or a
    /// scenario file (*.toml) by another kind of output.
    #[arg(long)]
    pub force: bool,
}

impl ForceArg {
    /// Set the process's overwrite policy from the flag; call before any output is checked.
    pub fn apply(&self) {
        crate::output::overwrite::allow_replacing(self.force);
    }
}

/// A failed start of worker threads in words: what failed and what to try, for an error
/// that otherwise says only the OS's "Resource temporarily unavailable".
pub fn threads_failed(threads: usize, error: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!(
        "cannot start {threads} worker thread(s): the operating system refused ({error}); each \
         thread needs memory and address space for its stack, so a memory limit (ulimit -v, a \
         cgroup) or a process limit (ulimit -u) can be in the way: try fewer threads \
         (--threads 1) or fewer stars, or raise the limit"
    )
}
