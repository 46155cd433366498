//! `erasure analytic [SCENARIO] [--json]`. Owned by the scenario/analytic work (H2).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let scenario = crate::scenario::load(args.scenario.as_deref())?;
    anyhow::bail!(
        "`analytic` is not implemented yet (scenario {} loaded)",
        scenario.source
    )
}
