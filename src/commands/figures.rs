//! `erasure figures [SCENARIO] [--set KEY=VALUE] [--out DIR] [--quick]`: the paper's figures and
//! the Monte Carlo figures as PNG and SVG, drawn from the same typed reports the JSON outputs
//! carry (`output::figures`). Load, compute (the analytic reports of the scenario's variants,
//! eight Monte Carlo runs, a flyby grid and map, sampled orbits, a kick-sum distribution,
//! phase-space snapshots and a rare-event run), draw, list what was written.

use crate::output::stdout::emit;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: super::ScenarioArgs,
    /// Directory the figures are written to (created if absent; figures of the same names in it
    /// are replaced, nothing else is touched).
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    /// Reduced runs (2000 stars per Monte Carlo run instead of 100000 and per rare-event
    /// ensemble instead of 20000, a 20 x 20 flyby grid instead of 40 x 40; about two minutes on
    /// 2 cores); each reduced figure says so.
    #[arg(long)]
    pub quick: bool,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load(&[])?;
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("{}: not a directory", args.out.display());
    }
    let sizes = crate::output::figures::FigureSizes::of(args.quick);
    let terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let progress = |label: &str, i: usize, n: usize| {
        if terminal {
            eprintln!(
                "figures: stage {}/{n}: {label} ({:.0} s elapsed)",
                i + 1,
                started.elapsed().as_secs_f64()
            );
        }
    };
    let figures = crate::output::figures::all_figures(&scenario, &sizes, None, &progress)?.figures;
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
