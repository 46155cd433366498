//! What produced an output: the command line, the program's version and git commit (recorded
//! at build time), the seed and the resolved scenario. One [`Provenance`] is written into every
//! output: as the top-level `"provenance"` object of every `--json` (see [`WithProvenance`]) and
//! as the root attributes `command`, `version`, `git_commit`, `seed`, `scenario` of every HDF5
//! file (`output::h5file::write_provenance`).

use crate::scenario::Scenario;
use serde::Serialize;

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit of the program that produced the outputs, as its front end (the `erasure`
/// binary, which records it at build time) set it with [`record_git_commit`]; "unknown" for a
/// library caller that did not.
pub fn git_commit() -> &'static str {
    GIT_COMMIT.get().copied().unwrap_or("unknown")
}

/// Set once, at start-up, by the front end. The commit lives in the binary rather than in this
/// library so that a new commit relinks the binary instead of rebuilding the library.
static GIT_COMMIT: std::sync::OnceLock<&'static str> = std::sync::OnceLock::new();

/// Records the commit every output of this process carries (the first call wins): the
/// binary's commit, with "-dirty" when its work tree had uncommitted changes.
pub fn record_git_commit(commit: &'static str) {
    let _ = GIT_COMMIT.set(commit);
}

/// The provenance of one output.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Provenance {
    /// The full command line of the process that wrote the output, arguments separated by
    /// spaces (an argument with a space or a quote is shown in double quotes, `"` escaped).
    pub command: String,
    pub version: &'static str,
    pub git_commit: &'static str,
    /// `seed` of the resolved scenario (every random stream derives from it).
    pub seed: u64,
    /// The resolved scenario as TOML, every key with the value that ran (external units):
    /// loading it gives back the scenario, so the output can be reproduced from it.
    pub scenario_toml: String,
}

impl Provenance {
    /// The provenance of an output of `scenario` written by this process.
    pub fn of(scenario: &Scenario) -> Self {
        Self::new(scenario.seed, scenario.resolved_toml())
    }

    /// The provenance of an output of the scenario whose resolved TOML is `scenario_toml`
    /// (seed `seed`), written by this process.
    pub fn new(seed: u64, scenario_toml: String) -> Self {
        Self {
            command: command_line(),
            version: VERSION,
            git_commit: git_commit(),
            seed,
            scenario_toml,
        }
    }
}

/// This process's command line, one string.
fn command_line() -> String {
    std::env::args_os()
        .map(|a| {
            let a = a.to_string_lossy();
            if a.is_empty() || a.contains([' ', '"', '\'', '\t', '\n']) {
                format!("\"{}\"", a.replace('\\', "\\\\").replace('"', "\\\""))
            } else {
                a.into_owned()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// A report with its provenance: serialises as one JSON object whose first key is
/// `"provenance"`, followed by the report's own keys.
#[derive(Debug, Serialize)]
pub struct WithProvenance<'a, R: Serialize> {
    pub provenance: &'a Provenance,
    #[serde(flatten)]
    pub report: &'a R,
}

/// `report` as pretty JSON with `provenance` as its first key (the `--json` of every command).
pub fn json_with_provenance<R: Serialize>(
    provenance: &Provenance,
    report: &R,
) -> serde_json::Result<String> {
    let mut text = serde_json::to_string_pretty(&WithProvenance { provenance, report })?;
    text.push('\n');
    Ok(text)
}
