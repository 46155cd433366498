//! The command line: turns flags into a request and hands it to `commands`. Nothing else.

use crate::commands;
use clap::{Parser, Subcommand};

/// Can the Milky Way's dark subhaloes erase the stars trapped in the Galactic bar's resonances?
///
/// Every command takes an optional SCENARIO (a TOML file; its keys are in docs/scenario_keys.md). Without
/// one it runs the embedded fiducial scenario (the paper's CDM model).
#[derive(Debug, Parser)]
#[command(name = "erasure", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The paper's analytic model: resonance, half-widths, population, D_II and t_diff.
    Analytic(commands::analytic::Args),
    /// The encounter Monte Carlo: kick an ensemble of resonant stars with sampled subhaloes.
    Run(commands::run::Args),
    /// The orbit ensemble: resonant stars integrated through their sampled subhalo encounters.
    Orbits(commands::orbits::Args),
    /// Join the parts of a job array (`run --star-range A..B --partial PART.h5`) into one run.
    Merge(commands::merge::Args),
    /// A parameter scan: one run per point of a product of `--vary` overrides, one HDF5 file.
    Scan(commands::scan::Args),
    /// Continue a checkpointed run (`run --checkpoint FILE.h5 --checkpoint-every-gyr X`).
    Resume(commands::resume::Args),
    /// One test-particle flyby in the barred Galaxy, against the impulse approximation.
    Flyby(commands::flyby::FlybyArgs),
    /// The paper's (M, b, |w|) grid of flybys and its R^2 table (Table 2).
    FlybyGrid(commands::flyby::GridArgs),
    /// Delta I / Delta I_half over (M, r_s) at fixed b and |w|.
    FlybyMap(commands::flyby::MapArgs),
    /// Fit a Ferrers bar whose bar-only force matches the analytic bar along the major axis.
    FerrersFit(commands::flyby::FerrersFitArgs),
    /// The impulse calibrated from flybys: response R(M, b, u) in both frames.
    KickResponse(commands::kick_response::Args),
    /// PNG and SVG figures: the paper's (analytic reports, flyby grid and map, orbits) and the
    /// Monte Carlo ones (escaped fractions, kicks, kick response, phase space, rare events).
    Figures(commands::figures::Args),
}

/// Run the parsed command.
pub fn execute(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Analytic(args) => commands::analytic::execute(args),
        Command::Run(args) => commands::run::execute(args),
        Command::Orbits(args) => commands::orbits::execute(args),
        Command::Merge(args) => commands::merge::execute(args),
        Command::Scan(args) => commands::scan::execute(args),
        Command::Resume(args) => commands::resume::execute(args),
        Command::Flyby(args) => commands::flyby::execute_flyby(args),
        Command::FlybyGrid(args) => commands::flyby::execute_grid(args),
        Command::FlybyMap(args) => commands::flyby::execute_map(args),
        Command::FerrersFit(args) => commands::flyby::execute_ferrers_fit(args),
        Command::KickResponse(args) => commands::kick_response::execute(args),
        Command::Figures(args) => commands::figures::execute(args),
    }
}
