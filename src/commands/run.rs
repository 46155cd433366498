//! `erasure run [SCENARIO] [--seed N] [--stars N] [--threads N] [--out FILE.h5] [--json]`.
//! Owned by the Monte Carlo work (H3).

use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML); the embedded fiducial scenario if absent.
    pub scenario: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override `[ensemble] stars`.
    #[arg(long)]
    pub stars: Option<u64>,
    /// Worker threads (never changes a number in the results).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Write the run to this HDF5 file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn execute(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`run` is not implemented yet ({args:?})")
}
