//! `erasure figures [SCENARIO] [--set KEY=VALUE] [--out DIR]`: the paper's figures as PNG and SVG,
//! drawn from the same typed reports the JSON outputs carry (`output::figures`). Load, compute
//! (the reports of the scenario's variants), draw, list what was written.

use crate::output::stdout::emit;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Directory the figures are written to (created if absent; figures of the same names in it
    /// are replaced, nothing else is touched).
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load(&[])?;
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("{}: not a directory", args.out.display());
    }
    let figures = crate::output::figures::analytic_figures(&scenario, "")?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the directory: {e}", args.out.display()))?;
    let mut listing = String::new();
    for figure in &figures {
        crate::output::plot::write(figure, &args.out)?;
        for ext in ["png", "svg"] {
            listing.push_str(&format!(
                "written: {}\n",
                args.out.join(format!("{}.{ext}", figure.name)).display()
            ));
        }
    }
    emit(&listing)?;
    Ok(())
}
