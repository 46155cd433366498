//! `erasure analytic [SCENARIO] [--json]`: every analytic number of the paper's model for one
//! scenario. Load, compute (`report::analytic`), render (JSON with its provenance, or the text
//! table of `output::table::analytic_text`), emit.

use crate::output::stdout::emit;
use crate::provenance::{Provenance, json_with_provenance};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load(&[])?;
    let report = crate::report::analytic(&scenario)?;
    let text = if args.json {
        json_with_provenance(&Provenance::of(&scenario), &report)?
    } else {
        crate::output::table::analytic_text(&report)
    };
    emit(&text)?;
    Ok(())
}
