//! One file per command: load the scenario, call the library, hand results to a writer.

pub mod analytic;
pub mod common;
pub mod figures;
pub mod flyby;
pub mod kick_response;
pub mod merge;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod orbits;
pub mod resume;
pub mod run;
pub mod scan;

use crate::scenario::error::{echoed, shortened};
use crate::scenario::{Override, Scenario, ScenarioError, parse_assignment};
use std::path::PathBuf;

/// The scenario of every command: a file (or the embedded fiducial one) and `--set` overrides.
#[derive(Debug, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Override one scenario key, e.g. `--set subhaloes.wdm_mass_kev=3 --set ensemble.stars=100`
    /// (repeatable; the value is TOML, or a bare word taken as a string; recorded in every
    /// output's resolved scenario).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = Unechoed(parse_assignment))]
    pub set: Vec<Override>,
}

/// A command's flag that is a shorthand for one `--set` (`--seed N` for `--set seed=N`).
#[derive(Clone, Debug)]
pub struct Shorthand {
    /// The flag, e.g. `--seed`.
    pub flag: &'static str,
    /// The scenario key it sets, e.g. `seed`.
    pub key: &'static str,
    pub value: toml::Value,
}

impl Shorthand {
    /// `--seed 5 (shorthand for --set seed=5)`.
    fn described(&self) -> String {
        let given = match &self.value {
            toml::Value::String(text) => shortened(text),
            other => echoed(&other.to_string()),
        };
        format!(
            "{} {given} (shorthand for --set {}={})",
            self.flag,
            self.key,
            echoed(&self.value.to_string())
        )
    }
}

impl ScenarioArgs {
    /// The scenario with the `--set` overrides and then `shorthands` (a command's shorthand
    /// flags) applied, validated as a file is. The error names a shorthand flag only when the
    /// value refused is that flag's own; otherwise it is the scenario's error naming the key.
    pub fn load(&self, shorthands: &[Shorthand]) -> anyhow::Result<Scenario> {
        let scenario = crate::scenario::load(self.scenario.as_deref())?;
        overridden(scenario, &self.set, shorthands)
    }

    /// The scenario as `erasure kick-response` measures it: [`Self::load`] with `[subhaloes]
    /// response` and `response_table` set aside, in the file and in `--set`
    /// (`scenario::load_measuring`), so that the command the refusal of a calibrated scenario
    /// without a table suggests runs on that same scenario and `--set` keys.
    pub fn load_measuring(&self) -> anyhow::Result<Scenario> {
        let scenario = crate::scenario::load_measuring(self.scenario.as_deref())?;
        let set: Vec<Override> = self
            .set
            .iter()
            .filter(|(key, _)| key != "subhaloes.response" && key != "subhaloes.response_table")
            .cloned()
            .collect();
        overridden(scenario, &set, &[])
    }
}

/// `scenario` with the `--set` overrides `set` and then `shorthands` applied (see
/// [`ScenarioArgs::load`]).
fn overridden(
    scenario: Scenario,
    set: &[Override],
    shorthands: &[Shorthand],
) -> anyhow::Result<Scenario> {
    let overrides: Vec<Override> = set
        .iter()
        .cloned()
        .chain(
            shorthands
                .iter()
                .map(|s| (s.key.to_string(), s.value.clone())),
        )
        .collect();
    scenario.with_overrides(&overrides).map_err(|error| {
        // The shorthands are applied last, so a refused value of their key is theirs.
        let blamed = match &error {
            ScenarioError::Invalid { error, .. } => shorthands.iter().find(|s| s.key == error.key),
            _ => None,
        };
        match blamed {
            Some(shorthand) => anyhow::Error::new(error).context(shorthand.described()),
            None => error.into(),
        }
    })
}

/// A clap value parser from a `fn(&str) -> Result<T, String>` whose error is printed as the
/// function words it: clap's own wording would echo the whole argument, unshortened and
/// unescaped (a 100 kB value, a newline, a bidirectional override), before the function's
/// message, which already quotes it short.
#[derive(Clone, Copy)]
pub struct Unechoed<T>(pub fn(&str) -> Result<T, String>);

impl<T: Clone + Send + Sync + 'static> clap::builder::TypedValueParser for Unechoed<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let flag = arg.map_or_else(|| "the argument".to_string(), |a| a.to_string());
        let text = value.to_str().ok_or_else(|| {
            clap::Error::raw(
                clap::error::ErrorKind::InvalidUtf8,
                format!("{flag}: the value is not UTF-8 text\n"),
            )
            .with_cmd(cmd)
        })?;
        (self.0)(text).map_err(|message| {
            clap::Error::raw(
                clap::error::ErrorKind::ValueValidation,
                format!("{flag}: {message}\n"),
            )
            .with_cmd(cmd)
        })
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
